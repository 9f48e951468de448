"""Finding and starting the server binary ``coham-serve``."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from coham.errors import CohamError

_REPO = Path(__file__).resolve().parents[3]


def binary() -> Path:
    """The ``coham-serve`` binary: ``$COHAM_SERVE_BIN``, else the virtual environment's, else
    one on ``PATH``, else the source tree's ``target/release``. ``make install`` puts it into
    the virtual environment."""
    candidates = [os.environ.get("COHAM_SERVE_BIN"), str(Path(sys.prefix) / "bin" / "coham-serve")]
    candidates += [shutil.which("coham-serve"), str(_REPO / "target" / "release" / "coham-serve")]
    for c in candidates:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return Path(c)
    raise CohamError(
        "the server binary coham-serve was not found: build it with `make install` "
        "(or `cargo build --release -p coham-serve`), or set COHAM_SERVE_BIN"
    )


def start_server(args: list[str], timeout_s: float = 10.0) -> subprocess.Popen:
    """Start ``coham-serve ARGS`` and return once it says it is listening (its stderr stays
    readable on ``.stderr``). Raises :class:`CohamError` with its message if it stops first."""
    proc = subprocess.Popen([str(binary()), *args], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if line:
            seen.append(line)
            if "listening" in line:
                return proc
        elif proc.poll() is not None:
            break
    proc.kill()
    raise CohamError("coham-serve did not start: " + "".join(seen).strip())
