"""R_a, b and V_max by least squares on the simulated rig (thesis ch. 8-10).

The experiment: the rod hanging and still, the cart near the centre, the board applies
a known sequence of duties (zero-order hold, one per sample) and disables the bridge for
some segments ("coast"), logging both encoders. The fit simulates the nonlinear rig,
:func:`pendolo.physics.rig.rig_dynamics`, from rest with the logged duty and bridge
mode held over each sample interval (the simulator's fixed-step RK4,
:func:`pendolo.sim.kernel.advance`), and minimises the difference
between simulated and logged ticks with ``scipy.optimize.least_squares`` over
``log R_a, log b, log V_max``.

What the data can tell apart (SPEC §4). With ``L_a = 0`` the motor's force on the cart
is, with the bridge driving and inside saturation::

    F = (K tau_m / (r R_a)) (V_max duty - K tau_m x_dot / r)
      = G duty - D_emf x_dot,     G = K tau_m V_max / (r R_a),  D_emf = K^2 tau_m^2 / (r^2 R_a)

so the cart sees only the gain ``G`` and the total damping ``b + D_emf``: two numbers
for three unknowns. A disabled bridge passes no current (while the back-EMF stays below
the supply), and the cart coasts on ``b`` alone. Logs with coast segments therefore fix
``b`` (coast), then ``R_a`` (``D_emf`` from the total damping, with ``K`` known) and
``V_max`` (``G`` with ``R_a``). Without a coast segment ``b`` must be given
(``known_b``, e.g. from :func:`pendolo.identify.friction.coast_down`).

Assumed known (from the parameters): ``K``, ``tau_m``, ``r``, ``M``, ``m``, ``L``,
``I``, ``g``, ``eta``, ``L_a``, ``J_m``, ``beta``, ``dead_band`` and the encoder scales.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.identify.estimate import Estimate, covariance
from pendolo.identify.logs import RigLog
from pendolo.params import RigParams
from pendolo.physics.motor import back_emf_damping, effective_cartpole, force_per_volt
from pendolo.physics.rig import state_size
from pendolo.physics.sensors import ideal_ticks

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["MIN_SEGMENT_ROWS", "RigFit", "fit_rig", "simulate_log", "with_values"]

Array = NDArray[np.float64]

H_MAX = 1e-3
"""Largest RK4 step [s], as the simulator's (docs/simulation.md)."""

STIFF_STEP = 0.3
"""RK4 step times the fastest decay rate: RK4's error there is 3e-6 of exp(-0.3)."""

MIN_SEGMENT_ROWS = 10
"""Least number of coast rows (for ``b``) and of driven rows (for ``V_max``)."""

NAMES = ("R_a", "b", "V_max")
UNITS = {"R_a": "Ohm", "b": "N s/m", "V_max": "V"}


def with_values(params: RigParams, values: dict[str, float]) -> RigParams:
    """``params`` with ``R_a``, ``b`` and/or ``V_max`` replaced."""
    cp = replace(params.cartpole, b=values["b"]) if "b" in values else params.cartpole
    mo_updates = {k: values[k] for k in ("R_a", "V_max") if k in values}
    return replace(params, cartpole=cp, motor=replace(params.motor, **mo_updates))


def fastest_rate(params: RigParams) -> float:
    """Fastest decay rate [1/s] of the rig about hanging.

    The cart's ``(b_eff + D_emf) J / q`` and, with ``L_a > 0``, the armature's
    ``R_a / L_a``; it bounds the RK4 step, ``h <= STIFF_STEP / rate``.
    """
    cp = effective_cartpole(params)
    rate = (cp.b + back_emf_damping(params.motor)) * cp.J / cp.q
    if params.motor.L_a > 0.0:
        rate = max(rate, params.motor.R_a / params.motor.L_a)
    return float(rate)


def simulate_log(log: RigLog, params: RigParams, *, h: float | None = None
                 ) -> tuple[Array, Array]:
    """Simulate the ticks of a log's duty and bridge, from rest.

    Parameters
    ----------
    log : RigLog
        Its first sample is taken as the rig at rest with the rod hanging; its counts
        there are the offsets of the simulated counts.
    params : RigParams
    h : float, optional
        Largest RK4 step [s]; default ``min(H_MAX, STIFF_STEP / fastest_rate(params))``.
        Each sample interval is cut into equal steps no longer than ``h``.

    Returns
    -------
    x_ticks, phi_ticks : ndarray, shape (n,)
        Unquantised counts (:func:`pendolo.physics.sensors.ideal_ticks`).

    Raises
    ------
    FloatingPointError
        When the simulated state stops being finite.

    Notes
    -----
    The RK4 is the simulator's (:func:`pendolo.sim.kernel.advance`, compiled on the
    physics' own cores, :func:`pendolo.physics.rig.rig_derivative_of`), the duty of row
    ``k`` held from ``t_k`` to ``t_k+1``.
    """
    from pendolo.sim.kernel import advance, constants

    if h is None:
        h = min(H_MAX, STIFF_STEP / fastest_rate(params))
    c = {False: constants(params, bridge="brake"), True: constants(params, bridge="coast")}
    n = len(log)
    y = np.zeros(state_size(params))                  # rest, rod hanging (theta = 0)
    states = np.empty((n, y.size))
    states[0] = y
    dts = np.diff(log.t)
    steps = np.maximum(1, np.ceil(dts / h - 1e-9)).astype(int)
    for k in range(n - 1):
        y = advance(y, float(log.duty[k]), 0.0, float(dts[k] / steps[k]), int(steps[k]),
                    c[bool(log.coast[k])])
        states[k + 1] = y
    x_t, phi_t = ideal_ticks(states, params)
    x0, phi0 = ideal_ticks(states[0], params)
    return log.x_ticks[0] + (x_t - x0), log.phi_ticks[0] + (phi_t - phi0)


@dataclass(frozen=True)
class RigFit:
    """R_a, b and V_max fitted to a logged open-loop run."""

    estimates: dict[str, Estimate]
    """``R_a`` [Ohm], ``b`` [N s/m], ``V_max`` [V]; ``b`` only when fitted."""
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
    rms_x: float
    """Root mean square residual of ``x_ticks`` [ticks]."""
    rms_phi: float
    """Root mean square residual of ``phi_ticks`` [ticks]."""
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
    def warnings(self) -> list[str]:
        """What makes the estimates doubtful, in words."""
        return [] if self.converged else [f"the optimiser did not converge: {self.message}"]

    def summary(self) -> dict[str, Any]:
        """The fit as plain JSON types."""
        names = list(self.estimates)
        return {
            "method": "rig",
            "estimates": {k: e.as_dict() for k, e in self.estimates.items()},
            "derived": {k: e.as_dict() for k, e in self.derived.items()},
            "start": self.start,
            "known_b": self.known_b,
            "correlation": {f"{a}-{b}": float(self.correlation[i, j])
                            for i, a in enumerate(names) for j, b in enumerate(names) if i < j},
            "residual_rms_ticks": {"x": self.rms_x, "phi": self.rms_phi},
            "n_samples": len(self.log),
            "n_coast": int(np.count_nonzero(self.log.coast[:-1])),
            "n_residuals": self.n_residuals,
            "dof": self.dof,
            "nfev": self.nfev,
            "converged": self.converged,
            "assumed": _assumed(self.params, self.known_b),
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


def _assumed(params: RigParams, known_b: float | None) -> dict[str, float]:
    cp, mo = params.cartpole, params.motor
    out = {"K": mo.K, "tau_m": mo.tau_m, "r": mo.r, "M": cp.M, "m": cp.m, "L": cp.L,
           "I": cp.I, "g": cp.g, "eta": cp.eta, "L_a": mo.L_a, "J_m": mo.J_m,
           "beta": mo.beta, "dead_band": mo.dead_band}
    if known_b is not None:
        out["b"] = known_b
    return out


def _check_identifiable(log: RigLog, known_b: float | None) -> None:
    intervals = slice(0, len(log) - 1)                 # row k holds for [t_k, t_k+1)
    coast = log.coast[intervals]
    driven = ~coast & (log.duty[intervals] != 0.0)
    if known_b is None and np.count_nonzero(coast) < MIN_SEGMENT_ROWS:
        raise InputError(
            f"{log.source}: column 'bridge' must have >= {MIN_SEGMENT_ROWS} 'coast' rows to "
            f"fit b, got {np.count_nonzero(coast)}: with the bridge driving, b and R_a enter "
            "only as b + K^2 tau_m^2/(r^2 R_a); log a coast segment or give b (--known-b)")
    if np.count_nonzero(driven) < MIN_SEGMENT_ROWS:
        raise InputError(
            f"{log.source}: column 'duty' must be nonzero on >= {MIN_SEGMENT_ROWS} 'brake' "
            f"rows to fit V_max, got {np.count_nonzero(driven)}")


def _derived(params: RigParams, cov_log: Array, names: list[str], dof: int
             ) -> dict[str, Estimate]:
    """``b + D_emf`` and ``G`` with their errors (delta method)."""
    mo = params.motor
    D_emf, G = back_emf_damping(mo), force_per_volt(mo) * mo.V_max
    damping = params.cartpole.b + D_emf
    # d(damping)/d(log R_a) = -D_emf, d/d(log b) = b;  d(log G) = d(log V_max) - d(log R_a)
    g_damp = {"R_a": -D_emf, "b": params.cartpole.b}
    g_gain = {"R_a": -1.0, "V_max": 1.0}
    vd = np.array([g_damp.get(k, 0.0) for k in names])
    vg = np.array([g_gain.get(k, 0.0) for k in names])
    with np.errstate(invalid="ignore"):
        se_d = float(np.sqrt(vd @ cov_log @ vd))
        se_g = float(np.sqrt(vg @ cov_log @ vg))
    return {"damping": Estimate.linear("b+D_emf", damping, se_d, dof, "N s/m"),
            "gain": Estimate.positive("G", G, se_g, dof, "N")}


def fit_rig(log: RigLog, params: RigParams, *, known_b: float | None = None,
            max_passes: int = 3) -> RigFit:
    """Fit ``R_a``, ``b`` and ``V_max`` to a logged open-loop run.

    Parameters
    ----------
    log : RigLog
        Starts at rest with the rod hanging; has coast rows unless ``known_b`` is given
        and driven rows (``brake``, duty != 0).
    params : RigParams
        The known parameters, and the starting values of ``R_a``, ``b``, ``V_max``.
    known_b : float, optional
        Cart friction [N s/m] known from elsewhere (a coast-down): then only ``R_a`` and
        ``V_max`` are fitted.
    max_passes : int
        The RK4 step is fixed within a pass (so the residual is smooth) from the
        current values; a new pass starts when the solution needs a shorter step.

    Returns
    -------
    RigFit

    Notes
    -----
    Residuals are simulated minus logged ticks, both encoders stacked, unweighted: the
    quantisation error is one tick wide on both. Standard errors are
    ``s^2 (J^T J)^-1`` in log space (:func:`pendolo.identify.estimate.covariance`),
    mapped back to first order; intervals are the log-space t intervals mapped back.
    """
    from scipy.optimize import least_squares

    if known_b is not None and not (math.isfinite(known_b) and known_b >= 0.0):
        raise InputError(f"known b must be >= 0 N s/m, got {known_b!r}")
    _check_identifiable(log, known_b)
    base = params if known_b is None else with_values(params, {"b": known_b})
    names = [k for k in NAMES if not (k == "b" and known_b is not None)]
    start = {"R_a": base.motor.R_a, "b": base.cartpole.b, "V_max": base.motor.V_max}
    start = {k: start[k] for k in names}
    if start.get("b", 1.0) <= 0.0:
        start["b"] = 0.01                              # log space needs b > 0 to begin
    data = np.concatenate([log.x_ticks, log.phi_ticks])

    def model(p: Array) -> RigParams:
        return with_values(base, dict(zip(names, np.exp(p).tolist(), strict=True)))

    p0, nfev = np.log(list(start.values())), 0
    for _ in range(max_passes):
        h = min(H_MAX, STIFF_STEP / fastest_rate(model(p0)))

        def resid(p: Array, h: float = h) -> Array:
            try:
                xs, ps = simulate_log(log, model(p), h=h)
            except FloatingPointError:
                return np.full(data.size, 1e12)
            return np.concatenate([xs, ps]) - data

        with np.errstate(over="ignore", invalid="ignore"):
            sol = least_squares(resid, p0, x_scale=1.0, diff_step=1e-6)
        nfev += sol.nfev
        p0 = sol.x
        if min(H_MAX, STIFF_STEP / fastest_rate(model(p0))) >= 0.9 * h:
            break                                      # the step suits the solution
    return _result(log, model(sol.x), sol, names, start, known_b, nfev, h)


def _result(log: RigLog, fitted: RigParams, sol: Any, names: list[str],
            start: dict[str, float], known_b: float | None, nfev: int, h: float) -> RigFit:
    """The :class:`RigFit` of a least-squares solution in log space."""
    cov, dof = covariance(sol.jac, sol.fun)
    se_log = np.sqrt(np.diag(cov))
    estimates = {k: Estimate.positive(k, float(v), float(s), dof, UNITS[k])
                 for k, v, s in zip(names, np.exp(sol.x), se_log, strict=True)}
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_log, se_log)
    xs, ps = simulate_log(log, fitted, h=h)
    return RigFit(estimates=estimates, derived=_derived(fitted, cov, names, dof),
                  start=start, known_b=known_b, params=fitted, correlation=corr,
                  rms_x=float(np.sqrt(np.mean((xs - log.x_ticks) ** 2))),
                  rms_phi=float(np.sqrt(np.mean((ps - log.phi_ticks) ** 2))),
                  n_residuals=2 * len(log), dof=dof, nfev=nfev,
                  converged=bool(sol.success), message=str(sol.message), log=log,
                  x_sim=xs, phi_sim=ps)
