"""The RK4 in SIMD lanes (pendolo.sim.lanes): its sine and cosine, its constants' row, its
step against the simulator's, and which rigs it takes."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from numba import njit

from pendolo.params import preset
from pendolo.physics.layout import RC, RIG_CONSTANTS, pack, pack_many
from pendolo.sim.kernel import rk4_step
from pendolo.sim.lanes import FASTMATH, FIXED, lane_row, plain, rk4_lanes, sincos


@njit
def _sincos_many(x):
    out = np.empty((x.size, 2))
    for i in range(x.size):
        t = sincos(x[i])
        out[i, 0], out[i, 1] = t.sin, t.cos
    return out


def test_sincos_is_libms_within_2_ulp() -> None:
    # against libm (numpy's sin and cos), over the angles a rod reaches in the longest
    # episode and well beyond, and at the quadrants' edges where the reduction switches
    rng = np.random.default_rng(0)
    edges = np.arange(-2000, 2001) * (math.pi / 4)
    x = np.concatenate([rng.uniform(-1300.0, 1300.0, 200_000), edges, edges + 1e-9,
                        rng.uniform(-1e-3, 1e-3, 1000), [0.0, -0.0]])
    got = _sincos_many(x)
    ulp = 2.0 ** -52
    for k, ref in ((0, np.sin(x)), (1, np.cos(x))):
        err = np.abs(got[:, k] - ref) / np.maximum(np.abs(ref), ulp)
        assert np.max(err) <= 2 * ulp
    assert tuple(_sincos_many(np.array([0.0]))[0]) == (0.0, 1.0)


@njit
def _row(CT, i):
    return lane_row(CT, i)


def test_a_lanes_row_is_the_layouts_with_the_branches_constants_zero() -> None:
    # every constant at its index of the layout, read by field; the three the cores branch
    # on are the literal 0.0
    CT = np.arange(len(RIG_CONSTANTS) * 3, dtype=float).reshape(len(RIG_CONSTANTS), 3) + 1.0
    row = _row(CT, 2)
    assert len(row) == len(RIG_CONSTANTS)
    for j in range(len(RIG_CONSTANTS)):
        assert row[j] == (0.0 if j in FIXED else CT[j, 2])
    assert {RC(j).name for j in FIXED} == {"F_c", "L_a", "coast"}


@njit
def _simulator_steps(S, C, duty, h):
    out = np.empty_like(S)
    for i in range(S.shape[0]):
        s = (S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4])
        out[i] = rk4_step(s, duty[i], 0.0, h[i], C[i])
    return out


@njit(fastmath=set(FASTMATH), error_model="numpy")           # as the environments compile it
def _lanes_steps(S, CT, duty, h):
    out = np.empty_like(S)
    for i in range(S.shape[0]):
        s = (S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4])
        out[i] = rk4_lanes(s, duty[i], h[i], lane_row(CT, i))
    return out


def test_a_lanes_step_is_the_simulators_to_a_few_ulp() -> None:
    # 2000 plain rigs (each constant of the thesis' rig moved up to +-30 %, a dead band),
    # random states (the rod anywhere, spinning), duties (past full scale too) and steps:
    # one RK4 step in lanes against the simulator's rk4_step on libm
    rng = np.random.default_rng(1)
    p = preset()
    n = 2000
    rigs = []
    for f in rng.uniform(0.7, 1.3, size=(n, 6)):
        cp = replace(p.cartpole, M=p.cartpole.M * f[0], m=p.cartpole.m * f[1],
                     L=p.cartpole.L * f[2], b=p.cartpole.b * f[3])
        mo = replace(p.motor, K=p.motor.K * f[4], R_a=p.motor.R_a * f[5], dead_band=0.05)
        rigs.append(replace(p, cartpole=cp, motor=mo))
    C = np.ascontiguousarray(pack_many(rigs))
    S = np.column_stack([rng.uniform(-0.4, 0.4, n), rng.uniform(-1.5, 1.5, n),
                         rng.uniform(-30.0, 30.0, n), rng.uniform(-20.0, 20.0, n),
                         np.zeros(n)])
    duty = rng.uniform(-1.2, 1.2, n)
    h = rng.uniform(1e-4, 5e-3, n)
    want = _simulator_steps(S, C, duty, h)
    got = _lanes_steps(S, np.ascontiguousarray(C.T), duty, h)
    scale = np.maximum(np.abs(want), np.abs(S))
    assert np.all(np.abs(got - want) <= 64 * 2.0 ** -52 * scale + 1e-300)
    assert np.any(got != want)                # its own sines: not the simulator's bits


def test_plain_rigs_are_those_without_dry_friction_inductance_or_coasting() -> None:
    p = preset()
    assert plain(pack(p)[None, :])
    rough = replace(p, cartpole=replace(p.cartpole, F_c=0.2))
    inductive = replace(p, motor=replace(p.motor, L_a=2e-3))
    for other in (pack(rough), pack(inductive), pack(p, bridge="coast")):
        assert not plain(np.stack([pack(p), other]))


@pytest.mark.parametrize("which", ["rough", "plain"])
def test_the_environment_steps_a_rig_the_lanes_cannot_take_rig_by_rig(which: str) -> None:
    # dry friction: the scalar RK4 (its tanh); the thesis' rig: the lanes. Either way the
    # environment reads the simulator's ticks
    gym = pytest.importorskip("gymnasium")
    import pendolo.gym  # noqa: F401  (registers the environments)
    from pendolo.gym.kernel import RK4_SIMULATOR

    p = preset()
    if which == "rough":
        p = replace(p, cartpole=replace(p.cartpole, F_c=0.2))
    envs = [gym.make_vec("pendolo/Balance-v0", num_envs=8, params=p,
                         vectorization_mode="vector_entry_point") for _ in range(2)]
    envs[1].unwrapped._work.rk4 = RK4_SIMULATOR
    assert envs[0].unwrapped._rigs.plain == (which == "plain")
    for env in envs:
        env.reset(seed=3)
    for a in np.random.default_rng(2).uniform(-1, 1, size=(300, 8, 1)):
        got, want = (env.step(a) for env in envs)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[2], want[2])
