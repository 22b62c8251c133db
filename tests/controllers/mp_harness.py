"""Run the board-side controllers under real MicroPython (WebAssembly, in Node.js).

The npm package ``@micropython/micropython-webassembly-pyscript`` (pinned by
``tools/micropython/package-lock.json``) is installed on first use with ``npm ci``; Node.js
and npm must be on PATH. A missing tool fails the test with the command that fixes it:
the board-side files are only known to run on the board if this runs.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
TOOLS = REPO / "tools" / "micropython"
RUNNER = TOOLS / "run.mjs"
ENTRY = (TOOLS / "node_modules" / "@micropython" / "micropython-webassembly-pyscript"
         / "micropython.mjs")
PACKAGE = REPO / "src" / "pendolo" / "controllers"
BOARD_FILES = ("__init__.py", "base.py", "supervisor.py", "pid.py", "cascade.py", "lqg.py",
               "policy.py", "swingup.py")
"""What the board gets of ``pendolo.controllers`` (``gains.py`` is CPython-only)."""

__all__ = ["BOARD_FILES", "PACKAGE", "ensure_micropython", "run_cpython", "run_micropython",
           "same_under_both"]


def ensure_micropython() -> str:
    """Install the MicroPython npm package if needed; return the path of ``node``."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if node is None or npm is None:
        pytest.fail("the MicroPython tests need Node.js (>= 18) and npm on PATH: install them"
                    " (e.g. apt-get install nodejs npm); they run the board-side controllers"
                    " under real MicroPython", pytrace=False)
    if not ENTRY.exists():
        cmd = [npm, "ci", "--prefix", str(TOOLS), "--no-audit", "--no-fund"]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=900, check=False)
        if done.returncode != 0 or not ENTRY.exists():
            pytest.fail(f"{' '.join(cmd)} failed (status {done.returncode}):\n"
                        f"{done.stdout}{done.stderr}", pytrace=False)
    return node


def _puts(tmp_path: Path) -> list[str]:
    """``--put`` arguments: the board files in ``/lib/pendolo/controllers``, a stub parent."""
    stub = tmp_path / "pendolo__init__.py"
    stub.write_text('"""pendolo on the board: only the controllers."""\n', encoding="utf-8")
    args = ["--put", f"{stub}=/lib/pendolo/__init__.py",
            "--put", f"{HERE / 'mp_common.py'}=/lib/mp_common.py"]
    for name in BOARD_FILES:
        args += ["--put", f"{PACKAGE / name}=/lib/pendolo/controllers/{name}"]
    return args


def run_micropython(node: str, script: Path, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    """Run ``script`` under MicroPython with the board files importable."""
    cmd = [node, str(RUNNER), *_puts(tmp_path), str(script)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)


def run_cpython(script: Path) -> subprocess.CompletedProcess[str]:
    """Run ``script`` under this CPython, with pendolo from the source tree."""
    path = os.pathsep.join([str(REPO / "src"), str(HERE)])      # and mp_common.py
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=300, check=False, cwd=REPO,
                          env=dict(os.environ, PYTHONPATH=path))


def same_under_both(node: str, script: Path, tmp_path: Path) -> list[str]:
    """Run ``script`` under CPython and MicroPython; fail unless both print the same
    lines; return them."""
    cpy = run_cpython(script)
    assert cpy.returncode == 0, cpy.stderr
    mpy = run_micropython(node, script, tmp_path)
    assert mpy.returncode == 0, f"MicroPython failed:\n{mpy.stderr}"
    a, b = cpy.stdout.splitlines(), mpy.stdout.splitlines()
    if a != b:
        first = next((f"line {k + 1}: CPython {x!r} != MicroPython {y!r}"
                      for k, (x, y) in enumerate(zip(a, b, strict=False)) if x != y),
                     f"lengths differ: CPython {len(a)} lines, MicroPython {len(b)} lines")
        pytest.fail(first, pytrace=False)
    return a
