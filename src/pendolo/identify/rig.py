"""R_a, b, V_max (and dry friction, dead band) by least squares on the simulated rig.

The experiment (thesis ch. 8-10): the rod hanging and still, the cart near the centre,
the board applies a known sequence of duties (zero-order hold, one per sample) and
disables the bridge for some segments ("coast"), logging both encoders. The fit
simulates the nonlinear rig, :func:`pendolo.physics.rig.rig_dynamics`, from rest with
the logged duty and bridge held over each sample interval (the simulator's fixed-step
RK4, :func:`pendolo.identify.rigmodel.simulate_log`), and minimises the difference
between simulated and logged ticks with ``scipy.optimize.least_squares``.

What the data can tell apart (docs/identification.md). With ``L_a = 0`` the motor's
force on the cart is, with the bridge driving and inside saturation::

    F = (K tau_m / (r R_a)) (V_max duty - K tau_m x_dot / r)
      = G duty - D_emf x_dot,     G = K tau_m V_max / (r R_a),  D_emf = K^2 tau_m^2 / (r^2 R_a)

so the cart sees only the gain ``G`` and the total damping ``b + D_emf``: two numbers
for three unknowns. A disabled bridge passes no current (while the back-EMF stays below
the supply), and the cart coasts on ``b`` (and the dry friction ``F_c``) alone. Logs
with coast segments therefore fix ``b``, then ``R_a`` (``D_emf`` from the total damping,
with ``K`` known) and ``V_max`` (``G`` with ``R_a``). Without a coast segment ``b`` must
be given (``known_b``, e.g. from :func:`pendolo.identify.friction.coast_down`). A dead
band ``d_0`` makes the force at duty ``d`` ``G (|d| - d_0) / (1 - d_0)``: told apart
from ``V_max`` only by two or more duty levels.

The counts' zero is the log's: the fit estimates the two offsets (eliminated as means,
variable projection) or takes them from the rest before the first drive, and compares
its residual with what noise and quantisation explain (:func:`fit_rig`, Notes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError, ParameterError
from pendolo.identify.estimate import Estimate, covariance
from pendolo.identify.logs import RigLog
from pendolo.identify.rigcheck import (
    MIN_REST_ROWS,
    MIN_SEGMENT_ROWS,
    OFFSET,
    check_budget,
    check_identifiable,
    values_text,
)
from pendolo.identify.rigmodel import (
    FITTABLE,
    NoiseFloor,
    longest_interval,
    noise_floor,
    simulate_log,
    step_for,
    with_values,
)
from pendolo.params import RigParams
from pendolo.physics.motor import back_emf_damping, force_per_volt
from pendolo.physics.rig import check_simulable

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["DEFAULT_FIT", "FIT_CHOICES", "MIN_REST_ROWS", "MIN_SEGMENT_ROWS",
           "RESIDUAL_RATIO", "RigFit", "fit_rig", "parse_fit", "simulate_log",
           "with_values"]

Array = NDArray[np.float64]

DEFAULT_FIT = ("R_a", "b", "V_max", OFFSET)
"""What :func:`fit_rig` fits unless told otherwise."""

FIT_CHOICES = (*FITTABLE, OFFSET)

RESIDUAL_RATIO = 2.0
"""A residual RMS above this many times what noise and quantisation explain is a warning."""

WEIGHT_FLOOR = 0.05

BOUND_TOL = 1e-5
"""A searched variable this many of its scales from a bound ended on it (the optimiser
keeps its iterates just inside, so its own ``active_mask`` may miss one)."""
"""Smallest residual RMS [ticks] an encoder's weight divides by."""


def parse_fit(text: str | Sequence[str], *, known_b: float | None = None) -> tuple[str, ...]:
    """The fit set of a comma-separated list (``--fit``), checked.

    Parameters
    ----------
    text : str or sequence of str
        Names from :data:`FIT_CHOICES`, e.g. ``"R_a,b,V_max,F_c,offset"``.
    known_b : float, optional
        ``b`` given: it must not also be fitted.
    """
    names = [w.strip() for w in text.split(",")] if isinstance(text, str) else list(text)
    shown = text if isinstance(text, str) else ",".join(text)
    for name in names:
        if name not in FIT_CHOICES:
            raise InputError(f"--fit must list names from {', '.join(FIT_CHOICES)}, got "
                             f"{name!r} in {shown!r}")
    if len(set(names)) != len(names):
        raise InputError(f"--fit must name each parameter once, got {shown!r}")
    if not any(n in FITTABLE for n in names):
        raise InputError(f"--fit must name at least one of {', '.join(FITTABLE)}, got "
                         f"{shown!r}")
    if known_b is not None and "b" in names:
        raise InputError(f"--fit must not list b when b is given (--known-b {known_b:g}), "
                         f"got {shown!r}")
    return tuple(names)


@dataclass(frozen=True)
class RigFit:
    """Rig parameters fitted to a logged open-loop run."""

    estimates: dict[str, Estimate]
    """The fitted parameters (:data:`~pendolo.identify.rigmodel.FITTABLE`), in SI units."""
    derived: dict[str, Estimate]
    """What the cart sees: ``damping`` ``b + D_emf`` [N s/m], ``gain`` ``G`` [N]."""
    start: dict[str, float]
    """Initial values of the fitted parameters."""
    known_b: float | None
    """``b`` given instead of fitted [N s/m]."""
    params: RigParams = field(repr=False)
    """The parameters with the estimates in."""
    correlation: Array = field(repr=False)
    """Correlation matrix of the fitted parameters, in the order of ``estimates``."""
    offsets: tuple[float, float]
    """Counts ``x_ticks``, ``phi_ticks`` at the initial rest [ticks]."""
    offsets_fitted: bool
    """Offsets estimated by the fit (else the mean over the initial rest rows)."""
    rms: tuple[float, float]
    """Root mean square residual of ``x_ticks``, ``phi_ticks`` [ticks]."""
    noise: NoiseFloor
    """The counts' noise at the initial rest, and the residual it explains."""
    at_bound: tuple[str, ...]
    """Fitted parameters that ended on a bound of their field."""
    n_residuals: int
    dof: int
    nfev: int
    """Simulations the optimiser ran (Jacobian ones not counted)."""
    converged: bool
    message: str
    log: RigLog = field(repr=False)
    x_sim: Array = field(repr=False)
    """Simulated ``x_ticks`` at the solution."""
    phi_sim: Array = field(repr=False)
    """Simulated ``phi_ticks`` at the solution."""

    @property
    def rms_x(self) -> float:
        """Root mean square residual of ``x_ticks`` [ticks]."""
        return self.rms[0]

    @property
    def rms_phi(self) -> float:
        """Root mean square residual of ``phi_ticks`` [ticks]."""
        return self.rms[1]

    @property
    def warnings(self) -> list[str]:
        """What makes the estimates doubtful, in words (:func:`fit_rig`, Notes)."""
        out = [] if self.converged else [f"the optimiser did not converge: {self.message}"]
        floor, n_rest = self.noise.expected_rms, self.noise.rest_rows
        for enc, rms, exp, lim in zip(("x", "phi"), self.rms, floor,
                                      self.noise.limit_rms(RESIDUAL_RATIO), strict=True):
            if rms > lim:
                out.append(
                    f"the model does not explain the log: {enc}_ticks residual RMS "
                    f"{rms:.3g} ticks is {rms / exp:.3g} times what noise and quantisation "
                    f"explain ({exp:.3g} ticks from {n_rest} rest rows; limit {lim:.3g} "
                    "ticks), so the estimates and their intervals are not to be trusted; "
                    "look at the plot (--plot) and fit what the log shows (dry friction: "
                    "--fit ...,F_c; a dead band: --fit ...,dead_band), or check K, the "
                    "masses and the end stops")
        if n_rest < MIN_REST_ROWS:
            rows = "row" if n_rest == 1 else "rows"
            out.append(f"only {n_rest} {rows} at rest before the first drive: the counts' "
                       "noise is hardly measured, so the residual check leans on "
                       f"quantisation alone; log >= {MIN_REST_ROWS} rest rows")
        for name in self.at_bound:
            e = self.estimates[name]
            unit = "" if e.unit == "1" else f" {e.unit}"
            out.append(f"{name} = {e.value:.4g}{unit} ended on a bound of its range: the "
                       "best fit lies at or beyond it, and its interval ignores the bound")
        for name, e in self.estimates.items():
            if not math.isfinite(e.se):
                out.append(f"the log does not determine {name}: its standard error is "
                           "infinite")
        return out

    def summary(self) -> dict[str, Any]:
        """The fit as plain JSON types."""
        names = list(self.estimates)
        return {
            "method": "rig",
            "fitted": names + ([OFFSET] if self.offsets_fitted else []),
            "estimates": {k: e.as_dict() for k, e in self.estimates.items()},
            "derived": {k: e.as_dict() for k, e in self.derived.items()},
            "start": self.start,
            "known_b": self.known_b,
            "correlation": {f"{a}-{b}": float(self.correlation[i, j])     # determined pairs
                            for i, a in enumerate(names) for j, b in enumerate(names)
                            if i < j and math.isfinite(self.correlation[i, j])},
            "offset_ticks": {"x": self.offsets[0], "phi": self.offsets[1],
                             "from": "fitted" if self.offsets_fitted else "initial rest"},
            "residual_rms_ticks": {"x": self.rms[0], "phi": self.rms[1]},
            "expected_rms_ticks": dict(zip(("x", "phi"), self.noise.expected_rms,
                                           strict=True)),
            "residual_limit_ticks": dict(zip(("x", "phi"),
                                             self.noise.limit_rms(RESIDUAL_RATIO),
                                             strict=True)),
            "rest_rows": self.noise.rest_rows,
            "rest_sd_ticks": dict(zip(("x", "phi"), self.noise.sd, strict=True)),
            "n_samples": len(self.log),
            "n_coast": int(np.count_nonzero(self.log.coast[:-1])),
            "n_residuals": self.n_residuals,
            "dof": self.dof,
            "nfev": self.nfev,
            "converged": self.converged,
            "assumed": _assumed(self.params, names, self.known_b),
            "warnings": self.warnings,
        }

    def plot(self, fig: Figure | None = None) -> tuple[Figure, tuple[Axes, Axes]]:
        """Draw logged and simulated ticks, coast segments shaded.

        Parameters
        ----------
        fig : matplotlib.figure.Figure, optional
            Figure to draw into; default a new one (not registered with pyplot).

        Returns
        -------
        fig, (ax_x, ax_phi)
        """
        from matplotlib.figure import Figure

        if fig is None:
            fig = Figure(figsize=(8, 6), layout="constrained")
        ax_x, ax_phi = fig.subplots(2, 1, sharex=True)
        t = self.log.t
        for ax, logged, sim, name in ((ax_x, self.log.x_ticks, self.x_sim, "x_ticks"),
                                      (ax_phi, self.log.phi_ticks, self.phi_sim, "phi_ticks")):
            ax.plot(t, logged, ".", ms=2, color="C0", label=f"logged {name}")
            ax.plot(t, sim, "-", lw=1, color="C1", label="simulated, fitted parameters")
            for k in np.flatnonzero(self.log.coast[:-1]):
                ax.axvspan(t[k], t[k + 1], color="0.9", lw=0)
            ax.set_ylabel(f"{name} [ticks]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best")
        ax_phi.set_xlabel("time t [s] (grey: bridge coasting)")
        est = ", ".join(f"{k} = {e.value:.4g} {e.unit}" for k, e in self.estimates.items())
        fig.suptitle(f"Rig identification: {est}")
        return fig, (ax_x, ax_phi)


_ASSUMED = {"cartpole": ("M", "m", "L", "I", "g", "eta", "b", "F_c", "v_c"),
            "motor": ("K", "tau_m", "r", "L_a", "J_m", "beta", "R_a", "V_max", "dead_band")}


def _assumed(params: RigParams, fitted: list[str], known_b: float | None
             ) -> dict[str, float]:
    """The parameters the fit takes as known, with their values."""
    out = {}
    for section, keys in _ASSUMED.items():
        sec = getattr(params, section)
        out.update({k: float(getattr(sec, k)) for k in keys
                    if k not in fitted and (k != "b" or known_b is not None)})
    if known_b is not None:
        out["b"] = known_b
    return out


def _derived(params: RigParams, cov: Array, names: list[str], dof: int
             ) -> dict[str, Estimate]:
    """``b + D_emf`` and ``G`` with their errors (delta method, in the searched variables)."""
    mo = params.motor
    D_emf, G = back_emf_damping(mo), force_per_volt(mo) * mo.V_max
    damping = params.cartpole.b + D_emf
    # d(damping)/d(log R_a) = -D_emf, d/d(log b) = b;  d(log G) = d(log V_max) - d(log R_a)
    g_damp = {"R_a": -D_emf, "b": params.cartpole.b}
    g_gain = {"R_a": -1.0, "V_max": 1.0}

    def se(grad: dict[str, float]) -> float:
        """``sqrt(g^T cov g)`` over the parameters it depends on (others may be unknown)."""
        idx = [i for i, k in enumerate(names) if grad.get(k, 0.0) != 0.0]
        g = np.array([grad[names[i]] for i in idx])
        with np.errstate(invalid="ignore", over="ignore"):     # inf: undetermined
            return float(np.sqrt(g @ cov[np.ix_(idx, idx)] @ g)) if idx else 0.0

    se_d, se_g = se(g_damp), se(g_gain)
    return {"damping": Estimate.linear("b+D_emf", damping, se_d, dof, "N s/m"),
            "gain": Estimate.positive("G", G, se_g, dof, "N")}


def _jacobian(resid: Any, z: Array, r0: Array, hi: Array) -> Array:
    """Forward-difference Jacobian of ``resid`` at ``z``, stepping back from an upper bound.

    The optimiser's own Jacobian has the columns of parameters on a bound zeroed; the
    covariance needs the real slopes there too.
    """
    J = np.empty((r0.size, z.size))
    for i in range(z.size):
        step = 1e-6 * max(1.0, abs(float(z[i])))
        if z[i] + step > hi[i]:
            step = -step
        zi = z.copy()
        zi[i] += step
        J[:, i] = (resid(zi) - r0) / step
    return J


def _rest_offset_covariance(jac: Array, weights: Array, noise: NoiseFloor) -> Array:
    """What the error of offsets taken from the rest adds to the covariance.

    An error ``dc`` of an encoder's offset shifts all its (weighted) residuals by
    ``w dc``; to first order the solution moves by ``-pinv(J) E dc``, ``E`` the two
    encoders' indicator columns. ``var(dc) = sd^2 / n_rest + 1/12``: the noise averaged
    over the rest rows, and the quantisation of the still count, an error uniform over a
    tick that no averaging removes (an upper bound once noise dithers it).
    """
    n = jac.shape[0] // 2
    E = np.zeros((jac.shape[0], 2))
    E[:n, 0], E[n:, 1] = weights[0], weights[1]
    finite = np.all(np.isfinite(jac))
    G = np.linalg.lstsq(jac, E, rcond=None)[0] if finite else np.full((jac.shape[1], 2),
                                                                        np.inf)
    var = np.array([sd**2 / noise.rest_rows + 1.0 / 12.0 for sd in noise.sd])
    out: Array = (G * var) @ G.T
    return out


def fit_rig(log: RigLog, params: RigParams, *, known_b: float | None = None,
            fit: str | Sequence[str] | None = None, max_passes: int = 4) -> RigFit:
    """Fit rig parameters to a logged open-loop run.

    Parameters
    ----------
    log : RigLog
        Starts at rest with the rod hanging; has coast rows to fit ``b`` and driven rows
        (``brake``, duty != 0).
    params : RigParams
        The known parameters, and the starting values of the fitted ones.
    known_b : float, optional
        Cart friction [N s/m] known from elsewhere (a coast-down), not fitted.
    fit : str or sequence of str, optional
        What to fit (:func:`parse_fit`): any of ``R_a``, ``b``, ``V_max``, ``F_c``,
        ``v_c``, ``dead_band`` and ``offset``; default :data:`DEFAULT_FIT` (without ``b``
        when ``known_b`` is given).
    max_passes : int
        The RK4 step and the encoders' weights are fixed within a pass (so the residual
        is smooth); a new pass starts from the solution when it needs a shorter step or
        other weights.

    Returns
    -------
    RigFit

    Notes
    -----
    Residuals are simulated minus logged ticks of both encoders, each divided by its own
    residual RMS of the previous pass (1 in the first), so that an encoder with more
    noise counts less and the pooled variance is that of independent residuals of equal
    variance. ``R_a``, ``b``, ``V_max``, ``v_c`` are searched as logarithms, ``F_c`` and
    ``dead_band`` as values, every one bounded by its field's range in
    :mod:`pendolo.params` (:meth:`~pendolo.identify.rigmodel.Fittable.value_range`), so
    each trial is a valid rig and a parameter that wants to leave its range ends on a
    bound, with a warning; a trial whose simulation diverges costs a huge residual.

    Refused up front: a log that cannot determine the fit set
    (:func:`~pendolo.identify.rigcheck.check_identifiable`: a cart that never moved, too
    few coast or driven rows, ...), starting values too stiff to simulate
    (:func:`pendolo.physics.rig.check_simulable`) and a log whose simulation takes more
    than :data:`~pendolo.identify.rigcheck.MAX_FIT_STEPS` RK4 steps; a later pass that
    would need more says the fit failed, and where.

    Offsets: with ``offset`` in the fit set the two counts' offsets are the least-squares
    ones, eliminated as the mean residual of each encoder (variable projection: the
    residuals and their Jacobian are projected, exactly), at the cost of two degrees of
    freedom; without, they are the mean counts over the initial rest, and their own error
    is added to the covariance (:func:`_rest_offset_covariance`). Either way no single
    noisy row sets them.

    Standard errors: ``s^2 (J^T J)^-1`` in the searched variables
    (:func:`pendolo.identify.estimate.covariance`), mapped back to first order; the
    intervals are the searched variables' t intervals mapped back.

    Model check: the residual RMS of each encoder is compared with what noise and whole
    ticks explain, ``sqrt(s_rest^2 + 1/12)`` with ``s_rest`` the counts' standard
    deviation over the rest before the first drive
    (:func:`pendolo.identify.rigmodel.noise_floor`). Above :data:`RESIDUAL_RATIO` times
    that (more after a short rest, :meth:`~pendolo.identify.rigmodel.NoiseFloor.limit_rms`)
    the fit warns that the model does not explain the log: with a right model the ratio
    is 1 within about 20 % (the spread of ``s_rest`` over 20 rest rows), and 2 is reached
    by chance with probability ``P(chi2_20 / 20 < 1/4) = 3e-4``, while a missing 0.1 N
    of dry friction makes it about 50.
    """
    from scipy.optimize import least_squares

    names_all = (parse_fit(fit, known_b=known_b) if fit is not None else
                 tuple(n for n in DEFAULT_FIT if not (n == "b" and known_b is not None)))
    check_identifiable(log, names_all, known_b)
    names = [n for n in names_all if n in FITTABLE]
    fit_offset = OFFSET in names_all
    base = params if known_b is None else with_values(params, {"b": known_b})
    check_simulable(base, T_s=longest_interval(log))
    specs = [FITTABLE[n] for n in names]
    start = {n: float(getattr(getattr(base, s.section), n)) for n, s in zip(names, specs,
                                                                            strict=True)}
    noise = noise_floor(log)
    rest_mean = noise.mean
    data = (log.x_ticks, log.phi_ticks)
    # the search stays inside each field's range: every trial is a valid rig
    lo, hi = np.array([s.bounds(base) for s in specs]).T
    scale = np.array([s.scale for s in specs])

    def model(z: Array) -> RigParams:
        return with_values(base, {n: s.decode(float(v), base)
                                  for n, s, v in zip(names, specs, z, strict=True)})

    def raw(z: Array, h: float) -> tuple[Array, Array]:
        """Simulated minus logged counts of each encoder, offsets applied."""
        xs, ps = simulate_log(log, model(z), h=h, offsets=(0.0, 0.0) if fit_offset
                              else rest_mean)
        rx, rp = xs - data[0], ps - data[1]
        if fit_offset:
            rx, rp = rx - rx.mean(), rp - rp.mean()    # the least-squares offsets
        return rx, rp

    z0 = np.array([s.encode(start[n]) for n, s in zip(names, specs, strict=True)])
    z0 = np.clip(z0, lo, hi)
    weights, nfev = np.ones(2), 0
    for k in range(max_passes):
        h, used = step_for(model(z0), log), weights
        check_budget(log, h, None if k == 0 else values_text(model(z0), names))

        def resid(z: Array, h: float = h, w: Array = weights) -> Array:
            try:
                rx, rp = raw(z, h)
            except (FloatingPointError, ParameterError):   # diverged, or no valid rig
                return np.full(2 * len(log), 1e12)
            return np.concatenate([w[0] * rx, w[1] * rp])

        with np.errstate(over="ignore", invalid="ignore"):
            sol = least_squares(resid, z0, x_scale=scale, diff_step=1e-6, bounds=(lo, hi))
        nfev += sol.nfev
        z0 = sol.x
        rx, rp = raw(sol.x, h)
        rms = np.array([np.sqrt(np.mean(rx**2)), np.sqrt(np.mean(rp**2))])
        new_w = 1.0 / np.maximum(rms, WEIGHT_FLOOR)
        same_w = abs(math.log(new_w[0] / new_w[1] * weights[1] / weights[0])) < math.log(1.1)
        if step_for(model(sol.x), log) >= 0.9 * h and same_w:
            break                                      # step and weights suit the solution
        weights = new_w
    fitted = model(sol.x)
    jac = _jacobian(resid, sol.x, sol.fun, hi)
    cov, dof = covariance(jac, sol.fun, eliminated=2 if fit_offset else 0)
    if not fit_offset:
        cov = cov + _rest_offset_covariance(jac, used, noise)
    se = np.sqrt(np.diag(cov))
    estimates = {}
    for n, s, z, e in zip(names, specs, sol.x, se, strict=True):
        value = s.decode(float(z), base)
        estimates[n] = (Estimate.positive(n, value, float(e), dof, s.unit) if s.log else
                        Estimate.linear(n, value, float(e), dof, s.unit))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    xs, ps = simulate_log(log, fitted, h=h, offsets=(0.0, 0.0))
    offsets = ((float(np.mean(data[0] - xs)), float(np.mean(data[1] - ps))) if fit_offset
               else rest_mean)
    x_sim, phi_sim = xs + offsets[0], ps + offsets[1]
    rms_xp = (float(np.sqrt(np.mean((x_sim - data[0]) ** 2))),
              float(np.sqrt(np.mean((phi_sim - data[1]) ** 2))))
    near = np.minimum(sol.x - lo, hi - sol.x) <= BOUND_TOL * scale
    at_bound = tuple(n for n, a, c in zip(names, sol.active_mask, near, strict=True)
                     if a != 0 or c)
    return RigFit(estimates=estimates, derived=_derived(fitted, cov, names, dof),
                  start=start, known_b=known_b, params=fitted, correlation=corr,
                  offsets=offsets, offsets_fitted=fit_offset, rms=rms_xp, noise=noise,
                  at_bound=at_bound,
                  n_residuals=2 * len(log), dof=dof, nfev=nfev,
                  converged=bool(sol.success), message=str(sol.message), log=log,
                  x_sim=x_sim, phi_sim=phi_sim)
