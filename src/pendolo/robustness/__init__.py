"""Which controller, how robust: comparisons over random rigs, regions of attraction.

Sweeps of the closed loop over rigs known to a tolerance (:mod:`~pendolo.robustness.rigs`),
run on the batch simulator in this process or, past one machine, on a Dask cluster
(docs/robustness.md).
"""

from pendolo.robustness.rigs import SPREAD_FIELDS, random_rigs, supply_energy

__all__ = ["SPREAD_FIELDS", "random_rigs", "supply_energy"]
