"""A stand-in for MicroPython's ``pyb`` module: enough of it for firmware/board.py and main.py.

Put at ``/lib/pyb.py`` under MicroPython (test_micropython.py). It logs what the program
sets up (``LOG``), plays the host's bytes into the UART at given ticks (``HOST``: a list of
``(tick, bytes)``), fires scripted events (``SCRIPT``: tick -> ``("switch", pin)`` pulls
the pin low and runs its interrupt, ``("encoder", timer, counter)`` sets a counter), and
collects what the program writes to the UART (``UART_OUT``). Each ``wfi()`` is one tick
of the loop timer; past ``MAX_TICKS`` it raises, so a program that never ends fails.
"""

# ruff: noqa: UP031  (%-formatting: MicroPython runs this file)

LOG = []
HOST = []
SCRIPT = {}
UART_OUT = bytearray()
MAX_TICKS = 500
SOURCE_HZ = 90000000

_timers = {}
_pins = {}
_extints = {}
_uarts = []
_state = {"tick": 0, "irq": False}


class Pin:
    IN = 0
    OUT_PP = 1
    AF_PP = 2
    PULL_NONE = 0
    PULL_UP = 1
    AF1_TIM1 = 1
    AF1_TIM2 = 1
    AF2_TIM3 = 2
    AF2_TIM4 = 2
    AF2_TIM5 = 2

    def __init__(self, name, mode=0, pull=0, value=None, alt=-1):
        self.name = name
        self.level = 1 if value is None else value
        _pins[name] = self

    def value(self, level=None):
        if level is None:
            return self.level
        self.level = level
        return None


class _Channel:
    def __init__(self):
        self.width = 0

    def pulse_width(self, width=None):
        if width is None:
            return self.width
        self.width = width
        if _state["irq"] and width == 0:
            LOG.append("halt")
        return None


class Timer:
    ENC_AB = 3
    PWM = 0

    def __init__(self, n, prescaler=0, period=0xFFFF, freq=None):
        self.n = n
        self.cnt = 0
        self.cb = None
        self.freq = freq
        self._period = period if freq is None else SOURCE_HZ * 2 // freq - 1
        self.pins = {}
        _timers[n] = self

    def channel(self, ch, mode, pin=None, pulse_width=0):
        self.pins[ch] = pin.name
        if mode == Timer.ENC_AB and ch == 2:
            LOG.append("encoder:%d:%s:%s" % (self.n, self.pins[1], self.pins[2]))
        if mode == Timer.PWM:
            LOG.append("pwm:%d:%d:%s:%d" % (self.n, ch, pin.name, self.freq))
            return _Channel()
        return None

    def counter(self):
        return self.cnt

    def period(self):
        return self._period

    def source_freq(self):
        return SOURCE_HZ

    def init(self, prescaler=0, period=0xFFFF, callback=None):
        self.cb = callback
        LOG.append("timer:%d:%d" % (self.n, round(SOURCE_HZ / ((prescaler + 1) * (period + 1)))))

    def deinit(self):
        self.cb = None


class ExtInt:
    IRQ_FALLING = 2

    def __init__(self, name, mode, pull, callback):
        _extints[name] = callback
        LOG.append("extint:%s" % name)


class UART:
    def __init__(self, n, baud, **options):
        self.n = n
        self.inbox = bytearray()
        _uarts.append(self)
        LOG.append("uart:%d:%d" % (n, baud))

    def init(self, baud, **options):
        LOG.append("uart:%d:%d" % (self.n, baud))

    def any(self):
        return len(self.inbox)

    def read(self, n):
        data = bytes(self.inbox[:n])
        self.inbox = self.inbox[n:]
        return data

    def write(self, data):
        UART_OUT.extend(data)
        return len(data)


def repl_uart(uart=None):
    LOG.append("repl_uart:%s" % ("None" if uart is None else "UART"))


def disable_irq():
    return 0


def enable_irq(state):
    pass


def _irq(callback, arg):
    _state["irq"] = True
    try:
        callback(arg)
    finally:
        _state["irq"] = False


def wfi():
    """One tick: the host's bytes, the scripted events, then the loop timer's interrupt."""
    _state["tick"] += 1
    tick = _state["tick"]
    if tick > MAX_TICKS:
        raise RuntimeError("stand-in pyb: the program ran past %d ticks" % MAX_TICKS)
    for at, data in HOST:
        if at == tick and _uarts:
            _uarts[-1].inbox.extend(data)
    event = SCRIPT.get(tick)
    if event is not None and event[0] == "switch":
        _pins[event[1]].level = 0
        LOG.append("switch:%s" % event[1])
        _irq(_extints[event[1]], 0)
    elif event is not None and event[0] == "encoder":
        _timers[event[1]].cnt = event[2]
    for timer in list(_timers.values()):
        if timer.cb is not None:
            _irq(timer.cb, timer)
