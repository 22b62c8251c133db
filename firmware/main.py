"""The rig's program (thesis ch. 16-18): boot the hardware layer and run the firmware's loop.

MicroPython runs this file at boot. It builds the board's hardware layer (board.py, on the
pin map of pins.py), loads the default law and runs the main loop of
pendolo/hardware/firmware.py until the host asks for the REPL. Hold the B1 USER button
during the reset to skip it (the REPL stays on the serial port, for mpremote).

The board's own numbers live here: the sample period, the encoders' scales and the
safety limits (the supervisor's: the host cannot change them).
"""

import board
import micropython
import pins
import pyb

from pendolo.hardware.firmware import Firmware, RigConfig

T_S = 0.005                     # [s], the thesis' TCAMP (ch. 18)
RIG = RigConfig(T_S, ticks_per_rev=2000, rail_ticks=39540, rail_length=0.39)   # ch. 9
SAFETY = {"fall_limit_deg": 30.0, "stall_duty": 0.6, "stall_samples": 40,
          "calibration_samples": 1}
# the gains of `pendolo tune` (the "tuned" preset of pendolo/controllers/gains.py), in the
# cascade's layout of pendolo/hardware/laws.py; the host may load another law in IDLE
DEFAULT_LAW = ("cascade", [0.01414, 0.0, 0.002493, -0.0006743, 0.0, -0.001416, 0.0, 100.0,
                           1.0, 0.01508, 0.01021])


def main():
    if pyb.Pin(pins.SKIP_BUTTON, pyb.Pin.IN, pyb.Pin.PULL_UP).value() == 0:
        return                                  # B1 held: the REPL only
    if hasattr(micropython, "alloc_emergency_exception_buf"):
        micropython.alloc_emergency_exception_buf(100)   # an interrupt's error is shown
    hw = board.Board(pins, T_S)
    try:
        Firmware(hw, RIG, law=DEFAULT_LAW[0], values=DEFAULT_LAW[1], divider=1,
                 **SAFETY).run()
    except Exception:
        hw.leave()                              # the REPL back, to show what happened
        raise
    finally:
        hw.close()


main()
