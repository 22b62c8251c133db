"""Fixed-step RK4 over one sample period, the duty held (zero-order hold).

The controller's duty is constant between samples, so the rig is integrated from one
sample to the next by classic fourth-order Runge-Kutta with ``n`` equal sub-steps; its
error against scipy's DOP853 is checked by the tests (below 1e-6 in every state over
15 s of closed loop, with and without the cart's dry friction).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from pendolo.params import RigParams
from pendolo.physics.layout import STATE_SIZE
from pendolo.physics.rig import MAX_SUBSTEPS, check_simulable, rig_dynamics, stable_step

__all__ = ["INTEGRATORS", "MAX_SUBSTEPS", "CompiledRigStepper", "RigStepper", "ScipyRigStepper",
           "rk4", "stepper"]

Array = NDArray[np.float64]


def rk4(f: Callable[[Array], Array], y: Array, h: float, n: int) -> Array:
    """``n`` classic RK4 steps of size ``h`` [s] of the autonomous ``y' = f(y)``."""
    for _ in range(n):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


class RigStepper:
    """Advance the rig by one sample period with the duty held.

    Parameters
    ----------
    params : RigParams
    T_s : float
        Sample period [s].
    bridge : {"brake", "coast"}
        H-bridge mode, see :func:`pendolo.physics.rig.rig_dynamics`.
    h_max : float
        Largest RK4 sub-step [s]; :func:`~pendolo.physics.rig.stable_step` shortens it
        for a stiff rig (the electrical time constant ``L_a / R_a``, the back-EMF damping
        of a strong motor or a large gear ratio, where explicit RK4 would go unstable) and
        for the cart's dry friction ``F_c > 0``, whose ``tanh`` it resolves (0.34 ms for
        0.1 N over 0.01 m/s: 15 sub-steps of a 5 ms sample instead of 5).
    """

    def __init__(self, params: RigParams, T_s: float, *, bridge: str = "brake",
                 h_max: float = 1e-3) -> None:
        self.params = params
        self.T_s = float(T_s)
        self.bridge = bridge
        check_simulable(params, T_s=self.T_s)
        h_max = stable_step(params, h_max=h_max)
        self.substeps = max(1, math.ceil(self.T_s / h_max - 1e-9))
        self.h = self.T_s / self.substeps

    def fast(self, state: Array, duty: float, disturbance: float) -> Array:
        """:meth:`advance` with floats already given: a simulator's per-sample path (the
        compiled stepper binds its kernel and constants to it once, and writes into two
        buffers in turn: keep a copy of a result that must outlive the next call)."""
        return self.advance(state, duty, disturbance)

    def advance(self, state: Array, duty: float, disturbance: float = 0.0) -> Array:
        """The state one sample period later [SI], from ``state`` with ``duty`` held.

        ``state`` is the rig's ``[x, x_dot, theta, theta_dot, i_a]`` (with ``L_a == 0``
        also the first four alone; the result has the state's width). Raises
        FloatingPointError when the state becomes non-finite.
        """
        p, bridge = self.params, self.bridge

        def f(y: Array) -> Array:
            return rig_dynamics(y, duty, p, disturbance=disturbance, bridge=bridge)

        y = rk4(f, np.asarray(state, dtype=float), self.h, self.substeps)
        if not np.all(np.isfinite(y)):
            raise FloatingPointError("non-finite rig state")
        return y


class CompiledRigStepper(RigStepper):
    """:class:`RigStepper` on the compiled kernel (:mod:`pendolo.sim.kernel`): same cores."""

    def __init__(self, params: RigParams, T_s: float, *, bridge: str = "brake",
                 h_max: float = 1e-3) -> None:
        from pendolo.sim.kernel import advance, constants

        super().__init__(params, T_s, bridge=bridge, h_max=h_max)
        self._c = constants(params, bridge=bridge)
        self._kernel = advance
        h, n, c = self.h, self.substeps, self._c
        from pendolo.sim.kernel import advance_into

        # two buffers taken in turn: the result of a call is overwritten two calls later
        first, second = np.empty(STATE_SIZE), np.empty(STATE_SIZE)

        def fast(state: Array, duty: float, disturbance: float) -> Array:
            if state.shape[0] != STATE_SIZE:
                out: Array = advance(state, duty, disturbance, h, n, c)
                return out
            into = second if state is first else first
            if not advance_into(state, into, duty, disturbance, h, n, c):
                raise FloatingPointError("non-finite rig state")
            return into

        self.fast = fast                                  # type: ignore[method-assign]

    def advance(self, state: Array, duty: float, disturbance: float = 0.0) -> Array:
        result: Array = self._kernel(state, float(duty), float(disturbance), self.h,
                                     self.substeps, self._c)
        return result


class ScipyRigStepper(RigStepper):
    """The obvious peer: scipy's ``solve_ivp`` called once per sample period.

    Parameters as :class:`RigStepper`, plus the method and tolerances of ``solve_ivp``
    (default DOP853 at ``rtol = 1e-10``, ``atol = 1e-12``).
    """

    def __init__(self, params: RigParams, T_s: float, *, bridge: str = "brake",
                 method: str = "DOP853", rtol: float = 1e-10, atol: float = 1e-12) -> None:
        super().__init__(params, T_s, bridge=bridge)
        self.method, self.rtol, self.atol = method, rtol, atol

    def advance(self, state: Array, duty: float, disturbance: float = 0.0) -> Array:
        from scipy.integrate import solve_ivp

        p, bridge = self.params, self.bridge
        y0 = np.asarray(state, dtype=float)
        # with L_a = 0 only the mechanical four evolve: the error control sees just them
        n = y0.size if p.motor.L_a > 0.0 else 4
        sol = solve_ivp(lambda t, y: rig_dynamics(y, duty, p, disturbance=disturbance,
                                                  bridge=bridge),
                        (0.0, self.T_s), y0[:n], method=self.method,
                        rtol=self.rtol, atol=self.atol)
        y: Array = y0.copy()
        y[:n] = sol.y[:, -1]
        if not sol.success or not np.all(np.isfinite(y)):
            raise FloatingPointError("non-finite rig state")
        return y


INTEGRATORS = {"rk4": CompiledRigStepper, "rk4-numpy": RigStepper, "scipy": ScipyRigStepper}


def stepper(name: str, params: RigParams, T_s: float, *, bridge: str = "brake") -> RigStepper:
    """The integrator called ``name``: ``rk4`` (compiled, the default), ``rk4-numpy``
    (the same RK4 on numpy) or ``scipy`` (``solve_ivp`` DOP853 per sample)."""
    try:
        cls = INTEGRATORS[name]
    except KeyError:
        raise ValueError(f"unknown integrator {name!r}; expected one of "
                         f"{', '.join(INTEGRATORS)}") from None
    result: RigStepper = cls(params, T_s, bridge=bridge)
    return result
