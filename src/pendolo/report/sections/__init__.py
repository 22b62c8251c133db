"""The report's sections, in the order of the thesis' chapters.

Adding a section is writing one function ``section(ctx) -> Section`` (in one of these
modules or a new one) and one line in :data:`SECTIONS`; see docs/report.md.
"""

from __future__ import annotations

from pendolo.report.builder import SectionFunction
from pendolo.report.sections.closing import commands_section, errata_section
from pendolo.report.sections.mass import mass_section
from pendolo.report.sections.model import equations_section, equilibria_section, linear_section
from pendolo.report.sections.plant import rig_section
from pendolo.report.sections.responses import (
    closed_loop_section,
    filmstrip_section,
    open_loop_section,
)
from pendolo.report.sections.rig import parameters_section

__all__ = [
    "PENDING",
    "SECTIONS",
    "closed_loop_section",
    "commands_section",
    "equations_section",
    "equilibria_section",
    "errata_section",
    "filmstrip_section",
    "linear_section",
    "mass_section",
    "open_loop_section",
    "parameters_section",
    "rig_section",
]

SECTIONS: list[SectionFunction] = [
    parameters_section,      # ch. 1, 5, 9, 11, 16
    equations_section,       # ch. 6
    equilibria_section,      # ch. 6
    linear_section,          # ch. 6, 12
    rig_section,             # ch. 7-10, 12-13
    open_loop_section,       # ch. 12
    # the loop functions L_Phi, L_X and Nyquist (ch. 13-15) go here (pendolo.design.loops)
    closed_loop_section,     # ch. 15, 18; every gain preset
    filmstrip_section,       # ch. 15, 20
    # tuning and the investigation of the gain readings (SPEC §6) go here
    mass_section,            # ch. 15
    errata_section,
    commands_section,        # last: it lists the commands of all the others
]
"""The sections of the report, in order."""

PENDING: tuple[str, ...] = (
    "the loop functions L_Phi and L_X with their Nyquist plots (ch. 13-15)",
    "the tuning of the two loops",
    "the investigation of how the printed gains are scaled by the sample period (SPEC §6)",
)
"""What the report will add as the modules it needs arrive (named in its header)."""
