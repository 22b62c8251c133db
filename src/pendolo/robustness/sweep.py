"""A sweep split into jobs: run here, or on a Dask cluster with the same result.

A sweep (one controller over many rigs, or over a grid of initial states) is a list of
:class:`Job`; each job is one batch of rigs for the batch simulator
(:func:`pendolo.sim.batch.simulate_batch`), and returns one :class:`Outcome` per rig.
:func:`run_jobs` runs them in this process, one after the other (the kernel is parallel
over the rigs of a batch), or, given a scheduler's address, as tasks of a Dask
distributed cluster, one task per job. Every run is deterministic (each rig carries its
own noise seed), so the two give the same outcomes, float for float (docs/robustness.md).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from pendolo.errors import InputError
from pendolo.params import RigParams
from pendolo.robustness.rigs import supply_energy
from pendolo.sim.trajectory import Trajectory

__all__ = ["BALANCED_DEG", "CONNECT_S", "JOB_RIGS", "SCHEMES", "Job", "Outcome",
           "check_scheduler", "outcome_of", "percentiles", "run_job", "run_jobs"]

BALANCED_DEG = 2.0
"""A run succeeds when it ends without a fault and ``|phi| <= BALANCED_DEG`` over its last
second: the rod is up at the end, whatever the encoder's noise does to the last 0.5 deg."""

CONNECT_S = 5.0
"""How long a scheduler may take to answer [s] before the sweep gives up on it."""

JOB_RIGS = 250
"""Rigs per job: a batch large enough to keep the kernel busy, small enough to spread."""


@dataclass(frozen=True)
class Job:
    """One batch: a controller spec on some rigs, one scenario per rig.

    The controller is built once, for ``design``: the rig its owner knows (the nominal
    one), not each drawn rig, which only the plant is. A design-based law (the built-in
    LQG, the swing-up's catch) therefore meets rigs it was not made for, as on the bench.
    """

    controller: str
    design: RigParams
    params: tuple[RigParams, ...]
    scenarios: tuple[str, ...]
    duration: float
    noise: float
    delay: bool
    seeds: tuple[int, ...]


@dataclass(frozen=True)
class Outcome:
    """What one run achieved (times from the release; ``None``: never)."""

    success: bool
    final_mode: str
    phi_settle_s: float | None
    x_settle_s: float | None
    peak_x_m: float
    duty_rms_steady: float | None
    energy_J: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def outcome_of(traj: Trajectory, params: RigParams) -> Outcome:
    """The :class:`Outcome` of one run."""
    m = traj.metrics()
    final = str(traj.mode[-1])
    last = traj.t >= traj.t[-1] - 1.0
    up = bool(np.max(np.abs(np.degrees(traj.phi[last])), initial=0.0) <= BALANCED_DEG)
    return Outcome(success=final != "FAULT" and up, final_mode=final,
                   phi_settle_s=m.phi_settle_s, x_settle_s=m.x_settle_s,
                   peak_x_m=m.peak_x_m, duty_rms_steady=m.duty_rms_steady,
                   energy_J=supply_energy(traj, params))


def run_job(job: Job) -> list[Outcome]:
    """The outcomes of one job's rigs, in order (a Dask task runs exactly this)."""
    from pendolo.controllers.build import build
    from pendolo.sim.batch import simulate_batch, supports
    from pendolo.sim.scenarios import parse_scenario

    n = len(job.params)
    upright = not any(parse_scenario(sc).hanging for sc in job.scenarios)
    if supports(job.controller) and upright:
        controller = build(job.controller, job.design)     # read, never stepped, by the batch
        run = simulate_batch(list(job.params), controller=[controller] * n,
                             scenario=list(job.scenarios), duration=job.duration,
                             noise=job.noise, delay=job.delay, seed=list(job.seeds),
                             telemetry=False)
        return [outcome_of(run.trajectory(i, events=False), job.params[i]) for i in range(n)]
    from pendolo.sim import simulate

    return [outcome_of(simulate(job.params[i], controller=build(job.controller, job.design),
                                scenario=job.scenarios[i], duration=job.duration,
                                noise=job.noise, delay=job.delay, seed=job.seeds[i]),
                       job.params[i]) for i in range(n)]


def _progress(done: int, total: int, stream: Any) -> None:
    stream.write(f"\r  {done}/{total} batches")
    if done == total:
        stream.write("\n")
    stream.flush()


def run_jobs(jobs: Sequence[Job], *, scheduler: str | None = None,
             progress: bool = False) -> list[list[Outcome]]:
    """Every job's outcomes, in the order of ``jobs``.

    Parameters
    ----------
    jobs : sequence of Job
    scheduler : str, optional
        A Dask distributed scheduler's address (``tcp://host:port``); ``None`` runs here.
    progress : bool
        Print ``k/n batches`` on standard error as they finish.
    """
    report: Callable[[int], None] = (
        (lambda k: _progress(k, len(jobs), sys.stderr)) if progress else (lambda k: None))
    if scheduler is None:
        out = []
        for k, job in enumerate(jobs, 1):
            out.append(run_job(job))
            report(k)
        return out
    return _run_on_dask(jobs, scheduler, report)


SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
"""The transports a Dask scheduler's address may name."""


def check_scheduler(address: str) -> None:
    """Reject a scheduler address that is not ``SCHEME://HOST:PORT`` before any connection.

    >>> check_scheduler("tcp://127.0.0.1:8786")
    >>> try:
    ...     check_scheduler("tcp://127.0.0.1")
    ... except InputError as exc:
    ...     print(str(exc)[-39:])
    PORT 1 to 65535), got 'tcp://127.0.0.1'
    """
    scheme, sep, rest = address.partition("://")
    host, colon, port = rest.rpartition(":")
    if not (sep and scheme in SCHEMES and colon and host.strip("[]") and port.isdigit()
            and 1 <= int(port) <= 65535):
        raise InputError(f"--scheduler must be an address SCHEME://HOST:PORT (SCHEME "
                         f"{', '.join(SCHEMES[:-1])} or {SCHEMES[-1]}; PORT 1 to 65535), got "
                         f"{address!r}")


def _run_on_dask(jobs: Sequence[Job], scheduler: str,
                 report: Callable[[int], None]) -> list[list[Outcome]]:
    check_scheduler(scheduler)
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs Dask's distributed scheduler: install the extra "
                         "pendolo[dask]") from None
    try:
        client = Client(scheduler, timeout=f"{CONNECT_S:g}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there "
                         f"({type(exc).__name__}: {exc})") from None
    try:
        futures = client.map(run_job, list(jobs), pure=False)
        out: list[list[Outcome]] = []
        for future in futures:                   # in the jobs' order, as they finish
            out.append(future.result())
            report(len(out))
        return out
    finally:
        client.close()


def percentiles(values: Sequence[float | None], qs: Sequence[float] = (10, 50, 90)
                ) -> dict[str, float | None]:
    """``p10``, ``p50``, ``p90`` of the values that exist; ``None`` when too few do.

    A run that never settles has no settling time: the percentiles are over the runs that
    have one, and the table says how many those are (the success rate).

    >>> percentiles([1.0, 2.0, None, 3.0])
    {'p10': 1.2, 'p50': 2.0, 'p90': 2.8}
    """
    have = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    return {f"p{q:g}": (round(float(np.percentile(have, q)), 9) if have.size else None)
            for q in qs}
