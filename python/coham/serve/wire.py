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
#: Server status bit: no valid input for the watchdog time (the core is fed a fault).
FLAG_WATCHDOG = 1 << 16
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


def pack_input(seq: int, t_s: float, nz_g: float, stick_pitch_lbf: float) -> bytes:
    """An input packet, checksummed."""
    body = _INPUT.pack(b"COHM", 1, 1, seq & 0xFFFFFFFF, 0, t_s, nz_g, stick_pitch_lbf, 0)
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
