"""The lab's fixtures: one server per test module, Chromium headless (Debian's package)."""

from __future__ import annotations

import shutil
from collections.abc import Iterator

import pytest

from .labproc import LabProcess


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LabProcess]:
    """``pendolo lab --no-browser --port P`` on a free port, stopped after the module."""
    server = LabProcess(tmp_path_factory.mktemp("lab"))
    yield server
    status = server.stop()
    errors = server.stderr()
    assert status == 0, f"the lab server ended with {status}: {errors}"
    assert "Traceback" not in errors, errors


def chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        pytest.fail("the lab's browser tests need Chromium: apt-get install chromium "
                    "(Debian's package; nothing is downloaded by the tests)")
    return path
