"""Estimates with standard errors and 95 % intervals, shared by the fits.

Conventions, stated once for :mod:`pendolo.identify`:

- every estimate carries its standard error (``se``, one standard deviation) and a
  two-sided 95 % confidence interval (``ci95``) from Student's t distribution with the
  fit's residual degrees of freedom;
- a least-squares fit's covariance is the Gauss-Newton one,
  ``cov = s^2 (J^T J)^-1`` with ``s^2 = sum(r^2) / (N - p)``, ``J`` the Jacobian of the
  ``N`` residuals ``r`` with respect to the ``p`` parameters at the solution. It assumes
  independent residuals of equal variance; quantisation of a smooth signal is not quite
  that, so the standard errors are a lower bound on the real uncertainty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["LEVEL", "Estimate", "covariance", "t_quantile"]

Array = NDArray[np.float64]

LEVEL = 0.95
"""Confidence level of every interval."""

MAX_LOG_HALF = 700.0
"""Largest half-width of a log-space interval: ``exp(700) = 1e304``, near a float's end."""

RCOND = 1e-12
"""Singular values of ``J`` below ``RCOND`` times the largest mark a direction unknown."""


def t_quantile(dof: int, level: float = LEVEL) -> float:
    """The two-sided Student t quantile ``t_{(1 + level)/2, dof}``.

    Parameters
    ----------
    dof : int
        Degrees of freedom, >= 1.
    level : float
        Confidence level in (0, 1).

    Examples
    --------
    >>> round(t_quantile(59), 4)              # 60 samples, one mean
    2.001

    Notes
    -----
    ``scipy.special.stdtrit``, the function behind ``scipy.stats.t.ppf``, without the
    second it takes to import ``scipy.stats``.
    """
    from scipy.special import stdtrit

    if dof < 1:
        raise ValueError(f"dof must be >= 1, got {dof!r}")
    return float(stdtrit(dof, 0.5 + level / 2.0))


def covariance(jac: ArrayLike, residuals: ArrayLike, *, eliminated: int = 0
               ) -> tuple[Array, int]:
    """Gauss-Newton covariance of a least-squares fit.

    ``cov = s^2 (J^T J)^-1`` with ``s^2 = sum(r^2) / (N - p - eliminated)``.

    Parameters
    ----------
    jac : array_like, shape (N, p)
        Jacobian of the residuals with respect to the parameters at the solution.
    residuals : array_like, shape (N,)
        Residuals at the solution.
    eliminated : int
        Linear parameters solved for inside the residuals (variable projection, e.g. an
        offset subtracted as a mean): the residuals and ``jac`` are then the projected
        ones, ``cov`` is the exact marginal covariance of the ``p`` others, and each
        eliminated parameter costs one degree of freedom.

    Returns
    -------
    cov : ndarray, shape (p, p)
        Parameter covariance; a direction the data do not determine (a singular value
        of ``J`` below ``RCOND`` times the largest) gets an infinite variance.
    dof : int
        Residual degrees of freedom ``N - p - eliminated``.
    """
    J = np.asarray(jac, dtype=float)
    r = np.asarray(residuals, dtype=float)
    N, p = J.shape
    dof = N - p - eliminated
    if dof < 1:
        raise ValueError(f"need more residuals than parameters, got N = {N}, "
                         f"p = {p} + {eliminated}")
    s2 = float(r @ r) / dof                                   # residual variance
    _, S, Vt = np.linalg.svd(J, full_matrices=False)
    known = S > RCOND * S[0] if S[0] > 0 else np.zeros_like(S, dtype=bool)
    inv_s2 = np.where(known, 1.0 / np.where(known, S, 1.0) ** 2, 0.0)
    cov = (Vt.T * inv_s2) @ Vt * s2                          # s^2 V S^-2 V^T
    if not np.all(known):
        unknown = np.abs(Vt[~known]).max(axis=0) > 1e-6
        cov[unknown, :] = np.inf
        cov[:, unknown] = np.inf
    return cov, dof


@dataclass(frozen=True)
class Estimate:
    """One estimated quantity with its uncertainty."""

    name: str
    """Symbol, e.g. ``"K"``."""
    value: float
    """The estimate, in ``unit``."""
    se: float
    """Standard error (one standard deviation), in ``unit``; inf when not determined."""
    ci95: tuple[float, float]
    """95 % confidence interval, in ``unit``."""
    unit: str
    """SI unit, e.g. ``"V s/rad"``."""

    @classmethod
    def linear(cls, name: str, value: float, se: float, dof: int, unit: str) -> Estimate:
        """An estimate with the symmetric t interval ``value +- t se``.

        A standard error that is not a finite number (an undetermined direction) is inf.
        """
        value, se = float(value), float(se)
        if not math.isfinite(se):
            se = math.inf
        half = t_quantile(dof) * se
        return cls(name, value, se, (value - half, value + half), unit)

    @classmethod
    def positive(cls, name: str, value: float, se_log: float, dof: int,
                 unit: str) -> Estimate:
        """A positive estimate fitted in log space.

        The standard error is ``value se_log`` (first order); the interval is the t
        interval of ``log value`` mapped back, so it never reaches 0. A ``se_log`` that
        is not finite, or so large that the interval's end overflows, is undetermined:
        ``se = inf``, interval ``(0, inf)``.
        """
        value, se_log = float(value), float(se_log)
        half = t_quantile(dof) * se_log if math.isfinite(se_log) else math.inf
        if not half < MAX_LOG_HALF:
            return cls(name, float(value), math.inf, (0.0, math.inf), unit)
        return cls(name, float(value), float(value * se_log),
                   (value * math.exp(-half), value * math.exp(half)), unit)

    @property
    def relative_se(self) -> float:
        """``se / |value|`` (inf for a zero value)."""
        return self.se / abs(self.value) if self.value else math.inf

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON types: value, se, ci95, unit."""
        return {"value": self.value, "se": self.se, "ci95": list(self.ci95),
                "unit": self.unit}

    def text(self, width: int = 6) -> str:
        """The estimate as one line of text.

        E.g. ``K      0.091434 V s/rad  +- 3.1e-05  95 % [0.09137, 0.0915]``.
        """
        lo, hi = self.ci95
        return (f"{self.name:<{width}} {self.value:.6g} {self.unit}  +- {self.se:.2g}"
                f"  95 % [{lo:.6g}, {hi:.6g}]")
