"""Fixtures of the hardware tests: the MicroPython interpreter, installed once."""

from __future__ import annotations

import pytest

from .mp_board import ensure_micropython


@pytest.fixture(scope="session")
def node() -> str:
    """Path of ``node`` with the MicroPython npm package installed (``npm ci`` if missing)."""
    return ensure_micropython()
