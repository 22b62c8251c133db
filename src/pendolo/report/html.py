"""HTML pieces of the report: tables, figures, numbers, the page.

The page is one self-contained file: inline CSS, figures as ``data:image/png;base64``
URIs, no scripts, fonts or links outside the file.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "CSS",
    "Column",
    "Plot",
    "Table",
    "code",
    "fmt",
    "fmt_pct",
    "fmt_poly",
    "fmt_roots",
    "page",
    "paragraph",
    "rel_error",
    "render_plot",
    "render_table",
]


def _fmt_real(v: float, digits: int) -> str:
    if not math.isfinite(v):
        return "—" if math.isnan(v) else ("∞" if v > 0 else "-∞")
    if v == 0.0:
        return "0"
    mag = abs(v)
    if 1e-3 <= mag < 1e6:
        # enough digits to show the integer part whole (39540, 101385, 27718)
        return f"{v:.{max(digits, math.floor(math.log10(mag)) + 1)}g}"
    mantissa, exponent = f"{v:.{digits - 1}e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def fmt(value: Any, digits: int = 5) -> str:
    """A value as the report prints it, HTML-escaped.

    Real numbers get ``digits`` significant figures (all of their integer part below
    1e6), complex numbers ``a + bj``, sequences are joined by commas, None is a dash.

    Examples
    --------
    >>> fmt(5.4277e-3), fmt(28291.128), fmt(complex(-6.04, 67.3)), fmt(None)
    ('0.0054277', '28291', '-6.04 + 67.3j', '—')
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _fmt_real(value, digits)
    if isinstance(value, complex):
        if value.imag == 0.0:
            return _fmt_real(value.real, digits)
        sign = "+" if value.imag > 0 else "-"
        return f"{_fmt_real(value.real, digits)} {sign} {_fmt_real(abs(value.imag), digits)}j"
    if isinstance(value, list | tuple):
        return ", ".join(fmt(v, digits) for v in value)
    if hasattr(value, "__float__"):                      # numpy scalars
        return fmt(complex(value) if "complex" in type(value).__name__ else float(value),
                   digits)
    return html.escape(str(value))


def fmt_pct(value: float | None) -> str:
    """A relative error as a signed percentage: ``+0.21 %``."""
    if value is None or not math.isfinite(value):
        return "—"
    if abs(value) < 5e-5:                 # no "-0.00 %"
        return "0.00 %"
    return f"{100.0 * value:+.2f} %"


def rel_error(ours: float | None, printed: float | None) -> float | None:
    """The relative error ``(ours - printed) / |printed|``.

    None when either value is missing or ``printed`` is 0.
    """
    if ours is None or printed is None or printed == 0.0:
        return None
    return (float(ours) - float(printed)) / abs(float(printed))


def fmt_roots(values: Sequence[complex], digits: int = 5) -> str:
    """Roots, each complex-conjugate pair written once as ``a ± bj``.

    Examples
    --------
    >>> fmt_roots([0j, complex(-0.01, 5.79), complex(-0.01, -5.79), -0.148])
    '0, -0.01 ± 5.79j, -0.148'
    """
    out, rest = [], [complex(v) for v in values]
    while rest:
        z = rest.pop(0)
        if z.imag == 0.0:
            out.append(_fmt_real(z.real, digits))
            continue
        partner = next((w for w in rest if math.isclose(w.real, z.real, rel_tol=1e-9,
                                                         abs_tol=1e-12)
                        and math.isclose(w.imag, -z.imag, rel_tol=1e-9)), None)
        if partner is None:
            out.append(fmt(z, digits))
            continue
        rest.remove(partner)
        im = _fmt_real(abs(z.imag), digits)
        out.append(f"±{im}j" if z.real == 0.0 else f"{_fmt_real(z.real, digits)} ± {im}j")
    return ", ".join(out)


def fmt_poly(coeffs: Sequence[float], var: str = "s", digits: int = 6) -> str:
    """A polynomial, highest power first, as text."""
    n = len(coeffs) - 1
    terms: list[tuple[str, str]] = []
    for i, c in enumerate(float(c) for c in coeffs):
        if c == 0.0:
            continue
        power = n - i
        mono = "" if power == 0 else var if power == 1 else f"{var}^{power}"
        mag = abs(c)
        body = _fmt_real(mag, digits) if (mono == "" or mag != 1.0) else ""
        terms.append(("-" if c < 0 else "+", f"{body} {mono}".strip()))
    if not terms:
        return "0"
    (sign, first), rest = terms[0], terms[1:]
    return ("-" if sign == "-" else "") + first + "".join(f" {sg} {t}" for sg, t in rest)


@dataclass(frozen=True)
class Column:
    """One column of a :class:`Table`.

    Attributes
    ----------
    name : str
        Header text (with the unit, e.g. ``"value [s]"``).
    kind : {"num", "pct", "roots", "text"}
        How cells are printed: numbers to ``digits`` figures, relative errors as signed
        percentages, lists of roots (conjugate pairs as ``a ± bj``), or text.
    thesis : bool
        A column of the thesis' printed values or of comparisons with them: left out of
        the report (and of its JSON) when the parameters are not the thesis'.
    digits : int
        Significant figures of ``"num"`` cells.
    """

    name: str
    kind: str = "num"
    thesis: bool = False
    digits: int = 5

    def render(self, value: Any) -> str:
        if self.kind == "pct":
            return fmt_pct(value)
        if self.kind == "text":
            return "—" if value is None else html.escape(str(value))
        if self.kind == "num":
            return fmt(value, self.digits)
        if self.kind == "roots":
            return "—" if value is None else fmt_roots(value, self.digits)
        raise ValueError(f"unknown column kind {self.kind!r}; expected num, pct, roots or "
                         "text")


@dataclass
class Table:
    """A table of raw values, for the HTML and the sidecar.

    Attributes
    ----------
    key : str
        Name of the table in the sidecar (unique within its section).
    columns : sequence of Column or str
        A plain string is a text column in the first position, a number column after.
    rows : sequence of sequences
        One sequence of raw values per row (floats, complex numbers, strings, None).
    caption : str
        Shown above the table.
    row_classes : sequence of str or None
        Optional CSS class per row (e.g. ``"inferred"``).
    """

    key: str
    columns: Sequence[Column | str]
    rows: Sequence[Sequence[Any]]
    caption: str = ""
    row_classes: Sequence[str | None] = ()
    cols: list[Column] = field(init=False, repr=False)
    """The columns as :class:`Column` objects."""

    def __post_init__(self) -> None:
        self.cols = [c if isinstance(c, Column) else Column(c, "text" if i == 0 else "num")
                     for i, c in enumerate(self.columns)]
        for row in self.rows:
            if len(row) != len(self.cols):
                raise ValueError(f"table {self.key!r}: a row has {len(row)} cells for "
                                 f"{len(self.cols)} columns")

    def visible(self, thesis: bool) -> list[int]:
        """Indices of the columns shown."""
        return [i for i, c in enumerate(self.cols) if thesis or not c.thesis]

    def as_dict(self, thesis: bool) -> dict[str, Any]:
        """Columns and raw rows as shown: the sidecar's record."""
        keep = self.visible(thesis)
        return {"caption": self.caption, "columns": [self.cols[i].name for i in keep],
                "rows": [[row[i] for i in keep] for row in self.rows]}


def render_table(table: Table, *, thesis: bool) -> str:
    """The table as HTML; thesis columns only when ``thesis`` is true."""
    keep = table.visible(thesis)
    cols = table.cols
    head = "".join(f'<th class="{_col_class(cols[i])}">{html.escape(cols[i].name)}</th>'
                   for i in keep)
    body = []
    for r, row in enumerate(table.rows):
        cls = table.row_classes[r] if r < len(table.row_classes) else None
        cells = "".join(f'<td class="{_col_class(cols[i])}">{cols[i].render(row[i])}</td>'
                        for i in keep)
        body.append(f'<tr class="{cls}">{cells}</tr>' if cls else f"<tr>{cells}</tr>")
    caption = f"<caption>{html.escape(table.caption)}</caption>" if table.caption else ""
    return (f'<table id="t-{html.escape(table.key)}">{caption}<thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table>")


def _col_class(col: Column) -> str:
    kind = {"text": "txt", "roots": "roots"}.get(col.kind, "num")
    return f"{kind} thesis" if col.thesis else kind


@dataclass
class Plot:
    """A matplotlib figure to embed, with its file name and caption.

    Attributes
    ----------
    name : str
        File stem: ``NAME.png`` in the ``--figures`` directory, unique in the report.
    fig : matplotlib.figure.Figure
    caption : str
    """

    name: str
    fig: Figure
    caption: str


def render_plot(name: str, png: bytes, caption: str) -> str:
    """A ``<figure>`` with the PNG embedded as a data URI."""
    data = base64.b64encode(png).decode("ascii")
    cap = html.escape(caption)
    return (f'<figure id="f-{html.escape(name)}"><img src="data:image/png;base64,{data}" '
            f'alt="{cap}"><figcaption>{cap}</figcaption></figure>')


def paragraph(text: str) -> str:
    """A paragraph of plain text (escaped)."""
    return f"<p>{html.escape(text)}</p>"


def code(text: str) -> str:
    """A preformatted block (escaped)."""
    return f"<pre>{html.escape(text)}</pre>"


CSS = """
:root { --ink: #1d232b; --muted: #5b6470; --rule: #d5dae0; --thesis: #f4f0e6;
        --inferred: #fff6d6; --accent: #1f5f99; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #fff;
       font: 16px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; }
header, main, nav { max-width: 1040px; margin: 0 auto; padding: 0 24px; }
header { padding-top: 24px; border-bottom: 2px solid var(--accent); }
h1 { font-size: 1.7rem; margin: 0 0 4px; }
h2 { font-size: 1.3rem; margin: 40px 0 8px; padding-top: 8px; border-top: 1px solid var(--rule); }
h2 .ch { font-size: 0.85rem; font-weight: normal; color: var(--muted); margin-left: 8px; }
h3 { font-size: 1.05rem; margin: 20px 0 6px; }
p, li { max-width: 80ch; }
.meta { color: var(--muted); font-size: 0.9rem; }
nav ol { columns: 2; font-size: 0.95rem; }
a { color: var(--accent); }
table { border-collapse: collapse; margin: 12px 0 18px; font-size: 0.9rem; }
caption { text-align: left; font-weight: 600; padding: 4px 0; }
th, td { border-bottom: 1px solid var(--rule); padding: 4px 10px; vertical-align: top; }
th { background: #eef2f6; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.roots { font-variant-numeric: tabular-nums; }
td.thesis, th.thesis { background: var(--thesis); }
tr.inferred td { background: var(--inferred); }
pre { background: #f6f8fa; border: 1px solid var(--rule); padding: 10px 12px;
      font-size: 0.85rem; overflow-x: auto; }
code { font-size: 0.9em; }
figure { margin: 16px 0 24px; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--rule); }
figcaption { color: var(--muted); font-size: 0.9rem; }
.note { border-left: 4px solid var(--accent); background: #f3f7fb; padding: 8px 12px; }
.repro { font-size: 0.85rem; color: var(--muted); }
footer { max-width: 1040px; margin: 40px auto; padding: 0 24px; color: var(--muted);
         font-size: 0.85rem; }
"""


def page(title: str, header: str, toc: str, body: str, footer: str) -> str:
    """The whole document: inline CSS, nothing from outside."""
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"<header>{header}</header>\n<nav>{toc}</nav>\n<main>\n{body}\n</main>\n"
            f"<footer>{footer}</footer>\n</body>\n</html>\n")
