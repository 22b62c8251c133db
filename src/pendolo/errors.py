"""The package's own exceptions; each subclasses the built-in a caller would expect."""

from __future__ import annotations

__all__ = ["InputError", "ParameterError", "SimulationError"]


class InputError(ValueError):
    """Bad input from a user: a file, an option or a value that pendolo cannot accept.

    The message is one line naming the field, the rule and the value; the command line
    prints it and exits with status 2.
    """


class ParameterError(InputError):
    """A parameter value, key or file that pendolo cannot accept."""


class SimulationError(RuntimeError):
    """A simulation that went numerically wrong (non-finite state), with when and where."""
