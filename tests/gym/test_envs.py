"""The Gymnasium environments: API, seeding, observation, reward, episodes, vector, render."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import pendolo.gym
from pendolo.errors import InputError
from pendolo.params import preset
from pendolo.physics.layout import RC, pack
from pendolo.sim.integrate import RigStepper

IDS = list(pendolo.gym.ENVIRONMENTS)
UPRIGHT = [0.0, 0.0, math.pi, 0.0, 0.0]


def _rollout(env: gym.Env, seed: int, actions: np.ndarray) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(a)
        out.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs)
    return np.array(out)


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # unbounded velocities, as CartPole's
        check_env(gym.make(env_id).unwrapped, skip_render_check=True)
        check_env(gym.make(env_id, render_mode="rgb_array").unwrapped)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_actions_same_observations(env_id: str) -> None:
    actions = np.random.default_rng(1).uniform(-1, 1, size=(400, 1)).astype(np.float32)
    options = {"noise": 0.3, "randomize": 0.2, "delay": True}
    first = _rollout(gym.make(env_id, **options), 7, actions)
    again = _rollout(gym.make(env_id, **options), 7, actions)
    other = _rollout(gym.make(env_id, **options), 8, actions)
    np.testing.assert_array_equal(first, again)
    assert first.shape != other.shape or not np.array_equal(first, other)


@pytest.mark.parametrize("env_id", IDS)
def test_a_reset_with_the_same_seed_repeats_the_episode(env_id: str) -> None:
    # the same environment, not a new one: nothing of the last episode (its last step's
    # encoder noise) may reach the next one's first reading
    options = {"noise": 3.0, "randomize": 0.2, "tap_Ns": 0.5}
    actions = np.random.default_rng(2).uniform(-1, 1, size=(300, 1)).astype(np.float32)
    env = gym.make(env_id, **options)
    first = _rollout(env, 7, actions)
    np.testing.assert_array_equal(_rollout(env, 7, actions), first)
    vec = gym.make_vec(env_id, num_envs=8, vectorization_mode="vector_entry_point", **options)
    runs = []
    for _ in range(2):
        obs, _ = vec.reset(seed=1)
        runs.append([obs] + [vec.step(np.repeat(a[None], 8, axis=0))[0] for a in actions])
    np.testing.assert_array_equal(np.array(runs[0]), np.array(runs[1]))


def test_the_observation_is_what_the_board_reads() -> None:
    env = gym.make("pendolo/Balance-v0").unwrapped
    p = preset()
    s = p.sensors
    obs, _ = env.reset(seed=0, options={"state": [0.01, 0.2, math.pi + 0.03, -0.4, 0.0]})
    x_count = math.floor(0.01 * s.ticks_per_m + 0.5)
    phi_count = math.floor(0.03 * s.ticks_per_rad + 0.5)
    assert obs[0] == pytest.approx(x_count / s.ticks_per_m, rel=1e-6)
    assert obs[1] == pytest.approx(phi_count / s.ticks_per_rad, rel=1e-6)
    assert obs[2] == obs[3] == 0.0                   # no reading before this one
    obs2, *_ = env.step(np.array([0.3], dtype=np.float32))
    state = env.state
    x2 = math.floor(state[0] * s.ticks_per_m + 0.5)
    phi2 = math.floor((state[2] - math.pi) * s.ticks_per_rad + 0.5)
    assert (x2, phi2) != (x_count, phi_count)
    assert obs2[0] == pytest.approx(x2 / s.ticks_per_m, rel=1e-6)
    assert obs2[2] == pytest.approx((x2 - x_count) / s.ticks_per_m / p.timing.T_s, rel=1e-6)
    assert obs2[3] == pytest.approx((phi2 - phi_count) / s.ticks_per_rad / p.timing.T_s,
                                    rel=1e-6, abs=1e-9)
    assert list(obs2[4:]) == [0.0, 0.0]
    exact = gym.make("pendolo/Balance-v0", observation="state").unwrapped
    exact.reset(seed=0, options={"state": [0.01, 0.2, math.pi + 0.03, -0.4, 0.0]})
    obs3, *_ = exact.step(np.array([0.3], dtype=np.float32))
    np.testing.assert_allclose(obs3[:4], [state[0], state[2] - math.pi, state[1], state[3]],
                               rtol=1e-6)


def test_one_step_is_the_rigs_sample_period() -> None:
    # the default sub-step: one RK4 step per 5 ms sample, as stable_step allows; against
    # the simulator's 1 ms sub-steps the state differs by far less than an encoder tick
    p = preset()
    env = gym.make("pendolo/SwingUp-v0", observation="state").unwrapped
    fine = gym.make("pendolo/SwingUp-v0", observation="state", h_max=1e-3).unwrapped
    start = {"state": [0.0, 0.0, 2 * math.pi - 0.3, 0.0, 0.0]}
    env.reset(seed=0, options=start)
    fine.reset(seed=0, options=start)
    duty = 0.4 * np.sin(np.arange(400) * 0.05)
    worst = 0.0
    for u in duty:
        env.step(np.array([u], dtype=np.float32))
        fine.step(np.array([u], dtype=np.float32))
        worst = max(worst, float(np.max(np.abs(env.state[:4] - fine.state[:4]))))
    assert worst < 0.01 / p.sensors.ticks_per_rad          # a hundredth of a rod tick
    # and the simulator's own stepper gives the fine run's first sample
    ref = gym.make("pendolo/SwingUp-v0", observation="state", h_max=1e-3).unwrapped
    ref.reset(seed=0, options=start)
    ref.step(np.array([0.375], dtype=np.float32))       # a float32 exactly
    stepper = RigStepper(p, p.timing.T_s)
    np.testing.assert_allclose(ref.state, stepper.advance(np.array(start["state"]), 0.375),
                               rtol=0, atol=1e-12)


def test_balance_episode_ends_on_a_fall_and_at_the_time_limit() -> None:
    env = gym.make("pendolo/Balance-v0", time_limit_s=0.05).unwrapped
    env.reset(seed=0, options={"state": UPRIGHT})
    flags = [env.step(np.zeros(1, dtype=np.float32))[2:4] for _ in range(10)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])
    falling = gym.make("pendolo/Balance-v0").unwrapped
    falling.reset(seed=0, options={"state": [0.0, 0.0, math.pi + 0.4, 2.0, 0.0]})
    steps, terminated = 0, False
    while not terminated:
        _, _, terminated, truncated, _ = falling.step(np.zeros(1, dtype=np.float32))
        steps += 1
        assert not truncated
    assert abs(falling.state[2] - math.pi) > math.radians(30)     # the supervisor's limit
    assert steps < 100


def test_episodes_end_at_the_rail() -> None:
    for env_id in IDS:
        env = gym.make(env_id).unwrapped
        env.reset(seed=0, options={"state": [0.15, 1.0, math.pi, 0.0, 0.0]})
        done = False
        for _ in range(60):
            obs, reward, done, _, _ = env.step(np.ones(1, dtype=np.float32))
            if done:
                break
        assert done and (obs[5] == 1.0 or env.state[0] >= preset().sensors.x_stop), env_id
        if env_id.endswith("SwingUp-v0"):
            assert reward < -50.0                     # the rail's penalty


def test_swingup_starts_hanging_and_pays_for_height() -> None:
    env = gym.make("pendolo/SwingUp-v0").unwrapped
    obs, info = env.reset(seed=3)
    assert abs(obs[1] - math.pi) < 0.03 and abs(info["state"][3]) == 0.0   # phi = pi
    _, hanging, *_ = env.step(np.zeros(1, dtype=np.float32))
    env.reset(seed=3, options={"state": UPRIGHT})
    _, upright, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert hanging < 0.01 < 0.99 < upright


def test_reward_counts_the_duty_and_its_changes() -> None:
    env = gym.make("pendolo/Balance-v0").unwrapped
    env.reset(seed=0, options={"state": UPRIGHT})
    _, still, *_ = env.step(np.zeros(1, dtype=np.float32))
    env.reset(seed=0, options={"state": UPRIGHT})
    _, pushed, *_ = env.step(np.array([0.5], dtype=np.float32))
    w = pendolo.gym.core.REWARDS["balance"]
    assert still == pytest.approx(w["alive"])
    assert still - pushed == pytest.approx(w["duty"] * 0.25 + w["duty_change"] * 0.25,
                                           rel=1e-3)


def test_the_balance_reward_takes_the_tilt_within_a_turn() -> None:
    # a rod a whole turn on from upright is upright: its reward is an upright rod's (the
    # board's count reads the turns, so the episode ends as a fall, with that reward)
    env = gym.make("pendolo/Balance-v0").unwrapped
    for turns in (0, 1, -3):
        env.reset(seed=0, options={"state": [0.0, 0.0, math.pi * (1 + 2 * turns), 0.0, 0.0]})
        _, reward, terminated, *_ = env.step(np.zeros(1, dtype=np.float32))
        assert reward == pytest.approx(1.0, abs=1e-6) and terminated == (turns != 0)


def test_delay_applies_each_duty_one_sample_late() -> None:
    late = gym.make("pendolo/Balance-v0", delay=True, observation="state").unwrapped
    now = gym.make("pendolo/Balance-v0", observation="state").unwrapped
    for env in (late, now):
        env.reset(seed=0, options={"state": UPRIGHT})
    late.step(np.ones(1, dtype=np.float32))
    now.step(np.zeros(1, dtype=np.float32))
    np.testing.assert_array_equal(late.state, now.state)        # the first duty waits
    late.step(np.zeros(1, dtype=np.float32))
    now.step(np.ones(1, dtype=np.float32))
    np.testing.assert_array_equal(late.state, now.state)


def test_domain_randomisation_moves_each_parameter_within_its_band() -> None:
    env = gym.make("pendolo/Balance-v0", randomize=0.2).unwrapped
    nominal = pack(preset())
    rows = []
    for seed in range(12):
        env.reset(seed=seed)
        rows.append(env._rigs.C[0].copy())
    rows_a = np.array(rows)
    for name in ("m", "L", "R_a", "V_max", "K"):
        r = rows_a[:, RC[name]] / nominal[RC[name]]
        assert np.all((r >= 0.8 - 1e-12) & (r <= 1.2 + 1e-12)) and np.ptp(r) > 0.05, name
    assert np.all(rows_a[:, RC.g] == nominal[RC.g])                  # gravity stays


def test_noise_jitters_the_counts() -> None:
    env = gym.make("pendolo/Balance-v0", noise=2.0).unwrapped
    env.reset(seed=0, options={"state": UPRIGHT})
    seen = {float(env.step(np.zeros(1, dtype=np.float32))[0][1]) for _ in range(30)}
    assert len(seen) > 2


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_runs_the_vector_entry_point(env_id: str) -> None:
    envs = gym.make_vec(env_id, num_envs=5, vectorization_mode="vector_entry_point")
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = envs.reset(seed=2)
    assert obs.shape == (5, 6) and obs.dtype == np.float32
    assert envs.observation_space.contains(obs)
    for _ in range(20):
        obs, reward, terminated, _, _ = envs.step(envs.action_space.sample())
        assert obs.shape == (5, 6) and reward.shape == terminated.shape == (5,)
    envs.close()


def test_vector_is_the_single_environment_rig_by_rig() -> None:
    rng = np.random.default_rng(4)
    starts = np.array([[0.01 * k, 0.0, math.pi + 0.02 * (k - 1), 0.0, 0.0] for k in range(3)])
    actions = rng.uniform(-0.5, 0.5, size=(200, 3, 1)).astype(np.float32)
    envs = gym.make_vec("pendolo/Balance-v0", num_envs=3, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=0, options={"state": starts})
    seen = [obs]
    for a in actions:
        seen.append(envs.step(a)[0])
    for k in range(3):
        env = gym.make("pendolo/Balance-v0").unwrapped
        mine = [env.reset(seed=0, options={"state": starts[k]})[0]]
        for a in actions:
            o, _, terminated, truncated, _ = env.step(a[k])
            mine.append(o)
            if terminated or truncated:
                break
        np.testing.assert_array_equal(np.array(mine), np.array(seen)[:len(mine), k])


def test_next_step_autoreset() -> None:
    envs = gym.make_vec("pendolo/Balance-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        time_limit_s=0.02)
    envs.reset(seed=0, options={"state": [UPRIGHT, UPRIGHT]})
    push = np.array([[0.2], [0.2]], dtype=np.float32)
    for _ in range(3):
        _, _, _, truncated, _ = envs.step(push)
        assert not truncated.any()
    obs, reward, terminated, truncated, _ = envs.step(push)        # 4 samples: 20 ms
    assert truncated.all() and not terminated.any()
    obs, reward, terminated, truncated, _ = envs.step(push)        # the reset step
    assert np.all(reward == 0.0) and not (terminated | truncated).any()
    assert np.all(obs[:, 2:4] == 0.0)                              # a fresh start
    assert np.all(np.abs(envs.unwrapped.state[:, 2] - math.pi) < 0.06)


def test_render_draws_the_rig() -> None:
    env = gym.make("pendolo/Balance-v0", render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (400, 600, 3) and image.dtype == np.uint8
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 10
    envs = gym.make_vec("pendolo/SwingUp-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        render_mode="rgb_array")
    envs.reset(seed=0)
    frames = envs.render()
    assert len(frames) == 2 and frames[0].shape == (400, 600, 3)
    # the title says what is drawn: the task, the rig, its time, cart, tilt and duty
    for _ in range(3):
        envs.step(np.full((2, 1), 0.5, dtype=np.float32))
    envs.render()
    title = envs.unwrapped._frames.scene.ax.get_title()
    T = envs.unwrapped.T_s
    assert title.startswith(f"pendolo swingup, rig 1: t = {3 * T:.2f} s, x = ")
    tilt = float(title.split("phi = ")[1].split(" deg")[0])
    assert 170.0 < abs(tilt) <= 180.0 and title.endswith("duty +0.50")     # still hanging
    env.close()
    envs.close()


def test_bad_options_are_one_line_errors() -> None:
    with pytest.raises(InputError, match=r"randomize must be a number between 0 and 0\.5"):
        gym.make("pendolo/Balance-v0", randomize=2.0)
    with pytest.raises(InputError, match="observation must be 'board' or 'state'"):
        gym.make("pendolo/Balance-v0", observation="pixels")
    with pytest.raises(InputError, match="reward has no weight 'speed'"):
        gym.make("pendolo/Balance-v0", reward={"speed": 1.0})
    with pytest.raises(InputError, match="num_envs must be an integer"):
        gym.make_vec("pendolo/Balance-v0", num_envs=0, vectorization_mode="vector_entry_point")
    env = gym.make("pendolo/Balance-v0")
    with pytest.raises(InputError, match="options\\['state'\\] must be 1 rig state"):
        env.reset(options={"state": [1.0, 2.0]})
    # options that do not exist, or do not apply, are named, not ignored
    with pytest.raises(InputError, match="unknown option 'spin'; the environments take"):
        gym.make("pendolo/Balance-v0", spin=1)
    with pytest.raises(InputError, match="fall_limit_deg applies to the balance task only"):
        gym.make("pendolo/SwingUp-v0", fall_limit_deg=10.0)
    with pytest.raises(InputError, match="reset options may hold only 'state', got 'foo'"):
        env.reset(options={"foo": 1})
    # starts a rig cannot be in: past its end stops, or absurdly fast (an overflow)
    with pytest.raises(InputError, match=r"options\['state'\] x must be within \+-0\.195 m "
                                         r"\(the end stops\), got 5\.0"):
        env.reset(options={"state": [5.0, 0.0, np.pi, 0.0, 0.0]})
    with pytest.raises(InputError, match=r"x_dot must be within \+-20 m/s, got 1e\+300"):
        env.reset(options={"state": [0.0, 1e300, np.pi, 0.0, 0.0]})
    # an action that is not one finite duty is the learner's bug: said, not replaced by 0
    env.reset(seed=0)
    with pytest.raises(InputError, match="action must be finite duties in \\[-1, 1\\], got nan"):
        env.step(np.array([np.nan], dtype=np.float32))
    with pytest.raises(InputError, match=r"action must be 1 duty .* shape \(1,\) or \(\), got "
                                         r"shape \(3,\)"):
        env.step(np.zeros(3, dtype=np.float32))
    for action in ([[0.1]], None, ["a"], [1 + 1j], [True]):   # a shape or kind not a duty's
        with pytest.raises(InputError, match=r"action must be 1 duty in \[-1, 1\] per rig"):
            env.step(action)
    envs = gym.make_vec("pendolo/Balance-v0", num_envs=2, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    with pytest.raises(InputError, match="got inf"):
        envs.step(np.array([[0.1], [np.inf]], dtype=np.float32))
    with pytest.raises(InputError, match=r"shape \(2, 1\) or \(2,\), got shape \(1, 2\)"):
        envs.step(np.zeros((1, 2)))
    # states: the shape given, signed values, and which rig
    for state in (np.zeros(10), np.zeros((5, 2)), np.zeros((2, 5, 1))):
        with pytest.raises(InputError, match=r"options\['state'\] must be 2 rig state\(s\) .* "
                                             r"shape \(2, 5\), got shape"):
            envs.reset(options={"state": state})
    with pytest.raises(InputError, match=r"x_dot must be within \+-20 m/s, got -21\.0 \(rig 1\)"):
        envs.reset(options={"state": [[0.0, 0.0, np.pi, 0.0, 0.0], [0.0, -21.0, np.pi, 0.0, 0.0]]})
    with pytest.raises(InputError, match=r"must be 2 rig state\(s\) of 5 real numbers"):
        envs.reset(options={"state": np.full((2, 5), 0.01 + 5j)})
    envs.close()
    # reward weights the task has no use for, and a reward that is no weights
    with pytest.raises(InputError, match="reward has no weight 'phi' for the swingup task"):
        gym.make("pendolo/SwingUp-v0", reward={"phi": 1.0})
    with pytest.raises(InputError, match="reward has no weight 'rail' for the balance task"):
        gym.make("pendolo/Balance-v0", reward={"rail": 5.0})
    with pytest.raises(InputError, match=r"reward must be a dict of weights .* got 'x'"):
        gym.make("pendolo/Balance-v0", reward="x")
    # a rig at the edge of a range: the randomised ones would leave it, refused at once
    heavy = replace(preset(), cartpole=replace(preset().cartpole, M=50.0))
    for make in (lambda: gym.make("pendolo/Balance-v0", params=heavy, randomize=0.1),
                 lambda: gym.make_vec("pendolo/Balance-v0", num_envs=2, params=heavy,
                                      randomize=0.1, vectorization_mode="vector_entry_point")):
        with pytest.raises(InputError, match=r"randomize=0\.1: a rig drawn .*cartpole\.M must "
                                             r"be .* <= 50 kg, got 55"):
            make()


def test_other_rigs_and_sample_periods() -> None:
    p = preset()
    heavy = replace(p, cartpole=replace(p.cartpole, F_c=0.1))       # dry friction: sub-steps
    env = gym.make("pendolo/Balance-v0", params=heavy, T_s=0.002).unwrapped
    env.reset(seed=0)
    assert env.T_s == 0.002 and env._rigs.nsub[0] > 1
    assert env.metadata["render_fps"] == 500


def test_import_pendolo_without_gymnasium() -> None:
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "import pendolo, pendolo.sim.batch, pendolo.controllers.policy_file\n"
            "try:\n    import pendolo.gym\nexcept ImportError:\n    print('no gym')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "no gym"


def test_turned_sines_are_libms_within_4e_16() -> None:
    # the angle-addition step of the environments' RK4 against libm, over the angles a
    # rig visits and every increment up to the formula's limit (both signs)
    from numba import njit

    from pendolo.sim.kernel import TURN_MAX, Turn, _turned

    turn = njit(lambda s0, c0, a, b: _turned(Turn(s0, c0), a, b))
    rng = np.random.default_rng(3)
    worst = 0.0
    for theta0, d in zip(rng.uniform(-10.0, 10.0, 4000),
                         rng.uniform(-TURN_MAX, TURN_MAX, 4000), strict=True):
        theta = theta0 + d
        got = turn(math.sin(theta0), math.cos(theta0), theta0, theta)
        worst = max(worst, abs(got.sin - math.sin(theta)), abs(got.cos - math.cos(theta)))
    assert worst < 4e-16
    far = turn(math.sin(1.0), math.cos(1.0), 1.0, 1.5)               # libm beyond the limit
    assert (far.sin, far.cos) == (math.sin(1.5), math.cos(1.5))


@pytest.mark.parametrize("rk4", ["turned", "lanes"])
@pytest.mark.parametrize("env_id", IDS)
def test_the_fast_rk4s_read_the_simulators_ticks(env_id: str, rk4: str) -> None:
    # 10^4 steps of 64 rigs with random duties and autoresets: the environments' RK4s
    # (one libm sine and cosine per step; the SIMD lanes, with their own) and the
    # simulator's give the same observations (whole ticks, switches) and episode ends;
    # the states (and the rewards, which read them) within 1e-9, a millionth of a tick
    # (seen: 5e-12 at most)
    from pendolo.gym.kernel import RK4_LANES, RK4_SIMULATOR, RK4_TURNED

    n = 64
    actions = np.random.default_rng(5).uniform(-1, 1, size=(10_000, n, 1)).astype(np.float32)
    fast, exact = (gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
                   for _ in range(2))
    fast.unwrapped._work.rk4 = {"turned": RK4_TURNED, "lanes": RK4_LANES}[rk4]
    exact.unwrapped._work.rk4 = RK4_SIMULATOR
    fast.reset(seed=11)
    exact.reset(seed=11)
    ends = 0
    for a in actions:
        got, want = fast.step(a), exact.step(a)
        for k in (0, 2, 3):
            np.testing.assert_array_equal(got[k], want[k])
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-9)
        ends += int(np.sum(got[2] | got[3]))
        assert np.max(np.abs(fast.unwrapped.state - exact.unwrapped.state)) < 1e-9
    assert ends > 50                                   # the episodes did end and reset


def test_the_starts_draw_numpys_uniform_to_the_bit() -> None:
    # the starts' quick draw is rng.uniform(-spread, spread), bit for bit and in the
    # same order, so that a seed gives the episodes it gave before the shortcut
    from pendolo.gym.core import _BALANCE_SPREAD, _SWINGUP_SPREAD, _symmetric

    for spread in (_BALANCE_SPREAD, _SWINGUP_SPREAD):
        want = np.random.default_rng(9).uniform(-spread, spread, size=(333, spread.size))
        got = _symmetric(np.random.default_rng(9), spread, 333)
        assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize("n", [1, 64, 1000, 16384])
def test_the_work_rows_start_apart_modulo_4_kib(n: int) -> None:
    # a row of n doubles is a multiple of 4 KiB for n a multiple of 512: every row's entry
    # i would then share its low twelve address bits with every other row's (4K aliasing)
    from pendolo.gym.core import Rigs, Work, padded
    assert padded(n) >= n
    env = gym.make_vec("pendolo/Balance-v0", num_envs=n, vectorization_mode="vector_entry_point")
    work: Work = env.unwrapped._work
    rigs: Rigs = env.unwrapped._rigs
    assert work.S.flags.c_contiguous and work.nxt.flags.c_contiguous
    starts = [row.ctypes.data % 4096 for row in (*work.S, *work.nxt)]
    gaps = np.diff(np.sort(starts + [starts[0] + 4096]))
    assert gaps.min() >= 64                                  # a cache line apart at least
    env.reset(seed=1)
    assert env.unwrapped.state.shape == (n, 5) and rigs.n == n
