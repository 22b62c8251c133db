"""Physics of the rig: the cart-pendulum, the motor and drive, the sensors."""

from pendolo.physics.cartpole import accelerations, dynamics, energy, mass_matrix, tap
from pendolo.physics.layout import RC, RS, STATE_SIZE, pack, pack_many
from pendolo.physics.motor import (
    armature_voltage,
    bridge_voltage,
    effective_cartpole,
    speed_over_voltage,
    steady_state,
    steady_state_speed,
    time_constants,
)
from pendolo.physics.rig import drive_force, rest_state, rig_current, rig_dynamics, rig_tap
from pendolo.physics.sensors import (
    LimitSwitch,
    QuadratureEncoder,
    RailSwitches,
    RigEncoders,
    RigSensors,
    SensorReadings,
    apply_end_stops,
    end_stop,
    ideal_ticks,
    quantize,
)

__all__ = [
    "RC",
    "RS",
    "STATE_SIZE",
    "LimitSwitch",
    "QuadratureEncoder",
    "RailSwitches",
    "RigEncoders",
    "RigSensors",
    "SensorReadings",
    "accelerations",
    "apply_end_stops",
    "armature_voltage",
    "bridge_voltage",
    "drive_force",
    "dynamics",
    "effective_cartpole",
    "end_stop",
    "energy",
    "ideal_ticks",
    "mass_matrix",
    "pack",
    "pack_many",
    "quantize",
    "rest_state",
    "rig_current",
    "rig_dynamics",
    "rig_tap",
    "speed_over_voltage",
    "steady_state",
    "steady_state_speed",
    "tap",
    "time_constants",
]
