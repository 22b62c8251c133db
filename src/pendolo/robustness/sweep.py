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
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.params import RigParams
from pendolo.physics.layout import RS
from pendolo.robustness.rigs import supply_energies
from pendolo.sim.trajectory import (
    MIN_HOLD_S,
    PHI_BAND_DEG,
    X_BAND_M,
    Trajectory,
    settling_times,
    steady_duties,
    wrapped_phi,
)

if TYPE_CHECKING:
    from pendolo.sim.batch import BatchRun

Array = NDArray[np.float64]

__all__ = ["BALANCED_DEG", "CONNECT_S", "JOB_RIGS", "SCHEMES", "Job", "Outcome",
           "batch_outcomes", "check_scheduler", "outcome_of", "outcomes_of", "percentiles",
           "run_job", "run_jobs"]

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
    """The duty's steady RMS (:func:`~pendolo.sim.trajectory.steady_duty`); ``None`` for a
    run that faulted, whose motor was switched off: its zero is no effort to compare."""
    energy_J: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def outcome_of(traj: Trajectory, params: RigParams) -> Outcome:
    """The :class:`Outcome` of one run."""
    i_a = None if traj.i_a is None else traj.i_a[None]
    return outcomes_of(traj.t, traj.x[None], traj.x_dot[None], traj.theta[None],
                       traj.duty[None], i_a, [str(traj.mode[-1])], traj.disturbance_t,
                       [params])[0]


def outcomes_of(t: Array, x: Array, x_dot: Array, theta: Array, duty: Array,
                i_a: Array | None, final_modes: Sequence[str], since: float,
                params: Sequence[RigParams]) -> list[Outcome]:
    """The :class:`Outcome` of runs sampled at the same ``t`` and released at ``since``.

    The series are ``(rows, samples)``, one run per row (``i_a``: the recorded current,
    None when no rig has an inductance); ``final_modes`` and ``params`` one per row. The
    metrics are :meth:`~pendolo.sim.trajectory.Trajectory.metrics`' own, by the row
    functions it calls, so a run's outcome is the same alone or among others.
    """
    phi_deg = np.degrees(wrapped_phi(theta))
    phi_settle = settling_times(t, phi_deg, PHI_BAND_DEG, since=since, min_hold=MIN_HOLD_S)
    x_settle = settling_times(t, x, X_BAND_M, since=since, min_hold=MIN_HOLD_S)
    rms_steady, _ = steady_duties(t, duty, since=since)
    after, last = t >= since, t >= t[-1] - 1.0
    peak_x = np.max(np.abs(x[:, after]), axis=1, initial=0.0)
    up = np.max(np.abs(phi_deg[:, last]), axis=1, initial=0.0) <= BALANCED_DEG
    energy = supply_energies(t, x_dot, duty, i_a, params)

    def known(v: float) -> float | None:
        return None if math.isnan(v) else float(v)

    return [Outcome(success=final_modes[k] != "FAULT" and bool(up[k]),
                    final_mode=final_modes[k], phi_settle_s=known(phi_settle[k]),
                    x_settle_s=known(x_settle[k]), peak_x_m=float(peak_x[k]),
                    duty_rms_steady=(None if final_modes[k] == "FAULT"
                                     else known(rms_steady[k])),
                    energy_J=float(energy[k]))
            for k in range(len(final_modes))]


def batch_outcomes(run: BatchRun, params: Sequence[RigParams]) -> list[Outcome]:
    """The :class:`Outcome` of every rig of a batch run, in order: :func:`outcomes_of`
    over the rigs that share a record (the same samples and release), as each one's
    :meth:`~pendolo.sim.batch.BatchRun.trajectory` would give it."""
    finals = run.final_modes()
    shared: dict[tuple[int, float], list[int]] = {}
    for i in range(run.rigs):
        shared.setdefault((int(run.samples[i]), float(run.release_t[i])), []).append(i)
    found: dict[int, Outcome] = {}
    for (n, since), rows in shared.items():
        idx = np.array(rows)
        state = run.state[idx, :n]
        i_a = state[:, :, RS.i_a] if run.inductive[idx].any() else None
        found.update(zip(rows, outcomes_of(
            run.t[:n], state[:, :, RS.x], state[:, :, RS.x_dot], state[:, :, RS.theta],
            run.duty[idx, :n], i_a, [finals[i] for i in rows], since,
            [params[i] for i in rows]), strict=True))
    return [found[i] for i in range(run.rigs)]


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
        return batch_outcomes(run, job.params)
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


def _probe(address: str) -> None:
    """Ask ``address`` who it is, within :data:`CONNECT_S`, before a client connects.

    A client given an address where something else listens (a web server, a stray
    service) can wait forever for the scheduler's handshake, or read the other side's
    bytes as a message of exabytes; a Dask scheduler answers ``identity`` with its type.
    """
    import asyncio

    from distributed.comm import connect

    async def ask() -> Any:
        comm = await connect(address, timeout=CONNECT_S)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        reply = asyncio.run(asyncio.wait_for(ask(), CONNECT_S))
    except Exception as exc:        # a closed port, a silent peer, bytes that are no message
        reason = (f"no answer within {CONNECT_S:g} s" if isinstance(exc, TimeoutError)
                  else f"{type(exc).__name__}: {exc}")
        raise InputError(f"--scheduler {address}: no Dask scheduler answers there "
                         f"({reason})") from None
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        raise InputError(f"--scheduler {address}: what answers there is not a Dask "
                         f"scheduler (it says {str(reply)[:60]!r})")


def _run_on_dask(jobs: Sequence[Job], scheduler: str,
                 report: Callable[[int], None]) -> list[list[Outcome]]:
    check_scheduler(scheduler)
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler needs Dask's distributed scheduler: install the extra "
                         "pendolo[dask]") from None
    if scheduler.startswith("tcp://"):
        _probe(scheduler)
    try:
        client = Client(scheduler, timeout=f"{CONNECT_S:g}s", set_as_default=False)
    except Exception as exc:        # what a peer that is no scheduler makes the client raise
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
