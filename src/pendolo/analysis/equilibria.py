"""Equilibria of the cart-pendulum and their stability (thesis ch. 6).

The equilibria are ``theta = k pi`` with the cart anywhere, both velocities zero and no
force. Two models are judged, each by two verdicts:

- the full 4-state model, linearised by :func:`pendolo.analysis.linear.jacobians`;
- the thesis' reduced 2-state model ``[theta, theta_dot]``: the cart's reaction and its
  friction neglected, ``x_dd = u / M``, so ``J theta_dd = -m g L sin(theta)
  - (m L / M) u cos(theta) - eta theta_dot``.

Verdicts:

- of the linearisation: ``"asymptotically stable"`` when every real part is < 0,
  ``"marginally stable"`` when none is > 0 and those on the imaginary axis are simple
  (non-defective), ``"unstable"`` otherwise;
- of the nonlinear system, by Lyapunov's first (indirect) method, thesis ch. 6 rules 1-3:
  all real parts < 0 gives ``"asymptotically stable"``, one > 0 gives ``"unstable"``,
  otherwise ``"inconclusive"``.

The thesis calls the hanging rod "stable": that is the verdict of physics (energy is a
Lyapunov function there), which the first method alone cannot reach when eta = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pendolo.analysis.linear import jacobians
from pendolo.params import CartPoleParams, RigParams
from pendolo.physics.cartpole import cartpole_of

__all__ = [
    "Equilibrium",
    "equilibria",
    "equilibrium_state",
    "linear_verdict",
    "lyapunov_verdict",
    "reduced_jacobian",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


def equilibrium_state(k: int = 0, x: float = 0.0) -> Array:
    """The equilibrium ``[x, 0, k pi, 0]``: hanging for even k, upright for odd k."""
    return np.array([x, 0.0, k * np.pi, 0.0])


def reduced_jacobian(theta: float, params: CartPoleParams | RigParams) -> Array:
    """Jacobian of the thesis' reduced model ``[theta, theta_dot]`` at rest, ``u = 0`` (ch. 6).

    ``A = [[0, 1], [-(m g L / J) cos(theta), -eta / J]]``.
    """
    p = cartpole_of(params)
    return np.array([[0.0, 1.0],
                     [-(p.m * p.g * p.L / p.J) * np.cos(theta), -p.eta / p.J]])


def _axis_tolerance(A: Array) -> float:
    return 1e-9 * max(1.0, float(np.linalg.norm(A)))


def _semisimple(A: Array, lam: complex, tol: float) -> bool:
    """True when ``lam`` has as many independent eigenvectors as its multiplicity."""
    eig = np.linalg.eigvals(A)
    multiplicity = int(np.sum(np.abs(eig - lam) <= 1e3 * tol))
    n = A.shape[0]
    geometric = n - np.linalg.matrix_rank(A - lam * np.eye(n), tol=1e3 * tol)
    return bool(geometric >= multiplicity)


def linear_verdict(A: ArrayLike) -> str:
    """Stability of ``x_dot = A x``: asymptotically stable, marginally stable or unstable."""
    A = np.asarray(A, dtype=float)
    eig = np.linalg.eigvals(A)
    tol = _axis_tolerance(A)
    if np.all(eig.real < -tol):
        return "asymptotically stable"
    if np.any(eig.real > tol):
        return "unstable"
    on_axis = eig[np.abs(eig.real) <= tol]
    if all(_semisimple(A, complex(lam), tol) for lam in on_axis):
        return "marginally stable"
    return "unstable"


def lyapunov_verdict(A: ArrayLike) -> str:
    """The nonlinear equilibrium's verdict by Lyapunov's first method (thesis ch. 6, rules 1-3)."""
    A = np.asarray(A, dtype=float)
    eig = np.linalg.eigvals(A)
    tol = _axis_tolerance(A)
    if np.all(eig.real < -tol):
        return "asymptotically stable"   # rule 1
    if np.any(eig.real > tol):
        return "unstable"                # rule 2
    return "inconclusive"                # rule 3


def _sorted(eig: ArrayLike) -> CArray:
    values = np.asarray(eig, dtype=complex) + 0.0  # no negative zeros in the output
    return np.asarray(sorted(values, key=lambda z: (-z.real, -z.imag)))


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium with the eigenvalues and verdicts of both models."""

    name: str
    theta: float
    A_full: Array
    A_reduced: Array

    @property
    def eigenvalues_full(self) -> CArray:
        """Eigenvalues of the full 4-state linearisation, by decreasing real part [1/s]."""
        return _sorted(np.linalg.eigvals(self.A_full))

    @property
    def eigenvalues_reduced(self) -> CArray:
        """Eigenvalues of the reduced 2-state linearisation [1/s]."""
        return _sorted(np.linalg.eigvals(self.A_reduced))

    @property
    def linear_verdict_full(self) -> str:
        return linear_verdict(self.A_full)

    @property
    def linear_verdict_reduced(self) -> str:
        return linear_verdict(self.A_reduced)

    @property
    def lyapunov_full(self) -> str:
        return lyapunov_verdict(self.A_full)

    @property
    def lyapunov_reduced(self) -> str:
        return lyapunov_verdict(self.A_reduced)

    def as_dict(self) -> dict[str, object]:
        """The fields the ``model`` command prints."""
        return {
            "name": self.name,
            "theta": self.theta,
            "eigenvalues_full": self.eigenvalues_full,
            "eigenvalues_reduced": self.eigenvalues_reduced,
            "linear_verdict_full": self.linear_verdict_full,
            "linear_verdict_reduced": self.linear_verdict_reduced,
            "lyapunov_full": self.lyapunov_full,
            "lyapunov_reduced": self.lyapunov_reduced,
        }


def equilibria(params: CartPoleParams | RigParams) -> list[Equilibrium]:
    """The two distinct equilibria, hanging (``"down"``, theta = 0) and upright (``"up"``).

    Every ``theta = k pi`` at any cart position is an equilibrium; the state is periodic in
    theta and the dynamics do not depend on x, so these two represent all of them.

    Examples
    --------
    >>> from pendolo import CartPoleParams
    >>> [e.lyapunov_full for e in equilibria(CartPoleParams())]
    ['inconclusive', 'unstable']
    """
    out = []
    for name, k in (("down", 0), ("up", 1)):
        state = equilibrium_state(k)
        A, _ = jacobians(state, 0.0, params)
        out.append(Equilibrium(name, float(state[2]), A, reduced_jacobian(state[2], params)))
    return out
