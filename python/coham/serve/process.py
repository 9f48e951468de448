"""Finding and starting the server binary ``coham-serve``."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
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


class Server(subprocess.Popen):
    """A running ``coham-serve``; its stderr is read continuously by a thread (so its reports
    can never fill the pipe and stall it) into :attr:`lines`; :meth:`stop` ends it and returns
    everything it said."""

    lines: list[str]

    def stop(self, timeout_s: float = 20.0) -> str:
        self.terminate()
        try:
            self.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.kill()
            self.wait()
        self._reader.join(timeout=5)
        return "".join(self.lines)


def start_server(args: list[str], timeout_s: float = 10.0) -> Server:
    """Start ``coham-serve ARGS`` and return once it says it is listening. Raises
    :class:`CohamError` with what it said if it stops first or stays silent ``timeout_s``."""
    proc = Server([str(binary()), *args], stderr=subprocess.PIPE, text=True)
    proc.lines = []
    listening = threading.Event()

    def drain() -> None:
        for line in proc.stderr:
            proc.lines.append(line)
            if "listening" in line:
                listening.set()

    proc._reader = threading.Thread(target=drain, daemon=True)
    proc._reader.start()
    deadline = time.monotonic() + timeout_s
    while not listening.wait(0.05):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            proc.wait()
            proc._reader.join(timeout=5)
            raise CohamError("coham-serve did not start: " + "".join(proc.lines).strip())
    return proc
