"""Which reading of the printed gains makes the claims true (docs/thesis.md, "Loops")?

The thesis prints two gain sets (``theory``, ``practical``) and claims that after the tap
"the pendulum settles in about 1 s, the cart returns to its start in about 10 s" (ch. 15).
It never says how its integral and derivative gains are scaled by the sample period, nor
the sample period. :func:`investigate` tries every reading of the firmware's PID
(``scaling``: ``continuous``, ``per-sample``, ``berk``) at ``T_s`` in 1, 2, 5 and 10 ms:

- **linear, discrete**: the ZOH plant with the firmware's difference equations; the angle
  loop alone and the whole cascade, stable or not (largest ``|z|``);
- **nonlinear, quantised**: :func:`pendolo.simulate` after the 1 N s tap, 20 s: what the
  supervisor did, when phi and x settled (the simulator's bands: 0.5 degree, 5 mm).

and, in continuous time only (the firmware has no filter), Simulink's other readings
(docs/tuning.md): the derivative filtered as ``Kd N s / (s + N)`` and the ideal form
``Kp (1 + Ki/s + Kd s)``, with the linear tap response of those that are stable.

A run is **as claimed** when the rod is still up at the end and phi and x settled
"in about" the claimed 1 s and 10 s: within a factor :data:`CLAIM_TOLERANCE` of each, either
way (a cart back in 0.3 s is not "about 10 s"). Everything is deterministic (no noise,
seed 0); nothing is cached.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from pendolo.controllers.gains import GainSet, gain_preset
from pendolo.controllers.pid import SCALINGS
from pendolo.params import RigParams, preset

__all__ = [
    "CLAIM",
    "CLAIM_TOLERANCE",
    "GAIN_SETS",
    "SAMPLE_TIMES_S",
    "Investigation",
    "ReadingRow",
    "SimulationRow",
    "docs_block",
    "investigate",
    "stable_filter_range",
]

GAIN_SETS = ("theory", "practical")
"""The thesis' gain sets (ch. 18 table)."""
SAMPLE_TIMES_S = (0.001, 0.002, 0.005, 0.010)
"""Sample periods tried [s]: the thesis says only "a few milliseconds" (ch. 16)."""
CLAIM = {"phi_settle_s": 1.0, "x_settle_s": 10.0}
"""The thesis' claim after the tap (ch. 15): phi settles in ~1 s, the cart in ~10 s."""
CLAIM_TOLERANCE = 2.0
"""How far "about" stretches: each settling time within a factor 2 of the claim."""
DURATION_S = 21.0
"""Simulated time after the tap [s]: room for 2 x 10 s and the 0.5 s seen settled."""
FILTERS = (100.0, 20.0, 10.0, 5.0, 1.0)
"""Derivative filters N [rad/s] tried in the linear readings; 100 is Simulink's default."""
FILTER_GRID = (0.01, 1000.0)
"""The range of N [rad/s] :func:`stable_filter_range` searches."""

_FAULTS = {"end_stop": "hit the rail's end", "limit_switch": "limit switch",
           "fall": "rod fell", "stall": "stall", "fault": "fault"}
_MARK_BEGIN = "<!-- investigation:begin -->"
_MARK_END = "<!-- investigation:end -->"


def _about(value: float | None, claim: float) -> bool:
    return value is not None and claim / CLAIM_TOLERANCE <= value <= claim * CLAIM_TOLERANCE


def _claimed(phi_s: float | None, x_s: float | None) -> bool:
    """Both settling times within the tolerance of the claim."""
    return _about(phi_s, CLAIM["phi_settle_s"]) and _about(x_s, CLAIM["x_settle_s"])


def _fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


@dataclass(frozen=True)
class SimulationRow:
    """One firmware reading at one sample period.

    Attributes
    ----------
    gains, scaling : str
        The gain set and the PID reading.
    T_s : float
        Sample period [s].
    inner_stable, cascade_stable : bool
        The discrete linear angle loop alone, and the whole double loop.
    spectral_radius : float
        Largest ``|z|`` of the double loop's closed-loop poles (stable below 1).
    outcome : str
        What the simulated rig did: ``settled``, ``up, not settled`` or the first fault
        (``hit the rail's end``, ``limit switch``, ``rod fell``, ``stall``).
    fault_after_s : float or None
        Time from the tap to the fault [s].
    phi_settle_s, x_settle_s : float or None
        Settling times after the tap [s] (``None``: not within the run).
    peak_x_m : float
        Largest ``|x|`` after the tap [m], until the fault if any.
    residual_phi_deg : float or None
        Largest ``|phi|`` over the last 5 s of a run that ends upright [deg].
    """

    gains: str
    scaling: str
    T_s: float
    inner_stable: bool
    cascade_stable: bool
    spectral_radius: float
    outcome: str
    fault_after_s: float | None
    phi_settle_s: float | None
    x_settle_s: float | None
    peak_x_m: float
    residual_phi_deg: float | None

    @property
    def as_claimed(self) -> bool:
        """Upright at the end, settled about as the thesis claims."""
        return self.outcome == "settled" and _claimed(self.phi_settle_s, self.x_settle_s)

    def as_dict(self) -> dict[str, Any]:
        """The row as plain values, with ``as_claimed``."""
        out = dict(self.__dict__)
        out["as_claimed"] = self.as_claimed
        return out

    def cells(self) -> list[str]:
        """The row of the Markdown table."""
        outcome = self.outcome
        if self.fault_after_s is not None:
            outcome += f" after {self.fault_after_s:.2f} s"
        if self.residual_phi_deg is not None and self.outcome != "settled":
            outcome += f", phi within ±{self.residual_phi_deg:.1f}° at the end"
        return [self.gains, self.scaling, f"{1e3 * self.T_s:g}",
                "stable" if self.inner_stable else "unstable",
                f"{'stable' if self.cascade_stable else 'unstable'} ({self.spectral_radius:.4f})",
                outcome, _fmt(self.phi_settle_s), _fmt(self.x_settle_s),
                f"{100 * self.peak_x_m:.1f}", "yes" if self.as_claimed else "no"]


@dataclass(frozen=True)
class ReadingRow:
    """One continuous-time reading of Simulink's PID block.

    Attributes
    ----------
    gains : str
        The gain set.
    form : str
        ``parallel`` or ``ideal``.
    N : float or None
        Derivative filter [rad/s]; ``None`` for a pure derivative.
    inner_stable, cascade_stable : bool
        The angle loop alone and the whole double loop, in continuous time.
    slowest : float
        Largest real part of the double loop's poles [1/s] (stable below 0).
    phi_settle_s, x_settle_s, peak_duty : float or None
        The linear tap response (no saturation) of a stable reading.
    """

    gains: str
    form: str
    N: float | None
    inner_stable: bool
    cascade_stable: bool
    slowest: float
    phi_settle_s: float | None = None
    x_settle_s: float | None = None
    peak_duty: float | None = None

    @property
    def as_claimed(self) -> bool:
        """Stable, and the linear tap settles about as the thesis claims."""
        return self.cascade_stable and _claimed(self.phi_settle_s, self.x_settle_s)

    def as_dict(self) -> dict[str, Any]:
        """The row as plain values, with ``as_claimed``."""
        out = dict(self.__dict__)
        out["as_claimed"] = self.as_claimed
        return out

    def cells(self) -> list[str]:
        """The row of the Markdown table."""
        return [self.gains, self.form, "pure" if self.N is None else f"N = {self.N:g}",
                "stable" if self.inner_stable else "unstable",
                "stable" if self.cascade_stable else "unstable", f"{self.slowest:+.3f}",
                _fmt(self.phi_settle_s), _fmt(self.x_settle_s), _fmt(self.peak_duty, 1),
                "yes" if self.as_claimed else "no"]


SIM_HEADER = ["gains", "scaling", "T_s [ms]", "angle loop (z)", "cascade (z), max abs(z)",
              "simulated tap", "phi settles [s]", "x settles [s]", "peak abs(x) [cm]",
              "as claimed"]
READING_HEADER = ["gains", "form", "derivative", "angle loop (s)", "cascade (s)",
                  "max Re(pole) [1/s]", "linear tap: phi [s]", "x [s]", "peak duty",
                  "as claimed"]


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


@dataclass(frozen=True)
class Investigation:
    """All rows of the investigation and what they add up to."""

    simulations: list[SimulationRow]
    readings: list[ReadingRow]
    filter_ranges: dict[str, list[tuple[float, float]]] = field(default_factory=dict)

    def findings(self) -> list[str]:
        """Plain statements: which reading, if any, behaves as claimed."""
        out = []
        for g in dict.fromkeys(r.gains for r in self.simulations):
            rows = [r for r in self.simulations if r.gains == g]
            ok = [f"{r.scaling} at {1e3 * r.T_s:g} ms" for r in rows if r.as_claimed]
            stable = [f"{r.scaling} at {1e3 * r.T_s:g} ms" for r in rows if r.cascade_stable]
            up = [f"{r.scaling} at {1e3 * r.T_s:g} ms" for r in rows
                  if r.outcome != "settled" and r.fault_after_s is None]
            line = (f"{g}: as claimed under {', '.join(ok)}" if ok else
                    f"{g}: no firmware reading at 1-10 ms behaves as claimed")
            line += ("; linearly stable under " + ", ".join(stable) if stable else
                     "; none is linearly stable")
            if up:
                line += "; the rod stays up without settling under " + ", ".join(up)
            out.append(line + ".")
        for g, ranges in self.filter_ranges.items():
            text = " or ".join(f"{lo:.3g} < N < {hi:.3g} rad/s" for lo, hi in ranges)
            claimed = [f"N = {r.N:g}" for r in self.readings
                       if r.gains == g and r.as_claimed]
            out.append(f"{g}, continuous, derivative filtered as Kd N s/(s + N): the cascade "
                       f"is stable for {text or 'no N'} (N tried from {FILTER_GRID[0]:g} to "
                       f"{FILTER_GRID[1]:g} rad/s); "
                       + (f"the linear tap as claimed with {', '.join(claimed)}" if claimed
                          else "no N tried gives the claimed settling times") + ".")
        return out

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> Investigation:
        """The investigation back from :meth:`as_dict` (e.g. from ``--json``)."""
        def row(kind: Any, data: dict[str, Any]) -> Any:
            names = {f.name for f in fields(kind)}
            return kind(**{k: v for k, v in data.items() if k in names})

        return cls([row(SimulationRow, r) for r in doc["simulations"]],
                   [row(ReadingRow, r) for r in doc["readings"]],
                   {g: [(float(lo), float(hi)) for lo, hi in v]
                    for g, v in doc["filter_ranges"].items()})

    def as_dict(self) -> dict[str, Any]:
        """Rows, filter ranges and findings as plain values."""
        return {"claim": {**CLAIM, "tolerance": CLAIM_TOLERANCE, "duration_s": DURATION_S},
                "simulations": [r.as_dict() for r in self.simulations],
                "readings": [r.as_dict() for r in self.readings],
                "filter_ranges": {g: [list(p) for p in v]
                                  for g, v in self.filter_ranges.items()},
                "findings": self.findings()}

    def markdown(self) -> str:
        """The tables and findings as Markdown, between the markers."""
        lines = [_MARK_BEGIN, "", "Firmware readings (linear in z, and the simulated rig):", ""]
        lines += _table(SIM_HEADER, [r.cells() for r in self.simulations])
        lines += ["", "Simulink's readings (linear, continuous time):", ""]
        lines += _table(READING_HEADER, [r.cells() for r in self.readings])
        lines += ["", "Findings:", ""] + [f"- {f}" for f in self.findings()]
        return "\n".join([*lines, "", _MARK_END])


# ---------------------------------------------------------------- the work


def _say(enabled: bool) -> Callable[[str], None]:
    def say(text: str) -> None:
        if enabled:
            sys.stderr.write(f"\r\033[K{text}")
            sys.stderr.flush()
    return say


def _simulation_row(params: RigParams, name: str, gains: GainSet, T_s: float) -> SimulationRow:
    from pendolo.design.loops import cascade_loops
    from pendolo.sim import simulate

    loops = cascade_loops(params, gains, discrete=True, T_s=T_s)
    inner = loops.inner.closed_loop_poles()
    traj = simulate(params, gains=gains, scenario="tap", duration=DURATION_S, T_s=T_s)
    m = traj.metrics()
    fault = next((e for e in traj.events if e.kind in ("fall", "stall", "limit_switch",
                                                       "end_stop", "fault")
                  and e.t >= traj.disturbance_t), None)
    upright = traj.meta["final_mode"] == "RUN" and fault is None
    after = traj.t >= traj.disturbance_t
    if fault is not None:
        after &= traj.t <= fault.t
    residual = None
    if upright:
        last = traj.t >= traj.t[-1] - 5.0
        residual = float(np.max(np.abs(np.degrees(traj.phi[last]))))
    settled = upright and m.phi_settle_s is not None and m.x_settle_s is not None
    outcome = ("settled" if settled else "up, not settled" if upright
               else _FAULTS.get(fault.kind, fault.kind) if fault is not None else "fault")
    return SimulationRow(
        gains=name, scaling=gains.scaling, T_s=T_s,
        inner_stable=bool(np.all(np.abs(inner) < 1.0)), cascade_stable=loops.cascade_stable,
        spectral_radius=float(np.max(np.abs(loops.cascade_poles))), outcome=outcome,
        fault_after_s=None if fault is None else float(fault.t - traj.disturbance_t),
        phi_settle_s=m.phi_settle_s if upright else None,
        x_settle_s=m.x_settle_s if upright else None,
        peak_x_m=float(np.max(np.abs(traj.x[after]), initial=0.0)),
        residual_phi_deg=residual)


def _reading_row(params: RigParams, name: str, gains: GainSet, form: str,
                 N: float | None) -> ReadingRow:
    from pendolo.design.loops import cascade_loops, tap_response

    loops = cascade_loops(params, gains, form=form, derivative_filter=N)
    row = ReadingRow(gains=name, form=form, N=N,
                     inner_stable=bool(np.all(loops.inner.closed_loop_poles().real < 0)),
                     cascade_stable=loops.cascade_stable,
                     slowest=float(np.max(loops.cascade_poles.real)))
    if not row.cascade_stable:
        return row
    tap = tap_response(params, gains, form=form, derivative_filter=N, duration=DURATION_S)
    m = tap.metrics()
    return replace(row, phi_settle_s=m["phi_settle_s"], x_settle_s=m["x_settle_s"],
                   peak_duty=m["peak_duty"])


def stable_filter_range(params: RigParams, gains: GainSet | str, *,
                        low: float = FILTER_GRID[0], high: float = FILTER_GRID[1],
                        points: int = 61) -> list[tuple[float, float]]:
    """The intervals of N [rad/s] that make the cascade stable.

    The continuous cascade with the derivative ``Kd N s/(s + N)``, on a log grid from
    ``low`` to ``high``, each edge refined by bisection. An interval that reaches an end
    of the grid is reported with that end.
    """
    from pendolo.design.loops import cascade_poles, is_stable

    def stable(N: float) -> bool:
        return is_stable(cascade_poles(params, gains, derivative_filter=N), None)

    grid = np.geomspace(low, high, points)
    flags = [stable(float(N)) for N in grid]
    edges = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], flags[:-1], flags[1:], strict=True):
        if fa == fb:
            continue
        lo, hi = float(a), float(b)
        for _ in range(20):
            mid = math.sqrt(lo * hi)
            if stable(mid) == fa:
                lo = mid
            else:
                hi = mid
        edges.append((math.sqrt(lo * hi), fb))
    ranges, start = [], float(low) if flags[0] else None
    for edge, now_stable in edges:
        if now_stable:
            start = edge
        elif start is not None:
            ranges.append((start, edge))
            start = None
    if start is not None:
        ranges.append((start, float(high)))
    return ranges


def investigate(params: RigParams | None = None, *,
                gain_sets: Sequence[str] = GAIN_SETS,
                scalings: Sequence[str] = SCALINGS,
                sample_times: Sequence[float] = SAMPLE_TIMES_S,
                filters: Sequence[float] = FILTERS,
                progress: bool | None = None) -> Investigation:
    """Run the investigation of the printed gains (module docstring).

    Parameters
    ----------
    params : RigParams, optional
        The rig; default the ``thesis`` preset.
    gain_sets : sequence of str
        Gain presets to read (default ``theory``, ``practical``).
    scalings : sequence of str
        Firmware readings (default all of ``SCALINGS``).
    sample_times : sequence of float
        Sample periods [s] (default 1, 2, 5, 10 ms).
    filters : sequence of float
        Derivative filters N [rad/s] for the continuous readings.
    progress : bool, optional
        Show progress on stderr; default when stderr is a terminal.

    Returns
    -------
    Investigation
    """
    params = params if params is not None else preset()
    say = _say(sys.stderr.isatty() if progress is None else progress)
    total = len(gain_sets) * len(scalings) * len(sample_times)
    sims: list[SimulationRow] = []
    for name in gain_sets:
        base = gain_preset(name)
        for scaling in scalings:
            for T_s in sample_times:
                say(f"pendolo: investigation {len(sims) + 1}/{total}: {name}, {scaling}, "
                    f"{1e3 * T_s:g} ms")
                sims.append(_simulation_row(params, name, replace(base, scaling=scaling),
                                            T_s))
    say("pendolo: investigation: the continuous readings")
    readings: list[ReadingRow] = []
    ranges: dict[str, list[tuple[float, float]]] = {}
    for name in gain_sets:
        base = replace(gain_preset(name), scaling="continuous")
        for form, N in ([("parallel", None)] + [("parallel", N) for N in filters]
                        + [("ideal", None), ("ideal", 100.0)]):
            readings.append(_reading_row(params, name, base, form, N))
        ranges[name] = stable_filter_range(params, base)
    say("")
    return Investigation(sims, readings, ranges)


def docs_block(text: str) -> str:
    """The investigation block of a Markdown text, markers included."""
    start, end = text.index(_MARK_BEGIN), text.index(_MARK_END)
    return text[start:end + len(_MARK_END)]
