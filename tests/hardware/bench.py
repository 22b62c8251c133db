"""A bench for the firmware's loop: the simulated rig, a link in memory, a host by hand."""

from __future__ import annotations

from typing import Any

from pendolo.controllers import build
from pendolo.hardware import protocol as proto
from pendolo.hardware.firmware import Firmware
from pendolo.hardware.laws import describe
from pendolo.hardware.simulated import MemoryLink, SimulatedHardware, rig_config
from pendolo.params import RigParams, preset


class Bench:
    """The firmware on :class:`SimulatedHardware`, and the host's side of its link."""

    def __init__(self, params: RigParams | None = None, *, hw: Any = None,
                 tilt_deg: float = 2.0, **firmware: Any) -> None:
        self.params = params if params is not None else preset()
        self.hw = hw if hw is not None else SimulatedHardware(self.params, tilt_deg=tilt_deg)
        self.fw = Firmware(self.hw, rig_config(self.params), **firmware)
        self.decoder = proto.Decoder()
        self.seq = 0
        self.frames: list[tuple[int, int, bytes]] = []
        self.read = 0

    @property
    def link(self) -> MemoryLink:
        link = getattr(self.hw, "hw", self.hw).link      # through a Recorder too
        assert isinstance(link, MemoryLink)
        return link

    def send(self, msg_type: int, body: bytes = b"") -> int:
        seq = self.seq
        self.link.inbox += proto.encode_frame(msg_type, seq, body)
        self.seq += 1
        return seq

    def run(self, samples: int) -> None:
        for _ in range(samples):
            self.fw.step(self.hw.wait())
            self.fw.service()
        sent = self.link.sent
        self.frames += self.decoder.feed(b"".join(sent[self.read:]))
        self.read = len(sent)

    def ack(self, seq: int) -> tuple[int, int, int, str]:
        acks = [proto.unpack_ack(b) for t, _, b in self.frames if t == proto.ACK]
        return next(a for a in acks if a[0] == seq)

    def command(self, msg_type: int, body: bytes = b"") -> tuple[int, str]:
        """Send, serve (one sample, more while the board has not read all that was sent:
        it serves SERVICE_BYTES a sample), and return the acknowledgement's code and
        reason."""
        seq = self.send(msg_type, body)
        self.run(1)
        while self.fw.backlog or self.link.inbox:
            self.run(1)
        _, _, code, reason = self.ack(seq)
        return code, reason

    def load(self, spec: str) -> tuple[int, str]:
        return self.load_values(*describe(build(spec, self.params).law))

    def load_values(self, name: str, values: list[float]) -> tuple[int, str]:
        step = proto.PARAMS_PER_FRAME
        for offset in range(0, len(values), step):
            self.send(proto.PARAMS, proto.pack_params(offset, values[offset:offset + step]))
        return self.command(proto.LAW, proto.pack_law(name, len(values)))

    def telemetry(self) -> list[tuple[Any, ...]]:
        return [proto.unpack_telemetry(b) for t, _, b in self.frames if t == proto.TELEMETRY]

    def info(self) -> tuple[Any, ...]:
        assert self.command(proto.REQUEST_INFO)[0] == proto.ACK_OK
        return next(proto.unpack_info(b) for t, _, b in reversed(self.frames)
                    if t == proto.INFO)


def record_counts(law: Any, scenario: str = "hanging", samples: int = 3000,
                  params: RigParams | None = None) -> list[tuple[int, int]]:
    """The counts ``law`` is stepped with in a closed-loop run of the supervisor around
    it on the simulated rig (the calibrated ``(x, phi)`` of every sample in RUN)."""
    from pendolo.controllers.supervisor import Supervisor
    from pendolo.sim.sampled import SampledRig

    params = params if params is not None else preset()
    counts: list[tuple[int, int]] = []
    step = law.step

    def recording(x: int, phi: int) -> float:
        counts.append((x, phi))
        return float(step(x, phi))

    law.step = recording
    sup = Supervisor(law, params)
    rig = SampledRig(params)
    m = rig.reset(scenario)
    for _ in range(samples):
        m, _ = rig.advance(sup.step(m))
    del law.step
    return counts


def duties(law: Any, counts: list[tuple[int, int]]) -> tuple[list[float], list[str]]:
    """``law`` reset and stepped with ``counts``: its duties, and its mode after each."""
    law.reset()
    out, modes = [], []
    for x, phi in counts:
        out.append(law.step(x, phi))
        modes.append(getattr(law, "mode", None))
    return out, modes
