"""Loop design: loop functions, Nyquist verdicts, the reading of the thesis' gains.

``loops``
    the cascade's loop functions (``L_Phi``, the inner loop, ``L_X``, the outer loop) and
    closed-loop poles, in s or in z, for any gains and PID scaling (thesis ch. 13-15);
``nyquist``
    encirclements, the generalised Nyquist criterion of ch. 14, margins, and the document
    of the loops and their verdicts (``pendolo loops --json``, the report);
``zpk``
    loop functions kept as zeros, poles and gain, integrators exact;
``tuning``
    the autotuner behind ``pendolo tune`` and the ``tuned`` gain preset;
``investigate``
    which PID reading and sample period make the printed gains behave as claimed (docs/tuning.md):
    ``pendolo.design.investigate.investigate()`` (the function is not re-exported here, so
    that the name stays the module's).
"""

from pendolo.design.investigate import Investigation
from pendolo.design.loops import (
    CascadeLoops,
    PIDLaw,
    TapResponse,
    cascade_loops,
    cascade_poles,
    pid_law,
    tap_response,
)
from pendolo.design.nyquist import NyquistResult, loop_reports, loops_document, nyquist_analysis
from pendolo.design.tuning import TuningResult, evaluate, lqr_gains, margins, tune
from pendolo.design.zpk import LoopFunction

__all__ = [
    "CascadeLoops",
    "Investigation",
    "LoopFunction",
    "NyquistResult",
    "PIDLaw",
    "TapResponse",
    "TuningResult",
    "cascade_loops",
    "cascade_poles",
    "evaluate",
    "loop_reports",
    "loops_document",
    "lqr_gains",
    "margins",
    "nyquist_analysis",
    "pid_law",
    "tap_response",
    "tune",
]
