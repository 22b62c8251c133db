"""``pendolo rig``'s mistakes: missing, busy-less and silent ports, bad options, bad paths.

Each is caught before any work (and ``/dev/ptmx`` is a port that never answers: a new
pseudo-terminal nobody serves, so ``--timeout 0.3`` ends it quickly).
"""

from __future__ import annotations

from pendolo.controllers.policy_file import PolicyFile, policy_bytes
from pendolo.params import preset

from .cases import Case, case

SEND = ("rig", "send", "--port")


def _policy(hidden: int, depth: int = 1) -> bytes:
    """A policy file for the thesis' rig with ``depth`` hidden layers of ``hidden`` units
    (zero weights)."""
    s = preset().sensors
    layers, width = [], 6
    for _ in range(depth):
        layers.append(([[0.0] * width] * hidden, [0.0] * hidden))
        width = hidden
    layers.append(([[0.0] * width], [0.0]))
    return policy_bytes(PolicyFile(env="pendolo/Balance-v0", T_s=0.005,
                                   m_per_tick=1.0 / s.ticks_per_m,
                                   rad_per_tick=1.0 / s.ticks_per_rad, scale=[1.0] * 6,
                                   tau_f=[0.0] * 3, duty_limit=1.0, layers=layers))

CASES: list[Case] = [
    case(*SEND, "/nonexistent", "start",
         expect="pendolo rig: error: --port '/nonexistent': no such port"),
    case(*SEND, "", "start", expect="--port must name a serial port, got ''"),
    case(*SEND, "/dev/ptmx", "start", "--timeout", "0.3",
         expect=("--port '/dev/ptmx': no answer to START from the board in 0.3 s",)),
    case(*SEND, "/dev/null", "stop", expect="--port '/dev/null': cannot open the port"),
    case(*SEND, "file.txt", "reset", expect="--port 'file.txt': cannot open the port"),
    case(*SEND, "/nonexistent", "start", "--timeout", "0",
         expect="--timeout must be >= 0.1 s and <= 60 s, got 0.0"),
    case(*SEND, "/nonexistent", "start", "--baud", "0",
         expect="--baud must be >= 1 and <= 20000000, got 0"),
    case(*SEND, "/nonexistent", "go", expect="argument command: invalid choice: 'go'"),
    case("rig", "send", "start", expect="the following arguments are required: --port"),
    case("rig", "set", "--port", "/nonexistent",
         expect="give --gains, --controller, --rate or --ts: nothing to set"),
    case("rig", "set", "--port", "/nonexistent", "--gains", "best",
         expect="--gains must be a preset (theory, practical, tuned) or a TOML file, got "
                "'best'"),
    case("rig", "set", "--port", "/nonexistent", "--gains", "tuned", "--controller", "lqg",
         expect="--gains and --controller: give one"),
    case("rig", "set", "--port", "/nonexistent", "--controller", "swing",
         expect="--controller: controller spec 'swing': unknown law 'swing'"),
    case("rig", "set", "--port", "/nonexistent", "--controller", "policy:big.npz",
         files={"big.npz": _policy(64, 2)},   # 15 + 3 + 64 x 7 + 64 x 65 + 65 floats
         expect="--controller policy:big.npz: the policy law takes 4691 floats and the "
                "board stages at most 1024: make it smaller"),
    case("rig", "virtual", "--controller", "policy:big.npz", files={"big.npz": _policy(64, 2)},
         expect="the policy law takes 4691 floats and the board stages at most 1024"),
    case("rig", "set", "--port", "/nonexistent", "--controller", "policy:ok.npz",
         files={"ok.npz": _policy(16)}, expect="--port '/nonexistent': no such port"),
    case("rig", "set", "--port", "/nonexistent", "--rate", "70000",
         expect="--rate must be >= 0 and <= 65535, got 70000"),
    case("rig", "set", "--port", "/nonexistent", "--ts", "0.5",
         expect="--ts must be >= 0.0001 s and <= 0.1 s, got 0.5"),
    case("rig", "set", "--port", "/nonexistent", "--gains", "tuned",
         expect="--port '/nonexistent': no such port"),
    case("rig", "log", "--port", "/nonexistent", expect="--duration S is required"),
    case("rig", "log", "--port", "/nonexistent", "--duration", "0",
         expect="--duration must be > 0 s and <= 3600 s, got 0.0"),
    case("rig", "log", "--port", "/nonexistent", "--duration", "nan",
         expect="--duration must be > 0 s and <= 3600 s, got nan"),
    case("rig", "log", "--port", "/nonexistent", "--dump", "--duration", "1",
         expect="--duration and --dump"),
    case("rig", "log", "--port", "/nonexistent", "--duration", "5", "-o", "run.txt",
         expect="-o must name a .csv file, got 'run.txt'"),
    case("rig", "log", "--port", "/nonexistent", "--duration", "5", "-o", "adir",
         expect="-o must name a .csv file, got 'adir'"),
    case("rig", "log", "--port", "/nonexistent", "--duration", "5", "-o", "run.csv",
         expect="--port '/nonexistent': no such port"),
    case("rig", "log", "--port", "/dev/ptmx", "--duration", "5", "-o", "run.csv",
         "--timeout", "0.3", expect="no answer to INFO from the board in 0.3 s"),
    case("rig", "monitor", "--port", "/nonexistent", "--duration", "-1",
         expect="--duration must be > 0 s"),
    case("rig", "monitor", "--port", "/nonexistent", "--plot",
         expect="--plot needs"),
    case("rig", "monitor", "--port", "/nonexistent", expect="no such port"),
    case("rig", "flash", "/nonexistent", expect="no firmware image there; run make firmware"),
    case("rig", "flash", "/nonexistent", "--image", "adir", expect="--image 'adir'"),
    case("rig", "flash", "/nonexistent", "--image", ".",
         files={"main.py": "print(1)\n"}, expect="PORT '/nonexistent': no such port"),
    case("rig", "virtual", "--link", "adir", expect="--link 'adir' is a directory"),
    case("rig", "virtual", "--link", "file.txt",
         expect="--link 'file.txt' exists and is not a symbolic link"),
    case("rig", "virtual", "--link", "nowhere/L", expect="directory 'nowhere' does not exist"),
    case("rig", "virtual", "--link", "", expect="--link must name a path, got ''"),
    case("rig", "virtual", "--tilt", "45", expect="--tilt must be >= -20 deg and <= 20 deg"),
    case("rig", "virtual", "--seed", "-1", expect="--seed must be an integer >= 0"),
    case("rig", "virtual", "--controller", "lqg:missing.toml",
         expect="missing.toml: cannot read LQG design file"),
    case("rig", "virtual", "--params", "bad.toml", files={"bad.toml": "[cartpole]\nM = -1\n"},
         expect="cartpole.M must be >= 0.01 kg"),
]
