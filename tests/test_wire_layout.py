"""The wire format's three copies agree, field by field: the Rust that writes and reads the
packets (``crates/coham-serve/src/wire.rs``: its constants, the offsets its ``encode_*`` and
``parse_*`` functions write and read), the hand-written C header (``coham_wire.h``, compiled
with ``cc``: ``offsetof`` and ``sizeof`` of every field, the value of every ``#define``) and
``coham.serve.wire``, the checked Python declaration. A difference fails naming the packet and
the field."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest
from coham.serve import wire

ROOT = Path(__file__).resolve().parents[1]
RUST = (ROOT / "crates/coham-serve/src/wire.rs").read_text()
HEADER = ROOT / "crates/coham-serve/include/coham_wire.h"
SIZES = {"u16": 2, "u32": 4, "f64": 8, "usize": 8}
PY = {"input": wire.INPUT_FIELDS, "control": wire.CONTROL_FIELDS, "output": wire.OUTPUT_FIELDS}
C_STRUCTS = {"input": "CohamWireInput", "control": "CohamWireControl", "output": "CohamWireOutput"}

# -- the Rust -----------------------------------------------------------------------------


def rust_constants() -> dict[str, int]:
    """``pub const NAME: u16/u32/usize = ...;`` (literals, ``a << b`` and earlier names)."""
    out: dict[str, int] = {}
    for name, _, expr in re.findall(r"pub const (\w+): (u16|u32|usize) = (.+?);", RUST):
        out[name] = eval(expr, {"__builtins__": {}}, dict(out))  # ints, << and names only
    return out


def _function(name: str) -> str:
    m = re.search(rf"\npub fn {name}\(.*?\n}}\n", RUST, re.S)
    assert m, f"wire.rs: no function {name}"
    return m[0]


def _reads(fn: str) -> dict[int, tuple[str, int]]:
    """What a ``parse_*`` function reads: offset -> (field, size)."""
    body = _function(fn)
    out = {
        int(off): (name, SIZES[t])
        for name, t, off in re.findall(r"(\w+): (u16|u32|f64)_at\(b, (\d+)\)", body)
    }
    closure = re.search(r"let f = \|k: usize\| f64_at\(b, (\d+) \+ (\d+) \* k\)", body)
    if closure:
        base, stride = map(int, closure.groups())
        for name, k in re.findall(r"(\w+): f\((\d+)\)", body):
            out[base + stride * int(k)] = (name, 8)
    return out


def rust_layout(packet: str) -> dict[str, tuple[int, int]]:
    """Field -> (offset, size) as ``encode_<packet>`` writes it (the bytes it leaves to
    ``out.fill(0)`` are not named)."""
    body = _function(f"encode_{packet}")
    reads = _reads("parse_output" if packet == "output" else "parse_datagram")
    out: dict[str, tuple[int, int]] = {}
    for lo, hi, expr in re.findall(r"out\[(\d+)\.\.(\d+)\]\.copy_from_slice\(&(.+?)\);", body):
        lo, hi = int(lo), int(hi)
        expr = expr.removesuffix(".to_le_bytes()")
        if expr.startswith("p."):
            name = expr[2:]
        elif expr.endswith("_MAGIC"):
            name = "magic"
        elif expr.startswith("KIND_"):
            name = "kind"
        else:
            fixed = {"VERSION": "version", "0u32": "reserved", "crc": "crc32", "c.code()": "command"}
            name = fixed.get(expr) or reads[lo][0]  # a local (the start state): the reader's name
        out[f"{name}@{lo}" if name == "reserved" else name] = (lo, hi - lo)
    loop = re.search(r"let values = \[(.*?)\];.*?out\[(\d+) \+ (\d+) \* k\.\.", body, re.S)
    if loop:
        base, stride = int(loop[2]), int(loop[3])
        for k, expr in enumerate(re.findall(r"p\.(\w+)", loop[1])):
            out[expr] = (base + stride * k, 8)
    return out


# -- the C header -------------------------------------------------------------------------


def c_fields() -> dict[str, list[str]]:
    """Each struct's field names, in declaration order, from the header's text."""
    text = HEADER.read_text()
    out = {}
    for body, name in re.findall(r"typedef struct \{(.*?)\} (\w+);", text, re.S):
        out[name] = re.findall(r"^\s*(?:char|uint16_t|uint32_t|double)\s+(\w+)(?:\[\d+\])?;", body, re.M)
    return out


@pytest.fixture(scope="module")
def c_layout(tmp_path_factory) -> tuple[dict[str, dict[str, tuple[int, int]]], dict[str, int]]:
    """Every struct field's (offset, size) and every #define's value, from the compiled header."""
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    # The project's set-up needs a C compiler (make test builds the C examples): none is a failure.
    assert cc is not None, "no C compiler (cc, gcc or clang) on PATH to compile coham_wire.h with"
    defines = re.findall(r"^#define (COHAM_WIRE_\w+) ", HEADER.read_text(), re.M)
    lines = ["#include <stdio.h>", '#include "coham_wire.h"', "int main(void) {"]
    for struct_name, fields in c_fields().items():
        for f in fields:
            lines.append(
                f'    printf("field {struct_name} {f} %zu %zu\\n", offsetof({struct_name}, {f}), '
                f"sizeof((({struct_name} *)0)->{f}));"
            )
        lines.append(f'    printf("size {struct_name} %zu\\n", sizeof({struct_name}));')
    lines += [f'    printf("define {d} %llu\\n", (unsigned long long)({d}));' for d in defines]
    lines += ["    return 0;", "}"]
    d = tmp_path_factory.mktemp("wire_c")
    (d / "layout.c").write_text("\n".join(lines) + "\n")
    exe = d / "layout"
    subprocess.run(
        [
            cc,
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{HEADER.parent}",
            str(d / "layout.c"),
            "-o",
            str(exe),
        ],
        check=True,
        capture_output=True,
    )
    structs: dict[str, dict[str, tuple[int, int]]] = {}
    values: dict[str, int] = {}
    for line in subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.splitlines():
        kind, *rest = line.split()
        if kind == "field":
            structs.setdefault(rest[0], {})[rest[1]] = (int(rest[2]), int(rest[3]))
        elif kind == "size":
            structs.setdefault(rest[0], {})["<size>"] = (0, int(rest[1]))
        else:
            values[rest[0]] = int(rest[1])
    return structs, values


# -- the comparisons ----------------------------------------------------------------------


def _differences(packet: str, a_name: str, a: dict, b_name: str, b: dict) -> list[str]:
    out = []
    for field in sorted(set(a) | set(b), key=lambda f: (a.get(f) or b.get(f))[0]):
        if a.get(field) != b.get(field):
            show = lambda v: "absent" if v is None else f"offset {v[0]}, {v[1]} bytes"  # noqa: E731
            out.append(f"{packet}.{field}: {a_name} {show(a.get(field))}, {b_name} {show(b.get(field))}")
    return out


def _canonical(fields: dict[str, tuple[int, int]]) -> dict[str, tuple[int, int]]:
    """``reserved0``/``reserved1`` (C, Python) as Rust names them: ``reserved@OFFSET``."""
    return {(f"reserved@{v[0]}" if re.fullmatch(r"reserved\d*", k) else k): v for k, v in fields.items()}


@pytest.mark.parametrize("packet", list(PY))
def test_wire_py_is_the_rust_layout(packet):
    py = _canonical(wire.layout(PY[packet]))
    rust = rust_layout(packet)
    if packet == "control":  # encode_control zero-fills the bytes it does not name
        assert "out.fill(0);" in _function("encode_control")
        py = {k: v for k, v in py.items() if k in rust or k in ("seq", "zero", "reserved@40")}
        rust = {**{k: v for k, v in py.items() if k not in rust}, **rust}
    diffs = _differences(packet, "wire.rs", rust, "wire.py", py)
    assert not diffs, "\n".join(diffs)
    consts = rust_constants()
    length = consts["OUTPUT_LEN" if packet == "output" else "INPUT_LEN"]
    assert sum(size for _, size in wire.layout(PY[packet]).values()) == length, f"{packet}: length"


@pytest.mark.parametrize("packet", ["input", "output"])
def test_the_rust_reads_what_it_writes(packet):
    reads = _reads("parse_output" if packet == "output" else "parse_datagram")
    written = {lo: (name, size) for name, (lo, size) in rust_layout(packet).items()}
    for lo, (name, size) in reads.items():
        if name in ("omega_centrifuge_rad_s", "theta_cabin_rad") and packet == "input":
            continue  # the control packet's fields, read from the input's words
        assert written.get(lo) == (name, size), (
            f"{packet}.{name}: read at {lo} ({size} bytes), written {written.get(lo)}"
        )


@pytest.mark.parametrize("packet", list(PY))
def test_the_c_header_is_wire_py(packet, c_layout):
    structs, _ = c_layout
    c = dict(structs[C_STRUCTS[packet]])
    size = c.pop("<size>")[1]
    assert list(c) == [n for n, _ in PY[packet]], f"{packet}: C fields {list(c)}"
    diffs = _differences(packet, C_STRUCTS[packet], c, "wire.py", wire.layout(PY[packet]))
    assert not diffs, "\n".join(diffs)
    assert size == sum(s for _, s in wire.layout(PY[packet]).values()), f"{packet}: sizeof"


def test_the_constants_agree(c_layout):
    _, c = c_layout
    rust = rust_constants()
    codes = {n.upper(): int(v) for n, v in re.findall(r"Control::(\w+)(?: \{ \.\. \})? => (\d+),", RUST)}
    rows = [
        ("version", rust["VERSION"], c["COHAM_WIRE_VERSION"], wire.VERSION),
        ("kind input", rust["KIND_INPUT"], c["COHAM_WIRE_KIND_INPUT"], wire.KIND_INPUT),
        ("kind output", rust["KIND_OUTPUT"], c["COHAM_WIRE_KIND_OUTPUT"], wire.KIND_OUTPUT),
        ("kind control", rust["KIND_CONTROL"], c["COHAM_WIRE_KIND_CONTROL"], wire.KIND_CONTROL),
        ("input stop flag", rust["INPUT_FLAG_STOP"], c["COHAM_WIRE_INPUT_STOP"], wire.INPUT_FLAG_STOP),
        ("control stop", codes["STOP"], c["COHAM_WIRE_CONTROL_STOP"], wire.CONTROL_STOP),
        ("control release", codes["RELEASE"], c["COHAM_WIRE_CONTROL_RELEASE"], wire.CONTROL_RELEASE),
        (
            "control start state",
            codes["STARTSTATE"],
            c["COHAM_WIRE_CONTROL_START_STATE"],
            wire.CONTROL_START_STATE,
        ),
    ]
    names = re.search(r"pub const SERVER_FLAG_NAMES: \[&str; \d+\] = \[(.*?)\];", RUST, re.S)
    assert names and tuple(re.findall(r'"(\w+)"', names[1])) == wire.SERVER_FLAG_NAMES
    for i, name in enumerate(wire.SERVER_FLAG_NAMES):
        key = f"FLAG_{name.upper()}"
        rows.append((f"flag {name}", rust[key], c[f"COHAM_WIRE_{key}"], getattr(wire, key)))
        assert rust[key] == 1 << (16 + i), f"flag {name}: bit {16 + i}"
    bad = [f"{what}: wire.rs {r}, coham_wire.h {h}, wire.py {p}" for what, r, h, p in rows if not r == h == p]
    assert not bad, "\n".join(bad)
    magics = dict(re.findall(r'pub const (\w+)_MAGIC: \[u8; 4\] = \*b"(\w{4})";', RUST))
    assert (magics["INPUT"].encode(), magics["OUTPUT"].encode()) == (wire.MAGIC_INPUT, wire.MAGIC_OUTPUT)


def test_a_difference_is_named():
    """The comparison names the packet and the field (a checked copy is no use otherwise)."""
    good = wire.layout(wire.INPUT_FIELDS)
    moved = {**good, "nz_g": (28, 8)}
    assert _differences("input", "wire.rs", good, "wire.py", moved) == [
        "input.nz_g: wire.rs offset 24, 8 bytes, wire.py offset 28, 8 bytes"
    ]
