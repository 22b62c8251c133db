"""The comparison, the region of attraction, and the same sweep on a Dask cluster."""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pendolo.params import preset
from pendolo.robustness.compare import compare, default_controllers
from pendolo.robustness.roa import largest_tilt, parse_grid, roa
from pendolo.robustness.sweep import Job, run_job
from pendolo.sim import simulate
from pendolo.sim.batch import simulate_batch

VENV_BIN = Path(sys.executable).parent


def test_the_batch_and_the_single_run_agree_on_an_outcome():
    # a rig of the draw, through the batch's twin and through simulate(): the same run
    params = preset()
    job = Job("lqg", params, (params, params), ("tilt:4:-1", "tap"), 3.0, 0.3, True, (5, 6))
    batch = run_job(job)
    from pendolo.robustness.sweep import outcome_of

    single = [outcome_of(simulate(params, controller="lqg", scenario=sc, duration=3.0,
                                  noise=0.3, delay=True, seed=s), params)
              for sc, s in (("tilt:4:-1", 5), ("tap", 6))]
    assert batch == single


def test_a_batchs_outcomes_are_each_trajectorys_own():
    # rigs of different records (a later release, a longer run) and motors (one with an
    # inductance) in one batch: each outcome is its own trajectory's
    from pendolo.robustness.sweep import batch_outcomes, outcome_of

    params = preset()
    coil = replace(params, motor=replace(params.motor, L_a=2e-3))
    rigs = [params, coil, params, coil, params]
    run = simulate_batch(rigs, controller="cascade:tuned",
                         scenario=["tap", "tap", "start", "tilt:3", "tilt:25"], duration=3.0,
                         telemetry=False)
    assert len(set(run.samples.tolist())) == 2 and run.final_modes()[-1] == "FAULT"
    found = batch_outcomes(run, rigs)
    assert found == [outcome_of(run.trajectory(i), p) for i, p in enumerate(rigs)]
    assert found[1].energy_J > 0.5 and not found[-1].success


def test_compare_flashes_the_nominal_design_onto_every_drawn_rig():
    # the owner knows the nominal rig: the LQG designed for it runs on each drawn rig, as
    # simulate() runs it given that controller; a design per drawn rig is another run
    from pendolo.controllers.build import build
    from pendolo.robustness.compare import rig_seeds
    from pendolo.robustness.rigs import random_rigs
    from pendolo.robustness.sweep import outcome_of

    params = preset()
    found = compare(params, ["lqg"], rigs=3, spread_pct=20.0, seed=5, duration=3.0)
    drawn, seeds = random_rigs(params, 3, 20.0, 5), rig_seeds(5, 3)
    nominal = [outcome_of(simulate(p, controller=build("lqg", params), duration=3.0, seed=s), p)
               for p, s in zip(drawn, seeds, strict=True)]
    own = [outcome_of(simulate(p, controller="lqg", duration=3.0, seed=s), p)
           for p, s in zip(drawn, seeds, strict=True)]
    assert found.outcomes["lqg"] == nominal
    assert nominal != own


def test_compare_takes_a_motor_with_an_inductance():
    # L_a > 0: the current is a state, which the batch records for the supply's energy
    p = preset()
    p = replace(p, motor=replace(p.motor, L_a=2e-3))
    found = compare(p, ["cascade:tuned"], rigs=2, spread_pct=5.0, seed=2, duration=2.0)
    assert all(o.energy_J > 0.5 for o in found.outcomes["cascade:tuned"])


def test_compare_is_the_same_for_a_seed_and_names_every_field():
    params = preset()
    a = compare(params, ["cascade:theory", "lqg"], rigs=12, seed=3, duration=5.0).doc
    b = compare(params, ["cascade:theory", "lqg"], rigs=12, seed=3, duration=5.0).doc
    assert a == b
    names = [c["controller"] for c in a["controllers"]]
    assert names == ["cascade:theory", "lqg"]
    theory, lqg = a["controllers"]
    # the thesis' printed gains lose the rod after the tap (docs/simulation.md); LQG keeps it
    assert theory["success_rate"] == 0.0 and theory["faults"] == 12
    assert lqg["success_rate"] == 1.0
    # a faulted run's motor is off: no steady duty to compare, not the gentlest one
    assert theory["duty_rms_steady"] == {"p10": None, "p50": None, "p90": None}
    for key in ("phi_settle_s", "x_settle_s", "peak_x_m", "duty_rms_steady", "energy_J"):
        p = lqg[key]
        assert p["p10"] <= p["p50"] <= p["p90"]
    assert default_controllers("hanging") == ["swingup"]
    assert default_controllers("tap") == ["cascade:theory", "cascade:tuned", "lqg"]


@pytest.mark.slow
def test_lqg_keeps_the_rod_on_200_rigs_within_20_percent():
    doc = compare(preset(), ["lqg"], rigs=200, spread_pct=20.0, seed=1, duration=10.0).doc
    assert doc["controllers"][0]["success_rate"] >= 0.99


def test_a_swing_up_comparison_runs_on_the_single_run_simulator():
    doc = compare(preset(), ["swingup"], rigs=2, spread_pct=5.0, seed=2, scenario="hanging",
                  duration=8.0).doc
    assert doc["controllers"][0]["runs"] == 2


def test_the_batch_refuses_a_hanging_start():
    from pendolo.errors import InputError

    with pytest.raises(InputError, match="holds the rod upright until the release"):
        simulate_batch([preset()], controller="lqg", scenario=["hanging"], duration=1.0)


def test_the_region_holds_upright_and_loses_far_tilts():
    region = roa(preset(), "lqg", grid=(5, 3), phi_max_deg=30.0, rate_max=1.0, duration=4.0)
    assert region.recovered.shape == (3, 5)
    assert region.recovered[1, 2]                   # let go upright at rest: recovered
    assert not region.recovered[:, 0].any() and not region.recovered[:, -1].any()   # 30 deg
    # docs/control.md, "Limits": tilt:10 is recovered, tilt:15 ends at the end stop
    assert 10.0 <= region.largest_tilt_deg < 15.0
    doc = region.as_dict()
    assert doc["largest_tilt_deg"] == region.largest_tilt_deg
    assert len(doc["recovered"]) == 3 and len(doc["recovered"][0]) == 5


def test_the_largest_tilt_is_found_by_bisection_to_a_quarter_degree():
    t = largest_tilt(preset(), "lqg", duration=4.0)
    p = preset()
    lo = run_job(Job("lqg", p, (p, p), (f"tilt:{t}", f"tilt:{-t}"), 4.0, 0.0, False, (0, 0)))
    hi = run_job(Job("lqg", p, (p, p), (f"tilt:{t + 0.25}", f"tilt:{-t - 0.25}"), 4.0, 0.0,
                     False, (0, 0)))
    assert all(o.success for o in lo) and not all(o.success for o in hi)


@pytest.mark.parametrize("text", ["4x5", "5x", "x", "1x1", "203x3", "5*5", "axb"])
def test_bad_grids_are_refused(text):
    from pendolo.errors import InputError

    with pytest.raises(InputError, match="--grid must be NxM with N and M odd"):
        parse_grid(text)


# ---------------------------------------------------------------- on a Dask cluster

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def scheduler():
    dask = shutil.which("dask", path=str(VENV_BIN)) or shutil.which("dask")
    if dask is None:
        pytest.fail("the Dask tests need the dask command of the extra pendolo[dask]")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    from distributed import Client

    deadline = time.monotonic() + 60
    while True:
        try:
            Client(address, timeout="2s", set_as_default=False).close()
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)
    procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers",
                                   "1", "--no-dashboard"], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL))
    yield address
    for p in reversed(procs):
        p.terminate()
    for p in procs:
        p.wait(timeout=30)


def _cli(*argv: str) -> dict:
    done = subprocess.run([sys.executable, "-m", "pendolo", *argv], capture_output=True,
                          text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_compare_on_a_dask_cluster_is_the_local_run(scheduler):
    argv = ("compare", "--controllers", "cascade:tuned,lqg", "--rigs", "40", "--spread", "20",
            "--seed", "1", "--scenario", "tap", "--duration", "5", "--json")
    local = _cli(*argv)
    remote = _cli(*argv, "--scheduler", scheduler)
    assert remote["controllers"] == local["controllers"]


def test_roa_on_a_dask_cluster_is_the_local_run(scheduler):
    argv = ("roa", "--controller", "lqg", "--grid", "7x5", "--duration", "3", "--json")
    local, remote = _cli(*argv), _cli(*argv, "--scheduler", scheduler)
    assert np.array_equal(remote["recovered"], local["recovered"])
    assert remote["largest_tilt_deg"] == local["largest_tilt_deg"]


def test_a_scheduler_that_does_not_answer_is_one_line():
    done = subprocess.run([sys.executable, "-m", "pendolo", "compare", "--rigs", "1",
                           "--scheduler", "tcp://127.0.0.1:1"], capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1
    assert "--scheduler tcp://127.0.0.1:1: no Dask scheduler answers there" in done.stderr


@pytest.mark.parametrize("peer", ["silent", "garbage"])
def test_something_that_is_no_scheduler_is_one_line(peer: str) -> None:
    # a listener that never answers the handshake (a client would wait forever) and one
    # that sends bytes which are no message (read as a frame of exabytes): both refused
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    port = server.getsockname()[1]
    held = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            held.append(conn)
            if peer == "garbage":
                conn.sendall(b"\xff" * 64 + b"not a scheduler" * 50)

    threading.Thread(target=serve, daemon=True).start()
    try:
        done = subprocess.run([sys.executable, "-m", "pendolo", "compare", "--rigs", "1",
                               "--scheduler", f"tcp://127.0.0.1:{port}"], capture_output=True,
                              text=True, timeout=120, check=False)
    finally:
        server.close()
        for conn in held:
            conn.close()
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1, done.stderr
    assert f"--scheduler tcp://127.0.0.1:{port}: no Dask scheduler answers there" in done.stderr


def test_no_tilt_is_recovered_when_upright_at_rest_is_not():
    # the swing-up starts from hanging: let go upright at rest it does not hold the rod, so
    # there is no largest tilt to report (not 0 degree, which would read as "only upright")
    from pendolo.robustness.roa import tilt_words

    assert largest_tilt(preset(), "swingup", duration=3.0) is None
    assert tilt_words(None).startswith("none")
