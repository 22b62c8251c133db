"""The report's sections: one function ``section(ctx) -> Section`` each.

Grouped by subject in the modules below and re-exported here; their order in the report
is :data:`pendolo.report.registry.SECTIONS` (docs/report.md). A section module imports
:mod:`pendolo.report.context`, :mod:`pendolo.report.html` and
:mod:`pendolo.report.results`, never the builder or the registry.
"""

from __future__ import annotations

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
from pendolo.report.sections.tuning import investigation_section, tuning_section

__all__ = [
    "closed_loop_section",
    "commands_section",
    "equations_section",
    "equilibria_section",
    "errata_section",
    "filmstrip_section",
    "investigation_section",
    "linear_section",
    "mass_section",
    "nyquist_section",
    "open_loop_section",
    "parameters_section",
    "rig_section",
    "tuning_section",
]
