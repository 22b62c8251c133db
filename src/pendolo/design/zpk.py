"""Loop functions kept as zeros, poles and gain, so that integrators stay exact.

Why not polynomials
-------------------
With a sample period of 1-10 ms every pole and zero of a discrete loop lies within a few
per cent of ``z = 1``. The polynomial of such a function is ill-conditioned: the double
integrator of the cart loop comes back from ``np.roots`` as ``1 +- 1e-4 j``, a pole
outside the unit circle that is not there, and a cancellation with a relative tolerance
small enough to keep the genuine near pairs (the zero at ``exp(5.42 T_s)`` and the pole at
``exp(5.50 T_s)``) misses the round-off pairs. So a :class:`LoopFunction` is computed from
a state-space interconnection (eigenvalues and invariant zeros, which are accurate),
cancels its decoupled modes root by root, puts the roots that are within
:data:`BOUNDARY_TOL` of the stability boundary exactly on it, and is realised for
python-control as a chain of first- and second-order sections whose integrators are
``1 x 1`` blocks: their eigenvalues are exactly 0 (or 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import control

__all__ = ["BOUNDARY_TOL", "CANCEL_TOL", "LoopFunction"]

Array = NDArray[np.complex128]

BOUNDARY_TOL = 1e-6
"""Roots closer than this (relative) to the stability boundary are put on it."""
CANCEL_TOL = 1e-6
"""A zero and a pole closer than this (relative) cancel: a mode the loop cannot see."""


def _snap(r: complex, dt: float | None) -> complex:
    """A root put on the real axis and the boundary when that close."""
    scale = max(1.0, abs(r))
    if abs(r.imag) < BOUNDARY_TOL * scale:
        r = complex(r.real, 0.0)
    if dt is None:
        if abs(r.real) < BOUNDARY_TOL * scale:
            r = complex(0.0, r.imag)
    elif abs(abs(r) - 1.0) < BOUNDARY_TOL:
        r = r / abs(r) if r.imag else complex(np.sign(r.real), 0.0)
    return r


def _conjugate_pairs(roots: Any, dt: float | None) -> Array:
    """Snapped roots with every complex root's conjugate made exact."""
    snapped = [_snap(complex(r), dt) for r in np.atleast_1d(roots)]
    upper = [r for r in snapped if r.imag > 0]
    real = [r for r in snapped if r.imag == 0]
    return np.array(real + upper + [r.conjugate() for r in upper], dtype=complex)


def _cancel(zeros: Array, poles: Array) -> tuple[Array, Array]:
    """Remove each zero that sits on a pole, with that pole."""
    poles_left = list(poles)
    zeros_left = []
    for z in zeros:
        if poles_left:
            dist = [abs(z - p) for p in poles_left]
            i = int(np.argmin(dist))
            if dist[i] <= CANCEL_TOL * max(1.0, abs(z)):
                poles_left.pop(i)
                continue
        zeros_left.append(z)
    return np.array(zeros_left, dtype=complex), np.array(poles_left, dtype=complex)


def _on_boundary(r: complex, dt: float | None) -> bool:
    return r.real == 0.0 if dt is None else abs(r) == 1.0


def _units(roots: Array) -> list[list[complex]]:
    """Real roots alone, complex ones with their conjugates."""
    return ([[r] for r in roots if r.imag == 0]
            + [[r, r.conjugate()] for r in roots if r.imag > 0])


@dataclass(frozen=True, eq=False)
class LoopFunction:
    """A SISO transfer function as zeros, poles and gain.

    Attributes
    ----------
    zeros, poles : ndarray of complex
        Roots of the numerator and the denominator, conjugate pairs exact.
    gain : float
        Ratio of the leading coefficients of numerator and denominator.
    dt : float or None
        Sample period [s] of a function of ``z``; ``None`` for a function of ``s``.
    name : str
        What the function is, for titles and JSON.
    """

    zeros: Array
    poles: Array
    gain: float
    dt: float | None = None
    name: str = ""
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    # ------------------------------------------------------------ construction

    @classmethod
    def from_ss(cls, sys: control.StateSpace, *, sign: float = 1.0,
                name: str = "") -> LoopFunction:
        """The minimal function of a SISO state space, times ``sign``.

        Modes the input cannot reach or the output cannot see appear as a pole and an
        invariant zero at the same place and cancel.
        """
        dt = sys.dt if sys.isdtime(strict=True) else None
        poles = _conjugate_pairs(np.linalg.eigvals(sys.A) if sys.nstates else [], dt)
        zeros = _conjugate_pairs(sys.zeros() if sys.nstates else [], dt)
        zeros, poles = _cancel(zeros, poles)
        value = complex(np.squeeze(sys(cls._probe(zeros, poles, dt))))
        ratio = cls(zeros, poles, 1.0, dt)._shape(cls._probe(zeros, poles, dt))
        gain = sign * value / ratio
        return cls(zeros, poles, float(gain.real), dt, name)

    @classmethod
    def from_tf(cls, tf: control.TransferFunction, *, name: str = "") -> LoopFunction:
        """The function of a low-order SISO transfer function."""
        dt = tf.dt if tf.isdtime(strict=True) else None
        num = np.trim_zeros(np.atleast_1d(np.asarray(tf.num[0][0], dtype=float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(tf.den[0][0], dtype=float)), "f")
        zeros, poles = _cancel(_conjugate_pairs(tf.zeros(), dt),
                               _conjugate_pairs(tf.poles(), dt))
        return cls(zeros, poles, float(num[0] / den[0]), dt, name)

    @staticmethod
    def _probe(zeros: Array, poles: Array, dt: float | None) -> complex:
        """A boundary point far from every root, to read the gain."""
        roots = np.concatenate([zeros, poles, [0j]])
        best, best_d = 1j, -1.0
        for w in np.geomspace(0.1, 1e3, 41):
            x = complex(0.0, w) if dt is None else complex(np.exp(1j * min(w * dt, 3.0)))
            d = float(np.min(np.abs(roots - x)) / max(1.0, abs(x)))
            if d > best_d:
                best, best_d = x, d
        return best

    def _shape(self, x: complex) -> complex:
        """``prod(x - zeros) / prod(x - poles)``: without the gain."""
        return complex(np.prod(x - self.zeros) / np.prod(x - self.poles))

    # ------------------------------------------------------------ views

    def __call__(self, x: Any) -> Any:
        """The value at ``x`` (complex s or z), over arrays."""
        x = np.asarray(x, dtype=complex)
        num = np.prod(x[..., None] - self.zeros, axis=-1)
        den = np.prod(x[..., None] - self.poles, axis=-1)
        return self.gain * num / den

    def tf(self) -> control.TransferFunction:
        """As a ``control.TransferFunction`` (for display only)."""
        import control

        tf: control.TransferFunction = control.zpk(self.zeros, self.poles, self.gain,
                                                   self.dt if self.dt else 0)
        return tf

    def ss(self) -> control.StateSpace:
        """A realisation with exact boundary poles (module docstring)."""
        if "ss" not in self._cache:
            self._cache["ss"] = self._realise()
        sys: control.StateSpace = self._cache["ss"]
        return sys

    def _sections(self) -> list[tuple[list[complex], list[complex]]]:
        """``(zeros, poles)`` of each section, boundary poles first."""
        dt = self.dt
        units = _units(self.poles)
        ordered = ([u for u in units if _on_boundary(u[0], dt)]
                   + [u for u in units if not _on_boundary(u[0], dt)])
        sections: list[tuple[list[complex], list[complex]]] = [
            (list[complex](), u) for u in ordered]
        for unit in sorted(_units(self.zeros), key=len, reverse=True):
            room = [s for s in reversed(sections) if len(s[1]) - len(s[0]) >= len(unit)]
            if not room and len(unit) == 2:
                room = [self._merge_two_real(sections)]
            if not room:
                raise ValueError(f"{self.name or 'the function'} is improper: "
                                 f"{self.zeros.size} zeros, {self.poles.size} poles")
            room[0][0].extend(unit)
        return sections

    def _merge_two_real(self, sections: list[tuple[list[complex], list[complex]]]
                        ) -> tuple[list[complex], list[complex]]:
        """Join two real-pole sections off the boundary into one."""
        single = [s for s in sections if len(s[1]) == 1 and not s[0]
                  and not _on_boundary(s[1][0], self.dt)]
        if len(single) < 2:
            raise ValueError(f"cannot realise {self.name or 'the function'} in sections: "
                             "a complex zero pair needs two free poles off the boundary")
        for s in single[:2]:
            sections.remove(s)
        merged: tuple[list[complex], list[complex]] = ([], single[0][1] + single[1][1])
        sections.append(merged)
        return merged

    def _realise(self) -> control.StateSpace:
        import control

        dt = self.dt if self.dt else 0
        # the boundary sections come first in the chain: the rows of A that hold their
        # states have nothing off the diagonal, so the eigenvalue solver isolates them
        # and returns the integrators exactly
        sys: control.StateSpace | None = None
        for k, (zs, ps) in enumerate(self._sections()):
            sec = control.ss(control.zpk(zs, ps, self.gain if k == 0 else 1.0, dt))
            sys = sec if sys is None else control.series(sys, sec)
        if sys is None:
            sys = control.ss([], [], [], [[self.gain]], dt)
        return sys

    # ------------------------------------------------------------ facts

    def unstable_poles(self) -> int:
        """Poles strictly outside the stability region: Nyquist's P."""
        p = self.poles
        return int(np.sum(p.real > 0) if self.dt is None else np.sum(np.abs(p) > 1.0))

    def boundary_poles(self) -> int:
        """Open-loop poles on the imaginary axis (or the unit circle)."""
        return int(sum(_on_boundary(complex(p), self.dt) for p in self.poles))

    def closed_loop_poles(self) -> Array:
        """Poles of ``L / (1 + L)``, from the sectioned realisation."""
        import control

        poles: Array = np.asarray(control.feedback(self.ss(), 1).poles(), dtype=complex)
        return poles

    def describe(self) -> dict[str, Any]:
        """Zeros, poles and gain as plain values."""
        return {"name": self.name, "zeros": list(self.zeros), "poles": list(self.poles),
                "gain": self.gain, "dt": self.dt}
