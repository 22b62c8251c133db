"""Nyquist analysis of a loop: encirclements, the thesis' verdict, margins (ch. 14-15).

The generalised criterion (thesis ch. 14): the closed loop ``L / (1 + L)`` is
asymptotically stable if and only if the Nyquist curve of ``L`` encircles ``-1``
counter-clockwise as many times as ``L`` has poles with positive real part.

Conventions
-----------
``N``
    net encirclements of ``-1``, **counter-clockwise positive** (the thesis' count).
``P``
    open-loop poles strictly in the right half-plane (outside the unit circle for a loop in
    ``z``). Poles on the imaginary axis (the PI's integrator, the cart's double integrator)
    are passed on the right by the contour, so they count as stable, as in python-control
    (``indent_direction="right"``).
``Z = P - N``
    closed-loop poles in the right half-plane that the criterion predicts; stable iff 0.

python-control's ``nyquist_response(...).count`` counts **clockwise** encirclements, so its
criterion reads ``Z = count + P`` and ``N = -count``. The curve is python-control's (its
contour, its indentation); ``N`` is computed again here from the whole closed curve (the
positive-frequency branch and its mirror image) and checked against ``-count``, and ``Z``
is checked against the closed-loop poles themselves.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pendolo.design.zpk import LoopFunction

if TYPE_CHECKING:
    from pendolo.design.loops import CascadeLoops

__all__ = ["LOOP_KEYS", "NyquistResult", "loop_reports", "loops_document", "nyquist_analysis"]

Array = NDArray[np.complex128]

LOOP_KEYS = ("inner_p_only", "inner", "outer")
"""The loops :func:`loop_reports` analyses, in the order of the thesis (ch. 15)."""

INDENT_RADIUS = 1e-4
"""Radius of the contour's detour around poles on the imaginary axis [rad/s]."""
MAX_STEP_RAD = 2.0
"""Largest change of ``arg(L + 1)`` between two points (well below pi, which would make
the unwrapped angle ambiguous) before the grid is refined."""
CL_TOL = 1e-9
"""Closed-loop poles this close (relative) to the boundary are marginal, not stable."""


def _count(poles: Array, dt: float | None) -> tuple[int, int]:
    """Closed-loop poles beyond and on the boundary: ``(Z, marginal)``."""
    p = np.atleast_1d(poles)
    # distance beyond the boundary: Re p (relative) in s, |p| - 1 in z
    margin = p.real / np.maximum(1.0, np.abs(p)) if dt is None else np.abs(p) - 1.0
    return int(np.sum(margin > CL_TOL)), int(np.sum(np.abs(margin) <= CL_TOL))


@dataclass(frozen=True, eq=False)
class NyquistResult:
    """The Nyquist analysis of one loop function.

    :func:`pendolo.viz.nyquist.plot_nyquist` draws it.

    Attributes
    ----------
    loop : LoopFunction
        The loop function ``L`` (closed with ``1 + L = 0``).
    label : str
        What the loop is, for titles (e.g. ``"inner loop, PI"``).
    contour : ndarray
        The positive-frequency branch of the contour (``s``, or ``z`` on the unit circle),
        indented around poles on the boundary.
    curve : ndarray
        ``L`` along ``contour``; the whole curve adds its mirror image ``conj(curve)``.
    encirclements : int
        ``N``, counter-clockwise positive.
    winding : float
        ``N`` before rounding (an integer to within the sampling error).
    python_control_count : int
        python-control's ``count`` (clockwise positive): ``-N`` when all is well.
    open_loop_rhp_poles : int
        ``P``.
    open_loop_boundary_poles : int
        Open-loop poles on the imaginary axis (unit circle), passed on the right.
    closed_loop_poles : ndarray
        Poles of ``L / (1 + L)``.
    gain_margin, phase_margin_deg : float or None
        python-control's ``stability_margins``: the gain margin as a factor, the phase
        margin in degrees; ``None`` when there is no crossing.
    phase_crossover, gain_crossover : float or None
        Where the phase crosses -180 degrees and where ``|L| = 1`` [rad/s].
    """

    loop: LoopFunction
    label: str
    contour: Array
    curve: Array
    encirclements: int
    winding: float
    python_control_count: int
    open_loop_rhp_poles: int
    open_loop_boundary_poles: int
    closed_loop_poles: Array
    gain_margin: float | None
    phase_margin_deg: float | None
    phase_crossover: float | None
    gain_crossover: float | None

    @property
    def predicted_rhp_poles(self) -> int:
        """``Z = P - N``: the unstable closed-loop poles predicted."""
        return self.open_loop_rhp_poles - self.encirclements

    @property
    def closed_loop_rhp_poles(self) -> int:
        """Closed-loop poles beyond the boundary, from the poles."""
        return _count(self.closed_loop_poles, self.loop.dt)[0]

    @property
    def closed_loop_marginal_poles(self) -> int:
        """Closed-loop poles on the boundary (curve through -1)."""
        return _count(self.closed_loop_poles, self.loop.dt)[1]

    @property
    def criterion_agrees(self) -> bool:
        """Whether N, python-control and the poles tell the same."""
        return (self.closed_loop_marginal_poles == 0
                and self.predicted_rhp_poles == self.closed_loop_rhp_poles
                and self.python_control_count == -self.encirclements)

    @property
    def stable(self) -> bool:
        """The verdict: ``Z = 0`` and no closed-loop pole on the boundary."""
        return (self.predicted_rhp_poles == 0 and self.closed_loop_rhp_poles == 0
                and self.closed_loop_marginal_poles == 0)

    @property
    def gain_margin_db(self) -> float | None:
        """The gain margin in dB, ``20 log10(gain_margin)``."""
        gm = self.gain_margin
        return None if gm is None or not gm > 0 else 20.0 * math.log10(gm)

    @property
    def verdict(self) -> str:
        """One line: ``N = +1, P = 1, Z = P - N = 0: stable``."""
        word = "stable" if self.stable else "unstable"
        return (f"N = {self.encirclements:+d}, P = {self.open_loop_rhp_poles}, "
                f"Z = P - N = {self.predicted_rhp_poles}: {word}")

    def as_dict(self) -> dict[str, Any]:
        """Counts, verdict, margins and poles as plain values."""
        return {
            "label": self.label,
            "open_loop_rhp_poles": self.open_loop_rhp_poles,
            "open_loop_boundary_poles": self.open_loop_boundary_poles,
            "encirclements": self.encirclements,
            "python_control_count": self.python_control_count,
            "predicted_closed_loop_rhp_poles": self.predicted_rhp_poles,
            "closed_loop_rhp_poles": self.closed_loop_rhp_poles,
            "stable": self.stable,
            "criterion_agrees": self.criterion_agrees,
            "gain_margin_db": self.gain_margin_db,
            "phase_margin_deg": self.phase_margin_deg,
            "phase_crossover_rad_s": self.phase_crossover,
            "gain_crossover_rad_s": self.gain_crossover,
            "closed_loop_poles": list(self.closed_loop_poles),
            "loop": self.loop.describe(),
        }


def _finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _margins(loop: LoopFunction) -> tuple[float | None, ...]:
    """python-control's ``stability_margins`` of the loop.

    In s on the transfer function; in z on the sectioned realisation's frequency response
    over the contour's grid, dense at the resonances (the polynomials in z are too
    ill-conditioned for the polynomial method, :mod:`pendolo.design.zpk`).
    """
    import control

    if loop.dt is None:
        data: Any = loop.tf()
    else:
        omega = _frequencies(loop, INDENT_RADIUS, 400)
        data = control.frd(loop.ss(), omega[omega > 10 * INDENT_RADIUS])
    gm, pm, _sm, wpc, wgc, _wms = control.stability_margins(data)
    gm, pm, wpc, wgc = (_finite_or_none(v) for v in (gm, pm, wpc, wgc))
    if gm is None or wpc is None:
        gm = wpc = None
    if pm is None or wgc is None:
        pm = wgc = None
    return gm, pm, wpc, wgc


def _s_equivalents(roots: Array, dt: float | None) -> Array:
    """Roots as s-plane points: ``log(z) / T_s`` in z, z = 0 left out."""
    r = np.asarray(roots, dtype=complex)
    if dt is None:
        return r
    r = r[np.abs(r) > 1e-12]
    return np.log(r) / dt


def _frequencies(loop: LoopFunction, indent_radius: float, density: int) -> NDArray[Any]:
    """The contour's frequencies [rad/s], dense at every resonance.

    Around each open- or closed-loop root with little damping (a sharp resonance of
    ``L``, or a near pass of -1) the grid gets ``density`` points over ten half-widths on
    either side; around poles on the boundary, points spaced well inside the indentation
    radius, which python-control then bends onto the detour.
    """
    s = _s_equivalents(np.concatenate([loop.poles, loop.zeros, loop.closed_loop_poles()]),
                       loop.dt)
    s = s[s.imag >= 0]
    mags = np.abs(s[np.abs(s) > 10 * indent_radius])
    top = math.pi / loop.dt if loop.dt else 100.0 * max(1.0, float(np.max(mags, initial=1.0)))
    low = 1e-2 * float(np.min(mags, initial=1.0))
    parts = [np.array([0.0]), np.geomspace(low, top, 4 * density)]
    for p in s:
        half = abs(p.real)
        if half <= indent_radius:
            parts.append(np.linspace(p.imag - 3 * indent_radius, p.imag + 3 * indent_radius,
                                     density))
        elif half < 0.2 * abs(p):
            parts.append(p.imag + half * np.linspace(-10.0, 10.0, density))
    w = np.unique(np.concatenate(parts))
    return w[(w >= 0.0) & (w <= top)]


def _response(loop: LoopFunction, indent_radius: float, density: int) -> Any:
    import control

    return control.nyquist_response(loop.ss(), _frequencies(loop, indent_radius, density),
                                    indent_direction="right", indent_radius=indent_radius,
                                    warn_encirclements=False, warn_nyquist=False)


def _winding(curve: Array) -> tuple[float, float]:
    """Counter-clockwise turns about -1 of the closed curve; largest step.

    The closed curve is the branch, then its mirror image ``conj(curve)`` backwards; the
    chord that joins them at the highest frequency stands for the arc at infinity, which
    stays near ``L(j inf)`` (0 for a strictly proper loop). The largest step is measured on
    the branch alone (the mirror's are the same).
    """
    closed = np.concatenate([curve, np.conj(curve[::-1])])
    angle = np.unwrap(np.angle(closed + 1.0))
    steps = np.abs(np.diff(angle[: curve.size]))
    return float((angle[-1] - angle[0]) / (2 * math.pi)), float(np.max(steps, initial=0.0))


def nyquist_analysis(loop: LoopFunction, *, label: str = "",
                     indent_radius: float = INDENT_RADIUS,
                     density: int = 400) -> NyquistResult:
    """Nyquist curve, encirclements, verdict and margins of a loop.

    Parameters
    ----------
    loop : LoopFunction
        ``L``, closed with negative feedback ``1 + L = 0``; in ``s`` or in ``z``.
    label : str
        What the loop is, for titles.
    indent_radius : float
        Radius of the detour around boundary poles [rad/s] (python-control's
        ``indent_radius``; in ``z`` it is mapped by ``z = exp(s T_s)``).
    density : int
        Points per resonance (and a quarter of the log grid's); doubled, at most three
        times, until ``arg(L + 1)`` moves by less than :data:`MAX_STEP_RAD` between
        points.

    Returns
    -------
    NyquistResult

    Examples
    --------
    >>> import numpy as np
    >>> L = LoopFunction(np.array([-1.0 + 0j]), np.array([1.0 + 0j, -2.0, -3.0]), 20.0)
    >>> nyquist_analysis(L).verdict
    'N = +1, P = 1, Z = P - N = 0: stable'
    """
    if not isinstance(density, int) or density < 8:
        raise ValueError(f"density must be an integer >= 8, got {density!r}")
    if not indent_radius > 0:
        raise ValueError(f"indent_radius must be > 0 rad/s, got {indent_radius!r}")
    for _ in range(4):
        resp = _response(loop, indent_radius, density)
        curve = np.asarray(resp.response, dtype=complex).ravel()
        winding, step = _winding(curve)
        if step <= MAX_STEP_RAD:
            break
        density *= 2
    gm, pm, wpc, wgc = _margins(loop)
    return NyquistResult(
        loop=loop, label=label or loop.name, contour=np.asarray(resp.contour).ravel(),
        curve=curve, encirclements=round(winding), winding=winding,
        python_control_count=int(resp.count), open_loop_rhp_poles=loop.unstable_poles(),
        open_loop_boundary_poles=loop.boundary_poles(),
        closed_loop_poles=loop.closed_loop_poles(), gain_margin=gm, phase_margin_deg=pm,
        phase_crossover=wpc, gain_crossover=wgc)


def loop_reports(loops: CascadeLoops) -> dict[str, NyquistResult]:
    """Nyquist analyses of P alone, the inner and the outer loop.

    Returns
    -------
    dict
        ``inner_p_only`` (``Kp_Phi L_Phi``), ``inner`` (``C_Phi L_Phi``) and ``outer``
        (``C_X L_X``), each a :class:`NyquistResult`.
    """
    where = "z" if loops.discrete else "s"
    law = loops.inner_law
    kind = "PI" if law.ki and not law.kd else "PID" if law.ki else "PD" if law.kd else "P"
    labels = {
        "inner_p_only": f"inner loop, P alone: Kp L_Phi({where})",
        "inner": f"inner loop, {kind}: C_Phi L_Phi({where})",
        "outer": f"outer loop: C_X L_X({where})",
    }
    loop_of = {"inner_p_only": loops.inner_p_only, "inner": loops.inner,
               "outer": loops.outer}
    return {key: nyquist_analysis(loop_of[key], label=labels[key]) for key in LOOP_KEYS}


def loops_document(loops: CascadeLoops, reports: Mapping[str, NyquistResult]) -> dict[str, Any]:
    """The loops and their Nyquist verdicts as one document (``pendolo loops --json``).

    Parameters
    ----------
    loops : CascadeLoops
        From :func:`pendolo.design.loops.cascade_loops`.
    reports : mapping of str to NyquistResult
        From :func:`loop_reports` (``loops``' own), in the order to list them.

    Returns
    -------
    dict
        ``gains``, ``scaling``, ``discrete``, ``T_s``, the two PID laws
        (``inner_law``, ``outer_law``), the loop functions ``L_Phi`` and ``L_X``, one
        entry per report (:meth:`NyquistResult.as_dict`), ``cascade`` (its closed-loop
        poles and whether it is stable) and ``inner_all_poles``; numpy values and
        complex poles as they are (:func:`pendolo.io.to_jsonable` makes it JSON).

    Examples
    --------
    >>> from pendolo.controllers.gains import load_gains
    >>> from pendolo.design.loops import cascade_loops
    >>> from pendolo.params import preset
    >>> loops = cascade_loops(preset(), load_gains("tuned"))
    >>> doc = loops_document(loops, loop_reports(loops))
    >>> [k for k in doc if k in LOOP_KEYS] == list(LOOP_KEYS)
    True
    >>> doc["cascade"]["stable"], doc["outer"]["stable"]
    (True, True)
    """
    doc: dict[str, Any] = {
        "gains": loops.gains.to_dict(), "scaling": loops.gains.scaling,
        "discrete": loops.discrete, "T_s": loops.T_s,
        "inner_law": loops.inner_law.as_dict(), "outer_law": loops.outer_law.as_dict(),
        "L_Phi": loops.plant_phi.describe(), "L_X": loops.x_from_phi_setpoint.describe(),
    }
    for key, rep in reports.items():
        doc[key] = rep.as_dict()
    doc["cascade"] = {"closed_loop_poles": list(loops.cascade_poles),
                      "stable": loops.cascade_stable}
    doc["inner_all_poles"] = list(loops.inner_all_poles)
    return doc
