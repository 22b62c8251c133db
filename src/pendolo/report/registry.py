"""The report's sections, in the order of the thesis' chapters.

The list the builder runs (:func:`pendolo.report.builder.build_report`). A section module
imports :mod:`pendolo.report.context` (the types) and never the builder; the builder
imports this list and never a section module, so neither imports the other.

Adding a section is writing one function ``section(ctx) -> Section`` (in one of the
modules of :mod:`pendolo.report.sections` or a new one) and one line in
:data:`SECTIONS`; see docs/report.md.

Examples
--------
>>> SECTIONS[0].__name__, SECTIONS[-1].__name__
('parameters_section', 'commands_section')
"""

from __future__ import annotations

from pendolo.report.context import SectionFunction
from pendolo.report.sections.closing import commands_section, errata_section
from pendolo.report.sections.mass import mass_section
from pendolo.report.sections.model import equations_section, equilibria_section, linear_section
from pendolo.report.sections.nyquist import nyquist_section
from pendolo.report.sections.plant import rig_section
from pendolo.report.sections.responses import (
    closed_loop_section,
    filmstrip_section,
    open_loop_section,
)
from pendolo.report.sections.rig import parameters_section
from pendolo.report.sections.robustness import robustness_section
from pendolo.report.sections.state_feedback import state_feedback_section
from pendolo.report.sections.swingup import swingup_section
from pendolo.report.sections.tuning import investigation_section, tuning_section

__all__ = ["PENDING", "SECTIONS"]

SECTIONS: list[SectionFunction] = [
    parameters_section,      # ch. 1, 5, 9, 11, 16
    equations_section,       # ch. 6
    equilibria_section,      # ch. 6
    linear_section,          # ch. 6, 12
    rig_section,             # ch. 7-10, 12-13, 15: L_Phi and L_X
    open_loop_section,       # ch. 12
    nyquist_section,         # ch. 13-15: every gain preset, in s and in z
    closed_loop_section,     # ch. 15, 18; every gain preset
    filmstrip_section,       # ch. 15, 20
    investigation_section,   # ch. 15, 18: the readings of the printed gains
    tuning_section,          # the autotuner's gains on the seven rigs, plain, delayed, jittered
    state_feedback_section,  # ch. 19, 21: the LQG beside the cascades
    swingup_section,         # ch. 17, 19: swing-up from hanging, the catch, the LQG
    robustness_section,      # ch. 18: every controller on random rigs, regions of attraction
    mass_section,            # ch. 15
    errata_section,
    commands_section,        # last: it lists the commands of all the others
]
"""The sections of the report, in order."""

PENDING: tuple[str, ...] = ()
"""What the report will add as the modules it needs arrive (named in its header)."""
