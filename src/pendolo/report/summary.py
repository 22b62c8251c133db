"""The report's summary for the terminal: what matters, from the sidecar."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pendolo.report.html import fmt_pct

__all__ = ["summary_text"]

TF_ROWS = ("L_Phi gain", "L_Phi unstable pole", "L_Phi stable pole", "L_Phi fast pole",
           "L_X gain")
"""Prefixes of the complete-rig rows the summary shows (the plant section's tables)."""


def _section(data: dict[str, Any], key: str) -> dict[str, Any] | None:
    return next((s for s in data["sections"] if s["key"] == key), None)


def _num(value: Any) -> str:
    return "-" if value is None else f"{value:.5g}"


def _grid(rows: Sequence[Sequence[str]], indent: str = "  ") -> list[str]:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return [indent + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
            for r in rows]


def _transfer(data: dict[str, Any]) -> list[str]:
    plant = _section(data, "plant")
    if plant is None:
        return []
    thesis = data["thesis_columns"]
    head = ["", "thesis", "pendolo", "rel. error"] if thesis else ["", "pendolo"]
    rows = [head]
    for key in ("complete_plant", "l_x"):
        table = plant["tables"].get(key)
        if table is None:
            continue
        for row in table["rows"]:
            label = row[0]
            if not label.startswith(TF_ROWS):
                continue
            short = label.split(" [")[0].split(" (")[0]
            rows.append([short, _num(row[1]), _num(row[2]), fmt_pct(row[3])] if thesis
                        else [short, _num(row[1])])
        if key == "l_x" and thesis:
            errors = [abs(r[3]) for r in table["rows"][1:] if r[3] is not None]
            if errors:
                rows.append(["L_X zeros and poles, largest |rel. error|", "", "",
                             fmt_pct(max(errors))])
    title = ("Transfer functions, pendolo against the thesis (ch. 15)" if thesis
             else "Transfer functions")
    return [title, *_grid(rows)]


def _word(stable: bool) -> str:
    return "stable" if stable else "unstable"


def _verdicts(data: dict[str, Any]) -> list[str]:
    nyq = _section(data, "nyquist")
    if nyq is None:
        return []
    rows = [["gains", "inner (s | z)", "outer (s | z)", "cascade (s | z)"]]
    for name, docs in nyq["data"]["loops"].items():
        s, z = docs["continuous"], docs["discrete"]
        rows.append([name] + [f"{_word(s[k]['stable'])} | {_word(z[k]['stable'])}"
                              for k in ("inner", "outer")]
                    + [f"{_word(s['cascade']['stable'])} | {_word(z['cascade']['stable'])}"])
    t_ms = next(iter(nyq["data"]["loops"].values()))["discrete"]["T_s"] * 1e3
    return [f"Loop verdicts, Nyquist (continuous | z at T_s = {t_ms:g} ms)", *_grid(rows)]


def _event(doc: dict[str, Any]) -> str:
    """Why a run did not settle: the supervisor's fault, or none."""
    if doc["final_mode"] != "FAULT":
        return ""
    t = next((e["t"] for e in doc["events"] if e["kind"] == "mode"
              and e["detail"].endswith("FAULT")), None)
    when = "" if t is None else f" at t = {t:.2f} s"
    return f"FAULT{when}: {doc['fault_reason']}"


def _settle(value: float | None) -> str:
    return "never" if value is None else f"{value:.2f} s"


def _settling(data: dict[str, Any]) -> list[str]:
    closed = _section(data, "closed-loop")
    if closed is None:
        return []
    rows = [["gains", "phi settles", "x settles", "event"]]
    duration = None
    for name, doc in closed["data"]["closed_loop"].items():
        m = doc["metrics"]
        duration = doc["duration_s"]
        rows.append([name, _settle(m["phi_settle_s"]), _settle(m["x_settle_s"]),
                     _event(doc) or "none"])
    if len(rows) == 1:
        return []
    return [f"Closed loop after the 1 N s tap, {duration:g} s (thesis: phi ~1 s, x ~10 s)",
            *_grid(rows)]


def summary_text(data: dict[str, Any], html_path: str) -> str:
    """What matters of a built report, as a few short tables.

    Parameters
    ----------
    data : dict
        The report's sidecar (:attr:`pendolo.report.builder.Report.data`).
    html_path : str
        Where the report was written.

    Returns
    -------
    str
        The transfer-function match, the loop verdicts, the settling times of every gain
        set after the tap (those of the sections present), and the report's path.
    """
    blocks = [b for b in (_transfer(data), _verdicts(data), _settling(data)) if b]
    lines: list[str] = []
    for block in blocks:
        lines += [*block, ""]
    return "\n".join([*lines, f"Report: {html_path}"])
