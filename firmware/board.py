"""The board's hardware layer on MicroPython's ``pyb`` (NUCLEO-F446RE, thesis ch. 16).

The methods of the hardware layer (pendolo/hardware/firmware.py) on the real rig:

- the encoders: two timers in encoder mode (x4 quadrature, ``Timer.ENC_AB``); their
  16-bit counters are unwrapped here into counts that never wrap;
- the limit switches and START/RESET: external interrupts that latch a flag (a contact
  shorter than a sample is still seen); a limit switch also sets the duty to 0 at once,
  between samples, and no duty but 0 is driven until the next sample has read it;
- the drive: sign-magnitude on the L6203, PWM on IN1 and the direction on IN2 (the duty
  ``d > 0``: IN2 low, IN1 high a fraction ``d`` of the time; ``d < 0``: IN2 high, IN1
  high ``1 - |d|`` of the time), ENABLE high; both inputs equal brake the motor;
- the tick: a basic timer whose interrupt counts periods; :meth:`Board.wait` sleeps
  (``pyb.wfi``) until the count moves and returns the periods elapsed;
- the link: USART2 through the ST-LINK's virtual COM port (or the MCU's USB), detached
  from the REPL while the program runs, never waited on: a host that does not read
  changes nothing.

Interrupt handlers here allocate nothing (MicroPython forbids it): they set attributes
to ``True`` and write small integers to the timer.
"""

# ruff: noqa: UP031  (%-formatting: every MicroPython port has it; f-strings are a build option)

import pyb


def _timer_af(timer):
    return 1 if timer in (1, 2) else (2 if timer in (3, 4, 5) else 3)


class Encoder:
    """A timer in encoder mode, unwrapped: :meth:`count` never wraps."""

    def __init__(self, timer, pin_a, pin_b, sign):
        self.timer = pyb.Timer(timer, prescaler=0, period=0xFFFF)
        af = getattr(pyb.Pin, "AF%d_TIM%d" % (_timer_af(timer), timer))
        for channel, name in ((1, pin_a), (2, pin_b)):
            pin = pyb.Pin(name, pyb.Pin.AF_PP, pull=pyb.Pin.PULL_UP, alt=af)
            self.timer.channel(channel, pyb.Timer.ENC_AB, pin=pin)
        self.sign = sign
        self.last = self.timer.counter()
        self.total = 0

    def count(self):
        raw = self.timer.counter()
        delta = (raw - self.last) & 0xFFFF
        if delta >= 0x8000:
            delta -= 0x10000
        self.last = raw
        self.total += delta
        return self.sign * self.total


class Board:
    """The hardware layer of the firmware's loop on the rig (module docstring).

    Parameters
    ----------
    pins : module
        The pin map (``pins.py``).
    T_s : float
        The first sample period [s].
    """

    repl = True

    def __init__(self, pins, T_s):
        self.pins = pins
        self.cart = Encoder(*pins.CART_ENCODER)
        self.rod = Encoder(*pins.ROD_ENCODER)
        timer, channel, pin = pins.PWM
        self.pwm_timer = pyb.Timer(timer, freq=pins.PWM_HZ)
        self.pwm = self.pwm_timer.channel(channel, pyb.Timer.PWM, pin=pyb.Pin(pin),
                                          pulse_width=0)
        self.full = self.pwm_timer.period() + 1
        self.direction = pyb.Pin(pins.DIRECTION, pyb.Pin.OUT_PP, value=0)
        self.enable = pyb.Pin(pins.ENABLE, pyb.Pin.OUT_PP, value=1)
        self.sign = pins.MOTOR_SIGN
        self.left = self.right = self.start = self.reset = False
        self._inputs = []
        for name, handler in ((pins.LEFT_SWITCH, self._left), (pins.RIGHT_SWITCH, self._right),
                              (pins.START_BUTTON, self._start),
                              (pins.RESET_BUTTON, self._reset)):
            self._inputs.append(pyb.Pin(name, pyb.Pin.IN, pyb.Pin.PULL_UP))
            pyb.ExtInt(name, pyb.ExtInt.IRQ_FALLING, pyb.Pin.PULL_UP, handler)
        self._open_link(pins.LINK)
        self.ticks = 0
        self.taken = 0
        self.loop_timer = pyb.Timer(pins.LOOP_TIMER)
        self.set_period(T_s)

    # ---------------------------------------------------------------- interrupts

    def _halt(self):
        self.pwm.pulse_width(0)
        self.direction.value(0)                 # both inputs low: the motor brakes

    def _left(self, line):
        self.left = True
        self._halt()

    def _right(self, line):
        self.right = True
        self._halt()

    def _start(self, line):
        self.start = True

    def _reset(self, line):
        self.reset = True

    def _tick(self, timer):
        self.ticks = (self.ticks + 1) & 0x3FFFFFFF

    # ---------------------------------------------------------------- the layer

    def wait(self):
        while self.ticks == self.taken:
            pyb.wfi()
        now = self.ticks
        elapsed = (now - self.taken) & 0x3FFFFFFF
        self.taken = now
        return elapsed

    def read(self):
        state = pyb.disable_irq()
        left, right, start, reset = self.left, self.right, self.start, self.reset
        self.left = self.right = self.start = self.reset = False
        pyb.enable_irq(state)
        level = [pin.value() == 0 for pin in self._inputs]
        return (self.cart.count(), self.rod.count(), left or level[0], right or level[1],
                start, reset)

    def drive(self, duty):
        duty = self.sign * duty
        if self.left or self.right or duty == 0.0:   # a switch since read(): 0 until read
            self._halt()
            return
        if duty > 0.0:
            self.direction.value(0)
            self.pwm.pulse_width(int(min(duty, 1.0) * self.full))
        else:
            self.direction.value(1)
            self.pwm.pulse_width(int((1.0 - min(-duty, 1.0)) * self.full))

    def press(self, start=False, reset=False):
        if start:
            self.start = True
        if reset:
            self.reset = True

    def receive(self):
        link = self.link
        n = link.any()
        if not n:
            return b""
        data = link.read(n)
        return data if data else b""

    def transmit(self, data):
        if self.usb:
            self.link.send(data, timeout=0)      # a host that does not read loses frames
        else:
            self.link.write(data)                # the UART drains at its baud rate

    def set_period(self, T_s):
        tim = self.loop_timer
        tim.deinit()
        total = round(T_s * tim.source_freq())
        prescaler = (total - 1) // 0x10000
        period = round(total / (prescaler + 1)) - 1
        tim.init(prescaler=prescaler, period=period, callback=self._tick)

    def leave(self):
        self.close()
        if self.usb:
            self.link.setinterrupt(3)
        else:
            self.link.init(self.pins.REPL_BAUD)
            pyb.repl_uart(self.link)

    def close(self):
        """Motor off, bridge disabled, the tick stopped."""
        self.loop_timer.deinit()
        self._halt()
        self.enable.value(0)

    # ---------------------------------------------------------------- the link

    def _open_link(self, link):
        self.usb = link[0] == "usb"
        if self.usb:
            self.link = pyb.USB_VCP()
            self.link.setinterrupt(-1)           # 0x03 in a frame is data, not Ctrl-C
        else:
            pyb.repl_uart(None)
            self.link = pyb.UART(link[1], link[2], timeout=0, read_buf_len=1024)
