"""Every module's docstring examples run, and print what they say.

One test per module under ``src/pendolo`` (but ``pendolo.__main__``, which runs the
command line when imported): its examples run with :mod:`doctest`, in a copy of the
module's namespace, under the suite's warning filter (a warning is a failure, as in every
other test). A second test checks that doctest sees every ``>>>`` prompt written in the
module's file, so that no example is silently left out (one in a comment, or in the
docstring of an object doctest does not visit, such as a compiled function).
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "pendolo"

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _modules() -> dict[str, Path]:
    mods = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = ["pendolo", *path.relative_to(SRC).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts[-1] != "__main__":
            mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def _doctests(name: str) -> list[doctest.DocTest]:
    module = importlib.import_module(name)
    return doctest.DocTestFinder(exclude_empty=True).find(module, name)


def _prompts(path: Path) -> int:
    """The ``>>>`` prompts in a file: lines that start with one."""
    return sum(line.lstrip().startswith(">>>")
               for line in path.read_text(encoding="utf-8").splitlines())


@pytest.mark.parametrize("name", sorted(MODULES))
def test_the_examples_are_right(name: str) -> None:
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report: list[str] = []
    for test in _doctests(name):
        runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_doctest_sees_every_example(name: str) -> None:
    seen = sum(len(test.examples) for test in _doctests(name))
    assert seen == _prompts(MODULES[name])


def test_the_suite_sees_a_known_example() -> None:
    assert any(t.name == "pendolo.design.nyquist.nyquist_analysis"
               for t in _doctests("pendolo.design.nyquist"))
