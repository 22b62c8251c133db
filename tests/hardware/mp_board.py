"""Run scripts under MicroPython with the board's whole image importable.

The image is what ``make firmware`` puts on the board (:mod:`pendolo.hardware.image`):
the controllers' and the hardware layer's board files under ``/lib/pendolo``, and
``firmware/``'s files at the top. The interpreter and its runner are the controllers'
(tests/controllers/mp_harness.py), loaded from their file.
"""

from __future__ import annotations

import importlib.util
import subprocess
from pathlib import Path

from pendolo.hardware.image import BOARD_FILES, PACKAGE

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location(
    "pendolo_tests_mp_harness", HERE.parent / "controllers" / "mp_harness.py")
assert _spec is not None and _spec.loader is not None
harness = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(harness)
ensure_micropython = harness.ensure_micropython

__all__ = ["ensure_micropython", "run_board_micropython"]


def _puts(tmp_path: Path, extra: dict[str, Path]) -> list[str]:
    stub = tmp_path / "pendolo__init__.py"
    stub.write_text('"""pendolo on the board."""\n', encoding="utf-8")
    files = {"/lib/pendolo/__init__.py": stub}
    for sub, names in BOARD_FILES.items():
        for name in names:
            files[f"/lib/pendolo/{sub}/{name}"] = PACKAGE / sub / name
    files.update(extra)
    args = []
    for target, source in files.items():
        args += ["--put", f"{source}={target}"]
    return args


def run_board_micropython(node: str, script: Path, tmp_path: Path,
                          extra: dict[str, Path] | None = None
                          ) -> subprocess.CompletedProcess[str]:
    """Run ``script`` under MicroPython with the board files (and ``extra``:
    target path -> host file) in its filesystem."""
    cmd = [node, str(harness.RUNNER), *_puts(tmp_path, extra or {}), str(script)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)

