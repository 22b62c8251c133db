"""Results the sections share, computed once per report."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pendolo.design.investigate import Investigation
    from pendolo.design.loops import CascadeLoops
    from pendolo.design.nyquist import NyquistResult
    from pendolo.design.tuning import Evaluation
    from pendolo.experiments import OpenLoopResult
    from pendolo.report.context import Context
    from pendolo.sim.trajectory import Trajectory

__all__ = [
    "TUNED",
    "closed_loop",
    "closed_loop_doc",
    "controller_run",
    "gain_sets",
    "investigation",
    "loops",
    "loops_doc",
    "model",
    "open_loop",
    "tuned_evaluation",
]

TUNED = "tuned"
"""The gain preset ``pendolo tune`` found for the thesis preset (docs/tuning.md)."""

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


def controller_run(ctx: Context, spec: str) -> Trajectory:
    """The run of any controller spec (``lqg``, ``cascade:tuned``) after the tap, shared.

    A cascade spec shares its run with :func:`closed_loop` of the same preset.
    """
    if spec.startswith("cascade:") and spec.removeprefix("cascade:") in gain_sets():
        return closed_loop(ctx, spec.removeprefix("cascade:"))

    def compute() -> Trajectory:
        from pendolo.sim import simulate

        return simulate(ctx.params, controller=spec, scenario=CLOSED_LOOP_SCENARIO,
                        duration=ctx.options.closedloop_s)

    traj: Trajectory = ctx.cached(f"controller_run:{spec}", compute)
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


Loops = tuple["CascadeLoops", dict[str, "NyquistResult"]]


def loops(ctx: Context, gains: str, *, discrete: bool = False) -> Loops:
    """The cascade's loops of a gain preset and their Nyquist analyses, shared.

    The same as ``pendolo loops --gains NAME [--discrete]``: the preset's own reading
    (``scaling``) at the parameters' ``T_s``.
    """
    def compute() -> Loops:
        from pendolo.controllers.gains import load_gains
        from pendolo.design.loops import cascade_loops
        from pendolo.design.nyquist import loop_reports

        cascade = cascade_loops(ctx.params, load_gains(gains), discrete=discrete)
        return cascade, loop_reports(cascade)

    result: Loops = ctx.cached(f"loops:{gains}:{'z' if discrete else 's'}", compute)
    return result


def loops_doc(ctx: Context, gains: str, *, discrete: bool = False) -> dict[str, Any]:
    """The document of ``pendolo loops --gains NAME [--discrete] --json``."""
    from pendolo.design.nyquist import loops_document
    from pendolo.io import to_jsonable

    doc: dict[str, Any] = to_jsonable(loops_document(*loops(ctx, gains, discrete=discrete)))
    return doc


def investigation(ctx: Context) -> Investigation:
    """The investigation of the gain readings (docs/tuning.md), shared.

    At the sample periods of ``ctx.options`` (all four of ``pendolo gains --investigate``
    in a full report, fewer in a quick one).
    """
    def compute() -> Investigation:
        from pendolo.design.investigate import investigate

        return investigate(ctx.params, sample_times=ctx.options.investigation_sample_times,
                           progress=False)

    result: Investigation = ctx.cached("investigation", compute)
    return result


def tuned_evaluation(ctx: Context) -> Evaluation:
    """The ``tuned`` gains on the nominal and the +-20 % rigs (``tuning.evaluate``)."""
    def compute() -> Evaluation:
        from pendolo.controllers.gains import load_gains
        from pendolo.design.tuning import evaluate

        return evaluate(load_gains(TUNED), ctx.params)

    result: Evaluation = ctx.cached("tuned_evaluation", compute)
    return result
