"""Sections: equations, equilibria, linearisation (ch. 6, 12)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from pendolo.report import results
from pendolo.report.context import Context, Part, Section
from pendolo.report.html import Column, Table, code, fmt_poly, paragraph, rel_error
from pendolo.report.thesis import LINEAR

__all__ = ["FRICTION_ETA", "equations_section", "equilibria_section", "linear_section"]

FRICTION_ETA = 0.002
"""The pivot friction [N m s/rad] the report adds to show its effect (ch. 6)."""

CONVENTIONS = [
    ["state", "[x, x_dot, theta, theta_dot] in m, m/s, rad, rad/s"],
    ["cart position", "x = 0 at the rail centre, positive to the right"],
    ["rod angle", "theta from the downward vertical: 0 hanging, pi upright (ch. 6)"],
    ["near upright", "phi = theta - pi, wrapped to (-pi, pi]; positive: top to the left"],
    ["sign of phi", "a positive force on the cart makes phi_dd positive (docs/model.md)"],
    ["input", "u = F, the force on the cart [N], positive to the right"],
    ["units", "SI inside; encoder ticks and PWM duty only at the sensors and the actuator"],
]

EQUATIONS = """\
J = I + m L^2                                    rod inertia about the pivot

(4)  J theta_dd = -m g L sin(theta) - m L x_dd cos(theta)          [- eta theta_d]
(5)  (M + m) x_dd + b x_d - m L theta_d^2 sin(theta) + m L theta_dd cos(theta) = F

solved for the accelerations, q(theta) = (M + m) J - m^2 L^2 cos^2(theta):

(8)  x_dd     = [J (F - b x_d + m L theta_d^2 sin) + m^2 L^2 g sin cos
                 + m L eta theta_d cos] / q(theta)
(7)  theta_dd = (-m g L sin - m L x_dd cos - eta theta_d) / J

linearised about upright (phi = theta - pi), q = (M + m) J - m^2 L^2:

A = [[0, 1, 0, 0],
     [0, -b J/q, m^2 L^2 g/q, -m L eta/q],
     [0, 0, 0, 1],
     [0, -m L b/q, m g L (M+m)/q, -(M+m) eta/q]]
B = [0, J/q, 0, m L/q]^T,   outputs x and phi

Phi/U = m L s / (q s^3 + b J s^2 - m g L (M+m) s - m g L b)
X/U   = (J s^2 - m g L) / (q s^4 + b J s^3 - m g L (M+m) s^2 - m g L b s)"""


def equations_section(ctx: Context) -> Section:
    """The conventions and the equations of motion."""
    parts: list[Part] = [
        Table("conventions", [Column("what", "text"), Column("convention", "text")], CONVENTIONS,
              "Conventions shared by every module"),
        paragraph("The equations of motion (thesis ch. 6, Newton's form; the pivot friction "
                  "eta is not in the thesis and is 0 unless a parameter file sets it). The "
                  "same equations follow from the Lagrangian T = (M + m) x_d^2/2 "
                  "+ m L cos(theta) x_d theta_d + J theta_d^2/2, V = -m g L cos(theta) "
                  "(checked symbolically by the tests)."),
        code(EQUATIONS),
        paragraph("The tap, the thesis' disturbance, is an impulse P at the cart's force "
                  "input: it changes the velocities by Mq(theta)^-1 [P, 0] and leaves the "
                  "positions, Mq = [[M + m, m L cos], [m L cos, J]]."),
    ]
    return Section("Equations of motion and conventions", parts, chapter="ch. 6",
                   commands=[ctx.command("model")], key="equations")


def _complex(pairs: list[list[float]]) -> list[complex]:
    return [complex(re, im) for re, im in pairs]


_THESIS_VERDICT = {
    ("down", False): "stable, not asymptotically (two simple imaginary poles)",
    ("down", True): "asymptotically stable (with friction)",
    ("up", False): "unstable",
    ("up", True): "unstable",
}


def _equilibria_rows(ctx: Context) -> list[list[Any]]:
    from pendolo.analysis.equilibria import equilibria
    from pendolo.io import to_jsonable

    eta0 = ctx.params.cartpole.eta
    etas = sorted({0.0, FRICTION_ETA, eta0})
    rows = []
    for eta in etas:
        p = replace(ctx.params, cartpole=replace(ctx.params.cartpole, eta=eta))
        eqs = (results.model(ctx)["equilibria"] if eta == eta0 else
               to_jsonable([e.as_dict() for e in equilibria(p)]))
        for e in eqs:
            for which in ("reduced", "full"):
                rows.append([e["name"], which, eta, _complex(e[f"eigenvalues_{which}"]),
                             e[f"linear_verdict_{which}"], e[f"lyapunov_{which}"],
                             _THESIS_VERDICT[(e["name"], eta > 0)] if which == "reduced"
                             else None])
    return rows


def equilibria_section(ctx: Context) -> Section:
    """Both equilibria, eigenvalues and verdicts, eta = 0 and > 0."""
    cols: list[Column | str] = [
        "equilibrium", Column("model", "text"), Column("eta [N m s/rad]"),
        Column("eigenvalues [1/s]", "roots"), Column("linearisation", "text"),
        Column("Lyapunov, 1st method", "text"), Column("thesis (ch. 6)", "text", thesis=True)]
    table = Table("equilibria", cols, _equilibria_rows(ctx),
                  "Equilibria theta = k pi (any x, F = 0): the full 4-state model and the "
                  "thesis' reduced 2-state model (cart reaction neglected, x_dd = u/M)")
    parts: list[Part] = [
        paragraph("The equilibria are theta = k pi with the cart anywhere, both velocities "
                  "zero and no force: hanging (down, theta = 0) and upright (up, theta = pi). "
                  "Each is judged by its linearisation (asymptotically stable: every real "
                  "part < 0; marginally stable: none > 0 and those on the imaginary axis "
                  "simple; else unstable) and by Lyapunov's first method, the thesis' rules "
                  "1-3 (all real parts < 0: asymptotically stable; one > 0: unstable; "
                  "otherwise inconclusive)."),
        table,
        paragraph("Why 'stable' and 'inconclusive' are both right for the hanging rod: with "
                  "eigenvalues on the imaginary axis the first method cannot decide (rule 3). "
                  "Stability comes from the direct method with the energy as Lyapunov "
                  "function, dE/dt = -b x_d^2 - eta theta_d^2 <= 0. With pivot friction "
                  f"(eta = {FRICTION_ETA:g} N m s/rad) the reduced model's eigenvalues move "
                  "into the left half plane and rule 1 applies. The full model keeps an "
                  "eigenvalue at 0: the cart's position is free."),
    ]
    return Section("Equilibria and their stability", parts, chapter="ch. 6",
                   commands=[ctx.command("model", "--json")], key="equilibria")


def _linear_rows(ctx: Context) -> list[list[Any]]:
    m = results.model(ctx)
    d, tf = m["derived"], m["tf"]
    phi, x = tf["phi_over_force"], tf["x_over_force"]
    q = d["q"]
    ours = {
        "q": q, "bJ": phi["den"][1] * q, "raw_num": phi["num"][0] * q,
        "raw_den1": phi["den"][2] * q, "raw_den0": phi["den"][3] * q,
        "num": phi["num"][0], "den2": phi["den"][1], "den1": phi["den"][2],
        "den0": phi["den"][3], "x_num2": x["num"][0], "x_num0": x["num"][2],
    }
    return [[LINEAR[k].label, LINEAR[k].value, v, rel_error(v, LINEAR[k].value)]
            for k, v in ours.items()]


def _tf_text(m: dict[str, Any]) -> str:
    labels = {"phi_over_force": "Phi/U", "x_over_force": "X/U", "x_over_phi": "X/Phi"}
    lines = []
    for key, label in labels.items():
        t = m["tf"][key]
        lines.append(f"{label:<6} = ({fmt_poly(t['num'])}) / ({fmt_poly(t['den'])})")
    return "\n".join(lines)


def linear_section(ctx: Context) -> Section:
    """The linear model and its transfer functions against ch. 12."""
    m = results.model(ctx)
    cols: list[Column | str] = [
        "quantity", Column("thesis (ch. 12)", thesis=True), Column("pendolo", digits=6),
        Column("rel. error", "pct", thesis=True)]
    coeffs = Table("transfer", cols, _linear_rows(ctx),
                   "Phi/U and X/U about upright (input F [N]; Phi/U raw: denominator led by "
                   "q, monic: led by 1)")
    poles = Table("poles", [Column("transfer function", "text"),
                            Column("poles [1/s]", "roots", digits=6),
                            Column("zeros [1/s]", "roots", digits=6)],
                  [[name, _complex(m["tf"][key]["poles"]), _complex(m["tf"][key]["zeros"])]
                   for name, key in (("Phi/U", "phi_over_force"), ("X/U", "x_over_force"))],
                  "Open-loop poles and zeros")
    parts: list[Part] = [
        paragraph("Linearised about upright with phi = theta - pi (states x, x_dot, phi, "
                  "phi_dot; input F; outputs x and phi). The transfer functions come from "
                  "the state space through python-control; the pole-zero pair at the origin "
                  "that x's integrator leaves in Phi/U is cancelled."),
        code(_tf_text(m)), coeffs, poles,
    ]
    if ctx.thesis:
        parts.append(paragraph(
            "The thesis' -33.53 comes from normalising its rounded -0.182: -0.182 / "
            "5.4277e-3 = -33.53, while the unrounded -0.18183 / 5.4277e-3 = -33.50. The "
            "thesis' 'pole at about +5.5' is that of the complete plant (next section); "
            "Phi/U's own unstable pole, with the force as input, is +5.78."))
    return Section("Linearisation and transfer functions", parts, chapter="ch. 6, 12",
                   commands=[ctx.command("model", "--json")], key="linear",
                   data={"model": m})
