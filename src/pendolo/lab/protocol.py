"""The lab's messages from the page: one JSON object per WebSocket text frame.

Every message is an object with a ``type`` and the fields that type has (docs/lab.md, "The
WebSocket's messages")::

    {"type": "start"}                          press START
    {"type": "reset"}                          press RESET (the rig put back)
    {"type": "tap", "impulse": 1.0}            tap the cart [N s], + to the right
    {"type": "controller", "spec": "lqg"}      load another controller (one the page offers)
    {"type": "gains", "gains": {"kp_x": -0.001}}   change some of the cascade's gains
    {"type": "pause", "paused": true}          stop or restart the clock
    {"type": "speed", "speed": 0.5}            simulated seconds per second

:func:`parse_message` checks the shape (JSON, an object, a known type, its fields and no
others); whoever acts on a message checks its values. Every mistake is a
:class:`ProtocolError` whose one-line message the server sends back.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from pendolo.errors import InputError, shown

__all__ = ["FIELDS", "MAX_MESSAGE_CHARS", "Message", "ProtocolError", "parse_message"]

FIELDS: dict[str, tuple[str, ...]] = {
    "start": (),
    "reset": (),
    "tap": ("impulse",),
    "controller": ("spec",),
    "gains": ("gains",),
    "pause": ("paused",),
    "speed": ("speed",),
}
"""Each message type and its fields, all required."""

MAX_MESSAGE_CHARS = 4096
"""The longest message the page has a reason to send (the six gains take 200 characters)."""


class ProtocolError(InputError):
    """A message the server cannot act on; ``about`` is its type when it has a known one."""

    def __init__(self, message: str, about: str | None = None) -> None:
        super().__init__(message)
        self.about = about


@dataclass(frozen=True)
class Message:
    """One message from the page."""

    type: str
    fields: dict[str, Any]


def _no_constants(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def parse_message(text: str) -> Message:
    """The message in ``text``, or a :class:`ProtocolError` saying what is wrong.

    Examples
    --------
    >>> parse_message('{"type": "tap", "impulse": 0.5}')
    Message(type='tap', fields={'impulse': 0.5})
    >>> parse_message('{"type": "tap"}')
    Traceback (most recent call last):
    ...
    pendolo.lab.protocol.ProtocolError: tap: missing field 'impulse'
    """
    if len(text) > MAX_MESSAGE_CHARS:
        raise ProtocolError(f"message too long: {len(text)} characters, at most "
                            f"{MAX_MESSAGE_CHARS}")
    try:
        doc = json.loads(text, parse_constant=_no_constants)
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"not valid JSON ({' '.join(str(exc).split())}): "
                            f"{shown(text, 40)}") from None
    if not isinstance(doc, dict):
        raise ProtocolError(f"a message must be a JSON object with a 'type', got "
                            f"{shown(doc, 40)}")
    kind = doc.get("type")
    if kind not in FIELDS:
        what = "no 'type'" if "type" not in doc else f"unknown message type {shown(kind, 40)}"
        raise ProtocolError(f"{what}; expected one of {', '.join(FIELDS)}")
    fields = {k: v for k, v in doc.items() if k != "type"}
    expected = FIELDS[kind]
    for name in fields:
        if name not in expected:
            wanted = ", ".join(expected) if expected else "no other field"
            raise ProtocolError(f"{kind}: unknown field {shown(name, 40)}; expected {wanted}",
                                kind)
    for name in expected:
        if name not in fields:
            raise ProtocolError(f"{kind}: missing field {name!r}", kind)
    return Message(kind, fields)
