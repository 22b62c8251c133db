"""The board-side controllers under real MicroPython: same files, bit-identical outputs."""

from __future__ import annotations

import ast
import subprocess
from pathlib import Path

import pytest

from .mp_harness import BOARD_FILES, PACKAGE, run_micropython, same_under_both

HERE = Path(__file__).resolve().parent
SCENARIOS = HERE / "mp_scenarios.py"

# What the board's files may import: MicroPython has these (and relative imports of each other).
ALLOWED_IMPORTS = {"math", "sys"}


def test_same_outputs_as_cpython_to_the_last_bit(node: str, tmp_path: Path) -> None:
    # mp_scenarios.py drives the PID (each scaling, limits, modes, set_*), the cascade on a
    # toy plant and the supervisor, printing every float as its 8 bytes in hex.
    lines = same_under_both(node, SCENARIOS, tmp_path)
    assert lines[-1] == "done" and len(lines) > 2000


def test_board_package_imports_without_gains(node: str, tmp_path: Path) -> None:
    script = tmp_path / "imports.py"
    script.write_text(
        "import sys\n"
        "import pendolo.controllers as c\n"
        "print(sys.implementation.name, c.PID.__name__, c.CascadeController.__name__,"
        " c.Measurement.__name__, hasattr(c, 'GainSet'))\n", encoding="utf-8")
    done = run_micropython(node, script, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["micropython", "PID", "CascadeController", "Measurement",
                                   "False"]


def test_micropython_facts_the_board_files_rely_on(node: str, tmp_path: Path) -> None:
    # docs/controllers.md lists what MicroPython lacks; these are the facts behind it.
    script = tmp_path / "facts.py"
    script.write_text(
        "import math\n"
        "try:\n"
        "    exec('from __future__ import annotations')\n"
        "    print('future yes')\n"
        "except ImportError:\n"
        "    print('future no')\n"
        "print('isinstance(True, int)', isinstance(True, int))\n"
        "print('isfinite', hasattr(math, 'isfinite'))\n"
        "def f(a: int, *, b: 'Unknown' = 1) -> float:\n"
        "    return a + b\n"
        "print('annotations+kwonly', f(1, b=2))\n"
        "print('percent %r %.1f %g' % (0.5, 166.66666666666666, 30.0))\n"
        "print('%.17g' % 0.1)\n", encoding="utf-8")
    done = run_micropython(node, script, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        "future no",                     # no __future__ module
        "isinstance(True, int) False",   # bool is not an int subclass
        "isfinite True",
        "annotations+kwonly 3",          # annotations are parsed, not evaluated
        "percent 0.5 166.7 30",
        "0.1",                           # CPython: 0.10000000000000001; hence the hex
    ]


@pytest.mark.parametrize("name", BOARD_FILES)
def test_board_files_compile_with_mpy_cross(name: str, tmp_path: Path) -> None:
    try:
        import mpy_cross
    except ImportError:
        pytest.fail("mpy-cross is needed: pip install mpy-cross (pendolo's test extra)",
                    pytrace=False)
    out = tmp_path / (Path(name).stem + ".mpy")
    proc = mpy_cross.run(str(PACKAGE / name), "-o", str(out),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err.decode()
    assert out.stat().st_size > 0


@pytest.mark.parametrize("name", BOARD_FILES)
def test_board_files_use_only_what_micropython_has(name: str) -> None:
    tree = ast.parse((PACKAGE / name).read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            assert {a.name for a in node.names} <= ALLOWED_IMPORTS, ast.dump(node)
        elif isinstance(node, ast.ImportFrom):
            # relative imports of the board files; gains and build only behind the
            # MicroPython guard
            assert node.level == 1, ast.dump(node)
            assert node.module in {m.removesuffix(".py") for m in BOARD_FILES} | {
                "gains", "build"}, node.module
        elif isinstance(node, ast.JoinedStr):
            pytest.fail(f"{name}:{node.lineno}: f-string (a MicroPython build option)")
        elif isinstance(node, ast.Name):
            assert node.id not in {"dataclass", "np", "numpy", "typing"}, node.id
