"""Results the sections share, computed once per report."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pendolo.experiments import OpenLoopResult
    from pendolo.report.builder import Context
    from pendolo.sim.trajectory import Trajectory

__all__ = ["closed_loop", "closed_loop_doc", "gain_sets", "model", "open_loop"]

CLOSED_LOOP_SCENARIO = "tap"
"""The thesis' disturbance for every closed-loop run: 1 N s at the cart (ch. 12, 15)."""


def gain_sets() -> list[str]:
    """The gain sets the report runs: every ``GAIN_PRESETS`` entry.

    A preset added to :data:`pendolo.controllers.gains.GAIN_PRESETS` (e.g. ``tuned``)
    appears in the report without any change here.
    """
    from pendolo.controllers.gains import GAIN_PRESETS

    return list(GAIN_PRESETS)


def model(ctx: Context) -> dict[str, Any]:
    """The document of ``pendolo model --rig --json``, as JSON types."""
    def compute() -> dict[str, Any]:
        from pendolo.analysis.summary import model_summary
        from pendolo.io import to_jsonable

        doc: dict[str, Any] = to_jsonable(model_summary(ctx.params, rig=True))
        return doc

    result: dict[str, Any] = ctx.cached("model", compute)
    return result


def closed_loop(ctx: Context, gains: str) -> Trajectory:
    """The closed loop of a gain preset after the tap, shared."""
    def compute() -> Trajectory:
        from pendolo.sim import simulate

        traj = simulate(ctx.params, gains=gains, scenario=CLOSED_LOOP_SCENARIO,
                        duration=ctx.options.closedloop_s)
        traj.meta["gains"] = gains
        return traj

    traj: Trajectory = ctx.cached(f"closed_loop:{gains}", compute)
    return traj


def closed_loop_doc(traj: Trajectory) -> dict[str, Any]:
    """The fields of ``pendolo simulate --json`` the report prints."""
    from pendolo.io import to_jsonable

    doc: dict[str, Any] = to_jsonable({
        "metrics": traj.metrics().as_dict(),
        "events": [e.as_dict() for e in traj.events],
        "final_mode": traj.meta["final_mode"], "fault_reason": traj.meta["fault_reason"],
        "scenario": traj.meta["scenario"], "T_s": traj.meta["T_s"],
        "duration_s": traj.meta["duration"], "release_t": traj.disturbance_t})
    return doc


def open_loop(ctx: Context) -> OpenLoopResult:
    """The open-loop tap of ch. 12 for the report's parameters."""
    def compute() -> OpenLoopResult:
        from pendolo.experiments import open_loop_tap

        # the label `pendolo openloop` gives the same parameters
        label = f"parameters {ctx.params_file}" if ctx.params_file else "preset thesis"
        return open_loop_tap(ctx.params, duration=ctx.options.openloop_s, label=label)

    result: OpenLoopResult = ctx.cached("open_loop", compute)
    return result
