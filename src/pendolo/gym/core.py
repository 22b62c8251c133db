"""What the single and the vector environments share: settings, rigs, starts, spaces.

The settings (:class:`Settings`) are checked once, with one-line errors naming the
option. The rigs (:class:`Rigs`) are the batch simulator's rows (packed constants, RK4
sub-steps, sensor rows: :func:`pendolo.sim.batch.rig_rows`, :func:`~pendolo.sim.batch.sensor_rows`),
for the nominal rig or, with domain randomisation, for rigs whose parameters are each
moved by up to ``+-randomize`` (:data:`RANDOMIZED`). The starts (:func:`start_states`)
are the task's: near upright for balancing, hanging at rest for the swing-up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError, first_non_finite, shown
from pendolo.gym import kernel as _kernel
from pendolo.gym.kernel import (
    BALANCE,
    CONFIG,
    K_DELAY,
    N_RIG_ROW,
    N_STATE_ROWS,
    RK4_LANES,
    RK4_TURNED,
    SWINGUP,
    V_K,
    V_LAST,
    W_TH,
    W_X,
)
from pendolo.params import RigParams, TimingParams, check_spread, preset, scaled_rig
from pendolo.physics.rig import rig_tap
from pendolo.sim.batch import rig_rows, sensor_rows
from pendolo.sim.lanes import plain

__all__ = ["FALL_LIMIT_DEG", "OBSERVATION", "RANDOMIZED", "RESET_OPTIONS", "REWARDS",
           "STATE_LIMITS", "TASKS", "Rigs", "Settings", "Work", "duties", "duty_of", "given_states",
           "observation_bounds", "padded", "randomized", "reset_state", "settings", "settings_of",
           "start_states"]

Array = NDArray[np.float64]

TASKS = {"balance": BALANCE, "swingup": SWINGUP}
OBSERVATION = ("x", "phi", "x_dot", "phi_dot", "left", "right")
"""The observation's entries [m, rad, m/s, rad/s, 0/1, 0/1] (docs/learning.md)."""
FALL_LIMIT_DEG = 30.0
"""The balance task's default fall: the episode ends past this tilt [deg]."""
RANDOMIZED = {"cartpole": ("M", "m", "L", "I", "b", "eta", "F_c"),
              "motor": ("K", "R_a", "L_a", "J_m", "beta", "V_max")}
"""The parameters domain randomisation moves, each by its own factor."""
REWARDS: dict[str, dict[str, float]] = {
    "balance": {"alive": 1.0, "phi": 10.0, "x": 10.0, "duty": 0.01, "duty_change": 1.0},
    "swingup": {"alive": 1.0, "x": 1.0, "duty": 0.01, "duty_change": 0.1, "rail": 100.0},
}
"""The reward's weights by task, the only ones it takes (docs/learning.md): per step
``alive`` (balance) or ``alive (1 + cos phi) / 2`` (swing-up), less ``phi phi^2`` (balance;
``phi`` the tilt from upright, within +-pi), less ``x x^2 + duty u^2 + duty_change
(u - u_prev)^2`` [SI], less ``rail`` once when the swing-up hits the rail."""


def _number(name: str, value: Any, lo: float, hi: float, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or not lo <= value <= hi:
        raise InputError(f"{name} must be a number between {lo:g} and {hi:g}{unit}, "
                         f"got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Settings:
    """An environment's options, checked (docs/learning.md, "Options")."""

    task: str
    params: RigParams
    T_s: float
    time_limit_s: float
    randomize: float = 0.0
    noise: float = 0.0
    delay: bool = False
    observation: str = "board"
    tap_Ns: float = 0.0
    fall_limit_deg: float = FALL_LIMIT_DEG
    h_max: float | None = None
    reward: dict[str, float] = field(default_factory=dict)

    @property
    def max_steps(self) -> int:
        """Samples in an episode before it is truncated."""
        return max(1, round(self.time_limit_s / self.T_s))

    @property
    def substep(self) -> float:
        """Largest RK4 sub-step [s]: one per sample unless the rig's rules need more."""
        return self.T_s if self.h_max is None else self.h_max

    def config(self) -> Array:
        """The kernel's settings row (:data:`pendolo.gym.kernel.CONFIG`)."""
        weights = {"phi": 0.0, "rail": 0.0} | REWARDS[self.task] | self.reward
        fall = self.fall_limit_deg * self.params.sensors.ticks_per_rev / 360.0
        values = {"task": TASKS[self.task], "noise": self.noise, "delay": float(self.delay),
                  "fall_ticks": fall, "max_steps": self.max_steps,
                  "state_obs": float(self.observation == "state")} | weights
        return np.array([values[name] for name in CONFIG], dtype=float)


def settings_of(task: str, options: dict[str, Any]) -> Settings:
    """:func:`settings` from an environment's keyword options, an unknown one named."""
    import inspect

    known = [name for name in inspect.signature(settings).parameters if name != "task"]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise InputError(f"unknown option {', '.join(map(repr, unknown))}; the environments "
                         f"take render_mode, {', '.join(known)} (docs/learning.md)")
    return settings(task, **options)


def settings(task: str, *, params: RigParams | None = None, T_s: float | None = None,
             time_limit_s: float = 10.0, randomize: float = 0.0, noise: float = 0.0,
             delay: bool = False, observation: str = "board", tap_Ns: float = 0.0,
             fall_limit_deg: float = FALL_LIMIT_DEG, h_max: float | None = None,
             reward: dict[str, float] | None = None) -> Settings:
    """Check an environment's options; InputError naming the option, rule and value."""
    from pendolo.params import T_S_MAX, T_S_MIN

    if params is None:
        params = preset()
    if not isinstance(params, RigParams):
        raise InputError(f"params must be RigParams, got {type(params).__name__}")
    T = params.timing.T_s if T_s is None else _number("T_s", T_s, T_S_MIN, T_S_MAX, " s")
    if T != params.timing.T_s:
        params = replace(params, timing=TimingParams(T_s=T))
    if not isinstance(delay, bool):
        raise InputError(f"delay must be True or False, got {delay!r}")
    if observation not in ("board", "state"):
        raise InputError(f"observation must be 'board' or 'state', got {observation!r}")
    if task == "swingup" and fall_limit_deg != FALL_LIMIT_DEG:
        raise InputError(f"fall_limit_deg applies to the balance task only (a swing-up's rod "
                         f"turns freely), got {fall_limit_deg!r}")
    if reward is not None and not isinstance(reward, Mapping):
        raise InputError(f"reward must be a dict of weights ({', '.join(REWARDS[task])}), "
                         f"got {shown(reward)}")
    weights = dict(reward or {})
    for key, value in weights.items():
        if key not in REWARDS[task]:
            raise InputError(f"reward has no weight {key!r} for the {task} task; expected one "
                             f"of {', '.join(REWARDS[task])}")
        weights[key] = _number(f"reward[{key!r}]", value, 0.0, 1e6)
    spread = _number("randomize", randomize, 0.0, 0.5)
    if spread > 0.0:                         # every randomised rig stays within the ranges
        check_spread(lambda f: _scaled(params, f), RANDOMIZED_COUNT, spread,
                     f"randomize={spread:g}")
    return Settings(task, params, T, _number("time_limit_s", time_limit_s, T, 3600.0, " s"),
                    spread, _number("noise", noise, 0.0, 100.0, " ticks"),
                    delay, observation, _number("tap_Ns", tap_Ns, 0.0, 10.0, " N s"),
                    _number("fall_limit_deg", fall_limit_deg, 0.1, 180.0, " deg"),
                    None if h_max is None else _number("h_max", h_max, 1e-5, T, " s"),
                    weights)


RANDOMIZED_COUNT = sum(len(names) for names in RANDOMIZED.values())


def _scaled(params: RigParams, factors: Sequence[float]) -> RigParams:
    """``params`` with each of :data:`RANDOMIZED`, in order, times its factor."""
    sections, k = {}, 0
    for section, names in RANDOMIZED.items():
        sec = getattr(params, section)
        sections[section] = replace(sec, **{n: getattr(sec, n) * float(factors[k + j])
                                            for j, n in enumerate(names)})
        k += len(names)
    return replace(params, **sections)


def randomized(params: RigParams, fraction: float, rng: np.random.Generator) -> RigParams:
    """``params`` with each of :data:`RANDOMIZED` times its own ``U(1 - f, 1 + f)``."""
    if fraction == 0.0:
        return params
    return scaled_rig(lambda f: _scaled(params, f),
                      rng.uniform(1.0 - fraction, 1.0 + fraction, size=RANDOMIZED_COUNT).tolist(),
                      f"randomize={fraction:g}")


class Rigs:
    """The batch simulator's rows for ``n`` rigs, one rig per row.

    With domain randomisation the rows are drawn from a pool of ``pool`` randomised rigs
    made at :meth:`draw_pool` (so that a reset costs an index, not a rig's packing).
    """

    def __init__(self, s: Settings, n: int, pool: int) -> None:
        self.settings, self.n, self.pool_size = s, n, pool
        self._fill([s.params])
        self.rows = np.zeros(n, dtype=np.int64)
        self.C = np.repeat(self._C, n, axis=0)
        # the same constants by field for the lanes (four rigs' entries in one load); the
        # per-rig pass reads C's rows (one stream where CT's columns would be fourteen)
        self.CT = np.ascontiguousarray(self.C.T)
        self.nsub = np.repeat(self._nsub, n)
        self.nsub_max = int(self._nsub.max())
        self.h = np.repeat(self._h, n)
        self.sensors = np.repeat(self._sensors, n, axis=0)

    def _fill(self, params: list[RigParams]) -> None:
        s = self.settings
        self.pool = params
        self._C, self._nsub, self._h = rig_rows(params, s.T_s, h_max=s.substep)
        self._sensors = sensor_rows(params, s.T_s)
        # the same for every pool: randomising scales F_c and L_a, never makes them 0
        self.plain = plain(self._C)

    def draw_pool(self, rng: np.random.Generator) -> None:
        """A new pool of randomised rigs (nothing without domain randomisation)."""
        s = self.settings
        if s.randomize > 0.0:
            self._fill([randomized(s.params, s.randomize, rng) for _ in range(self.pool_size)])

    def assign(self, which: NDArray[np.intp], rng: np.random.Generator) -> None:
        """Rigs ``which`` take fresh rows of the pool (domain randomisation)."""
        if self.settings.randomize == 0.0 or which.size == 0:
            return
        rows = rng.integers(0, len(self.pool), size=which.size)
        self.rows[which] = rows
        self.C[which], self.nsub[which] = self._C[rows], self._nsub[rows]
        self.CT[:, which] = self._C[rows].T
        self.nsub_max = int(self.nsub.max())
        self.h[which], self.sensors[which] = self._h[rows], self._sensors[rows]

    def switch_delay_max(self) -> int:
        return int(max(self._sensors[:, -1].max(), self.sensors[:, -1].max()))


def padded(n: int) -> int:
    """Row length for ``n`` rigs' fields stored by field: at least ``n``, and rows that
    start 320 bytes apart modulo 4 KiB. With rows a multiple of 4 KiB long, row ``j``'s
    entry ``i`` shares its low twelve address bits with every other row's, and a load
    that follows a store to such an address waits for the store ("4K aliasing"): a pass
    reading and writing a dozen fields per rig ran six times slower."""
    return -(-n // 512) * 512 + 40


class Work:
    """The compiled step's own arrays for the ``n`` rigs of :class:`Rigs`, and its call.

    ``S``: the work by field (``S[W_X, i]``, :mod:`pendolo.gym.kernel`: the state, the duty
    being applied), which the lanes read; ``V``: the rest by rig (``V[i, V_K]``); ``nxt``:
    the lanes' next states (``S`` and ``nxt`` are rows of one array, each :func:`padded`
    beyond the ``n`` rigs); ``hist``: the switches' delay lines. ``rk4``
    picks the RK4 (:func:`pendolo.gym.kernel._step`): None for the fastest the rigs allow,
    the SIMD lanes on plain rigs, else the turned one (tests/gym sets the others).
    """

    def __init__(self, rigs: Rigs) -> None:
        n = rigs.n
        rows = np.zeros((N_STATE_ROWS + 5, padded(n)))
        self.S, self.nxt = rows[:N_STATE_ROWS], rows[N_STATE_ROWS:]
        self.V = np.zeros((n, N_RIG_ROW))
        self.hist = np.zeros((n, 2, rigs.switch_delay_max() + 1), dtype=np.int8)
        self.rk4: int | None = None

    def state(self) -> Array:
        """Every rig's exact state, shape ``(n, 5)`` (a copy)."""
        return self.S[:5, :self.V.shape[0]].T.copy()

    def place(self, i: int) -> tuple[float, float]:
        """Rig ``i``'s ``(x, phi)`` for a drawing: the cart [m], the tilt from upright [rad]."""
        return float(self.S[W_X, i]), float(self.S[W_TH, i]) - math.pi

    def caption(self, i: int, T_s: float, what: str) -> str:
        """A drawing's title: ``what``, then rig ``i``'s time in its episode, cart, tilt
        (within +-180 degrees) and last duty."""
        x, phi = self.place(i)
        t = self.V[i, V_K] * T_s
        tilt = math.degrees(math.remainder(phi, 2.0 * math.pi))
        return (f"{what}: t = {t:.2f} s, x = {100.0 * x:+.1f} cm, phi = {tilt:+.1f} deg, "
                f"duty {self.V[i, V_LAST]:+.2f}")

    def call(self, serial: bool, rigs: Rigs, T_s: float, config: Array, duty: Array,
             reset: NDArray[np.bool_], start: Array, normals: Array, obs: Any, reward: Array,
             terminated: NDArray[np.bool_], truncated: NDArray[np.bool_]) -> None:
        """One step of every rig, the outputs written in place: the lanes' RK4 first when
        it is the one (:func:`pendolo.gym.kernel._lanes`), then the rest of the sample
        (:func:`pendolo.gym.kernel._step`); ``serial`` on one thread (one rig)."""
        rk4 = self.rk4
        if rk4 is None or (rk4 == RK4_LANES and not rigs.plain):
            rk4 = RK4_LANES if rigs.plain else RK4_TURNED
        if rk4 == RK4_LANES:
            lanes = _kernel.lanes_serial if serial else _kernel.lanes
            delay = bool(config[K_DELAY] != 0.0)
            for k in range(rigs.nsub_max):
                lanes(self.S, self.nxt, rigs.CT, rigs.nsub, k, rigs.h, delay, duty)
        step = _kernel.step_serial if serial else _kernel.step
        step(self.S, self.V, self.nxt, self.hist, rigs.C, rigs.nsub, rigs.h, rigs.sensors,
             T_s, config, duty, reset, start, normals, obs, reward, terminated, truncated, rk4)


_BALANCE_SPREAD = np.array([0.02, 0.05, 0.05, 0.1])     # x, x_dot, phi, phi_dot
_SWINGUP_SPREAD = np.array([0.02, 0.02])                # x, phi


def _symmetric(rng: np.random.Generator, spread: Array, n: int) -> Array:
    """``rng.uniform(-spread, spread, size=(n, len(spread)))`` to the bit, at half the cost
    (numpy's uniform is ``low + (high - low) * random()`` too; its broadcasting of the
    bounds is what costs, every autoreset)."""
    return -spread + (2.0 * spread) * rng.random((n, spread.size))


def start_states(s: Settings, rigs: Rigs, which: NDArray[np.intp],
                 rng: np.random.Generator) -> Array:
    """The first state of a new episode for rigs ``which``, shape ``(len(which), 5)``.

    Balance: near upright, as the operator leaves the rig after calibrating it: ``x`` in
    +-2 cm, ``phi`` in +-0.05 rad, ``x_dot`` in +-0.05 m/s, ``phi_dot`` in +-0.1 rad/s,
    then a tap of up to ``tap_Ns`` either way (:func:`pendolo.physics.rig.rig_tap`).
    Swing-up: hanging at rest (``phi = pi``), ``x`` in +-2 cm, ``phi`` within +-0.02 rad.
    """
    n = which.size
    out = np.zeros((n, 5))
    if s.task == "balance":
        x, x_d, phi, phi_d = _symmetric(rng, _BALANCE_SPREAD, n).T
        out[:, 0], out[:, 1], out[:, 2], out[:, 3] = x, x_d, math.pi + phi, phi_d
    else:
        x, phi = _symmetric(rng, _SWINGUP_SPREAD, n).T
        out[:, 0], out[:, 2] = x, 2.0 * math.pi + phi
    if s.tap_Ns > 0.0:
        impulse = rng.uniform(-s.tap_Ns, s.tap_Ns, size=n)
        if len(rigs.pool) == 1:                # one rig for all: no grouping by row
            return rig_tap(out, impulse, rigs.pool[0])
        rows = rigs.rows[which]
        for row in np.unique(rows):
            mine = rows == row
            out[mine] = rig_tap(out[mine], impulse[mine], rigs.pool[int(row)])
    return out


STATE_LIMITS = (("x_dot", 1, 20.0, "m/s"), ("theta", 2, 200.0 * math.pi, "rad"),
                ("theta_dot", 3, 200.0, "rad/s"), ("i_a", 4, 1000.0, "A"))
"""The largest ``|value|`` a reset's ``options["state"]`` may give each entry besides
``x`` (which must lie between the end stops): far beyond what the rig reaches (its cart
runs at about 1.3 m/s with the bridge full on, thesis ch. 9), so a start is a rig's
state and never an overflow in the encoders' counts."""

RESET_OPTIONS = ("state",)
"""What ``reset(options=...)`` may hold."""


def reset_state(options: dict[str, Any] | None, n: int, s: Settings) -> Array | None:
    """A reset's ``options``: its ``state`` as :func:`given_states` checks it, or None for
    the task's random start; InputError for anything else in them."""
    if options is None:
        return None
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise InputError(f"reset options may hold only {', '.join(map(repr, RESET_OPTIONS))}, "
                         f"got {', '.join(map(repr, unknown))}")
    given = options.get("state")
    return None if given is None else given_states(given, n, s)


def _reals(value: Any, what: str, rule: str) -> NDArray[np.float64]:
    """``value`` as an array of floats when it holds real numbers (integers or floats, of
    any shape), else InputError: ``what`` must be ``rule``, got the value."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):           # ragged nested lists
        array = np.asarray(None)
    if array.dtype.kind not in "iuf":
        raise InputError(f"{what} must be {rule}, got {shown(value)}")
    return array.astype(float)


def given_states(value: Any, n: int, s: Settings) -> Array:
    """A reset's ``options["state"]``: ``n`` rig states, shape ``(n, 5)`` (one rig's also
    ``(5,)``), each with the cart between its end stops and the rest within
    :data:`STATE_LIMITS`."""
    rule = (f"{n} rig state(s) of 5 real numbers (x, x_dot, theta, theta_dot, i_a), shape "
            + ("(5,) or (1, 5)" if n == 1 else f"({n}, 5)"))
    states = _reals(value, "options['state']", rule)
    if states.shape != (n, 5) and not (n == 1 and states.shape == (5,)):
        raise InputError(f"options['state'] must be {rule}, got shape {states.shape}")
    states = states.reshape(n, 5)
    bad = first_non_finite(states)
    if bad is not None:
        raise InputError(f"options['state'] must be finite numbers, got {bad!r}")
    x_stop = s.params.sensors.x_stop
    limits = (("x", 0, x_stop, "m"), *STATE_LIMITS)
    for name, j, limit, unit in limits:
        column = states[:, j]
        worst = int(np.argmax(np.abs(column)))
        if abs(column[worst]) > limit:
            where = " (the end stops)" if name == "x" else ""
            rig = f" (rig {worst})" if n > 1 else ""
            raise InputError(f"options['state'] {name} must be within +-{limit:g} {unit}"
                             f"{where}, got {float(column[worst])!r}{rig}")
    return states


def duty_of(action: Any) -> float:
    """One rig's action as its duty (the single environment's step): :func:`duties` for
    one rig, with the usual case, an array of one finite number, taken at once."""
    if (isinstance(action, np.ndarray) and action.shape == (1,)
            and action.dtype.kind == "f"):
        u = float(action[0])
        if math.isfinite(u):
            return u
    return float(duties(action, 1, single=True)[0])


def duties(action: Any, n: int, *, single: bool = False) -> NDArray[np.float64]:
    """The actions of ``n`` rigs as duties: ``n`` finite real numbers, shape ``(n, 1)`` (the
    vector action space's) or ``(n,)``; ``single``: one rig's, ``(1,)`` (the single
    environment's action space) or a plain number. Clipped to [-1, 1] by the kernel;
    InputError otherwise."""
    shapes = ((1,), ()) if single else ((n, 1), (n,))
    rule = f"{n} duty in [-1, 1] per rig, shape " + " or ".join(map(str, shapes))
    if isinstance(action, np.ndarray) and action.dtype.kind == "f":
        duty = action.astype(float, copy=False)     # the usual case, checked at once
    else:
        duty = _reals(action, "action", rule)
    if duty.shape not in shapes:
        raise InputError(f"action must be {rule}, got shape {duty.shape}")
    duty = duty.reshape(n)
    bad = first_non_finite(duty)
    if bad is not None:
        raise InputError(f"action must be finite duties in [-1, 1], got {bad!r}")
    return duty


def observation_bounds(s: Settings) -> tuple[Array, Array]:
    """The observation space's bounds: the cart between its stops (and a tick), the
    switches 0 or 1, the rest unbounded (the rod's count runs on through turns)."""
    x = s.params.sensors.x_stop + 0.01
    inf = np.inf
    high = np.array([x, inf, inf, inf, 1.0, 1.0])
    low = np.array([-x, -inf, -inf, -inf, 0.0, 0.0])
    return low, high


