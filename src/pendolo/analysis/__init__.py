"""Analysis of the cart-pendulum: equilibria, linearisation, transfer functions, symbolic form."""

from pendolo.analysis.equilibria import (
    Equilibrium,
    equilibria,
    linear_verdict,
    lyapunov_verdict,
    reduced_jacobian,
)
from pendolo.analysis.linear import (
    jacobians,
    linearize,
    monic,
    open_loop_poles,
    transfer_functions,
)

__all__ = [
    "Equilibrium",
    "equilibria",
    "jacobians",
    "linear_verdict",
    "linearize",
    "lyapunov_verdict",
    "monic",
    "open_loop_poles",
    "reduced_jacobian",
    "transfer_functions",
]
