"""What the bit-exact scenario scripts share, under CPython and MicroPython alike.

The harness puts this file beside the board files (``/lib`` on MicroPython, on the path
under CPython). Plain Python both run: floats are printed as the hex of their 8 bytes, so
equal strings mean equal floats, to the last bit.
"""

import binascii
import struct


def bits(value):
    """The 8 bytes of a double as hex: equal strings mean equal floats, to the last bit."""
    return binascii.hexlify(struct.pack("<d", float(value))).decode()


def show(label, *values):
    print(label + " " + " ".join(bits(v) for v in values))


class Lcg:
    """A small linear congruential generator (numbers are the same in every interpreter)."""

    def __init__(self, seed):
        self.state = seed

    def next(self):
        self.state = (1103515245 * self.state + 12345) % 2147483648
        return self.state

    def uniform(self, lo, hi):
        return lo + (hi - lo) * (self.next() / 2147483648.0)


def decode(tree):
    """Hex strings of doubles (nested in lists and dicts) back to floats."""
    if isinstance(tree, str):
        return struct.unpack("<d", binascii.unhexlify(tree))[0]
    if isinstance(tree, list):
        return [decode(v) for v in tree]
    return dict((k, decode(v)) for k, v in tree.items())


def floor(v):
    """``math.floor`` with ``int`` and a comparison (exact in IEEE 754)."""
    i = int(v)
    return i - 1 if v < i else i
