"""The sampled-data simulator: the board's controller in the loop with the rig."""

from pendolo.sim.engine import simulate
from pendolo.sim.sampled import SampledRig, StepInfo
from pendolo.sim.scenarios import Scenario, parse_scenario
from pendolo.sim.trajectory import Event, Metrics, Trajectory, settling_time

__all__ = ["Event", "Metrics", "SampledRig", "Scenario", "StepInfo", "Trajectory",
           "parse_scenario", "settling_time", "simulate"]
