"""One mistake at the command line, as the bad-input corpus runs it.

``test_bad_inputs.py`` runs every case it lists and every ``CASES`` list of a module
``tests/cli/cases_*.py``: a command added later brings its mistakes in a module of its own.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

CORPUS = Path(__file__).parent / "bad_inputs"


@dataclass(frozen=True)
class Case:
    """One mistake: the arguments, the files it needs, what the error line must say."""

    argv: tuple[str, ...]
    expect: tuple[str, ...] = ()
    files: Mapping[str, bytes | str] = field(default_factory=dict)
    dirs: tuple[str, ...] = ()
    fifos: tuple[str, ...] = ()

    @property
    def id(self) -> str:
        return " ".join(self.argv)[:90]


def case(*argv: str, expect: str | tuple[str, ...] = (),
         files: Mapping[str, bytes | str] | None = None, dirs: tuple[str, ...] = (),
         fifos: tuple[str, ...] = ()) -> Case:
    return Case(tuple(argv), (expect,) if isinstance(expect, str) else expect, files or {},
                dirs, fifos)


def corpus(name: str) -> bytes:
    return (CORPUS / name).read_bytes()
