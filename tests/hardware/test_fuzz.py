"""The frame decoder fuzzed: random, truncated, bit-flipped and concatenated frames.

Each hypothesis example draws a seed and rates and builds a whole stream from them (a
batch of frames, so that the 10^5 frames and more run in seconds): frames of random types,
numbers and bodies, some with bits flipped, some cut short, some with their delimiter
lost (merged with the next), random bytes between them, the stream fed in random pieces.
The decoder must never raise, must accept every frame left intact (it resynchronises at
the next delimiter) and nothing else: not one corrupted frame.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pendolo.hardware import protocol as proto

FRAMES_PER_EXAMPLE = 2000
EXAMPLES = 60                        # 1.2e5 frames in all


@dataclass
class Batch:
    stream: bytes
    sent: list[tuple[int, int, bytes]]
    """Every frame, by its sequence number."""
    intact: list[tuple[int, int, bytes]]
    """The frames left whole, between two delimiters that are there."""
    corrupted: int


def make_batch(seed: int, p_flip: float, p_cut: float, p_merge: float,
               p_garbage: float) -> Batch:
    rng = random.Random(seed)
    pieces: list[bytes] = []
    sent: list[tuple[int, int, bytes]] = []
    intact: list[tuple[int, int, bytes]] = []
    corrupted = 0
    merged = False                   # the previous frame lost its delimiter
    for seq in range(FRAMES_PER_EXAMPLE):
        if rng.random() < p_garbage:             # noise on the line, then a delimiter
            noise = rng.randbytes(rng.randrange(1, 60))
            pieces.append(noise + b"\x00")
            merged = False
        body = rng.randbytes(rng.choice((0, 1, 22, 60, 245)))
        frame = (rng.randrange(256), seq, body)
        sent.append(frame)
        wire = bytearray(proto.encode_frame(*frame))
        roll = rng.random()
        if roll < p_flip:                        # 1 to 3 bits flipped, not the delimiter
            for _ in range(rng.randrange(1, 4)):
                i = rng.randrange(len(wire) - 1)
                wire[i] ^= 1 << rng.randrange(8)
            bad = bytes(wire) != proto.encode_frame(*frame)
        elif roll < p_flip + p_cut:              # cut short, its delimiter kept
            wire = wire[:rng.randrange(len(wire) - 1)] + b"\x00"
            bad = True
        else:
            bad = False
        lost_delimiter = rng.random() < p_merge
        if lost_delimiter:
            wire = wire[:-1]
        if bad or merged or lost_delimiter:
            corrupted += 1
        else:
            intact.append(frame)
        merged = lost_delimiter
        pieces.append(bytes(wire))
    return Batch(b"".join(pieces), sent, intact, corrupted)


def feed(stream: bytes, rng: random.Random) -> tuple[proto.Decoder, list]:
    dec = proto.Decoder()
    got = []
    i = 0
    while i < len(stream):
        n = rng.choice((1, 7, 64, 1000, 100_000))
        got += dec.feed(stream[i:i + n])
        i += n
    return dec, got


TOTALS = {"frames": 0, "corrupted": 0}


@pytest.mark.slow
@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), p_flip=st.floats(0.0, 0.5),
       p_cut=st.floats(0.0, 0.2), p_merge=st.floats(0.0, 0.2), p_garbage=st.floats(0.0, 0.2))
def test_the_decoder_accepts_exactly_the_intact_frames(seed: int, p_flip: float, p_cut: float,
                                                       p_merge: float, p_garbage: float) -> None:
    batch = make_batch(seed, p_flip, p_cut, p_merge, p_garbage)
    dec, got = feed(batch.stream, random.Random(seed + 1))
    # nothing corrupted accepted: what comes out is frames as sent, in order (a corrupted
    # neighbour may leave a frame whole: a flip that makes the next frame's first byte a
    # zero gives a lost delimiter back) ...
    assert all(frame == batch.sent[frame[1]] for frame in got)
    assert [frame[1] for frame in got] == sorted({frame[1] for frame in got})
    # ... and nothing intact lost: the decoder resynchronises at every delimiter
    assert set(f[1] for f in batch.intact) <= set(f[1] for f in got)
    assert dec.frames == len(got)
    TOTALS["frames"] += len(batch.sent)
    TOTALS["corrupted"] += batch.corrupted


def test_the_fuzzing_saw_enough() -> None:
    # runs after the fuzz test (file order); alone it checks one batch instead
    if TOTALS["frames"] == 0:
        batch = make_batch(0, 0.3, 0.1, 0.1, 0.1)
        got = feed(batch.stream, random.Random(1))[1]
        assert set(batch.intact) <= set(got) <= set(batch.sent)
        return
    assert TOTALS["frames"] >= 100_000 and TOTALS["corrupted"] >= 10_000, TOTALS
    print(f"fuzzed {TOTALS['frames']} frames, {TOTALS['corrupted']} of them corrupted")


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=3000))
def test_any_bytes_never_raise(data: bytes) -> None:
    dec = proto.Decoder()
    for kind, seq, body in dec.feed(data):   # what passes is a well-formed frame
        assert 0 <= kind < 256 and 0 <= seq < 65536 and len(body) <= 246
    dec.feed(b"\x00" + proto.encode_frame(proto.ACK, 5, b"ok"))
    assert dec.frames >= 1                   # and decoding goes on after any prefix
