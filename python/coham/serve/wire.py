"""Wire format v1 (little-endian), as ``crates/coham-serve/src/wire.rs`` and
``crates/coham-serve/include/coham_wire.h`` define it; ``docs/protocol.md`` explains it."""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

INPUT_LEN = 48
OUTPUT_LEN = 96
#: magic, version, kind, seq, flags, t_s, nz_g, stick_pitch_lbf, reserved (then crc32).
_INPUT = struct.Struct("<4sHHIIdddI")
#: magic, version, kind, seq, in_seq, status_flags, reserved, 8 x f64, reserved (then crc32).
_OUTPUT = struct.Struct("<4sHHIIII8dI")
_CRC = struct.Struct("<I")
#: Input ``flags`` bit 0: the host asks for a soft stop (held while set).
INPUT_FLAG_STOP = 1 << 0
#: Control packet (kind 3) commands.
CONTROL_STOP, CONTROL_RELEASE, CONTROL_START_STATE = 1, 2, 3
#: The server's status bits 16-23, in bit order (``docs/protocol.md``, "The state machine").
SERVER_FLAG_NAMES = (
    "watchdog",
    "time_fault",
    "stop_request",
    "stopping",
    "stopped",
    "resuming",
    "rate_learning",
    "repeat",
)
FLAG_WATCHDOG = 1 << 16
FLAG_TIME_FAULT = 1 << 17
FLAG_STOP_REQUEST = 1 << 18
FLAG_STOPPING = 1 << 19
FLAG_STOPPED = 1 << 20
FLAG_RESUMING = 1 << 21
FLAG_RATE_LEARNING = 1 << 22
FLAG_REPEAT = 1 << 23
assert _INPUT.size + 4 == INPUT_LEN and _OUTPUT.size + 4 == OUTPUT_LEN


@dataclass(frozen=True)
class InputPacket:
    """One input sample (host -> server)."""

    seq: int
    t_s: float
    nz_g: float
    stick_pitch_lbf: float


@dataclass(frozen=True)
class OutputPacket:
    """One output sample (server -> host/drive); angles in radians, as the C ABI."""

    seq: int
    in_seq: int
    status_flags: int
    t_s: float
    theta_cabin_rad: float
    cabin_rate_rad_s: float
    cabin_acc_rad_s2: float
    omega_centrifuge_rad_s: float
    omega_dot_centrifuge_rad_s2: float
    mismatch_rad: float
    g_sim_g: float


def pack_input(seq: int, t_s: float, nz_g: float, stick_pitch_lbf: float, flags: int = 0) -> bytes:
    """An input packet, checksummed (``flags``: :data:`INPUT_FLAG_STOP` or 0)."""
    body = _INPUT.pack(b"COHM", 1, 1, seq & 0xFFFFFFFF, flags, t_s, nz_g, stick_pitch_lbf, 0)
    return body + _CRC.pack(zlib.crc32(body))


def pack_control(command: int, omega_centrifuge_rad_s: float = 0.0, theta_cabin_rad: float = 0.0) -> bytes:
    """A control packet (kind 3): :data:`CONTROL_STOP`, :data:`CONTROL_RELEASE`, or
    :data:`CONTROL_START_STATE` with the drive's arm rate [rad/s] and cabin angle [rad]."""
    if command not in (CONTROL_STOP, CONTROL_RELEASE, CONTROL_START_STATE):
        raise ValueError(
            f"control command: expected 1 (stop), 2 (release) or 3 (start state), got {command!r}"
        )
    body = _INPUT.pack(b"COHM", 1, 3, 0, command, 0.0, omega_centrifuge_rad_s, theta_cabin_rad, 0)
    return body + _CRC.pack(zlib.crc32(body))


def unpack_output(data: bytes) -> OutputPacket:
    """Check and read an output packet; ``ValueError`` names what is wrong."""
    if len(data) != OUTPUT_LEN:
        raise ValueError(f"output packet: expected {OUTPUT_LEN} bytes, got {len(data)}")
    if zlib.crc32(data[:92]) != _CRC.unpack(data[92:])[0]:
        raise ValueError("output packet: bad crc32")
    magic, version, kind, seq, in_seq, flags, _, *values, _ = _OUTPUT.unpack(data[:92])
    if magic != b"COHC" or version != 1 or kind != 2:
        raise ValueError(f"output packet: expected COHC v1 kind 2, got {magic!r} v{version} kind {kind}")
    return OutputPacket(seq, in_seq, flags, *values)
