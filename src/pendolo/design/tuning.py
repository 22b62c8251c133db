"""An autotuner for the thesis' cascade: the role Simulink's PID Tuner plays in ch. 15.

The thesis tuned its two loops in Simulink, then needed a month on the rig (ch. 18). This
tuner finds gains, in the thesis' units and sign conventions (``scaling="continuous"``,
ticks in, duty out, ``kp_x, kd_x < 0``), that keep the thesis' promise on the full
nonlinear, quantised, sampled-data rig: after the 1 N s tap, phi inside +-0.5 degree
within 1 s and the cart inside +-5 mm of the centre within 10 s, with no limit switch,
and the same when ``R_a``, ``b`` or ``V_max`` is off by +-20 %.

How
---
1. **Seeds from LQR.** With PD terms only, the cascade is a state feedback:
   ``duty = -kp_phi kp_x x - kp_phi kd_x x_dot - kp_phi phi - kd_phi phi_dot`` (ticks),
   so a discrete LQR gain ``K`` on the rig's linear model (ZOH at T_s) maps exactly to
   ``kp_phi = K_phi, kd_phi = K_phidot, kp_x = K_x / K_phi, kd_x = K_xdot / K_phi``. A
   fixed grid of weights gives the seeds.
2. **Scoring on the rig.** Each candidate is simulated after the tap on the nominal rig
   and the six rigs with one of ``R_a, b, V_max`` moved by +-20 %
   (:func:`robust_cases`). A candidate that misses the promise on any of them, or whose
   discrete double loop goes unstable with either loop's gains x1.4 or /1.4
   (:func:`gain_robust`, a 3 dB gain margin each way), scores above :data:`FAIL`;
   otherwise its cost is the mean RMS duty (the effort, which with quantised encoders is
   mostly derivative chatter) plus the worst settling times relative to the promise.
3. **Refinement.** Nelder-Mead on the logarithms of the four gains from the best seed,
   a fixed budget of evaluations. Everything is deterministic: no random numbers.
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

__all__ = [
    "FAIL",
    "PROMISE",
    "CaseResult",
    "Evaluation",
    "TuningResult",
    "evaluate",
    "gain_robust",
    "lqr_gains",
    "margins",
    "robust_cases",
    "tune",
]

PROMISE = {"phi_settle_s": 1.0, "x_settle_s": 10.0}   # thesis ch. 15
MARGIN = 0.8            # aim for 80 % of each promised time on the worst rig
FAIL = 100.0            # cost of a candidate that breaks the promise somewhere
DURATION_S = 11.0       # after the tap: the 10 s promise plus the 0.5 s seen settled
GAIN_SPREAD = 1.4       # each loop's gains may be off by x1.4 or /1.4 (+-3 dB), linearly
SEED_GRID = [(qx, qphi) for qx in (10.0, 30.0, 100.0) for qphi in (10.0, 30.0, 100.0)]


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
    """One rig's run after the tap."""

    case: str
    phi_settle_s: float | None
    x_settle_s: float | None
    rms_duty: float
    peak_x_m: float
    events: tuple[str, ...]

    @property
    def meets(self) -> bool:
        """The thesis' promise holds on this rig."""
        return (not self.events and self.phi_settle_s is not None
                and self.x_settle_s is not None
                and self.phi_settle_s <= PROMISE["phi_settle_s"]
                and self.x_settle_s <= PROMISE["x_settle_s"])


def gain_robust(params: RigParams, gains: GainSet, spread: float = GAIN_SPREAD) -> bool:
    """The discrete double loop stays stable with either loop's gains x spread or / spread.

    A linear check (:func:`pendolo.design.loops.cascade_loops`, ZOH at ``T_s``) of a
    +-20 log10(spread) dB gain margin for each loop, the other one unchanged.
    """
    from pendolo.design.loops import cascade_loops

    for keys in (("kp_phi", "ki_phi", "kd_phi"), ("kp_x", "ki_x", "kd_x")):
        for factor in (spread, 1.0 / spread):
            scaled = replace(gains, **{k: getattr(gains, k) * factor for k in keys})
            if not cascade_loops(params, scaled, discrete=True).cascade_stable:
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
                "cases": [c.__dict__ | {"meets": c.meets} for c in self.cases]}


def _run_case(name: str, params: RigParams, gains: GainSet) -> CaseResult:
    from pendolo.sim import simulate

    run = simulate(params, gains=gains, scenario="tap", duration=DURATION_S)
    m = run.metrics()
    bad = tuple(sorted({e.kind for e in run.events
                        if e.kind in ("fall", "limit_switch", "end_stop", "stall", "fault")}))
    return CaseResult(name, m.phi_settle_s, m.x_settle_s, m.rms_duty, m.peak_x_m, bad)


def _cost(cases: Sequence[CaseResult]) -> float:
    """Effort plus worst settling relative to the promise; above FAIL when it is broken."""
    effort = float(np.mean([c.rms_duty for c in cases]))
    if not all(c.meets for c in cases):
        broken = sum(not c.meets for c in cases)
        return FAIL + broken + effort
    phi = max(c.phi_settle_s or 0.0 for c in cases) / (MARGIN * PROMISE["phi_settle_s"])
    x = max(c.x_settle_s or 0.0 for c in cases) / (MARGIN * PROMISE["x_settle_s"])
    # beyond the margin the cost climbs steeply, within it gently
    slack = sum(10.0 * (v - 1.0) if v > 1.0 else 0.1 * v for v in (phi, x))
    return effort + slack


def evaluate(gains: GainSet, params: RigParams | None = None) -> Evaluation:
    """Score ``gains`` after the tap on the nominal and the +-20 % rigs.

    A candidate that keeps the promise on every rig is also checked for gain margins
    (:func:`gain_robust`); failing that costs :data:`FAIL` too.
    """
    params = params if params is not None else preset()
    cases = tuple(_run_case(name, p, gains) for name, p in robust_cases(params))
    cost = _cost(cases)
    robust = gain_robust(params, gains) if cost < FAIL else None   # None: not checked
    if robust is False:
        cost += FAIL
    return Evaluation(gains, cases, cost, robust)


@dataclass
class TuningResult:
    """What :func:`tune` found and how."""

    best: Evaluation
    seeds: list[tuple[tuple[float, float], Evaluation]]
    evaluations: int
    history: list[float] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"best": self.best.as_dict(), "evaluations": self.evaluations,
                "seeds": [{"q_x": q[0], "q_phi": q[1], "cost": e.cost, "meets": e.meets}
                          for q, e in self.seeds],
                "history": self.history}


def _progress(enabled: bool) -> Callable[[str], None]:
    def say(text: str) -> None:
        if enabled:
            print(f"\rtune: {text:<70}", end="", file=sys.stderr, flush=True)
    return say


def _with(gains: GainSet, logs: Sequence[float], signs: Sequence[float]) -> GainSet:
    kp_phi, kd_phi, kp_x, kd_x = (s * math.exp(v) for s, v in zip(signs, logs, strict=True))
    return replace(gains, kp_phi=kp_phi, kd_phi=kd_phi, kp_x=kp_x, kd_x=kd_x)


def tune(params: RigParams | None = None, *, max_evals: int = 40,
         progress: bool | None = None) -> TuningResult:
    """Find cascade gains that keep the thesis' promise on the uncertain rig.

    Parameters
    ----------
    params : RigParams, optional
        The nominal rig (default: the thesis preset).
    max_evals : int
        Budget of Nelder-Mead evaluations after the seeds (each runs the 7 rigs).
    progress : bool, optional
        Show progress on stderr; default when stderr is a terminal.

    Returns
    -------
    TuningResult
        ``best.gains`` is a :class:`GainSet` in the thesis' units (continuous scaling).
    """
    from scipy.optimize import minimize

    params = params if params is not None else preset()
    say = _progress(sys.stderr.isatty() if progress is None else progress)
    seeds = []
    for i, (q_x, q_phi) in enumerate(SEED_GRID):
        say(f"seed {i + 1}/{len(SEED_GRID)} (LQR q_x = {q_x:g}, q_phi = {q_phi:g})")
        seeds.append(((q_x, q_phi), evaluate(lqr_gains(params, q_x, q_phi), params)))
    start = min(seeds, key=lambda s: s[1].cost)[1]
    g0 = start.gains
    signs = [math.copysign(1.0, v) for v in (g0.kp_phi, g0.kd_phi, g0.kp_x, g0.kd_x)]
    x0 = [math.log(abs(v)) for v in (g0.kp_phi, g0.kd_phi, g0.kp_x, g0.kd_x)]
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
             options={"maxfev": max_evals, "initial_simplex": _simplex(x0, 0.15),
                      "xatol": 1e-3, "fatol": 1e-4})
    say("done")
    if progress or (progress is None and sys.stderr.isatty()):
        print(file=sys.stderr)
    return TuningResult(best, seeds, len(SEED_GRID) + len(history) - 1, history)


def _simplex(x0: Sequence[float], step: float) -> Any:
    """A regular starting simplex: each log-gain moved by ``step`` (15 % in the gain)."""
    x = np.asarray(x0, dtype=float)
    return np.vstack([x] + [x + step * e for e in np.eye(x.size)])


def margins(params: RigParams, gains: GainSet) -> dict[str, dict[str, Any]]:
    """Gain and phase margins of both loops with ``gains``, in the discrete reading.

    From :func:`pendolo.design.nyquist.loop_reports` on the loops in ``z`` (the firmware's
    PIDs, the ZOH plant at ``T_s``): ``inner`` is ``C_Phi L_Phi``, ``outer`` is
    ``C_X L_X`` with the inner loop closed. Each entry has ``gain_margin_db``,
    ``phase_margin_deg``, ``stable`` and the Nyquist ``verdict``.
    """
    from pendolo.design.loops import cascade_loops
    from pendolo.design.nyquist import loop_reports

    reports = loop_reports(cascade_loops(params, gains, discrete=True))
    return {key: {"gain_margin_db": reports[key].gain_margin_db,
                  "phase_margin_deg": reports[key].phase_margin_deg,
                  "stable": reports[key].stable, "verdict": reports[key].verdict}
            for key in ("inner", "outer")}
