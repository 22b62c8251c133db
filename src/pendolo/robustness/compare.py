"""Every controller on the same random rigs: which one to flash, and with what margin.

The question of a rig owner whose masses, resistance and friction are known to +-20 %
(the thesis answered it with a month on the rig, ch. 18). :func:`compare` runs each
controller spec on the same ``rigs`` random rigs (:func:`~pendolo.robustness.rigs.
random_rigs`), under the same scenario, encoder noise and delay, and summarises: the
success rate (:data:`~pendolo.robustness.sweep.BALANCED_DEG`), and percentiles of the
settling times, the peak cart excursion, the duty's steady RMS and the energy drawn from
the supply (docs/robustness.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pendolo.errors import InputError
from pendolo.params import RigParams
from pendolo.robustness.rigs import random_rigs
from pendolo.robustness.sweep import JOB_RIGS, Job, Outcome, percentiles, run_jobs
from pendolo.sim.scenarios import parse_scenario

__all__ = ["METRICS", "Comparison", "compare", "default_controllers", "rig_seeds"]

METRICS = ("phi_settle_s", "x_settle_s", "peak_x_m", "duty_rms_steady", "energy_J")
"""The quantities summarised by percentiles, per controller."""


@dataclass(frozen=True)
class Comparison:
    """What :func:`compare` found: the document, and every run's outcome per controller."""

    doc: dict[str, Any]
    """What ``pendolo compare --json`` prints (see :func:`compare`)."""
    outcomes: dict[str, list[Outcome]]
    """Per controller spec, one outcome per rig, in the rigs' order."""


def default_controllers(scenario: str) -> list[str]:
    """The thesis' gains, the tuned cascade, the LQG; the swing-up for a hanging start."""
    if parse_scenario(scenario).hanging:
        return ["swingup"]
    return ["cascade:theory", "cascade:tuned", "lqg"]


def rig_seeds(seed: int, n: int) -> list[int]:
    """The noise seed of each rig: distinct, and the same for every controller."""
    return [(seed * 1_000_003 + i) % 2**32 for i in range(n)]


def compare(params: RigParams, controllers: Sequence[str], *, rigs: int = 100,
            spread_pct: float = 20.0, scenario: str = "tap", duration: float = 10.0,
            noise: float = 0.0, delay: bool = False, seed: int = 0,
            scheduler: str | None = None, progress: bool = False) -> Comparison:
    """Each controller on the same random rigs.

    Returns
    -------
    Comparison
        ``doc`` holds the settings and ``controllers``: one entry per spec with
        ``controller``, ``runs``, ``success_rate``, ``faults`` and, for each of
        :data:`METRICS`, its ``p10``, ``p50`` and ``p90``.
    """
    from pendolo.controllers.build import build, same_controller

    parse_scenario(scenario)
    if not controllers:
        raise InputError("--controllers must name at least one controller")
    named = [same_controller(spec) for spec in controllers]
    # each repeat with the spelling it repeats: the outcomes are kept by spec
    twice = [(spec, controllers[named.index(key)]) for k, (spec, key)
             in enumerate(zip(controllers, named, strict=True)) if key in named[:k]]
    if twice:
        raise InputError("--controllers must name each controller once, got " + ", ".join(
            f"{spec!r}" + (f" (the same as {one!r})" if one != spec else " more than once")
            for spec, one in twice))
    for spec in controllers:
        build(spec, params)                      # a bad spec fails before any run
    drawn = random_rigs(params, rigs, spread_pct, seed)
    seeds = rig_seeds(seed, rigs)
    jobs = [Job(spec, params, tuple(drawn[k:k + JOB_RIGS]),
                (scenario,) * len(drawn[k:k + JOB_RIGS]), duration, noise, delay,
                tuple(seeds[k:k + JOB_RIGS]))
            for spec in controllers for k in range(0, rigs, JOB_RIGS)]
    done = run_jobs(jobs, scheduler=scheduler, progress=progress)
    per_spec: dict[str, list[Outcome]] = {spec: [] for spec in controllers}
    for job, outcomes in zip(jobs, done, strict=True):
        per_spec[job.controller].extend(outcomes)
    doc = {"rigs": rigs, "spread_pct": spread_pct, "scenario": scenario,
           "duration_s": duration, "noise": noise, "delay": delay, "seed": seed,
           "varied": ["R_a", "b", "V_max", "M", "m", "L", "K"],
           "controllers": [_summary(spec, per_spec[spec]) for spec in controllers]}
    return Comparison(doc, per_spec)


def _summary(spec: str, outcomes: list[Outcome]) -> dict[str, Any]:
    n = len(outcomes)
    entry: dict[str, Any] = {
        "controller": spec, "runs": n,
        "success_rate": round(sum(o.success for o in outcomes) / n, 9),
        "faults": sum(o.final_mode == "FAULT" for o in outcomes)}
    for name in METRICS:
        entry[name] = percentiles([getattr(o, name) for o in outcomes])
    return entry
