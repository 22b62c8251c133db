"""Logs for identification: CSV reading, validation and writing.

Conventions, stated once for the logs (docs/identification.md has the tables):

- a log is a CSV file with one header row of column names, then one row per sample,
  comma-separated; lines starting with ``#`` and blank lines are ignored, columns the
  method does not use are ignored too (a board may stream more);
- ``t`` [s] is required in every log and must increase strictly;
- the column's name carries its unit: ``omega`` [rad/s] or ``rev_per_s`` [rev/s],
  ``x`` [m] or ``x_ticks`` [ticks], ``phi_ticks`` [ticks]; of two alternatives exactly
  one must be present;
- encoder counts follow :mod:`pendolo.physics.sensors` (39540 ticks per 0.39 m, 2000
  ticks/rev, positive with ``x`` and ``theta``) but may have any zero: the fits use
  displacements only;
- in a rig log, row ``k`` holds the counts read at ``t_k`` and the duty the board
  applied from ``t_k`` to ``t_{k+1}`` (zero-order hold, thesis ch. 17); ``bridge`` is
  ``brake`` (driving; duty 0 shorts the armature) or ``coast`` (bridge disabled, duty
  ignored), default ``brake``;
- every number is bounded by its column's kind (:data:`LIMITS`): times within
  +-1e6 s (11 days), counts within +-1e12 ticks, positions within +-1e6 m, speeds
  within +-1e6 rad/s or rev/s, voltages within +-1e4 V (as ``--voltage``); a rig
  log's sample intervals lie in [:data:`MIN_RIG_INTERVAL`, :data:`MAX_RIG_INTERVAL`],
  a board's loop. Far beyond these a value is a wrong column or unit, and the fits'
  arithmetic would overflow.

Every error is an :class:`~pendolo.errors.InputError` whose one-line message names the
file, the line, the column, the rule and the value.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pendolo.errors import InputError
from pendolo.identify.motor import K_MAX, MAX_RATIO, MAX_SPEED, MAX_VOLTAGE
from pendolo.params import T_S_MAX, SensorParams

__all__ = [
    "BRIDGE_VALUES",
    "LIMITS",
    "MAX_RIG_INTERVAL",
    "MAX_VOLTAGE",
    "MIN_RIG_INTERVAL",
    "CoastLog",
    "RigLog",
    "SpeedLog",
    "Table",
    "format_csv",
    "parse_table",
    "read_coast_log",
    "read_rig_log",
    "read_speed_log",
    "read_table",
]

Array = NDArray[np.float64]

BRIDGE_VALUES = ("brake", "coast")
"""The values of a rig log's ``bridge`` column."""

MIN_SPEED_ROWS = 3
MIN_COAST_ROWS = 10
MIN_RIG_ROWS = 20

LIMITS: dict[str, float] = {"s": 1e6, "ticks": 1e12, "m": 1e6, "rad/s": MAX_SPEED,
                            "rev/s": 1e6, "V": MAX_VOLTAGE}
"""Largest magnitude of a logged number, by its column's unit."""

MIN_RIG_INTERVAL = 1e-5
"""Shortest sample interval [s] of a rig log (a 100 kHz loop)."""

MAX_RIG_INTERVAL = T_S_MAX
"""Longest sample interval [s] of a rig log: the longest sample period of the board's
loop (:data:`pendolo.params.T_S_MAX`); the fit simulates every interval."""


@dataclass(frozen=True)
class Table:
    """A CSV file's header and rows as text, with their lines."""

    source: str
    """File name, for messages."""
    names: tuple[str, ...]
    """Column names, stripped."""
    rows: tuple[tuple[str, ...], ...]
    """Data rows, each with one field per column, stripped."""
    lines: tuple[int, ...]
    """The file's line number (1-based) of each data row."""

    def __len__(self) -> int:
        return len(self.rows)

    def has(self, name: str) -> bool:
        """Whether the column ``name`` is present."""
        return name in self.names

    def one_of(self, *names: str) -> str:
        """The one of ``names`` present; an error for none or several."""
        present = [n for n in names if self.has(n)]
        alts = " or ".join(repr(n) for n in names)
        if len(present) > 1:
            raise InputError(f"{self.source}: give one of the columns {alts}, not both")
        if not present:
            raise InputError(f"{self.source}: missing column {alts} "
                             f"(columns found: {', '.join(self.names)})")
        return present[0]

    def _field(self, name: str) -> list[tuple[int, str]]:
        if not self.has(name):
            raise InputError(f"{self.source}: missing column {name!r} "
                             f"(columns found: {', '.join(self.names)})")
        j = self.names.index(name)
        return [(line, row[j]) for line, row in zip(self.lines, self.rows, strict=True)]

    def numbers(self, name: str, *, lo: float | None = None, hi: float | None = None,
                nonzero: bool = False, unit: str = "") -> Array:
        """Column ``name`` as finite floats in ``[lo, hi]``.

        Default bounds ``-+LIMITS[unit]`` (:data:`LIMITS`), else unbounded.
        """
        limit = LIMITS.get(unit, math.inf)
        bounded = lo is not None or hi is not None
        lo = -limit if lo is None else lo
        hi = limit if hi is None else hi
        u = f" {unit}" if unit else ""
        rule = f">= {lo:g}{u} and <= {hi:g}{u}" if bounded else f"within +-{limit:g}{u}"
        out = np.empty(len(self.rows))
        for i, (line, text) in enumerate(self._field(name)):
            where = f"{self.source}: line {line}, column {name!r}"
            try:
                value = float(text)
            except ValueError:
                raise InputError(f"{where}: must be a number, got {text!r}") from None
            if not math.isfinite(value):
                raise InputError(f"{where}: must be a finite number, got {text!r}")
            if not lo <= value <= hi:
                raise InputError(f"{where}: must be {rule}, got {text!r}")
            if nonzero and value == 0.0:
                raise InputError(f"{where}: must not be 0, got {text!r}")
            out[i] = value
        return out

    def words(self, name: str, choices: Sequence[str]) -> list[str]:
        """Column ``name`` as words from ``choices``."""
        out = []
        for line, text in self._field(name):
            if text not in choices:
                raise InputError(f"{self.source}: line {line}, column {name!r}: must be one "
                                 f"of {', '.join(choices)}, got {text!r}")
            out.append(text)
        return out

    def times(self, interval: tuple[float, float] | None = None) -> Array:
        """Column ``t`` [s]: finite and strictly increasing.

        Parameters
        ----------
        interval : (float, float), optional
            The least and the largest sample interval [s] allowed.
        """
        t = self.numbers("t", unit="s")
        dt = np.diff(t)
        j = self.names.index("t")
        bad = np.flatnonzero(dt <= 0.0)
        if bad.size:
            i = int(bad[0]) + 1
            raise InputError(f"{self.source}: line {self.lines[i]}, column 't': time must "
                             f"increase strictly, got {self.rows[i][j]} s after "
                             f"{self.rows[i - 1][j]} s")
        if interval is not None:
            slack = 1e-9                   # times written in decimal: 0.4 - 0.3 > 0.1
            bad = np.flatnonzero((dt < interval[0] * (1.0 - slack)) |
                                 (dt > interval[1] * (1.0 + slack)))
            if bad.size:
                i = int(bad[0]) + 1
                raise InputError(
                    f"{self.source}: line {self.lines[i]}, column 't': the sample interval "
                    f"must be >= {interval[0]:g} s and <= {interval[1]:g} s (a board's "
                    f"loop), got {dt[i - 1]:.3g} s ({self.rows[i][j]} s after "
                    f"{self.rows[i - 1][j]} s)")
        return t

    def window(self, start: float | None, stop: float | None) -> Table:
        """The rows with ``start <= t <= stop`` (``t`` validated first)."""
        if start is None and stop is None:
            return self
        t = self.times()
        keep = (t >= (-math.inf if start is None else start)) & (
            t <= (math.inf if stop is None else stop))
        idx = np.flatnonzero(keep)
        if idx.size == 0 and t.size:
            bounds = " and ".join(f"{name} = {value!r} s" for name, value in
                                  (("start", start), ("stop", stop)) if value is not None)
            raise InputError(f"{self.source}: no sample has start <= t <= stop ({bounds}; "
                             f"the log's t runs from {float(t.min())!r} to "
                             f"{float(t.max())!r} s)")
        return Table(self.source, self.names, tuple(self.rows[i] for i in idx),
                     tuple(self.lines[i] for i in idx))

    def require_rows(self, n: int, what: str = "data rows") -> None:
        """At least ``n`` rows, else an error."""
        if len(self.rows) < n:
            raise InputError(f"{self.source}: too few {what}: need >= {n}, "
                             f"got {len(self.rows)}")


def parse_table(text: str, source: str = "<csv>") -> Table:
    """Parse CSV text into a :class:`Table`, checking its shape.

    Parameters
    ----------
    text : str
        The file's content.
    source : str
        Name for messages.

    Examples
    --------
    >>> tab = parse_table("# a comment\\nt,omega\\n1,259.2\\n")
    >>> tab.names, tab.rows, tab.lines
    (('t', 'omega'), (('1', '259.2'),), (3,))
    """
    if "\x00" in text:                       # valid UTF-8 can still be a binary file
        raise InputError(f"{source}: holds NUL characters (at character {text.index(chr(0))})"
                         ": a binary file, not a CSV log")
    numbered = [(i + 1, line) for i, line in enumerate(text.splitlines())
                if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputError(f"{source}: no header row (the file has no data)")
    reader = csv.reader(io.StringIO("\n".join(line for _, line in numbered)))
    parsed = [[f.strip() for f in row] for row in reader]
    if len(parsed) != len(numbered):      # a quoted field spanning lines
        raise InputError(f"{source}: fields must not span lines")
    (_, _), *body = numbered
    names = tuple(parsed[0])
    for name in names:
        if not name:
            raise InputError(f"{source}: line {numbered[0][0]}: empty column name in the "
                             f"header {', '.join(names)!r}")
        if names.count(name) > 1:
            raise InputError(f"{source}: line {numbered[0][0]}: column {name!r} appears "
                             "more than once")
    rows, lines = [], []
    for (line, _), fields in zip(body, parsed[1:], strict=True):
        if len(fields) != len(names):
            raise InputError(f"{source}: line {line}: expected {len(names)} fields "
                             f"({', '.join(names)}), got {len(fields)}")
        rows.append(tuple(fields))
        lines.append(line)
    return Table(source, names, tuple(rows), tuple(lines))


def read_table(path: str | Path) -> Table:
    """Read and parse a CSV file.

    A missing, unreadable, oversized or non-UTF-8 file raises
    :class:`~pendolo.errors.InputError` (:func:`pendolo.io.read_text`).
    """
    from pendolo.io import read_text

    text = read_text(path, what="CSV file")
    return parse_table(text, str(path))


def _table(source: str | Path | Table) -> Table:
    return source if isinstance(source, Table) else read_table(source)


@dataclass(frozen=True)
class SpeedLog:
    """Steady-state motor speeds at a known voltage (ch. 9)."""

    t: Array
    """Sample times [s]."""
    omega: Array
    """Rotor speed [rad/s]."""
    V_a: Array
    """Armature voltage [V] of each sample."""
    voltage_column: bool
    """Whether ``V_a`` came from the log (else from the voltage option)."""


def read_speed_log(source: str | Path | Table, *, voltage: float | None = None,
                   start: float | None = None, stop: float | None = None) -> SpeedLog:
    """Read a motor log of steady-state speeds.

    Columns ``t``, ``omega`` or ``rev_per_s``, and ``V_a`` unless ``voltage`` is given.

    Parameters
    ----------
    source : str, Path or Table
        The CSV file (or an already parsed table).
    voltage : float, optional
        The armature voltage [V] of every sample, when the log has no ``V_a`` column.
    start, stop : float, optional
        Use only the samples with ``start <= t <= stop`` [s] (e.g. to drop the spin-up).
    """
    tab = _table(source).window(start, stop)
    tab.require_rows(MIN_SPEED_ROWS)
    t = tab.times()
    col = tab.one_of("omega", "rev_per_s")
    unit = "rad/s" if col == "omega" else "rev/s"
    speed = tab.numbers(col, nonzero=True, unit=unit)
    omega = speed if col == "omega" else 2.0 * math.pi * speed
    if tab.has("V_a") and voltage is not None:
        raise InputError(f"{tab.source}: give the armature voltage either as the column "
                         f"'V_a' or as the voltage option (--voltage {voltage:g}), not both")
    if tab.has("V_a"):
        V_a = tab.numbers("V_a", nonzero=True, unit="V")
    elif voltage is None:
        raise InputError(f"{tab.source}: missing the armature voltage: give a column 'V_a' "
                         f"[V] or the voltage option (--voltage V)")
    else:
        if not (math.isfinite(voltage) and 0.0 < abs(voltage) <= MAX_VOLTAGE):
            raise InputError(f"the voltage option (--voltage) must be nonzero with |V| <= "
                             f"{MAX_VOLTAGE:g} V, got {voltage!r}")
        V_a = np.full(len(tab), float(voltage))
    for i in range(len(tab)):
        V, w, text = float(V_a[i]), float(omega[i]), tab.rows[i][tab.names.index(col)]
        where = f"{tab.source}: line {tab.lines[i]}, column {col!r}"
        if V * w < 0.0:
            raise InputError(f"{where}: the speed must have the sign of V_a = {V:g} V, got "
                             f"{text!r}")
        if abs(V) > MAX_RATIO * abs(w):
            least = abs(V) / MAX_RATIO / (1.0 if col == "omega" else 2.0 * math.pi)
            raise InputError(f"{where}: the speed must be >= |V_a| / ({MAX_RATIO:g} V s/rad) "
                             f"= {least:.3g} {unit} at V_a = {V:g} V (no motor constant <= "
                             f"{K_MAX:g} V s/rad, the range of motor.K, turns slower), got "
                             f"{text!r}")
    return SpeedLog(t, omega, V_a, tab.has("V_a"))


@dataclass(frozen=True)
class CoastLog:
    """A coast-down: cart positions, and the rod's angle if logged."""

    t: Array
    """Sample times [s]."""
    x: Array
    """Cart position [m] (any zero)."""
    theta: Array | None
    """Rod angle [rad] from the log's own zero (``phi_ticks``), or None."""


def read_coast_log(source: str | Path | Table, sensors: SensorParams, *,
                   start: float | None = None, stop: float | None = None) -> CoastLog:
    """Read a coast-down log.

    Columns ``t``, ``x`` or ``x_ticks``, and optionally ``phi_ticks``.

    Parameters
    ----------
    source : str, Path or Table
    sensors : SensorParams
        The encoder scales (``x_ticks`` to m, ``phi_ticks`` to rad).
    start, stop : float, optional
        Use only the samples with ``start <= t <= stop`` [s]: the coasting part.
    """
    tab = _table(source).window(start, stop)
    tab.require_rows(MIN_COAST_ROWS)
    t = tab.times()
    col = tab.one_of("x", "x_ticks")
    if col == "x":
        x = tab.numbers("x", unit="m")
    else:
        x = tab.numbers("x_ticks", unit="ticks") / sensors.ticks_per_m
    theta = (tab.numbers("phi_ticks", unit="ticks") / sensors.ticks_per_rad
             if tab.has("phi_ticks") else None)
    return CoastLog(t, x, theta)


@dataclass(frozen=True)
class RigLog:
    """An open-loop run of the rig as the board logs it."""

    t: Array
    """Sample times [s]."""
    duty: Array
    """PWM duty in [-1, 1], held from ``t[k]`` to ``t[k+1]``."""
    coast: NDArray[np.bool_]
    """Whether the bridge was disabled from ``t[k]`` to ``t[k+1]``."""
    x_ticks: Array
    """Cart encoder count [ticks], any zero."""
    phi_ticks: Array
    """Rod encoder count [ticks], any zero."""
    source: str = "<log>"
    """File name, for messages."""

    def __post_init__(self) -> None:
        n = self.t.shape
        for name in ("duty", "coast", "x_ticks", "phi_ticks"):
            if np.shape(getattr(self, name)) != n:
                raise ValueError(f"{name} must have the shape of t, {n}, "
                                 f"got {np.shape(getattr(self, name))}")

    def __len__(self) -> int:
        return int(self.t.size)


def read_rig_log(source: str | Path | Table) -> RigLog:
    """Read a rig log.

    Columns ``t``, ``duty``, ``x_ticks``, ``phi_ticks`` and optionally ``bridge``.
    """
    tab = _table(source)
    tab.require_rows(MIN_RIG_ROWS)
    t = tab.times(interval=(MIN_RIG_INTERVAL, MAX_RIG_INTERVAL))
    duty = tab.numbers("duty", lo=-1.0, hi=1.0)
    if tab.has("bridge"):
        coast = np.array([w == "coast" for w in tab.words("bridge", BRIDGE_VALUES)])
    else:
        coast = np.zeros(len(tab), dtype=bool)
    return RigLog(t, duty, coast, tab.numbers("x_ticks", unit="ticks"),
                  tab.numbers("phi_ticks", unit="ticks"), tab.source)


def format_csv(columns: Mapping[str, Sequence[object]], *,
               comments: Sequence[str] = ()) -> str:
    """CSV text of equal-length columns, after ``# `` comment lines.

    Floats are written with 10 significant digits, integers and words as they are.

    Examples
    --------
    >>> print(format_csv({"t": [0.0, 0.01], "x_ticks": [0, 3]}, comments=["demo"]), end="")
    # demo
    t,x_ticks
    0,0
    0.01,3
    """
    names = list(columns)
    n = {len(v) for v in columns.values()}
    if len(n) > 1:
        raise ValueError(f"columns must have equal lengths, got {sorted(n)}")

    def cell(v: object) -> str:
        if isinstance(v, float | np.floating):
            return f"{float(v):.10g}"
        if isinstance(v, np.integer):
            return str(int(v))
        return str(v)

    out = [f"# {c}" for c in comments]
    out.append(",".join(names))
    out.extend(",".join(cell(columns[k][i]) for k in names) for i in range(n.pop() if n else 0))
    return "\n".join(out) + "\n"
