"""The package's own exceptions; each subclasses the built-in a caller would expect."""

from __future__ import annotations

__all__ = ["InputError", "ParameterError", "SimulationError", "first_non_finite", "shown"]


class InputError(ValueError):
    """Bad input from a user: a file, an option or a value that pendolo cannot accept.

    The message is one line naming the field, the rule and the value; the command line
    prints it and exits with status 2.
    """


class ParameterError(InputError):
    """A parameter value, key or file that pendolo cannot accept."""


class SimulationError(RuntimeError):
    """A simulation that went numerically wrong (non-finite state), with when and where."""


def shown(value: object, limit: int = 60) -> str:
    """``repr(value)`` for a one-line message, cut to about ``limit`` characters.

    Examples
    --------
    >>> shown(10**100, limit=20)
    '10000000000000000000... (101 characters)'
    """
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def first_non_finite(values: object) -> float | None:
    """The first NaN or infinity among ``values`` (numbers of any shape), as a plain float
    for a message; None when all are finite.

    >>> first_non_finite([[1.0, float("inf")], [float("nan"), 2.0]])
    inf
    """
    import numpy as np

    flat = np.asarray(values, dtype=float).ravel()
    # a NaN or an infinity makes the sum one too: one pass for the usual case (a sum that
    # overflows only sends it the long way)
    with np.errstate(over="ignore", invalid="ignore"):
        if np.isfinite(np.add.reduce(flat)):
            return None
    bad = flat[~np.isfinite(flat)]
    return float(bad[0]) if bad.size else None
