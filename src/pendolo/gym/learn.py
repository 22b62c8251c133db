"""Learning a controller on the vector environment: the cross-entropy method, in numpy.

The policy is the board's :class:`~pendolo.controllers.policy.PolicyLaw`: the
environment's observation (the counts in SI units and their backward differences), each
velocity through a first-order low-pass, then a linear map (or a small ReLU network) to
the duty. Its numbers are searched by the cross-entropy method (Rubinstein; de Boer,
Kroese, Mannor and Rubinstein, "A tutorial on the cross-entropy method", 2005): every
generation draws ``population`` parameter vectors from a diagonal Gaussian, runs each on
the same ``starts`` episodes of the vector environment (common random numbers: the
candidates differ by their numbers only), and refits the Gaussian to the best
``elite`` of them, with a little extra spread that decays. A curriculum brings in the
taps: the episodes start near upright without one until the elite keeps the rod up for
90 % of the best return, and each such generation raises the taps' size by a tenth of
the largest (:data:`ENVS`). Two CPU cores run it well: one
generation is one vector environment of ``population x starts`` rigs stepped to the time
limit, the policy evaluated for all of them at once in numpy.

The numbers are, for the linear policy, the gains on ``x, phi, x_dot, phi_dot`` (inputs
scaled by :data:`SCALE`) and the logarithms of the two velocity filters' time constants
and of the duty's low-pass (kept within :data:`TAU_RANGE`); the ReLU network has
``hidden`` units instead of the gains. Everything is seeded: a seed and a number of
generations make one policy on one machine; within a budget of wall time, how many
generations fit depends on the machine and its load.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pendolo.controllers.policy import N_INPUTS
from pendolo.controllers.policy_file import NUMBER_MAX, UNITS_MAX, PolicyFile
from pendolo.errors import InputError

__all__ = ["ENVS", "SCALE", "TAU_RANGE", "LearnResult", "Policies", "learn"]

Array = NDArray[np.float64]

SCALE = (10.0, 10.0, 10.0, 5.0, 0.0, 0.0)
"""What the inputs are multiplied by: 0.1 m, 0.1 rad, 0.1 m/s and 0.2 rad/s are one
unit; the switches are not used (in RUN they are open: the supervisor faults on them)."""
TAU_RANGE = (1e-4, 0.05)
"""The filters' time constants [s] stay within this range."""
ENVS: dict[str, dict[str, Any]] = {
    "pendolo/Balance-v0": {"hidden": 0, "time_limit_s": 8.0, "tap_Ns": 1.2,
                           "reward": {"x": 100.0, "duty": 0.15, "duty_change": 0.3}},
    "pendolo/SwingUp-v0": {"hidden": 16, "time_limit_s": 8.0, "tap_Ns": 0.0, "reward": {}},
}
"""What the learner sets for each environment: the policy's hidden units (0: linear),
the episode, the taps at the start (the thesis' disturbance, up to 1.2 N s either way)
and reward weights beyond the environment's defaults (the cart's centring 10 times the
default's, for the thesis' 10 s promise on x)."""


class Policies:
    """``n`` policies of one shape evaluated at once on a vector environment's rigs.

    Parameters
    ----------
    theta : array, shape (n, dim)
        One parameter vector per policy (module docstring; :meth:`dim`).
    hidden : int
        Hidden ReLU units; 0 for the linear policy.
    T_s : float
        Sample period [s].
    """

    def __init__(self, theta: Array, hidden: int, T_s: float) -> None:
        self.hidden, self.T_s = hidden, T_s
        self.theta = np.atleast_2d(np.asarray(theta, dtype=float))
        # the weights as a policy file bounds them (NUMBER_MAX), so every one it saves loads
        self.layers = [self._unpack(np.clip(row, -NUMBER_MAX, NUMBER_MAX)) for row in self.theta]
        taus = np.array([self.taus(row) for row in self.theta])          # (n, 3)
        self.a = taus / (taus + T_s)
        self.b = T_s / (taus + T_s)
        self.scale = np.array(SCALE)
        self.bind(np.arange(self.theta.shape[0]))

    @staticmethod
    def dim(hidden: int) -> int:
        """Length of a parameter vector: the gains (or the network) and three log-taus."""
        inputs = 4
        return (inputs if hidden == 0 else hidden * inputs + hidden + hidden + 1) + 3

    def taus(self, row: Array) -> list[float]:
        lo, hi = (math.log(v) for v in TAU_RANGE)
        return [math.exp(min(max(v, lo), hi)) for v in row[-3:]]

    def _unpack(self, row: Array) -> list[tuple[Array, Array]]:
        """The layers ``[(W, b), ...]`` of one parameter vector (inputs: 6 columns)."""
        H = self.hidden
        if H == 0:
            W = np.zeros((1, N_INPUTS))
            W[0, :4] = row[:4]
            return [(W, np.zeros(1))]
        k = 0
        W0 = np.zeros((H, N_INPUTS))
        W0[:, :4] = row[k:k + 4 * H].reshape(H, 4)
        k += 4 * H
        b0 = row[k:k + H]
        k += H
        W1 = row[k:k + H].reshape(1, H)
        b1 = row[k + H:k + H + 1]
        return [(W0, b0), (W1, b1)]

    def bind(self, owner: NDArray[np.intp]) -> None:
        """Rig ``j`` runs policy ``owner[j]`` from now on; every filter starts at rest."""
        self.owner = owner
        self.v = np.zeros((owner.size, 2))
        self.u = np.zeros(owner.size)
        self._a, self._b = self.a[owner], self.b[owner]
        if self.hidden == 0:
            self._W = np.stack([lay[0][0][0] for lay in self.layers])[owner]
        else:
            self._W0 = np.stack([lay[0][0] for lay in self.layers])[owner]
            self._b0 = np.stack([lay[0][1] for lay in self.layers])[owner]
            self._W1 = np.stack([lay[1][0][0] for lay in self.layers])[owner]
            self._b1 = np.array([lay[1][1][0] for lay in self.layers])[owner]

    def act(self, obs: NDArray[np.float32]) -> Array:
        """The duty of every bound rig from its observation (the board's arithmetic:
        :class:`~pendolo.controllers.policy.PolicyLaw`)."""
        o = obs.astype(float)
        self.v = self._a[:, :2] * self.v + self._b[:, :2] * o[:, 2:4]
        z = np.column_stack([o[:, 0], o[:, 1], self.v, o[:, 4:6]]) * self.scale
        if self.hidden == 0:
            u = np.einsum("ni,ni->n", self._W, z)
        else:
            h = np.maximum(np.einsum("nhi,ni->nh", self._W0, z) + self._b0, 0.0)
            u = np.einsum("nh,nh->n", self._W1, h) + self._b1
        self.u = self._a[:, 2] * self.u + self._b[:, 2] * u
        return np.clip(self.u, -1.0, 1.0)

    def policy_file(self, i: int, env_id: str, params: Any,
                    learning: dict[str, Any]) -> PolicyFile:
        """Policy ``i`` as the board's numbers."""
        s = params.sensors
        return PolicyFile(env=env_id, T_s=self.T_s, m_per_tick=1.0 / s.ticks_per_m,
                          rad_per_tick=1.0 / s.ticks_per_rad, scale=list(SCALE),
                          tau_f=self.taus(self.theta[i]), duty_limit=1.0,
                          layers=[(W.tolist(), b.tolist()) for W, b in self.layers[i]],
                          learning=learning)


@dataclass
class LearnResult:
    """What :func:`learn` found and how."""

    policy: PolicyFile
    generations: int
    episodes: int
    env_steps: int
    seconds: float
    history: list[dict[str, float]] = field(default_factory=list)
    """Per generation: the mean's return, the elite's mean and the best return."""

    def as_dict(self) -> dict[str, Any]:
        return {"env": self.policy.env, "generations": self.generations,
                "episodes": self.episodes, "env_steps": self.env_steps,
                "seconds": self.seconds, "tau_f": self.policy.tau_f,
                "layers": [{"W": W, "b": b} for W, b in self.policy.layers],
                "history": self.history}


def _progress(enabled: bool, budget_s: float) -> Callable[[float | None, str], None]:
    """A line on stderr: rewritten in place on a terminal, else one per tenth of the budget
    (``elapsed`` None: a line before the clock starts, always shown)."""
    tty = sys.stderr.isatty()
    next_line = [0.0]

    def say(elapsed: float | None, text: str) -> None:
        if not enabled:
            return
        if tty:
            print(f"\rlearn: {text:<78}", end="", file=sys.stderr, flush=True)
        elif elapsed is None or elapsed >= next_line[0]:
            print(f"learn: {text}", file=sys.stderr, flush=True)
            if elapsed is not None:
                next_line[0] = elapsed + budget_s / 10.0
    return say


def _episodes(envs: Any, policies: Policies, owner: NDArray[np.intp], starts: Array
              ) -> tuple[Array, int]:
    """Every rig's first episode from ``starts``: its return and the steps taken."""
    obs, _ = envs.reset(options={"state": starts})
    policies.bind(owner)
    n = starts.shape[0]
    total, alive = np.zeros(n), np.ones(n, dtype=bool)
    steps = 0
    while alive.any():
        obs, reward, terminated, truncated, _ = envs.step(policies.act(obs)[:, None])
        total += np.where(alive, reward, 0.0)
        alive &= ~(terminated | truncated)
        steps += int(alive.sum())
    return total, steps


def _compile(envs: Any, n: int) -> None:
    """One step from rest, so the kernel compiles (or loads from numba's disk cache) before
    the budget's clock starts: a cold compile takes longer than a short budget. The learner's
    environment neither randomises nor adds noise, so this draws nothing from its generator,
    and every episode starts from a reset with given states."""
    envs.reset(options={"state": np.zeros((n, 5))})
    envs.step(np.zeros((n, 1)))


def learn(env_id: str = "pendolo/Balance-v0", *, budget_s: float = 180.0, seed: int = 0,
          population: int = 48, elite: int = 8, starts: int = 8, hidden: int | None = None,
          generations: int | None = None, progress: bool | None = None,
          params: Any = None) -> LearnResult:
    """Learn a policy for ``env_id`` within ``budget_s`` seconds (module docstring).

    Parameters
    ----------
    env_id : str
        One of :data:`ENVS`.
    budget_s : float
        Wall time for the generations [s] (the last one started in it ends); compiling
        the environment's kernel first is not counted.
    seed : int
        Seeds the Gaussian draws and the starting states.
    population, elite, starts : int
        Candidates per generation, how many best refit the Gaussian, episodes each.
    hidden : int, optional
        Hidden ReLU units (0: the linear policy); default the environment's.
    generations : int, optional
        Stop after this many generations, within the budget.
    progress : bool, optional
        Show progress on stderr (default): one line rewritten in place on a terminal,
        else a line per tenth of the budget; False: none.
    params : RigParams, optional
        The rig the environment simulates (default the thesis preset).
    """
    import gymnasium as gym

    import pendolo.gym  # noqa: F401  (registers the environments)
    from pendolo.gym.core import REWARDS, start_states
    from pendolo.physics.rig import rig_tap

    if env_id not in ENVS:
        raise InputError(f"--env must be one of {', '.join(ENVS)}, got {env_id!r}")
    setup = ENVS[env_id]
    H = setup["hidden"] if hidden is None else hidden
    if isinstance(H, bool) or not isinstance(H, int) or not 0 <= H <= UNITS_MAX:
        raise InputError(f"hidden must be an integer between 0 and {UNITS_MAX} (units a "
                         f"policy file holds), got {H!r}")
    rng = np.random.default_rng(seed)
    n = population * starts
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        time_limit_s=setup["time_limit_s"], reward=setup["reward"],
                        params=params)
    base: Any = envs.unwrapped
    owner = np.repeat(np.arange(population), starts)
    dim = Policies.dim(H)
    mean = np.zeros(dim)
    mean[-3:] = math.log(0.01), math.log(0.01), math.log(0.001)
    std = np.full(dim, 3.0 if H == 0 else 0.5)
    std[-3:] = 0.5
    extra = std.copy() * 0.2
    say = _progress(progress is not False, budget_s)
    history: list[dict[str, float]] = []
    full = base.settings.max_steps * (REWARDS[base.settings.task] | setup["reward"])["alive"]
    level = 0.0
    say(None, "preparing the environment (compiled the first time on a machine: a minute "
              "or two)")
    _compile(envs, n)
    t0 = time.perf_counter()
    env_steps = done = 0
    while (time.perf_counter() - t0 < budget_s or done == 0) and (
            generations is None or done < generations):
        theta = mean + std * rng.standard_normal((population, dim))
        theta[0] = mean                                   # the mean itself, to report
        first = start_states(base.settings, base._rigs, np.arange(starts), rng)
        if setup["tap_Ns"] > 0.0:              # the taps, as the curriculum allows them
            impulse = rng.uniform(-1.0, 1.0, size=starts) * setup["tap_Ns"] * level
            first = rig_tap(first, impulse, base.settings.params)
        policies = Policies(theta, H, base.T_s)
        returns, steps = _episodes(envs, policies, owner, np.tile(first, (population, 1)))
        env_steps += steps
        score = returns.reshape(population, starts).mean(axis=1)
        best = np.argsort(-score)[:elite]
        mean = theta[best].mean(axis=0)
        decay = max(0.0, 1.0 - done / 100.0)
        std = theta[best].std(axis=0) + extra * decay
        done += 1
        if score[best].mean() >= 0.9 * full:
            level = min(1.0, level + 0.1)
        history.append({"mean_return": float(score[0]), "elite_return": float(score[best].mean()),
                        "best_return": float(score[best[0]]), "taps": level})
        elapsed = time.perf_counter() - t0
        say(elapsed, f"generation {done}, {elapsed:.0f}/{budget_s:g} s, return of the "
                     f"mean {score[0]:.1f}, best {score[best[0]]:.1f}")
    if progress is not False and sys.stderr.isatty():
        print(file=sys.stderr)
    seconds = time.perf_counter() - t0
    final = Policies(mean[None, :], H, base.T_s)
    learning = {"method": "cross-entropy", "seed": seed, "population": population,
                "elite": elite, "starts": starts, "generations": done,
                "env_steps": env_steps, "seconds": round(seconds, 3), "hidden": H,
                "time_limit_s": setup["time_limit_s"], "tap_Ns": setup["tap_Ns"],
                "reward": setup["reward"]}
    envs.close()
    return LearnResult(final.policy_file(0, env_id, base.settings.params, learning),
                       done, done * n, env_steps, seconds, history)
