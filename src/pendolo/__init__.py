"""pendolo: the linear inverted pendulum on a rail, from the thesis to the board.

The public names are re-exported here and loaded on first use, so that importing the
package (and so ``pendolo --help``) does not pay for numpy, scipy or python-control.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

# The project's matrices are 4x4 to 8x8, which OpenBLAS's threads never speed up; on a
# small machine those threads, spinning after each call, take a core from the compiled
# simulators (seen in profiles of pendolo compare). A setting of the user's own wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    "CartPoleParams": "pendolo.params",
    "MotorParams": "pendolo.params",
    "SensorParams": "pendolo.params",
    "TimingParams": "pendolo.params",
    "RigParams": "pendolo.params",
    "ParameterError": "pendolo.params",
    "preset": "pendolo.params",
    "load_params": "pendolo.params",
    "dynamics": "pendolo.physics.cartpole",
    "energy": "pendolo.physics.cartpole",
    "tap": "pendolo.physics.cartpole",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'pendolo' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
