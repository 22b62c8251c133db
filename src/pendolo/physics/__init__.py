"""Physics of the rig: the cart-pendulum, the motor and drive, the sensors."""

from pendolo.physics.cartpole import accelerations, dynamics, energy, mass_matrix, tap

__all__ = ["accelerations", "dynamics", "energy", "mass_matrix", "tap"]
