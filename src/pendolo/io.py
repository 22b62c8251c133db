"""Plain output helpers the library and the command line share: JSON values, safe writes."""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Any

from pendolo.errors import InputError

__all__ = ["to_jsonable", "write_atomic"]


def to_jsonable(obj: Any) -> Any:
    """Convert numpy values and complex numbers (as ``[re, im]``) to plain JSON types."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, complex | np.complexfloating):
        return [to_jsonable(float(obj.real)), to_jsonable(float(obj.imag))]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj


def write_atomic(path: str | Path, data: bytes | str) -> Path:
    """Write a file all at once: a temporary file beside it, then a rename.

    A failure leaves any earlier file untouched and no partial file behind.
    """
    path = Path(path)
    if not path.parent.exists():
        raise InputError(f"output directory {str(path.parent)!r} does not exist")
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.chmod(tmp, 0o666 & ~_umask())        # mkstemp makes 0600; a file is for reading
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
