"""Wire format v1 (little-endian), as ``crates/coham-serve/src/wire.rs`` and
``crates/coham-serve/include/coham_wire.h`` define it; ``docs/protocol.md`` explains it.

The packets' layouts are declared once here, as fields in wire order (:data:`INPUT_FIELDS`,
:data:`CONTROL_FIELDS`, :data:`OUTPUT_FIELDS`): the struct formats, sizes and offsets come from
them. ``tests/test_wire_layout.py`` checks them, field by field, against the Rust that writes and
reads the packets and against the C header compiled with ``cc`` (``offsetof``, ``sizeof``).
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

#: Input packet (host -> server): (field, struct code) in wire order; ``crc32`` of the rest.
INPUT_FIELDS: tuple[tuple[str, str], ...] = (
    ("magic", "4s"),
    ("version", "H"),
    ("kind", "H"),
    ("seq", "I"),
    ("flags", "I"),
    ("t_s", "d"),
    ("nz_g", "d"),
    ("stick_pitch_lbf", "d"),
    ("reserved", "I"),
    ("crc32", "I"),
)
#: Control packet (kind 3): the input's layout, other fields in its words.
CONTROL_FIELDS: tuple[tuple[str, str], ...] = (
    *INPUT_FIELDS[:4],
    ("command", "I"),
    ("zero", "d"),
    ("omega_centrifuge_rad_s", "d"),
    ("theta_cabin_rad", "d"),
    *INPUT_FIELDS[-2:],
)
#: Output packet (server -> host/drive); angles in radians, as the C ABI.
OUTPUT_FIELDS: tuple[tuple[str, str], ...] = (
    *INPUT_FIELDS[:4],
    ("in_seq", "I"),
    ("status_flags", "I"),
    ("reserved0", "I"),
    ("t_s", "d"),
    ("theta_cabin_rad", "d"),
    ("cabin_rate_rad_s", "d"),
    ("cabin_acc_rad_s2", "d"),
    ("omega_centrifuge_rad_s", "d"),
    ("omega_dot_centrifuge_rad_s2", "d"),
    ("mismatch_rad", "d"),
    ("g_sim_g", "d"),
    ("reserved1", "I"),
    ("crc32", "I"),
)


def layout(fields: tuple[tuple[str, str], ...]) -> dict[str, tuple[int, int]]:
    """Each field's ``(offset, size)`` in bytes."""
    out, offset = {}, 0
    for name, code in fields:
        size = struct.calcsize("<" + code)
        out[name] = (offset, size)
        offset += size
    return out


def _body(fields: tuple[tuple[str, str], ...]) -> struct.Struct:
    """The packet without its trailing ``crc32``."""
    assert fields[-1][0] == "crc32"
    return struct.Struct("<" + "".join(code for _, code in fields[:-1]))


_INPUT = _body(INPUT_FIELDS)
_OUTPUT = _body(OUTPUT_FIELDS)
_CRC = struct.Struct("<I")
INPUT_LEN = _INPUT.size + _CRC.size
OUTPUT_LEN = _OUTPUT.size + _CRC.size
MAGIC_INPUT, MAGIC_OUTPUT = b"COHM", b"COHC"
VERSION = 1
KIND_INPUT, KIND_OUTPUT, KIND_CONTROL = 1, 2, 3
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
assert _body(CONTROL_FIELDS).size == _INPUT.size, "a control packet is an input packet of kind 3"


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
    body = _INPUT.pack(
        MAGIC_INPUT, VERSION, KIND_INPUT, seq & 0xFFFFFFFF, flags, t_s, nz_g, stick_pitch_lbf, 0
    )
    return body + _CRC.pack(zlib.crc32(body))


def pack_control(command: int, omega_centrifuge_rad_s: float = 0.0, theta_cabin_rad: float = 0.0) -> bytes:
    """A control packet (kind 3): :data:`CONTROL_STOP`, :data:`CONTROL_RELEASE`, or
    :data:`CONTROL_START_STATE` with the drive's arm rate [rad/s] and cabin angle [rad]."""
    if command not in (CONTROL_STOP, CONTROL_RELEASE, CONTROL_START_STATE):
        raise ValueError(
            f"control command: expected 1 (stop), 2 (release) or 3 (start state), got {command!r}"
        )
    body = _INPUT.pack(
        MAGIC_INPUT, VERSION, KIND_CONTROL, 0, command, 0.0, omega_centrifuge_rad_s, theta_cabin_rad, 0
    )
    return body + _CRC.pack(zlib.crc32(body))


def unpack_output(data: bytes) -> OutputPacket:
    """Check and read an output packet; ``ValueError`` names what is wrong."""
    if len(data) != OUTPUT_LEN:
        raise ValueError(f"output packet: expected {OUTPUT_LEN} bytes, got {len(data)}")
    if zlib.crc32(data[: _OUTPUT.size]) != _CRC.unpack(data[_OUTPUT.size :])[0]:
        raise ValueError("output packet: bad crc32")
    magic, version, kind, seq, in_seq, flags, _, *values, _ = _OUTPUT.unpack(data[: _OUTPUT.size])
    if magic != MAGIC_OUTPUT or version != VERSION or kind != KIND_OUTPUT:
        raise ValueError(f"output packet: expected COHC v1 kind 2, got {magic!r} v{version} kind {kind}")
    return OutputPacket(seq, in_seq, flags, *values)
