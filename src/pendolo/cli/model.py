"""``pendolo model``: parameters, equilibria and verdicts, linear model, transfer functions."""

from __future__ import annotations

import argparse
from typing import Any

from pendolo.cli._common import add_json, load_info, params_lines, print_json

NAME = "model"
HELP = "the cart-pendulum model: equilibria, stability, linearisation, transfer functions"
ORDER = 20


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--rig", action="store_true",
                        help="add the complete plant, PWM duty to encoder ticks (ch. 12-13)")
    add_json(parser)


def _poly(coeffs: Any, var: str = "s") -> str:
    """A polynomial, highest power first, as text: ``s^3 + 0.16904 s^2 - 33.5 s``."""
    n = len(coeffs) - 1
    terms = []
    for i, c in enumerate(coeffs):
        c = float(c)
        if c == 0.0:
            continue
        power = n - i
        mono = "" if power == 0 else var if power == 1 else f"{var}^{power}"
        mag = abs(c)
        body = f"{mag:.6g}" if (mono == "" or mag != 1.0) else ""
        body = f"{body} {mono}".strip()
        sign = "-" if c < 0 else "+"
        terms.append((sign, body))
    if not terms:
        return "0"
    first_sign, first = terms[0]
    text = ("-" if first_sign == "-" else "") + first
    return text + "".join(f" {sg} {t}" for sg, t in terms[1:])


def _complex(z: complex) -> str:
    z = complex(z)
    if z.imag == 0.0:
        return f"{z.real:.6g}"
    return f"{z.real:.6g} {'+' if z.imag > 0 else '-'} {abs(z.imag):.6g}j"


def _matrix(name: str, M: Any) -> list[str]:
    rows = [" ".join(f"{float(v):>12.6g}" for v in row) for row in M]
    heads = [f"{name} ="] + [" " * (len(name) + 2)] * (len(rows) - 1)
    return [f"  {head} [{row} ]" for head, row in zip(heads, rows, strict=True)]


def format_text(summary: dict[str, Any], *, base: str = "thesis",
                source: str | None = None) -> str:
    """The summary as the text the command prints; ``base`` and ``source`` say where
    parameters that are not the thesis' come from (:func:`pendolo.params.fields_of`)."""
    from pendolo.params import params_from_mapping

    params = params_from_mapping(summary["params"])
    out = ["Parameters", *params_lines(params, base=base, source=source)]
    d = summary["derived"]
    out += ["", "Derived",
            f"  J = I + m L^2          {d['J']:.6g} kg m^2",
            f"  q = (M + m) J - m²L²   {d['q']:.6g} kg^2 m^2",
            f"  sqrt(m g L / J)        {d['natural_frequency']:.6g} rad/s",
            "", "Equilibria (theta = k pi, any x, F = 0)"]
    for e in summary["equilibria"]:
        out.append(f"  {e['name']} (theta = {e['theta']:.6g} rad)")
        for model in ("full", "reduced"):
            eig = ", ".join(_complex(z) for z in e[f"eigenvalues_{model}"])
            out.append(f"    {model:<8} eigenvalues  {eig}")
            out.append(f"    {'':<8} linearisation {e[f'linear_verdict_{model}']}; "
                       f"Lyapunov (1st method) {e[f'lyapunov_{model}']}")
    lin = summary["linear"]
    out += ["", f"Linearised about upright, states {lin['states']}, input {lin['inputs']}, "
            f"outputs {lin['outputs']}"]
    for name in "ABCD":
        out += _matrix(name, lin[name])
    out += ["", "Transfer functions about upright (monic denominators)"]
    labels = {"phi_over_force": "Phi/U", "x_over_force": "X/U", "x_over_phi": "X/Phi"}
    for key, label in labels.items():
        tf = summary["tf"][key]
        out.append(f"  {label:<6} = ({_poly(tf['num'])}) / ({_poly(tf['den'])})")
    poles = ", ".join(_complex(z) for z in summary["poles"]["open_loop"])
    out += ["", f"Open-loop poles of Phi/U: {poles}"]
    if "rig_tf" in summary:
        out += ["", "The complete rig, PWM duty to encoder ticks (motor, gears, pulley, encoders)"]
        names = {"phi_ticks_over_pwm": "L_Phi = Phi_ticks/PWM", "x_ticks_over_pwm": "X_ticks/PWM"}
        for key, label in names.items():
            tf = summary["rig_tf"][key]
            zeros = ", ".join(_complex(complex(*z)) for z in tf["zeros"]) or "none"
            poles = ", ".join(_complex(complex(*z)) for z in tf["poles"])
            out += [f"  {label} = ({_poly(tf['num'])}) / ({_poly(tf['den'])})",
                    f"    gain {tf['gain']:.6g}; zeros {zeros}; poles {poles}"]
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    from pendolo.analysis.summary import model_summary

    loaded = load_info(args)
    summary = model_summary(loaded.params, rig=args.rig)
    if args.json:
        print_json(summary)
    else:
        print(format_text(summary, base=loaded.preset, source=loaded.source))
    return 0
