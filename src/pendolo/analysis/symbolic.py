"""Symbolic derivation of the cart-pendulum from its Lagrangian (sympy; thesis ch. 6).

The thesis derives the equations of motion by Newton's laws on the cart and the rod
(ch. 6). Here the same system is derived from the Lagrangian

    T = (M + m) x_d^2 / 2 + m L cos(theta) x_d theta_d + J theta_d^2 / 2,
    V = -m g L cos(theta),

with the generalised forces ``F - b x_d`` on ``x`` and ``-eta theta_d`` on ``theta``, and
shown equal to the thesis' Newton form (ch. 6). The symbolic Jacobians A and B check the
analytic ones of :mod:`pendolo.analysis.linear`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

from pendolo.params import q_of

__all__ = ["SymbolicModel", "derive", "equal", "newton_form", "numeric_jacobians"]


@dataclass(frozen=True)
class SymbolicModel:
    """The symbols, the equations of motion and their Jacobians."""

    symbols: dict[str, Any]       # name -> sympy Symbol (parameters, state, input)
    lagrange: list[Any]           # Euler-Lagrange residuals, each == 0 on trajectories
    x_dd: Any                     # cart acceleration solved from the Lagrangian
    theta_dd: Any                 # rod angular acceleration solved from the Lagrangian
    f: Any                        # Matrix [x_d, x_dd, theta_d, theta_dd]
    A: Any                        # df/dstate, 4x4
    B: Any                        # df/dF, 4x1


def _symbols() -> dict[str, Any]:
    import sympy as sp

    names = "M m L I g b eta"
    params = dict(zip(names.split(), sp.symbols(names, positive=True), strict=True))
    params["b"], params["eta"] = sp.symbols("b eta", nonnegative=True)
    state = dict(zip(["x", "x_d", "theta", "theta_d", "F"],
                     sp.symbols("x x_d theta theta_d F", real=True), strict=True))
    return {**params, **state}


@cache
def derive() -> SymbolicModel:
    """Derive the equations of motion and A, B from the Lagrangian (cached)."""
    import sympy as sp

    S = _symbols()
    M, m, L, I, g, b, eta = (S[k] for k in "M m L I g b eta".split())
    t = sp.Symbol("t")
    xf, thf = sp.Function("x")(t), sp.Function("theta")(t)
    # rod centre of mass at (x + L sin(theta), -L cos(theta)); theta = 0 hanging
    px, py = xf + L * sp.sin(thf), -L * sp.cos(thf)
    T = sp.trigsimp(sp.expand((M * xf.diff(t) ** 2 + m * (px.diff(t) ** 2 + py.diff(t) ** 2)
                               + I * thf.diff(t) ** 2) / 2))
    V = m * g * py
    Lag = T - V
    Q = {xf: S["F"] - b * xf.diff(t), thf: -eta * thf.diff(t)}    # generalised forces
    residuals = [sp.diff(Lag.diff(qi.diff(t)), t) - Lag.diff(qi) - Q[qi] for qi in (xf, thf)]
    xdd, thdd = sp.symbols("x_dd theta_dd")
    plain = {xf.diff(t, 2): xdd, thf.diff(t, 2): thdd,
             xf.diff(t): S["x_d"], thf.diff(t): S["theta_d"]}
    eqs = [sp.expand(r.subs(plain).subs({xf: S["x"], thf: S["theta"]})) for r in residuals]
    # the residuals are linear in the accelerations: Mq [x_dd, theta_dd] = h
    Mq, h = sp.linear_eq_to_matrix(eqs, [xdd, thdd])
    x_dd, theta_dd = (sp.factor(sp.cancel(e)) for e in Mq.LUsolve(h))
    f = sp.Matrix([S["x_d"], x_dd, S["theta_d"], theta_dd])
    z = sp.Matrix([S["x"], S["x_d"], S["theta"], S["theta_d"]])
    return SymbolicModel(S, eqs, x_dd, theta_dd, f, f.jacobian(z), f.jacobian([S["F"]]))


def newton_form(S: dict[str, Any]) -> tuple[Any, Any]:
    """The thesis' solved Newton form (ch. 6): ``(x_dd, theta_dd)`` as sympy expressions."""
    import sympy as sp

    M, m, L, I, g, b, eta = (S[k] for k in "M m L I g b eta".split())
    x_d, th, th_d, F = S["x_d"], S["theta"], S["theta_d"], S["F"]
    J = I + m * L**2
    q = q_of(sp.cos(th), M, m, L, J)                      # (M + m) J - m^2 L^2 cos^2
    x_dd = (J * (F - b * x_d + m * L * th_d**2 * sp.sin(th))
            + m**2 * L**2 * g * sp.sin(th) * sp.cos(th) + m * L * eta * th_d * sp.cos(th)) / q
    theta_dd = (-m * g * L * sp.sin(th) - m * L * x_dd * sp.cos(th) - eta * th_d) / J
    return x_dd, theta_dd


def numeric_jacobians(model: SymbolicModel) -> Any:
    """A function ``(state, F, params) -> (A, B)`` compiled from the symbolic Jacobians."""
    import numpy as np
    import sympy as sp

    S = model.symbols
    args = [S[k] for k in "M m L I g b eta x x_d theta theta_d F".split()]
    fA = sp.lambdify(args, model.A, "numpy")
    fB = sp.lambdify(args, model.B, "numpy")

    def jac(state: Any, F: float, params: Any) -> tuple[Any, Any]:
        p = params.cartpole if hasattr(params, "cartpole") else params
        vals = [p.M, p.m, p.L, p.I, p.g, p.b, p.eta, *np.asarray(state, float), F]
        return np.asarray(fA(*vals), float), np.asarray(fB(*vals), float)

    return jac


def equal(a: Any, b: Any, S: dict[str, Any]) -> bool:
    """True when two expressions in ``sin(theta)``, ``cos(theta)`` are identical.

    The sine and cosine are replaced by free symbols ``s, c``; the numerator of the
    difference must vanish modulo ``s^2 + c^2 - 1``: an exact polynomial test.
    """
    import sympy as sp

    s, c = sp.symbols("s c")
    th = S["theta"]
    diff = (a - b).subs({sp.sin(th): s, sp.cos(th): c})
    numerator, _ = sp.fraction(sp.together(diff))
    _, remainder = sp.reduced(sp.expand(numerator), [s**2 + c**2 - 1], s, c)
    return bool(remainder == 0)
