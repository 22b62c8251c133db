"""The page's messages: every malformed one is named in one line."""

from __future__ import annotations

import pytest

from pendolo.lab.protocol import FIELDS, MAX_MESSAGE_CHARS, Message, ProtocolError, parse_message


@pytest.mark.parametrize(("text", "message"), [
    ('{"type": "start"}', Message("start", {})),
    ('{"type": "tap", "impulse": -0.5}', Message("tap", {"impulse": -0.5})),
    ('{"gains": {"kp_x": -0.001}, "type": "gains"}', Message("gains", {"gains": {"kp_x": -0.001}})),
    ('{"type": "speed", "speed": 2}', Message("speed", {"speed": 2})),
])
def test_good_messages(text: str, message: Message) -> None:
    assert parse_message(text) == message


@pytest.mark.parametrize(("text", "words", "about"), [
    ("{bad", "not valid JSON (Expecting property name", None),
    ("", "not valid JSON", None),
    ('{"type": "tap", "impulse": NaN}', "not valid JSON (NaN is not a JSON number)", None),
    ('{"type": "tap", "impulse": Infinity}', "Infinity is not a JSON number", None),
    ("[1, 2]", "a message must be a JSON object with a 'type', got [1, 2]", None),
    ('"start"', "a message must be a JSON object", None),
    ("{}", "no 'type'; expected one of start, reset, tap", None),
    ('{"type": "jump"}', "unknown message type 'jump'", None),
    ('{"type": 3}', "unknown message type 3", None),
    ('{"type": "tap"}', "tap: missing field 'impulse'", "tap"),
    ('{"type": "start", "now": true}', "start: unknown field 'now'; expected no other field",
     "start"),
    ('{"type": "speed", "factor": 2}', "speed: unknown field 'factor'; expected speed", "speed"),
    ("[" * 100_000, "message too long", None),
    ("[" * 4000, "not valid JSON", None),
])
def test_bad_messages_are_named(text: str, words: str, about: str | None) -> None:
    with pytest.raises(ProtocolError) as info:
        parse_message(text)
    assert words in str(info.value) and "\n" not in str(info.value)
    assert info.value.about == about


def test_the_limit_is_far_above_the_longest_message() -> None:
    gains = ", ".join(f'"{k}": -1.2345678901234567e-05' for k in
                      ("kp_phi", "ki_phi", "kd_phi", "kp_x", "ki_x", "kd_x"))
    text = '{"type": "gains", "gains": {' + gains + "}}"
    assert len(text) * 5 < MAX_MESSAGE_CHARS
    assert parse_message(text).type == "gains"
    assert set(FIELDS) == {"start", "reset", "tap", "controller", "gains", "pause", "speed"}
