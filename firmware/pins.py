"""The pin map of the NUCLEO-F446RE on the thesis' rig (thesis ch. 16): one place to edit.

The thesis prints the wiring only as a figure (ch. 16, "Pinout della scheda"); these are
the pins pendolo assumes, chosen for what the STM32F446RE's peripherals can do on them
(docs/hardware.md, "The pin map" says why each):

- the encoders need timers with an encoder mode on two channels: the cart on TIM2
  (CH1 PA0, CH2 PA1: Arduino A0, A1), the rod on TIM3 (CH1 PB4, CH2 PB5: Arduino D5, D4);
- the PWM of the L6203 on an advanced timer channel: TIM1 CH1 on PA8 (D7), 20 kHz
  (the bridge switches up to 100 kHz, ch. 8), with the direction on PA9 (D8) and the
  bridge's ENABLE on PC7 (D9);
- the limit switches and the START/RESET buttons on pins of distinct EXTI lines (one line
  per pin number): left PA10 (D2, line 10), right PB3 (D3, line 3), START PC8 and
  RESET PC9 (ST Morpho CN10, lines 8 and 9, where the thesis put the buttons);
- the serial link to the PC: USART2 (PA2, PA3), which the ST-LINK's USB virtual COM port
  carries; the B1 USER button (PC13) held at boot skips the program (REPL only).

Every input is active low with the pull-up on (a switch or button closes to ground).
The signs make the counts and the duty follow pendolo's conventions: x positive to the
right, phi positive with the rod's top to the left, a positive duty pushing right.
"""

# (timer, channel A pin, channel B pin, sign)
CART_ENCODER = (2, "PA0", "PA1", 1)
ROD_ENCODER = (3, "PB4", "PB5", 1)

# the L6203: IN1 <- PWM (timer, channel, pin), IN2 <- direction, ENABLE
PWM = (1, 1, "PA8")
PWM_HZ = 20000
DIRECTION = "PA9"
ENABLE = "PC7"
MOTOR_SIGN = 1

LEFT_SWITCH = "PA10"
RIGHT_SWITCH = "PB3"
START_BUTTON = "PC8"
RESET_BUTTON = "PC9"
SKIP_BUTTON = "PC13"

# the control loop's tick: a basic timer, no pins
LOOP_TIMER = 6

# ("uart", number, baud rate): USART2 through the ST-LINK; ("usb",): the MCU's own USB
# (PA11/PA12, on a board that has the connector wired)
LINK = ("uart", 2, 921600)
REPL_BAUD = 115200
