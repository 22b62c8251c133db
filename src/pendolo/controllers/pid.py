"""The firmware's PID (thesis ch. 18), in plain Python that MicroPython runs unchanged.

Conventions
-----------
Every call to :meth:`PID.compute` is one sample; the sample period ``T_s`` [s] is given
to the constructor and never read from a clock. ``error = setpoint - process value``.
The gains ``kp``, ``ki``, ``kd`` are those of the parallel form
``u = kp e + ki integral(e) dt - kd d(pv)/dt``; ``scaling`` says how the firmware's folded
coefficients ``Kc``, ``tauR``, ``tauD`` are made from them (docs/controllers.md):

``"continuous"`` (default; Beauregard's PID_v1 ``SetTunings``)
    ``Kc = kp``, ``tauR = ki T_s``, ``tauD = kd / T_s``: ``ki`` in 1/s, ``kd`` in s.
``"per-sample"`` (the thesis' code read literally: "tauR corrisponde a KI")
    ``Kc = kp``, ``tauR = ki``, ``tauD = kd``: ``ki`` and ``kd`` per sample.
``"berk"`` (Aaron Berk's mbed PID library, which the thesis' class API comes from)
    process value, setpoint and output normalised to 0..1 of their spans;
    ``Kc = kp in_span / out_span``, ``tauR = T_s / tauI`` with ``tauI = kp / ki``,
    ``tauD = (kd / kp) / T_s``; conditional integration; the measurement difference is
    divided by ``T_s`` once more (a derivative ``1/T_s`` times the continuous one).

The two thesis readings run the thesis' six lines (ch. 18)::

    error = setPoint - processVariable
    accError += tauR * error; clamp accError to [outMin, outMax]   # integral, anti-windup
    dMeas = processVariable - prevProcessVariable                  # derivative on measurement
    output = Kc * error + accError - tauD * dMeas                  # clamp to [outMin, outMax]

The ``"berk"`` reading runs Berk's ``PID::compute()``::

    e_n = clamp01((sp - inMin)/inSpan) - clamp01((pv - inMin)/inSpan)
    if not (prevOut_n >= 1 and e_n > 0) and not (prevOut_n <= 0 and e_n < 0): acc += e_n
    dMeas_n = (pv_n - prevPv_n) / T_s
    out_n = clamp01(bias_n + Kc * (e_n + tauR * acc - tauD * dMeas_n))
    output = out_n * outSpan + outMin

Derivative filter (optional; off by default, so the thesis' PID is unchanged)
    ``tau_f`` [s] > 0 low-passes the measurement difference ``dMeas`` of either form before
    ``tauD`` multiplies it: the backward-Euler (implicit) discretisation of
    ``kd s / (tau_f s + 1)`` (Simulink's ``Kd N s / (s + N)`` with ``N = 1 / tau_f``)::

        a = tau_f / (tau_f + T_s)                       # pole in z, 0 <= a < 1
        dMeas_f = a * dMeas_f + (T_s / (tau_f + T_s)) * dMeas  # after line 5, for each form
        output = ... - tauD * dMeas_f

    so ``C_fb(z) = C_sp(z) + tauD (1 - a) (z - 1) / (z - a)``. The pole is real and in
    [0, 1) for every ``tau_f >= 0`` (a bilinear map would put it at ``z < 0``, ringing at
    the Nyquist frequency, for ``tau_f < T_s / 2``); the DC gain of ``dMeas_f / dMeas`` is
    1, so a steady ramp's derivative comes through unchanged. ``dMeas`` is per sample in
    the two thesis readings and per second (normalised) in ``"berk"``; the same ``a``
    serves all three, so each reading's continuous-equivalent derivative ``Kd s``
    (docs/tuning.md) becomes ``Kd s / (tau_f s + 1)``. ``tau_f = 0`` or ``None`` runs the
    unfiltered line 5: bit-identical outputs.

References
----------
- Thesis ch. 18, "La mia implementazione del PID in C" (the six lines and the class API).
- Aaron Berk, mbed PID library, ``PID.cpp`` (2010, MIT; os.mbed.com/users/aberk/code/PID),
  read in the copy abuchan/mbed_wiggle_jig ``PID/PID.cpp``: ``setTunings`` (``tauR_ =
  (1.0 / tauI) * tSample_``, ``tauD_ = tauD / tSample_``, bumpless rescale of
  ``accError_``), ``reset`` (``accError_ = 0``), ``setInterval``, ``compute``.
- Brett Beauregard, Arduino-PID-Library ``PID_v1.cpp`` v1.2.1 (br3ttb/Arduino-PID-Library):
  ``SetTunings`` (``ki = Ki * SampleTimeInSec``, ``kd = Kd / SampleTimeInSec``),
  ``Compute`` (clamped ``outputSum``, ``kd * dInput``), ``Initialize`` (bumpless transfer:
  ``outputSum = *myOutput``, ``lastInput = *myInput``, clamp) and ``SetOutputLimits``.

This file must stay plain Python that MicroPython runs unchanged: no numpy, no dataclasses,
no typing or ``__future__`` imports, no f-strings (``%`` formatting instead).
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import math

__all__ = ["AUTO", "MANUAL", "PID", "SCALINGS"]

MANUAL = 0
"""Mode of a PID whose output is set by hand (Berk's and Beauregard's ``setMode(0)``)."""
AUTO = 1
"""Mode of a PID that computes its output (``setMode(1)``)."""
SCALINGS = ("continuous", "per-sample", "berk")
"""How the gains ``kp, ki, kd`` relate to the sample period: see the module docstring."""


def _number(name, value):
    """``value`` as a float, or TypeError/ValueError naming ``name`` if it is not finite."""
    kind = type(value)
    if kind is float:                          # the per-sample path: a finite float as is
        if value - value == 0.0:               # False for inf and nan
            return value
    elif kind is int:
        return float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError("%s must be a number, got %r" % (name, value))
    if not math.isfinite(value):
        raise ValueError("%s must be a finite number, got %r" % (name, value))
    return float(value)


def _limits(name, limits):
    """A validated ``(low, high)`` pair of floats with ``low < high``."""
    try:
        lo, hi = limits
    except (TypeError, ValueError):
        raise TypeError("%s must be a pair (min, max), got %r" % (name, limits)) from None
    lo = _number(name + " min", lo)
    hi = _number(name + " max", hi)
    if not lo < hi:
        raise ValueError("%s must satisfy min < max, got (%r, %r)" % (name, lo, hi))
    return lo, hi


def _clamp(value, lo, hi):
    """Saturate ``value`` to ``[lo, hi]`` with the thesis' if-else (ch. 13, 18)."""
    if value > hi:
        return hi
    if value < lo:
        return lo
    return value


class PID:
    """The firmware PID: derivative on measurement, clamped integral, clamped output.

    Parameters
    ----------
    kp : float
        Proportional gain [output units per input unit]; may be negative (PID_X, thesis ch. 15).
    ki : float
        Integral gain: [1/s] with ``scaling="continuous"`` or ``"berk"``, per sample with
        ``"per-sample"``.
    kd : float
        Derivative gain: [s] with ``"continuous"`` or ``"berk"``, per sample with
        ``"per-sample"``.
    T_s : float
        Sample period [s], > 0: the time between two calls to :meth:`compute`.
    scaling : {"continuous", "per-sample", "berk"}, keyword-only
        How the gains are folded with ``T_s`` (module docstring). Default ``"continuous"``.
    output_limits : (float, float), keyword-only
        ``(out_min, out_max)``, ``out_min < out_max``; clamp both the integral and the
        output (anti-windup). Default ``(-1.0, 1.0)``, the duty range.
    input_limits : (float, float) or None, keyword-only
        ``(in_min, in_max)``: the span ``"berk"`` normalises the process value and the
        setpoint by (Berk's ``setInputLimits``; values outside are clamped to it). Required
        by ``"berk"``, unused by the other scalings.
    bias : float or None, keyword-only
        Feed-forward [output units] added to the output (Berk's ``setBias``). ``None``: no
        feed-forward; then ``"berk"`` has Berk's offset ``out_min`` (a normalised output of
        0 is ``out_min``), so a symmetric output range needs ``bias=0.0`` to be centred.
    mode : {AUTO, MANUAL}, keyword-only
        Initial mode. Default :data:`AUTO`.
    tau_f : float or None, keyword-only
        Time constant [s] of the first-order filter on the derivative's measurement
        difference (module docstring), finite and >= 0; ``None`` or 0 (default): none.

    Notes
    -----
    ``components`` holds the three terms ``(p, i, d)`` of the last computation in output
    units, so that ``output = clamp(p + i + d)`` (with ``"berk"``,
    ``clamp(offset + p + i + d)``, ``offset = bias`` or ``out_min``); with ``tau_f``, ``d``
    is the filtered term. ``integral`` is the integral term ``i`` as it stands.

    In :data:`MANUAL` mode :meth:`compute` returns the output set by :meth:`set_output`
    and changes nothing (Beauregard's ``Compute`` returns false; Berk's ``compute`` ignores
    the mode, and every scaling here follows Beauregard). Switching to :data:`AUTO` is
    bumpless: the integral starts from the current output and the derivative's memory
    from the current process value, clamped (Beauregard's ``Initialize``); with
    ``"berk"``, Berk's ``reset()``: the accumulated error restarts from 0 and the
    pegged-output memory from the bias or the output.

    The thesis' C API is available under its names: ``setOutputLimits``,
    ``setInputLimits``, ``setMode``, ``setInterval``, ``setSetPoint``,
    ``setProcessValue``, ``setTunings``, ``setBias``, ``compute``, ``reset``.

    Examples
    --------
    >>> pid = PID(0.167, 1.73, 0.0, 0.005)
    >>> pid.update(1.0)     # pv 1 tick, setpoint 0: e = -1, acc = 1.73 * 0.005 * e
    -0.17565
    >>> pid.components
    (-0.167, -0.00865, 0.0)
    """

    def __init__(self, kp, ki, kd, T_s, *, scaling="continuous", output_limits=(-1.0, 1.0),
                 input_limits=None, bias=None, mode=AUTO, tau_f=None):
        if scaling not in SCALINGS:
            raise ValueError("unknown scaling %r; expected one of %s"
                             % (scaling, ", ".join(repr(s) for s in SCALINGS)))
        self._scaling = scaling
        self._T_s = self._check_interval(T_s)
        self._out_min, self._out_max = _limits("output_limits", output_limits)
        if input_limits is None:
            if scaling == "berk":
                raise ValueError("scaling 'berk' needs input_limits (in_min, in_max): the span"
                                 " it normalises by (setInputLimits), got None")
            self._in_min, self._in_max = None, None
        else:
            self._in_min, self._in_max = _limits("input_limits", input_limits)
        self._bias = None if bias is None else _number("bias", bias)
        self._kp, self._ki, self._kd = self._check_gains(kp, ki, kd)
        self._Kc, self._tauR, self._tauD = self._fold()
        self._tau_f = self._check_filter(tau_f)
        self._a, self._b = self._filter_coefficients(self._tau_f, self._T_s)
        self._setpoint = 0.0
        self._check_mode(mode)
        self._auto = mode == AUTO
        self.reset()

    # ---------------------------------------------------------------- validation

    def _check_interval(self, T_s):
        T_s = _number("T_s", T_s)
        if not T_s > 0.0:
            raise ValueError("T_s must be > 0 s, got %r" % T_s)
        return T_s

    def _check_gains(self, kp, ki, kd):
        kp, ki, kd = _number("kp", kp), _number("ki", ki), _number("kd", kd)
        if self._scaling == "berk":
            # Berk's setTunings ignores Kc == 0, tauI < 0 or tauD < 0; we refuse them.
            if kp == 0.0:
                raise ValueError("scaling 'berk' needs kp != 0 (its form is Kc (e + ...)),"
                                 " got kp=0.0")
            if ki / kp < 0.0:
                raise ValueError("scaling 'berk' needs ki of the sign of kp (tauI = kp/ki >= 0),"
                                 " got kp=%r, ki=%r" % (kp, ki))
            if kd / kp < 0.0:
                raise ValueError("scaling 'berk' needs kd of the sign of kp (tauD = kd/kp >= 0),"
                                 " got kp=%r, kd=%r" % (kp, kd))
        return kp, ki, kd

    @staticmethod
    def _check_filter(tau_f):
        if tau_f is None:
            return 0.0
        tau_f = _number("tau_f", tau_f)
        if not tau_f >= 0.0:
            raise ValueError("tau_f must be >= 0 s (0 or None: no filter), got %r" % tau_f)
        return tau_f

    @staticmethod
    def _filter_coefficients(tau_f, T_s):
        """``(a, 1 - a)`` of the derivative filter, ``a = tau_f / (tau_f + T_s)``."""
        return tau_f / (tau_f + T_s), T_s / (tau_f + T_s)

    @staticmethod
    def _check_mode(mode):
        if isinstance(mode, bool) or mode not in (MANUAL, AUTO):
            raise ValueError("mode must be MANUAL (0) or AUTO (1), got %r" % (mode,))

    # ---------------------------------------------------------------- folding

    def _fold(self, gains=None, T_s=None, in_limits=None, out_limits=None):
        """The firmware's ``(Kc, tauR, tauD)`` from the gains, ``T_s`` and the spans.

        Arguments left ``None`` are the current ones; nothing is stored, so a setter can
        validate its new values before it changes anything.
        """
        kp, ki, kd = self.gains if gains is None else gains
        T_s = self._T_s if T_s is None else T_s
        if self._scaling == "continuous":
            folded = (kp, ki * T_s, kd / T_s)
        elif self._scaling == "per-sample":
            folded = (kp, ki, kd)
        else:
            in_min, in_max = self.input_limits if in_limits is None else in_limits
            out_min, out_max = self.output_limits if out_limits is None else out_limits
            folded = (kp * (in_max - in_min) / (out_max - out_min),  # real units -> 0..1
                      0.0 if ki == 0.0 else T_s / (kp / ki),         # T_s / tauI
                      (kd / kp) / T_s)                               # tauD [s] / T_s
        for k in range(3):  # no zip(strict=...) in MicroPython
            if not math.isfinite(folded[k]):
                raise ValueError("%s must be finite, got %r from kp=%r, ki=%r, kd=%r, T_s=%r"
                                 % (("Kc", "tauR", "tauD")[k], folded[k], kp, ki, kd, T_s))
        return folded

    # ---------------------------------------------------------------- state

    def reset(self):
        """Forget the past: integral, derivative memory and filter, output, terms back to 0.

        The gains, limits, ``T_s``, scaling, mode and setpoint are kept; the process value
        and its memory become 0.
        """
        self._pv = 0.0
        self._prev_pv = 0.0
        self._dmeas = 0.0                         # the (filtered) measurement difference
        self._acc = 0.0
        self._output = 0.0
        self._p = self._i = self._d = 0.0
        self._prev_out_n = self._pegging_memory()

    def _pegging_memory(self):
        """Berk's ``prevControllerOutput_`` after ``reset()``: the bias or the output, 0..1."""
        if self._scaling != "berk":
            return 0.0
        start = self._output if self._bias is None else self._bias
        return (start - self._out_min) / (self._out_max - self._out_min)

    def _initialize(self):
        """Bumpless transfer from manual to automatic."""
        self._prev_pv = self._pv
        self._dmeas = 0.0
        if self._scaling == "berk":
            self._acc = 0.0                       # Berk's reset(): accError_ = 0
            self._prev_out_n = self._pegging_memory()
        else:
            self._acc = _clamp(self._output, self._out_min, self._out_max)
        self._i = self.integral

    # ---------------------------------------------------------------- computation

    def compute(self):
        """One sample: the output from the stored setpoint and process value.

        Returns
        -------
        float
            The output, within ``output_limits``.
        """
        if not self._auto:
            return self._output
        if self._scaling == "berk":
            self._output = self._compute_berk()
        else:
            self._output = self._compute_thesis()
        return self._output

    def update(self, pv, setpoint=None):
        """Set the process value ``pv`` (and the setpoint, if given) and compute: one
        sample. Returns the output."""
        if setpoint is not None:
            self._setpoint = _number("setpoint", setpoint)   # set_setpoint(setpoint)
        self._pv = _number("process value", pv)              # set_process_value(pv)
        return self.compute()

    def _compute_thesis(self):
        lo, hi = self._out_min, self._out_max
        pv = self._pv
        error = self._setpoint - pv                            # 1. error = sp - pv
        acc = _clamp(self._acc + self._tauR * error, lo, hi)   # 2-4. accError, anti-windup
        dMeas = pv - self._prev_pv                             # 5. derivative on measurement
        if self._tau_f > 0.0:                                  #    through the filter:
            dMeas = self._a * self._dmeas + self._b * dMeas    #    backward Euler, pole a
        self._dmeas = dMeas
        output = self._Kc * error + acc - (self._tauD * dMeas)  # 6. Kc e + accError - tauD dMeas
        output = _clamp(output, lo, hi)
        self._p = self._Kc * error
        self._d = 0.0 - self._tauD * dMeas
        self._acc = acc
        self._i = acc
        self._prev_pv = pv
        return output

    def _filtered(self, dMeas):
        """The measurement difference through the derivative filter, if there is one."""
        if self._tau_f > 0.0:
            dMeas = self._a * self._dmeas + self._b * dMeas   # backward Euler, pole a
        self._dmeas = dMeas
        return dMeas

    def _scaled(self, value):
        """``value`` in 0..1 of the input span, clamped (Berk's ``scaledPV``)."""
        return _clamp((value - self._in_min) / (self._in_max - self._in_min), 0.0, 1.0)

    def _compute_berk(self):
        out_min = self._out_min
        out_span = self._out_max - out_min
        scaled_pv = self._scaled(self._pv)
        error = self._scaled(self._setpoint) - scaled_pv
        pegged_high = self._prev_out_n >= 1 and error > 0
        pegged_low = self._prev_out_n <= 0 and error < 0
        if not pegged_high and not pegged_low:               # conditional integration
            self._acc += error
        dMeas = (scaled_pv - self._scaled(self._prev_pv)) / self._T_s  # 1/T_s here, in tauD too
        dMeas = self._filtered(dMeas)
        scaled_bias = 0.0 if self._bias is None else (self._bias - out_min) / out_span
        Kc, tauR, tauD = self._Kc, self._tauR, self._tauD
        out_n = scaled_bias + Kc * (error + (tauR * self._acc) - (tauD * dMeas))
        out_n = _clamp(out_n, 0.0, 1.0)
        self._p = out_span * Kc * error
        self._i = out_span * Kc * tauR * self._acc
        self._d = 0.0 - out_span * Kc * tauD * dMeas
        self._prev_out_n = out_n
        self._prev_pv = self._pv
        # Berk returns out_n * outSpan + outMin; the clamp only undoes its rounding
        # (1 * (max - min) + min can exceed max by an ulp)
        return _clamp((out_n * out_span) + out_min, out_min, self._out_max)

    # ---------------------------------------------------------------- setters

    def set_setpoint(self, sp):
        """Set the setpoint (``setSetPoint``), in the process value's units."""
        self._setpoint = _number("setpoint", sp)

    def set_process_value(self, pv):
        """Set the process value read this sample (``setProcessValue``)."""
        self._pv = _number("process value", pv)

    def set_output(self, value):
        """Set the output by hand, clamped to the output limits (for :data:`MANUAL` mode)."""
        self._output = _clamp(_number("output", value), self._out_min, self._out_max)

    def set_mode(self, mode):
        """Switch between :data:`MANUAL` and :data:`AUTO` (``setMode``); bumpless to auto."""
        self._check_mode(mode)
        if mode == AUTO and not self._auto:
            self._initialize()
        self._auto = mode == AUTO

    def set_output_limits(self, out_min, out_max):
        """Set the output clamp (``setOutputLimits``); integral and output are re-clamped."""
        lo, hi = _limits("output_limits", (out_min, out_max))
        folded = self._fold(out_limits=(lo, hi))   # kp stays in real units: Kc has the spans
        self._out_min, self._out_max = lo, hi
        self._Kc, self._tauR, self._tauD = folded
        self._output = _clamp(self._output, lo, hi)
        if self._scaling == "berk":
            self._prev_out_n = _clamp((self._output - lo) / (hi - lo), 0.0, 1.0)
        else:
            self._acc = _clamp(self._acc, lo, hi)
            self._i = self._acc

    def set_input_limits(self, in_min, in_max):
        """Set the input span ``"berk"`` normalises by (``setInputLimits``).

        The accumulated error is rescaled so that the integral term in output units is
        kept (Berk's own rescaling multiplies by the new span over the old one).
        """
        lo, hi = _limits("input_limits", (in_min, in_max))
        if self._scaling == "berk":
            folded = self._fold(in_limits=(lo, hi))
            self._acc *= (self._in_max - self._in_min) / (hi - lo)
            self._dmeas *= (self._in_max - self._in_min) / (hi - lo)   # same rate, new span
            self._Kc, self._tauR, self._tauD = folded
        self._in_min, self._in_max = lo, hi

    def set_interval(self, T_s):
        """Change the sample period (``setInterval``), keeping the integral term.

        The folded coefficients are recomputed from ``kp, ki, kd`` (Berk's ``setInterval``
        scales ``tauD_`` by new/old where its ``tauD / tSample_`` needs old/new), and the
        derivative filter's pole from ``tau_f``; its state keeps the rate it estimates.
        """
        T_s = self._check_interval(T_s)
        folded = self._fold(T_s=T_s)
        if self._scaling == "berk":
            self._acc *= self._T_s / T_s               # Berk: accError_ *= tSample_/interval
        else:
            self._dmeas *= T_s / self._T_s             # a difference per sample: same rate
        self._a, self._b = self._filter_coefficients(self._tau_f, T_s)
        self._T_s = T_s
        self._Kc, self._tauR, self._tauD = folded

    def set_tunings(self, kp, ki, kd):
        """Change the gains (``setTunings``), with the meaning ``scaling`` gives them.

        The integral term is kept (with ``"berk"`` by Berk's bumpless rescaling of the
        accumulated error; it restarts from 0 if the new ``ki`` is 0).
        """
        gains = self._check_gains(kp, ki, kd)
        folded = self._fold(gains=gains)
        if self._scaling == "berk":
            old_gain, new_gain = self._Kc * self._tauR, folded[0] * folded[1]
            self._acc = 0.0 if new_gain == 0.0 else self._acc * old_gain / new_gain
        self._kp, self._ki, self._kd = gains
        self._Kc, self._tauR, self._tauD = folded

    def set_bias(self, bias):
        """Set the feed-forward added to the output (Berk's ``setBias``); ``None``: none."""
        self._bias = None if bias is None else _number("bias", bias)

    def set_derivative_filter(self, tau_f):
        """Set the derivative filter's time constant [s]; ``None`` or 0: none.

        The filter's state (the last measurement difference, filtered or not) is kept, so
        switching the filter on or off does not bump the output.
        """
        tau_f = self._check_filter(tau_f)
        self._a, self._b = self._filter_coefficients(tau_f, self._T_s)
        self._tau_f = tau_f

    # ---------------------------------------------------------------- inspection

    @property
    def setpoint(self):
        """The setpoint, in the process value's units."""
        return self._setpoint

    @setpoint.setter
    def setpoint(self, sp):
        self.set_setpoint(sp)

    @property
    def process_value(self):
        """The last process value given."""
        return self._pv

    @process_value.setter
    def process_value(self, pv):
        self.set_process_value(pv)

    @property
    def output(self):
        """The last output, within ``output_limits``."""
        return self._output

    @property
    def components(self):
        """The terms ``(p, i, d)`` of the last computation, in output units."""
        return (self._p, self._i, self._d)

    @property
    def integral(self):
        """The integral term as it stands, in output units (the thesis' ``accError``)."""
        if self._scaling == "berk":
            out_span = self._out_max - self._out_min
            return out_span * self._Kc * self._tauR * self._acc
        return self._acc

    @property
    def mode(self):
        """:data:`AUTO` or :data:`MANUAL`."""
        return AUTO if self._auto else MANUAL

    @property
    def gains(self):
        """``(kp, ki, kd)`` as given."""
        return (self._kp, self._ki, self._kd)

    @property
    def folded(self):
        """The firmware's coefficients ``(Kc, tauR, tauD)`` made from the gains."""
        return (self._Kc, self._tauR, self._tauD)

    @property
    def T_s(self):
        """The sample period [s]."""
        return self._T_s

    @property
    def scaling(self):
        """How the gains relate to ``T_s``: one of :data:`SCALINGS`."""
        return self._scaling

    @property
    def output_limits(self):
        """``(out_min, out_max)``."""
        return (self._out_min, self._out_max)

    @property
    def input_limits(self):
        """``(in_min, in_max)``, or ``None`` when not set."""
        if self._in_min is None:
            return None
        return (self._in_min, self._in_max)

    @property
    def bias(self):
        """The feed-forward, or ``None``."""
        return self._bias

    @property
    def tau_f(self):
        """The derivative filter's time constant [s]; 0.0: no filter."""
        return self._tau_f

    def __repr__(self):
        text = "PID(kp=%r, ki=%r, kd=%r, T_s=%r, scaling=%r, output_limits=%r" % (
            self._kp, self._ki, self._kd, self._T_s, self._scaling, self.output_limits)
        if self._in_min is not None:
            text += ", input_limits=%r" % (self.input_limits,)
        if self._bias is not None:
            text += ", bias=%r" % (self._bias,)
        if self._tau_f > 0.0:
            text += ", tau_f=%r" % (self._tau_f,)
        return text + ")"

    # ---------------------------------------------------------------- the thesis' C API

    setOutputLimits = set_output_limits
    setInputLimits = set_input_limits
    setMode = set_mode
    setInterval = set_interval
    setSetPoint = set_setpoint
    setProcessValue = set_process_value
    setTunings = set_tunings
    setBias = set_bias
