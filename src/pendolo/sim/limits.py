"""The limits of a run: sample period, length, memory, noise and seed, checked up front."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pendolo.errors import InputError
from pendolo.params import T_S_MAX, T_S_MIN

__all__ = ["BYTES_PER_SAMPLE", "MAX_NOISE", "MAX_SAMPLES", "MAX_SEED", "check_run"]


MAX_SAMPLES = 2_000_000
"""Most samples one run may take after the release: about 0.9 GB of memory at
:data:`BYTES_PER_SAMPLE`, and about 100 s at some 20,000 samples per second."""

BYTES_PER_SAMPLE = 450
"""Peak memory of a run per sample [bytes], measured with tracemalloc (about 410 for a
20,000-sample run: the recorded rows and modes, then the Trajectory's arrays)."""

MAX_NOISE = 100.0
"""Largest encoder edge jitter [ticks, standard deviation]."""

MAX_SEED = 2**32
"""Seeds are integers in [0, 2**32)."""


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InputError(f"{name} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return number


def check_run(*, T_s: Any, duration: Any, seed: Any = 0, noise: Any = 0.0,
              miss_probability: Any = 0.0,
              names: dict[str, str] | None = None) -> tuple[float, float]:
    """Check the timing, length, noise and seed of a run before any work.

    The rules: ``T_S_MIN <= T_s <= T_S_MAX`` (0.1 ms to 100 ms); ``duration >= T_s``
    and at most :data:`MAX_SAMPLES` samples (``duration / T_s``), the memory that would
    need being said in the message; ``0 <= noise <= MAX_NOISE`` ticks;
    ``0 <= miss_probability < 1``; ``seed`` an integer in ``[0, 2**32)`` (or a numpy
    Generator).

    Parameters
    ----------
    names : dict, optional
        How the messages call each argument (``{"T_s": "--ts"}``); default its own name.

    Returns
    -------
    (float, float)
        ``T_s`` and the duration the run covers: ``duration`` rounded down to a whole
        number of samples, so that the last sample is at or before it.
    """
    name = {"T_s": "T_s", "duration": "duration", "seed": "seed", "noise": "noise",
            "miss_probability": "miss_probability", **(names or {})}
    T = _number(name["T_s"], T_s)
    if not T_S_MIN <= T <= T_S_MAX:
        raise InputError(f"{name['T_s']} must be >= {T_S_MIN:g} s and <= {T_S_MAX:g} s, "
                         f"got {T_s!r}")
    d = _number(name["duration"], duration)
    if not d >= T * (1.0 - 1e-9):
        raise InputError(f"{name['duration']} must be >= the sample period T_s = {T:g} s, "
                         f"got {duration!r}")
    if d > MAX_SAMPLES * T_S_MAX:
        raise InputError(f"{name['duration']} must be <= {MAX_SAMPLES * T_S_MAX:g} s "
                         f"({MAX_SAMPLES} samples of at most {T_S_MAX:g} s), got {duration!r}")
    n = math.floor(d / T + 1e-9)
    if n > MAX_SAMPLES:
        need = (n + 1) * BYTES_PER_SAMPLE
        raise InputError(f"{name['duration']} {d:g} s at T_s = {T:g} s is {n} samples, about "
                         f"{need / 1e9:.2g} GB of memory; at most {MAX_SAMPLES} samples "
                         f"({MAX_SAMPLES * T:g} s at this T_s)")
    if abs(n * T - d) > 1e-9 * max(1.0, d):
        d = n * T
    jitter = _number(name["noise"], noise)
    if not 0.0 <= jitter <= MAX_NOISE:
        raise InputError(f"{name['noise']} must be >= 0 ticks and <= {MAX_NOISE:g} ticks, "
                         f"got {noise!r}")
    miss = _number(name["miss_probability"], miss_probability)
    if not 0.0 <= miss < 1.0:
        raise InputError(f"{name['miss_probability']} must be >= 0 and < 1, "
                         f"got {miss_probability!r}")
    integer = isinstance(seed, int | np.integer) and not isinstance(seed, bool)
    if not isinstance(seed, np.random.Generator) and not (integer and 0 <= seed < MAX_SEED):
        raise InputError(f"{name['seed']} must be an integer >= 0 and < 2**32, got {seed!r}")
    return T, d
