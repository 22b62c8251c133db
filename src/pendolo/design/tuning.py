"""An autotuner for the thesis' cascade: the role Simulink's PID Tuner plays in ch. 15.

The thesis tuned its two loops in Simulink, then needed a month on the rig (ch. 18). This
tuner finds gains, in the thesis' units and sign conventions (``scaling="continuous"``,
ticks in, duty out, ``kp_x, kd_x < 0``), that keep the thesis' promise on the full
nonlinear, quantised, sampled-data rig: after the 1 N s tap, phi inside +-0.5 degree
within 1 s and the cart inside +-5 mm of the centre within 10 s, with no limit switch,
and the same when ``R_a``, ``b`` or ``V_max`` is off by +-20 %, with a duty a motor can
live with once the rod is up.

How
---
1. **Seeds from LQR.** With PD terms only, the cascade is a state feedback:
   ``duty = -kp_phi kp_x x - kp_phi kd_x x_dot - kp_phi phi - kd_phi phi_dot`` (ticks),
   so a discrete LQR gain ``K`` on the rig's linear model (ZOH at T_s) maps exactly to
   ``kp_phi = K_phi, kd_phi = K_phidot, kp_x = K_x / K_phi, kd_x = K_xdot / K_phi``. A
   fixed grid of weights, each with a few time constants ``tau_f_phi`` of PID_Phi's
   derivative filter (:data:`SEED_FILTERS`), gives the seeds.
2. **Scoring on the rig.** Each candidate is simulated after the tap on the nominal rig
   and the six rigs with one of ``R_a, b, V_max`` moved by +-20 % (:func:`robust_cases`),
   each of them also with the duty one sample late and with 0.3 tick of encoder jitter
   (:data:`SENSING_CASES`). A candidate that misses the promise on any of them,
   or whose discrete double loop goes unstable with either loop's gains x1.4 or /1.4
   (:func:`gain_robust`, a 3 dB gain margin each way), scores above :data:`FAIL`;
   otherwise its cost (:func:`cost`) is the effort (mean RMS duty), the chatter (mean
   RMS duty from 3 s after the tap on, ``duty_rms_steady``) and the worst settling times
   and steady RMS relative to their budgets. The runs of a stage go together through the
   batch simulator (:func:`pendolo.sim.batch.simulate_batch`: the board's double loop
   compiled, every rig in one kernel call), which reproduces :func:`pendolo.sim.simulate`
   sample for sample.
3. **Refinement.** Nelder-Mead on the logarithms of the four gains and of ``tau_f_phi``
   from the best seed, a fixed budget of evaluations. Everything is deterministic: the
   jittered run has a fixed seed, and nothing else is random.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pendolo.controllers.gains import GainSet
from pendolo.errors import InputError
from pendolo.params import RigParams, preset
from pendolo.sim.trajectory import Trajectory

__all__ = [
    "DUTY_RMS_STEADY_MAX",
    "FAIL",
    "MAX_EVALS",
    "PROMISE",
    "SENSING_CASES",
    "CaseResult",
    "Evaluation",
    "TuningResult",
    "closed_loop_poles",
    "cost",
    "evaluate",
    "gain_robust",
    "lqr_gains",
    "margins",
    "robust_cases",
    "tune",
]

PROMISE = {"phi_settle_s": 1.0, "x_settle_s": 10.0}   # thesis ch. 15
DUTY_RMS_STEADY_MAX = 0.08
"""Budget of the duty's RMS once the rod is up (``duty_rms_steady``, 3 s after the tap to
the end). With the thesis' motor (24 V, R_a = 24.9 Ohm: 0.96 A at stall) a duty of 0.08
drives at most 0.08 A, a twelfth of the stall current; the unfiltered ``tuned`` gains ran
at 0.42 (0.4 A, reversing every 5-10 ms)."""
MARGIN = 0.8            # aim for 80 % of each promised time and of the RMS budget
FAIL = 100.0            # cost of a candidate that breaks the promise somewhere
DURATION_S = 11.0       # after the tap: the 10 s promise plus the 0.5 s seen settled
GAIN_SPREAD = 1.4       # each loop's gains may be off by x1.4 or /1.4 (+-3 dB), linearly
SEED_GRID = [(qx, qphi) for qx in (1.0, 3.0) for qphi in (1.0, 3.0, 10.0)]
"""LQR weights ``(q_x, q_phi)`` of the seeds, ``r = 1``. The angle loop crosses over near
``kd_phi`` times L_Phi's high-frequency gain (28291 rad/s per duty s/tick on the thesis
preset): 70-85 rad/s with these weights, 100-220 rad/s with 10-100, which no derivative
filter slow enough to quiet the 0.18 degree rod tick leaves stable."""
SEED_FILTERS = ((0.01, 0.01), (0.015, 0.01), (0.02, 0.01))
"""``(tau_f_phi, tau_f_x)`` [s] of the seeds: the rod's derivative filtered at 16, 11 or
8 Hz, the cart's at 16 Hz."""
SENSING_CASES: dict[str, dict[str, Any]] = {
    "delay": {"delay": True},
    "noise 0.3": {"noise": 0.3, "seed": 0},
}
"""Runs of the nominal rig with imperfect sensing and timing: the duty applied one sample
late, and 0.3 tick of edge jitter on both encoders (``pendolo simulate --delay``,
``--noise 0.3``); the jitter is what makes a filtered derivative's chatter grow (from
0.05 to 0.06 of duty on the tuned gains; 0.42 to 0.53 without the filters)."""


def robust_cases(params: RigParams, spread: float = 0.2) -> list[tuple[str, RigParams]]:
    """The nominal rig and the rigs with ``R_a``, ``b`` or ``V_max`` moved by +-spread."""
    cases = [("nominal", params)]
    for section, key in (("motor", "R_a"), ("cartpole", "b"), ("motor", "V_max")):
        sec = getattr(params, section)
        for factor in (1.0 - spread, 1.0 + spread):
            changed = replace(sec, **{key: getattr(sec, key) * factor})
            cases.append((f"{key} {factor - 1.0:+.0%}", replace(params, **{section: changed})))
    return cases


def lqr_gains(params: RigParams, q_x: float, q_phi: float, r: float = 1.0) -> GainSet:
    """Cascade gains equal to the discrete LQR of the rig's linear model (module doc).

    Parameters
    ----------
    params : RigParams
    q_x, q_phi : float
        State weights on x [1/m^2] and phi [1/rad^2]; the velocities are not weighted.
    r : float
        Weight on the duty.
    """
    import control

    from pendolo.analysis.rig_linear import rig_linearize

    sys_ = rig_linearize(params)
    if sys_.nstates != 4:
        raise InputError(f"motor.L_a must be 0 H for the cascade's LQR seeds (a 4-state "
                         f"rig model), got {params.motor.L_a!r}")
    d = control.c2d(control.ss(sys_.A, sys_.B, np.eye(4), 0), params.timing.T_s, "zoh")
    K, _, _ = control.dlqr(d.A, d.B, np.diag([q_x, 0.0, q_phi, 0.0]), [[r]])
    k_x, k_xd, k_phi, k_phid = np.asarray(K, dtype=float).ravel()
    tpm, tpr = params.sensors.ticks_per_m, params.sensors.ticks_per_rad
    k_x, k_xd, k_phi, k_phid = k_x / tpm, k_xd / tpm, k_phi / tpr, k_phid / tpr
    return GainSet(kp_phi=k_phi, ki_phi=0.0, kd_phi=k_phid, kp_x=k_x / k_phi, ki_x=0.0,
                   kd_x=k_xd / k_phi)


@dataclass(frozen=True)
class CaseResult:
    """One rig's run after the tap.

    ``duty_rms_steady`` and ``duty_reversals_per_s`` are the duty's RMS and sign changes
    per second from 3 s after the tap to the end (the simulator's metrics,
    docs/simulation.md): what the motor feels once the rod is up. ``phi_margin_s`` and
    ``x_margin_s`` are the settling times into bands of :data:`MARGIN` times the
    promise's (0.4 degree, 4 mm), seen there for 0.5 s too: what the cost aims at, so
    that a rod that peaks at 0.49 degree a second after the tap, and at 0.51 degree with
    other encoder jitter, does not pass for settled.
    """

    case: str
    phi_settle_s: float | None
    x_settle_s: float | None
    rms_duty: float
    peak_x_m: float
    events: tuple[str, ...]
    duty_rms_steady: float = 0.0
    duty_reversals_per_s: float = 0.0
    phi_margin_s: float | None = None
    x_margin_s: float | None = None

    @property
    def meets(self) -> bool:
        """The thesis' promise holds on this rig."""
        return (not self.events and self.phi_settle_s is not None
                and self.x_settle_s is not None
                and self.phi_settle_s <= PROMISE["phi_settle_s"]
                and self.x_settle_s <= PROMISE["x_settle_s"])


def _pid_z(gains: GainSet, loop: str, T_s: float,
           factor: float) -> tuple[Any, Any, Any, Any]:
    """One firmware PID as ``s+ = A s + B (sp, pv)``, ``u = C s + D (sp, pv)``.

    The states are the integral ``accError`` (if any), the last process value and the
    filtered measurement difference (``pid.py``): with ``a = tau_f / (tau_f + T_s)``,
    ``b = 1 - a`` and ``(Kc, tauR, tauD)`` the folded gains times ``factor``::

        acc+ = acc + tauR e,  f+ = a f + b (pv - prev),  prev+ = pv
        u    = Kc e + acc+ - tauD f+
    """
    from pendolo.design.loops import pid_law

    law = pid_law(*(getattr(gains, f"k{t}_{loop}") for t in "pid"), scaling=gains.scaling,
                  T_s=T_s)
    Kc, tauR, tauD = (factor * c for c in law.folded(T_s))
    tau_f = getattr(gains, f"tau_f_{loop}")
    a, b = tau_f / (tau_f + T_s), T_s / (tau_f + T_s)
    # states (prev, f[, acc]); inputs (sp, pv)
    A = [[0.0, 0.0], [-b, a]]
    B = [[0.0, 1.0], [0.0, b]]
    C = [tauD * b, -tauD * a]
    D = [Kc + tauR, -(Kc + tauR) - tauD * b]
    if tauR:
        A = [[*row, 0.0] for row in A] + [[0.0, 0.0, 1.0]]
        B = [*B, [tauR, -tauR]]
        C = [*C, 1.0]
    return np.array(A), np.array(B), np.array([C]), np.array([D])


def closed_loop_poles(params: RigParams, gains: GainSet, *, phi_factor: float = 1.0,
                      x_factor: float = 1.0) -> Any:
    """Every pole of the firmware's double loop in ``z``, derivative filters included.

    The ZOH plant at ``T_s`` (:func:`pendolo.design.loops.rig_plant`: the encoders read at
    the start of a period, the duty held over it) and the two PIDs of ``pid.py`` without
    their clamps; ``phi_factor`` and ``x_factor`` multiply PID_Phi's and PID_X's gains.
    Without filters these are :func:`pendolo.design.loops.cascade_poles` (``discrete=True``)
    and a pole at 0 per PID (the filter's unused state).
    """
    from pendolo.design.loops import rig_plant

    T = params.timing.T_s
    P = rig_plant(params, T_s=T)
    Ap, Bp, Cp = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C))
    cx, cphi = Cp[0:1], Cp[1:2]
    Ax, Bx, Cx, Dx = _pid_z(gains, "x", T, x_factor)
    Af, Bf, Cf, Df = _pid_z(gains, "phi", T, phi_factor)
    n, nx, nf = Ap.shape[0], Ax.shape[0], Af.shape[0]
    zeros = np.zeros
    # u_x = Cx s_x + Dx[pv] x;  duty = Cf s_phi + Df[sp] u_x + Df[pv] phi  (rows of [xp sx sf])
    u_x = np.hstack([Dx[0, 1] * cx, Cx, zeros((1, nf))])
    duty = Df[0, 0] * u_x + np.hstack([Df[0, 1] * cphi, zeros((1, nx)), Cf])
    rows = [np.hstack([Ap, zeros((n, nx + nf))]) + Bp @ duty,
            np.hstack([Bx[:, 1:2] @ cx, Ax, zeros((nx, nf))]),
            Bf[:, 0:1] @ u_x + np.hstack([Bf[:, 1:2] @ cphi, zeros((nf, nx)), Af])]
    return np.linalg.eigvals(np.vstack(rows))


def gain_robust(params: RigParams, gains: GainSet, spread: float = GAIN_SPREAD) -> bool:
    """The discrete double loop stays stable with either loop's gains x spread or / spread.

    A linear check (:func:`closed_loop_poles`, ZOH at ``T_s``, the derivative filters
    included) of a +-20 log10(spread) dB gain margin for each loop, the other one
    unchanged: every pole inside the unit circle.
    """
    for factor in (spread, 1.0 / spread):
        for loop in ("phi_factor", "x_factor"):
            poles = closed_loop_poles(params, gains, **{loop: factor})
            if not np.all(np.abs(poles) < 1.0 - 1e-9):
                return False
    return True


@dataclass(frozen=True)
class Evaluation:
    """A gain set scored on every rig of :func:`robust_cases` and for gain margins."""

    gains: GainSet
    cases: tuple[CaseResult, ...]
    cost: float
    gain_robust: bool | None = None   # None: not checked (the promise broke already)

    @property
    def meets(self) -> bool:
        return all(c.meets for c in self.cases) and self.gain_robust is True

    def worst(self, key: str) -> float | None:
        values = [getattr(c, key) for c in self.cases]
        return None if any(v is None for v in values) else max(values)

    def as_dict(self) -> dict[str, Any]:
        return {"gains": self.gains.to_dict(), "cost": self.cost, "meets": self.meets,
                "gain_robust": self.gain_robust,
                "worst_phi_settle_s": self.worst("phi_settle_s"),
                "worst_x_settle_s": self.worst("x_settle_s"),
                "worst_duty_rms_steady": self.worst("duty_rms_steady"),
                "cases": [c.__dict__ | {"meets": c.meets} for c in self.cases]}


def _case_result(name: str, run: Trajectory) -> CaseResult:
    """One rig's run after the tap, scored (:class:`CaseResult`)."""
    from pendolo.sim.trajectory import MIN_HOLD_S, PHI_BAND_DEG, X_BAND_M, settling_time

    m = run.metrics()
    bad = tuple(sorted({e.kind for e in run.events
                        if e.kind in ("fall", "limit_switch", "end_stop", "stall", "fault")}))
    since = run.disturbance_t
    phi_margin = settling_time(run.t, np.degrees(run.phi), MARGIN * PHI_BAND_DEG, since=since,
                               min_hold=MIN_HOLD_S)
    x_margin = settling_time(run.t, run.x, MARGIN * X_BAND_M, since=since, min_hold=MIN_HOLD_S)
    return CaseResult(name, m.phi_settle_s, m.x_settle_s, m.rms_duty, m.peak_x_m, bad,
                      m.duty_rms_steady or 0.0, m.duty_reversals_per_s or 0.0,
                      phi_margin, x_margin)


def _run_cases(cases: Sequence[tuple[str, RigParams, dict[str, Any]]],
               gains: GainSet) -> list[CaseResult]:
    """The tap on every ``(name, rig, options)``, all in one batch.

    :func:`pendolo.sim.batch.simulate_batch` runs the board's double loop on its
    compiled kernel, sample for sample the runs :func:`pendolo.sim.simulate` makes.
    """
    from pendolo.controllers.gains import build_cascade
    from pendolo.sim.batch import simulate_batch

    rigs = [p for _, p, _ in cases]
    options = [o for _, _, o in cases]
    batch = simulate_batch(rigs, controller=[build_cascade(gains, p) for p in rigs],
                           scenario="tap", duration=DURATION_S,
                           delay=[bool(o.get("delay", False)) for o in options],
                           noise=[float(o.get("noise", 0.0)) for o in options],
                           seed=[int(o.get("seed", 0)) for o in options])
    return [_case_result(name, batch.trajectory(i)) for i, (name, _, _) in enumerate(cases)]


def _or_end(settle_s: float | None) -> float:
    return DURATION_S if settle_s is None else settle_s


def cost(cases: Sequence[CaseResult]) -> float:
    """Effort, chatter and the worst case against each budget; above FAIL when broken.

    ``effort + chatter + slack``: ``effort`` is the mean RMS duty of the 11 s runs and
    ``chatter`` the mean ``duty_rms_steady`` (3-11 s). The steady duty is thus counted
    twice, once inside the effort and once on its own: the tap's transient happens once,
    while the steady duty goes on for as long as the rod is up, minutes on a rig against
    the 8 s measured here; with a weight of 1 a candidate trades 0.01 of steady RMS for
    0.02 of transient RMS. ``slack`` takes the worst times to settle into 80 % of the
    promise's bands (``phi_margin_s``, ``x_margin_s``; :data:`DURATION_S` if never) over
    80 % of the promised times, and the worst ``duty_rms_steady`` over 80 % of
    :data:`DUTY_RMS_STEADY_MAX`: 0.1 per unit of that ratio within it, 10 per unit beyond.
    """
    effort = float(np.mean([c.rms_duty for c in cases]))
    chatter = float(np.mean([c.duty_rms_steady for c in cases]))
    if not all(c.meets for c in cases):
        broken = sum(not c.meets for c in cases)
        return FAIL + broken + effort + chatter
    phi = max(_or_end(c.phi_margin_s) for c in cases) / (MARGIN * PROMISE["phi_settle_s"])
    x = max(_or_end(c.x_margin_s) for c in cases) / (MARGIN * PROMISE["x_settle_s"])
    rms = max(c.duty_rms_steady for c in cases) / (MARGIN * DUTY_RMS_STEADY_MAX)
    # beyond the margin the cost climbs steeply, within it gently
    slack = sum(10.0 * (v - 1.0) if v > 1.0 else 0.1 * v for v in (phi, x, rms))
    return effort + chatter + slack


def evaluate(gains: GainSet, params: RigParams | None = None) -> Evaluation:
    """Score ``gains`` after the tap on the nominal and the +-20 % rigs, late and jittered.

    The cases are the seven rigs of :func:`robust_cases`, then the same seven under each
    of :data:`SENSING_CASES` (21 runs of 11 s). A candidate that keeps the promise on the
    seven is checked for gain margins (:func:`gain_robust`), and one that has them is run
    late and jittered; failing any stage costs :data:`FAIL` and skips the later ones.
    """
    params = params if params is not None else preset()
    rigs = robust_cases(params)
    cases = _run_cases([(name, p, {}) for name, p in rigs], gains)
    robust = None                                   # None: not checked
    if all(c.meets for c in cases):
        robust = gain_robust(params, gains)
        if robust:
            cases += _run_cases([(f"{name}, {sensing}", p, options)
                                 for sensing, options in SENSING_CASES.items()
                                 for name, p in rigs], gains)
    total = cost(cases) + (FAIL if robust is False else 0.0)
    return Evaluation(gains, tuple(cases), total, robust)


@dataclass
class TuningResult:
    """What :func:`tune` found and how."""

    best: Evaluation
    seeds: list[tuple[tuple[float, float, float, float], Evaluation]]
    """``((q_x, q_phi, tau_f_phi, tau_f_x), evaluation)`` of each seed."""
    evaluations: int
    history: list[float] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"best": self.best.as_dict(), "evaluations": self.evaluations,
                "seeds": [{"q_x": q[0], "q_phi": q[1], "tau_f_phi": q[2], "tau_f_x": q[3],
                           "cost": e.cost, "meets": e.meets} for q, e in self.seeds],
                "history": self.history}


def _progress(enabled: bool) -> Callable[[str], None]:
    def say(text: str) -> None:
        if enabled:
            print(f"\rtune: {text:<70}", end="", file=sys.stderr, flush=True)
    return say


MAX_EVALS = 60
"""Nelder-Mead's default budget after the seeds (six values to move)."""
STEP = 0.05
"""The starting simplex's step in each logarithm (5 % in each gain): on the rig the gains
that keep the promise, the RMS budget and the gain margins at once lie within about
+-5 % of each other, and a wider first simplex lands outside."""
SEARCHED = ("kp_phi", "kd_phi", "kp_x", "kd_x", "tau_f_phi", "tau_f_x")
"""What Nelder-Mead moves, by the logarithm of its size (signs kept)."""


def _with(gains: GainSet, logs: Sequence[float], signs: Sequence[float]) -> GainSet:
    values = (s * math.exp(v) for s, v in zip(signs, logs, strict=True))
    changes: dict[str, Any] = dict(zip(SEARCHED, values, strict=True))
    return replace(gains, **changes)


def tune(params: RigParams | None = None, *, max_evals: int = MAX_EVALS,
         progress: bool | None = None) -> TuningResult:
    """Find cascade gains that keep the thesis' promise on the uncertain rig.

    Parameters
    ----------
    params : RigParams, optional
        The nominal rig (default: the thesis preset).
    max_evals : int
        Budget of Nelder-Mead evaluations after the seeds (each runs the 9 cases of
        :func:`evaluate`).
    progress : bool, optional
        Show progress on stderr; default when stderr is a terminal.

    Returns
    -------
    TuningResult
        ``best.gains`` is a :class:`GainSet` in the thesis' units (continuous scaling),
        with both derivative filters.
    """
    from scipy.optimize import minimize

    params = params if params is not None else preset()
    say = _progress(sys.stderr.isatty() if progress is None else progress)
    seeds = []
    grid = [(q, taus) for q in SEED_GRID for taus in SEED_FILTERS]
    for i, ((q_x, q_phi), (tau_phi, tau_x)) in enumerate(grid):
        say(f"seed {i + 1}/{len(grid)} (LQR q_x = {q_x:g}, q_phi = {q_phi:g}, "
            f"tau_f = {1e3 * tau_phi:g}, {1e3 * tau_x:g} ms)")
        gains = replace(lqr_gains(params, q_x, q_phi), tau_f_phi=tau_phi, tau_f_x=tau_x)
        seeds.append(((q_x, q_phi, tau_phi, tau_x), evaluate(gains, params)))
    start = min(seeds, key=lambda s: s[1].cost)[1]
    g0 = start.gains
    signs = [math.copysign(1.0, getattr(g0, k)) for k in SEARCHED]
    x0 = [math.log(abs(getattr(g0, k))) for k in SEARCHED]
    best = start
    history = [start.cost]

    def objective(logs: Any) -> float:
        nonlocal best
        ev = evaluate(_with(g0, logs, signs), params)
        history.append(ev.cost)
        if ev.cost < best.cost:
            best = ev
        say(f"refine {len(history) - 1}/{max_evals}, best cost {best.cost:.4f}")
        return ev.cost

    minimize(objective, x0, method="Nelder-Mead",
             options={"maxfev": max_evals, "initial_simplex": _simplex(x0, STEP),
                      "xatol": 1e-3, "fatol": 1e-4})
    say("done")
    if progress or (progress is None and sys.stderr.isatty()):
        print(file=sys.stderr)
    return TuningResult(best, seeds, len(grid) + len(history) - 1, history)


def _simplex(x0: Sequence[float], step: float) -> Any:
    """A starting simplex: each log-gain moved by ``step`` in turn."""
    x = np.asarray(x0, dtype=float)
    return np.vstack([x] + [x + step * e for e in np.eye(x.size)])


def margins(params: RigParams, gains: GainSet) -> dict[str, dict[str, Any]]:
    """Gain and phase margins of both loops with ``gains``, in the discrete reading.

    From :func:`pendolo.design.nyquist.loop_reports` on the loops in ``z`` (the firmware's
    PIDs, the ZOH plant at ``T_s``): ``inner`` is ``C_Phi L_Phi``, ``outer`` is
    ``C_X L_X`` with the inner loop closed. Each entry has ``gain_margin_db``,
    ``phase_margin_deg``, ``stable`` and the Nyquist ``verdict``.

    The loops are used only if their closed double loop has the poles of
    :func:`closed_loop_poles` (the firmware with its derivative filters); where it does
    not (a filter the loop functions do not model), every entry is ``None`` and the
    verdict says so, rather than margins of another controller.
    """
    from pendolo.design.loops import cascade_loops
    from pendolo.design.nyquist import loop_reports

    loops = cascade_loops(params, gains, discrete=True)
    firmware = closed_loop_poles(params, gains)
    if not math.isclose(float(np.max(np.abs(loops.cascade_poles))),
                        float(np.max(np.abs(firmware))), rel_tol=1e-6):
        why = ("not computed: the loop functions do not model the derivative filter "
               f"(tau_f_phi = {gains.tau_f_phi:g} s, tau_f_x = {gains.tau_f_x:g} s)")
        return {key: {"gain_margin_db": None, "phase_margin_deg": None, "stable": None,
                      "verdict": why} for key in ("inner", "outer")}
    reports = loop_reports(loops)
    return {key: {"gain_margin_db": reports[key].gain_margin_db,
                  "phase_margin_deg": reports[key].phase_margin_deg,
                  "stable": reports[key].stable, "verdict": reports[key].verdict}
            for key in ("inner", "outer")}
