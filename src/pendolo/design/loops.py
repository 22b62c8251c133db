"""The cascade's loop functions and closed-loop poles (thesis ch. 13-15; docs/thesis.md).

Conventions
-----------
Signals are the firmware's: rod and cart in encoder ticks, the duty in [-1, 1]. Both PIDs
use ``error = setpoint - pv`` and take the derivative on the measurement (ch. 18)::

    phi_sp = PID_X(0 - x)              phi_sp = - C_X,fb x
    duty   = PID_Phi(phi_sp - phi)     duty   = C_Phi,sp phi_sp - C_Phi,fb phi

with ``C_sp = Kp + Ki/s`` (what acts on the error) and ``C_fb = C_sp + Kd s`` (what acts on
the measurement). The derivative on the measurement leaves the loop functions unchanged
(they are seen from the feedback path) and only changes the path from the setpoint. Every
loop is closed with negative feedback, ``1 + L = 0``:

``L_Phi``
    the plant, duty to rod ticks, ``27718 s / ((s + 22.85)(s + 5.308)(s - 5.498))`` in the
    thesis (ch. 15); ours has the gain 28291 (``V_max = 24 V``, docs/thesis.md).
``inner = C_Phi,fb L_Phi``
    the angle loop; ``inner_p_only = Kp_Phi L_Phi`` is P alone (ch. 15: unstable).
``L_X = C_Phi,sp X/PWM / (1 + C_Phi,fb L_Phi)``
    cart ticks from the rod's setpoint with the inner loop closed: the thesis' ``L_X(s)``
    (ch. 15), which does not contain PID_X.
``outer = C_X,fb L_X``
    the cart loop: with ``Kp_X, Kd_X < 0`` and ``L_X(0) < 0`` its gain is positive.

Discrete loops (``T_s`` given) replace ``L_Phi`` and ``X/PWM`` by their zero-order-hold
equivalents and the PIDs by the firmware's difference equations (backward-rectangular
integral accumulated before use, backward difference derivative)::

    C_sp(z) = Kc + tauR z / (z - 1),    C_fb(z) = C_sp(z) + tauD (z - 1) / z

with the output-unit coefficients ``(Kc, tauR, tauD) = (Kp, Ki T_s, Kd / T_s)`` of the
continuous-equivalent gains. How the printed gains map to these depends on the PID's
``scaling`` (``pendolo.controllers.pid``, docs/controllers.md):

=============  ===========  ===========
scaling        Ki (1/s)     Kd (s)
=============  ===========  ===========
continuous     ki           kd
per-sample     ki / T_s     kd T_s
berk           ki           kd / T_s      (Berk divides the difference by T_s twice)
=============  ===========  ===========

Two more readings of the printed gains exist for Simulink's PID block (docs/tuning.md): the
*ideal* form ``Kp (1 + Ki/s + Kd s)`` (parallel gains ``Kp, Kp Ki, Kp Kd``) and the
filtered derivative ``Kd N s / (s + N)`` (Simulink's default ``N = 100`` rad/s). The filter
is analysed in continuous time only: the firmware has none.

How it is computed
------------------
The plant (:func:`pendolo.analysis.rig_linear.rig_linearize`, or its ZOH equivalent) and
the two PIDs are state spaces wired by ``control.interconnect``; a pure derivative on the
measurement reads the output's rate ``C A x`` (the encoders read positions: ``C B = 0``).
Every loop is broken at a controller's output and turned into a
:class:`~pendolo.design.zpk.LoopFunction`: eigenvalues and invariant zeros, the modes
the loop cannot see cancelled, integrators put exactly on the boundary. Polynomials in
``z`` at a few ms are too ill-conditioned for this (see :mod:`pendolo.design.zpk`). The
cascade's closed-loop poles are the eigenvalues of the whole interconnection, every mode
kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pendolo.controllers.pid import SCALINGS
from pendolo.design.zpk import LoopFunction

if TYPE_CHECKING:
    import control

    from pendolo.controllers.gains import GainSet
    from pendolo.params import RigParams

__all__ = [
    "FORMS",
    "PATHS",
    "CascadeLoops",
    "PIDLaw",
    "TapResponse",
    "cascade_loops",
    "cascade_poles",
    "is_stable",
    "pid_law",
    "rig_plant",
    "sort_roots",
    "tap_response",
]

Array = NDArray[np.complex128]

FORMS = ("parallel", "ideal")
"""How the printed gains combine: ``Kp + Ki/s + Kd s`` or ``Kp (1 + Ki/s + Kd s)``."""
PATHS = ("feedback", "setpoint")
"""Which path of a PID a transfer function describes (module docstring)."""


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _positive_T_s(T_s: float) -> float:
    T_s = _finite("T_s", T_s)
    if not T_s > 0.0:
        raise ValueError(f"T_s must be > 0 s, got {T_s!r}")
    return T_s


def _check_T_s(T_s: float | None) -> float | None:
    return None if T_s is None else _positive_T_s(T_s)


@dataclass(frozen=True)
class PIDLaw:
    """One PID as a linear law: continuous-equivalent gains.

    Attributes
    ----------
    kp : float
        Proportional gain [output units per input unit].
    ki : float
        Integral gain [output units per input unit and second].
    kd : float
        Derivative gain [output units s per input unit], on the measurement.
    N : float or None
        Derivative filter ``Kd N s / (s + N)`` [rad/s]; ``None`` for a pure derivative.

    Examples
    --------
    >>> PIDLaw(0.167, 1.73, 0.0).folded(0.005)
    (0.167, 0.00865, 0.0)
    """

    kp: float
    ki: float
    kd: float
    N: float | None = None

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.N is not None:
            N = _finite("N", self.N)
            if not N > 0.0:
                raise ValueError(f"derivative filter N must be > 0 rad/s, got {N!r}")
            object.__setattr__(self, "N", N)

    def folded(self, T_s: float) -> tuple[float, float, float]:
        """The firmware's ``(Kc, tauR, tauD)``: ``(kp, ki T_s, kd / T_s)``."""
        T = _positive_T_s(T_s)
        return (self.kp, self.ki * T, self.kd / T)

    def tf(self, *, T_s: float | None = None, path: str = "feedback") -> control.TransferFunction:
        """The PID as a transfer function, in s or the firmware's in z.

        Parameters
        ----------
        T_s : float, optional
            Sample period [s]: the firmware's difference equation as a function of ``z``
            with ``dt = T_s``. Default: continuous.
        path : {"feedback", "setpoint"}
            ``C_fb`` (on the measurement, with the derivative) or ``C_sp`` (on the error).

        Returns
        -------
        control.TransferFunction
            From the input (the negated measurement, or the error) to the output. The
            continuous ``C_fb`` with a pure derivative is improper (``Kd s``).
        """
        import control

        if path not in PATHS:
            raise ValueError(f"unknown path {path!r}; expected one of {', '.join(PATHS)}")
        T_s = _check_T_s(T_s)
        if T_s is None:
            s = control.tf("s")
            C = control.tf([self.kp], [1.0])
            if self.ki:
                C = C + self.ki / s                                   # Ki / s
            if path == "feedback" and self.kd:
                D = self.kd * s if self.N is None else self.kd * self.N * s / (s + self.N)
                C = C + D
            return C
        Kc, tauR, tauD = self.folded(T_s)
        z = control.tf([1.0, 0.0], [1.0], T_s)
        C = control.tf([Kc], [1.0], T_s)
        if tauR:
            C = C + tauR * z / (z - 1)                                # accError += tauR e
        if path == "feedback" and tauD:
            a = self.filter_pole(T_s)                   # pid.py's tau_f = 1 / N, backward Euler
            C = C + tauD * (1 - a) * (z - 1) / (z - a)                # tauD (pv - prev pv)
        return C

    def filter_pole(self, T_s: float) -> float:
        """The firmware filter's pole ``a = tau_f / (tau_f + T_s)``, ``tau_f = 1 / N``."""
        return 0.0 if self.N is None else (1.0 / self.N) / (1.0 / self.N + T_s)

    def as_dict(self) -> dict[str, Any]:
        """The gains as plain JSON values."""
        return {"kp": self.kp, "ki": self.ki, "kd": self.kd, "N": self.N}


def pid_law(kp: float, ki: float, kd: float, *, scaling: str = "continuous",
            T_s: float, form: str = "parallel", N: float | None = None) -> PIDLaw:
    """The linear law printed gains stand for under one reading.

    Parameters
    ----------
    kp, ki, kd : float
        The printed gains (as in a :class:`~pendolo.controllers.gains.GainSet`).
    scaling : {"continuous", "per-sample", "berk"}
        How the firmware folds them with the sample period (module docstring).
    T_s : float
        Sample period [s], > 0.
    form : {"parallel", "ideal"}
        ``kp + ki/s + kd s`` or Simulink's ideal ``kp (1 + ki/s + kd s)``.
    N : float, optional
        Simulink's derivative filter [rad/s] (continuous analysis only).

    Returns
    -------
    PIDLaw
        Continuous-equivalent parallel gains.

    Examples
    --------
    >>> pid_law(-0.00014, 0.0, -0.00047, scaling="berk", T_s=0.005).kd
    -0.094
    """
    T = _positive_T_s(T_s)
    if form == "ideal":
        ki, kd = kp * ki, kp * kd
    elif form != "parallel":
        raise ValueError(f"unknown form {form!r}; expected one of {', '.join(FORMS)}")
    if scaling == "continuous":
        return PIDLaw(kp, ki, kd, N)
    if scaling == "per-sample":
        return PIDLaw(kp, ki / T, kd * T, N)          # tauR = ki, tauD = kd
    if scaling == "berk":
        return PIDLaw(kp, ki, kd / T, N)              # tauD = kd / T_s, dMeas / T_s again
    raise ValueError(f"unknown scaling {scaling!r}; expected one of {', '.join(SCALINGS)}")


# ---------------------------------------------------------------- the plant


def rig_plant(params: RigParams, *, T_s: float | None = None) -> control.StateSpace:
    """The rig about upright, duty to ticks, continuous or ZOH.

    Parameters
    ----------
    params : RigParams
    T_s : float, optional
        Sample period [s]: the zero-order-hold equivalent (the duty held over a period,
        the encoders read at its start). Default: continuous.
    """
    import control

    from pendolo.analysis.rig_linear import rig_linearize

    sys = rig_linearize(params)
    T_s = _check_T_s(T_s)
    return sys if T_s is None else control.c2d(sys, T_s, "zoh")


def sort_roots(values: Any) -> Array:
    """Roots sorted by decreasing real, then imaginary, part."""
    roots = np.atleast_1d(np.asarray(values, dtype=complex))
    order = sorted(range(roots.size), key=lambda i: (-roots[i].real, -roots[i].imag))
    return roots[order]


def is_stable(poles: Any, dt: float | None, *, tol: float = 1e-9) -> bool:
    """Whether all poles lie inside the stability region by ``tol``."""
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    if dt is None:
        return bool(np.all(p.real < -tol))
    return bool(np.all(np.abs(p) < 1.0 - tol))


# ---------------------------------------------------------------- state space (all modes)


Mode = tuple[float, list[float], float]


def _pid_modes(law: PIDLaw, T_s: float | None) -> tuple[list[Mode], list[float]]:
    """The PID's first-order modes and its direct gains.

    Each mode is ``w' = a w + b . inputs`` (``w+ = ...`` in z) with ``u += c w``; the inputs
    are ``(sp, pv, pv_dot)`` in s and ``(sp, pv)`` in z.
    """
    if T_s is None:
        kp, ki, kd, N = law.kp, law.ki, law.kd, law.N
        D = [kp, -kp, 0.0]                                   # kp (sp - pv)
        modes: list[Mode] = []
        if ki:
            modes.append((0.0, [1.0, -1.0, 0.0], ki))        # xi' = sp - pv, u += ki xi
        if kd and N is None:
            D[2] = -kd                                       # u -= kd pv_dot
        elif kd and N is not None:
            modes.append((-N, [0.0, N, 0.0], kd * N))        # w' = N (pv - w)
            D[1] -= kd * N                                   # u -= kd N (pv - w)
        return modes, D
    Kc, tauR, tauD = law.folded(T_s)
    a = law.filter_pole(T_s)
    D = [Kc + tauR, -(Kc + tauR + tauD * (1 - a))]           # Kc e + tauR e - tauD (1-a) pv
    modes = []
    if tauR:
        modes.append((1.0, [tauR, -tauR], 1.0))              # accError += tauR e, u += acc
    if tauD:
        modes.append((a, [0.0, 1.0], tauD * (1 - a) ** 2))   # w+ = a w + pv: the filter
    return modes, D


def _pid_ss(law: PIDLaw, T_s: float | None, names: tuple[str, str, str],
            output: str, name: str) -> control.StateSpace:
    """The PID as a state space from ``(sp, pv[, pv_dot])``.

    Continuous: states the integral (if ``ki``) and the filter (if ``kd`` and ``N``); a pure
    derivative reads ``pv_dot``. Discrete: the firmware's ``accError`` (if ``tauR``) and
    ``prevProcessVariable`` (if ``tauD``).
    """
    import control

    modes, D = _pid_modes(law, T_s)
    n, m = len(modes), len(D)
    A = np.diag([a for a, _, _ in modes]).reshape(n, n)
    B = np.array([b for _, b, _ in modes], dtype=float).reshape(n, m)
    C = np.array([c for _, _, c in modes], dtype=float).reshape(1, n)
    return control.ss(A, B, C, np.array([D]), T_s if T_s is not None else 0,
                      inputs=list(names[:m]), outputs=[output], name=name)


def _plant_ss(params: RigParams, T_s: float | None) -> control.StateSpace:
    """The plant with the outputs the PIDs read (and their rates)."""
    import control

    P = rig_plant(params, T_s=T_s)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    outputs = ["x", "phi"]
    if T_s is None:
        # d/dt y = C A x + C B u; the encoders read positions, so C B = 0
        if np.any(np.abs(C @ B) > 1e-12 * max(1.0, float(np.abs(C @ A).max()))):
            raise ValueError("the plant's outputs depend on the duty directly; a pure "
                             "derivative on the measurement needs C B = 0")
        C, D = np.vstack([C, C @ A]), np.vstack([D, np.zeros_like(D)])
        outputs += ["x_dot", "phi_dot"]
    return control.ss(A, B, C, D, T_s if T_s is not None else 0, inputs=["duty"],
                      outputs=outputs, name="rig")


def _wiring(T_s: float | None, *, outer: bool) -> list[list[str]]:
    """The feedback paths: each PID reads its measurement."""
    wires = [["pid_phi.pv", "rig.phi"]]
    if outer:
        wires.append(["pid_x.pv", "rig.x"])
    if T_s is None:
        wires.append(["pid_phi.pv_dot", "rig.phi_dot"])
        if outer:
            wires.append(["pid_x.pv_dot", "rig.x_dot"])
    return wires


def _connect(params: RigParams, inner: PIDLaw, outer: PIDLaw | None, T_s: float | None,
             *, closed: list[list[str]], inplist: str,
             outlist: str | list[str]) -> control.StateSpace:
    """Plant, PID_Phi and PID_X wired as asked, every mode kept.

    The plant's states come first in the result, in the order of :func:`rig_plant`.
    """
    import control

    names = ("sp", "pv", "pv_dot")
    systems = [_plant_ss(params, T_s), _pid_ss(inner, T_s, names, "u", "pid_phi")]
    if outer is not None:
        systems.append(_pid_ss(outer, T_s, names, "u", "pid_x"))
    wires = _wiring(T_s, outer=outer is not None) + closed
    sys: control.StateSpace = control.interconnect(
        systems, connections=wires, inplist=[inplist],
        outlist=[outlist] if isinstance(outlist, str) else outlist, check_unused=False)
    return sys


# ---------------------------------------------------------------- the cascade


@dataclass(frozen=True, eq=False)
class CascadeLoops:
    """The loop functions of the double loop and its closed-loop poles.

    Attributes
    ----------
    gains : GainSet
        The printed gains (with the scaling actually used).
    inner_law, outer_law : PIDLaw
        PID_Phi and PID_X as continuous-equivalent parallel laws.
    T_s : float
        The sample period the reading uses [s].
    discrete : bool
        Loops in ``z`` (ZOH plant, firmware PIDs) rather than in ``s``.
    form : str
        ``"parallel"`` or ``"ideal"``.
    plant_phi, plant_x : LoopFunction
        ``L_Phi`` (duty to rod ticks) and ``X/PWM`` (duty to cart ticks).
    inner, inner_p_only, x_from_phi_setpoint, outer : LoopFunction
        The angle loop, P alone, the thesis' ``L_X`` and the cart loop (module docstring).
    inner_all_poles : ndarray
        Every mode of the inner loop closed, PID_X open: the angle loop's poles and the
        cart's own (its position and its drift, at 0: ch. 15, "cosa succede al carrello").
    cascade_poles : ndarray
        Every mode of the whole double loop, closed.
    """

    gains: GainSet
    inner_law: PIDLaw
    outer_law: PIDLaw
    T_s: float
    discrete: bool
    form: str
    plant_phi: LoopFunction
    plant_x: LoopFunction
    inner: LoopFunction
    inner_p_only: LoopFunction
    x_from_phi_setpoint: LoopFunction
    outer: LoopFunction
    inner_all_poles: Array
    cascade_poles: Array

    @property
    def dt(self) -> float | None:
        """The time base of the loops: ``T_s`` if discrete, else ``None``."""
        return self.T_s if self.discrete else None

    @property
    def cascade_stable(self) -> bool:
        """Whether every mode of the closed double loop decays."""
        return is_stable(self.cascade_poles, self.dt)

    def as_dict(self) -> dict[str, Any]:
        """The reading, laws, ``L_X`` and cascade poles as plain values."""
        return {
            "gains": self.gains.to_dict(), "scaling": self.gains.scaling, "form": self.form,
            "T_s": self.T_s, "discrete": self.discrete,
            "inner_law": self.inner_law.as_dict(), "outer_law": self.outer_law.as_dict(),
            "L_X": self.x_from_phi_setpoint.describe(),
            "inner_all_poles": list(self.inner_all_poles),
            "cascade": {"closed_loop_poles": list(self.cascade_poles),
                        "stable": self.cascade_stable},
        }


def _laws(gains: GainSet, T_s: float, form: str, N: float | None) -> tuple[PIDLaw, PIDLaw]:
    g = gains
    def n(tau: float) -> float | None:          # the gain set's own filter, unless N is given
        return N if N is not None else (1.0 / tau if tau > 0.0 else None)
    inner = pid_law(g.kp_phi, g.ki_phi, g.kd_phi, scaling=g.scaling, T_s=T_s, form=form,
                    N=n(g.tau_f_phi))
    outer = pid_law(g.kp_x, g.ki_x, g.kd_x, scaling=g.scaling, T_s=T_s, form=form,
                    N=n(g.tau_f_x))
    return inner, outer


def _resolve(params: RigParams, gains: GainSet | str, scaling: str | None,
             T_s: float | None) -> tuple[GainSet, float]:
    from dataclasses import replace

    from pendolo.controllers.gains import load_gains

    g = gains if not isinstance(gains, str) else load_gains(gains)
    if scaling is not None:
        g = replace(g, scaling=scaling)
    return g, _positive_T_s(params.timing.T_s if T_s is None else T_s)


def _cascade(params: RigParams, inner: PIDLaw, outer: PIDLaw, dt: float | None,
             outlist: str | list[str] = "rig.x") -> control.StateSpace:
    """The whole double loop, closed, from the cart's setpoint."""
    return _connect(params, inner, outer, dt,
                    closed=[["rig.duty", "pid_phi.u"], ["pid_phi.sp", "pid_x.u"]],
                    inplist="pid_x.sp", outlist=outlist)


def cascade_poles(params: RigParams, gains: GainSet | str, *, scaling: str | None = None,
                  discrete: bool = False, T_s: float | None = None, form: str = "parallel",
                  derivative_filter: float | None = None) -> Array:
    """Every closed-loop pole of the double loop, and nothing else.

    Parameters as :func:`cascade_loops`. Returns the poles sorted by decreasing real part.
    """
    g, T = _resolve(params, gains, scaling, T_s)
    if discrete and derivative_filter is not None:
        raise ValueError("derivative_filter is a continuous reading; use discrete=False")
    inner_law, outer_law = _laws(g, T, form, derivative_filter)
    return sort_roots(_cascade(params, inner_law, outer_law, T if discrete else None).poles())


def cascade_loops(params: RigParams, gains: GainSet | str, *, scaling: str | None = None,
                  discrete: bool = False, T_s: float | None = None, form: str = "parallel",
                  derivative_filter: float | None = None) -> CascadeLoops:
    """Loop functions and closed-loop poles under one reading.

    Parameters
    ----------
    params : RigParams
        The rig (its linear model about upright).
    gains : GainSet or str
        A gain set, a preset name or a TOML path.
    scaling : str, optional
        Override the gain set's PID scaling (one of ``SCALINGS``).
    discrete : bool
        Loops in ``z``: the ZOH plant and the firmware's difference equations.
    T_s : float, optional
        Sample period [s]; default ``params.timing.T_s``. Also used by the continuous
        analysis to turn per-sample or Berk gains into continuous ones.
    form : {"parallel", "ideal"}
        How the printed gains combine (module docstring).
    derivative_filter : float, optional
        Simulink's derivative filter N [rad/s]; continuous analysis only.

    Returns
    -------
    CascadeLoops

    Examples
    --------
    >>> from pendolo.params import preset
    >>> loops = cascade_loops(preset(), "theory")
    >>> sorted(round(float(abs(p)), 2) for p in loops.inner.closed_loop_poles())  # docs/thesis.md
    [10.58, 67.55, 67.55]
    >>> loops.cascade_stable
    False
    """
    g, T = _resolve(params, gains, scaling, T_s)
    if discrete and derivative_filter is not None:
        raise ValueError("derivative_filter is a continuous reading; use discrete=False")
    inner_law, outer_law = _laws(g, T, form, derivative_filter)
    dt = T if discrete else None
    plant = rig_plant(params, T_s=dt)
    plant_x = LoopFunction.from_ss(plant[0, 0], name="X/PWM")
    plant_phi = LoopFunction.from_ss(plant[1, 0], name="L_Phi")

    def loop(outer: PIDLaw | None, closed: list[list[str]], inp: str, out: str, *,
             sign: float, name: str) -> LoopFunction:
        sys = _connect(params, inner_law, outer, dt, closed=closed, inplist=inp, outlist=out)
        return LoopFunction.from_ss(sys, sign=sign, name=name)

    drive = [["rig.duty", "pid_phi.u"]]
    # each loop is broken at a controller's output: L = -(what it returns) / (what went in)
    inner = loop(None, [], "rig.duty", "pid_phi.u", sign=-1.0, name="C_Phi L_Phi")
    x_from_sp = loop(None, drive, "pid_phi.sp", "rig.x", sign=1.0, name="L_X")
    outer = loop(outer_law, drive, "pid_phi.sp", "pid_x.u", sign=-1.0, name="C_X L_X")
    p_only = LoopFunction(plant_phi.zeros, plant_phi.poles, inner_law.kp * plant_phi.gain,
                          dt, "Kp_Phi L_Phi")
    inner_all = _connect(params, inner_law, None, dt, closed=drive,
                         inplist="pid_phi.sp", outlist="rig.x").poles()
    cascade = _cascade(params, inner_law, outer_law, dt).poles()
    return CascadeLoops(gains=g, inner_law=inner_law, outer_law=outer_law, T_s=T,
                        discrete=discrete, form=form, plant_phi=plant_phi, plant_x=plant_x,
                        inner=inner, inner_p_only=p_only, x_from_phi_setpoint=x_from_sp,
                        outer=outer, inner_all_poles=sort_roots(inner_all),
                        cascade_poles=sort_roots(cascade))


# ---------------------------------------------------------------- the linear tap


@dataclass(frozen=True, eq=False)
class TapResponse:
    """The linear closed loop's answer to the tap.

    Attributes
    ----------
    t : ndarray
        Time from the tap [s].
    x, phi, duty : ndarray
        Cart [m], rod [deg] and duty; the duty is not clamped.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    phi: NDArray[np.float64]
    duty: NDArray[np.float64]

    def metrics(self) -> dict[str, float | None]:
        """Settling times (the simulator's bands) and peaks."""
        from pendolo.sim.trajectory import MIN_HOLD_S, PHI_BAND_DEG, X_BAND_M, settling_time

        return {
            "phi_settle_s": settling_time(self.t, self.phi, PHI_BAND_DEG, min_hold=MIN_HOLD_S),
            "x_settle_s": settling_time(self.t, self.x, X_BAND_M, min_hold=MIN_HOLD_S),
            "peak_phi_deg": float(np.max(np.abs(self.phi))),
            "peak_x_m": float(np.max(np.abs(self.x))),
            "peak_duty": float(np.max(np.abs(self.duty))),
        }


def tap_response(params: RigParams, gains: GainSet | str, *, scaling: str | None = None,
                 discrete: bool = False, T_s: float | None = None, form: str = "parallel",
                 derivative_filter: float | None = None, impulse_Ns: float = 1.0,
                 duration: float = 20.0) -> TapResponse:
    """The linear double loop after a tap on the cart (ch. 15).

    The tap is the state it leaves the rig in (:func:`pendolo.physics.rig.rig_tap`), the
    controllers at rest; the rest is :func:`control.initial_response` of the closed loop.
    Parameters as :func:`cascade_loops`, plus the impulse [N s] and the duration [s].
    """
    import control

    from pendolo.analysis.rig_linear import linear_size
    from pendolo.physics.rig import rest_state, rig_tap

    g, T = _resolve(params, gains, scaling, T_s)
    inner_law, outer_law = _laws(g, T, form, derivative_filter)
    dt = T if discrete else None
    sys = _cascade(params, inner_law, outer_law, dt, ["rig.x", "rig.phi", "pid_phi.u"])
    rest = rest_state(params)
    n = linear_size(params)                  # the linear model's states (4 when L_a = 0)
    X0 = np.zeros(sys.nstates)
    X0[:n] = (rig_tap(rest, _finite("impulse_Ns", impulse_Ns), params) - rest)[:n]
    step = T if discrete else min(T, 1e-3)
    t = np.arange(0.0, _positive_T_s(duration) + step / 2, step)
    resp = control.initial_response(sys, T=t, X0=X0)
    s = params.sensors
    x_ticks, phi_ticks, duty = np.asarray(resp.outputs)
    return TapResponse(t=np.asarray(resp.time), x=x_ticks / s.ticks_per_m,
                       phi=np.degrees(phi_ticks / s.ticks_per_rad), duty=duty)
