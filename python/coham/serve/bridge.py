"""Bridges from real flight simulators to ``coham serve``: each turns the simulator's own UDP
output into wire-format v1 input packets.

- :class:`JSBSimBridge`: JSBSim's socket output (``<output type="SOCKET" protocol="UDP">``):
  a ``<LABELS>`` line naming the columns, then one comma-separated line per output step
  (the first value is the simulation time). Properties are picked by their caption.
- :func:`xplane_bridge`: X-Plane's native UDP (not a plugin). With ``xplane=(host, 49000)`` it
  subscribes with ``RREF`` requests (413 bytes: ``"RREF\0"``, int32 frequency, int32 id, the
  dataref's name in 400 bytes) to the datarefs of :data:`XPLANE_RREF_DATAREFS` and X-Plane
  answers each frame with ``"RREF,"`` (``"RREFO"`` before X-Plane 11) and records of an int32 id
  and one float32 value, little-endian; stopping the bridge unsubscribes (frequency 0). It also
  reads ``DATA`` output (records of an int32 index and eight float32 values after a 5-byte
  header) a facility has set up in X-Plane's Data Output screen.

X-Plane's frame rate varies, so the X-Plane bridge is for ``coham serve --clock internal`` (the
server's clock and zero-order hold); its samples carry X-Plane's own time (a float32: exact to
about 1e-4 s after an hour, so not fit for the lockstep time check), and, while X-Plane is paused,
the input's soft-stop flag: the platform ramps to the safe state and resumes with the ramp when
X-Plane runs again.

Each mapping gives, per input (``nz_g``, ``stick_pitch_lbf``), where the value is and a scale:
``value = scale * raw + offset``. The defaults are stated with their sign conventions (JSBSim's
``accelerations/n-pilot-z-norm`` reads -1 in level flight; a normalised elevator command of -1
is full nose-up, taken here as a full aft pull of 32 lbf, the default stick law's end); they
are our assumptions for the F-16 models, to be checked against each facility's setup.
"""

from __future__ import annotations

import socket
import struct
import threading
from collections.abc import Callable
from dataclasses import dataclass

from coham.errors import InputError
from coham.serve.wire import INPUT_FLAG_STOP, pack_input


@dataclass(frozen=True)
class Source:
    """Where one input comes from in the simulator's output, and how it converts."""

    key: str | tuple[int, int] | int  # JSBSim caption; X-Plane DATA (index, slot); RREF id
    scale: float = 1.0
    offset: float = 0.0

    def convert(self, raw: float) -> float:
        return self.scale * raw + self.offset


#: JSBSim output file captions (see :func:`jsbsim_output_xml`) and conversions.
JSBSIM_DEFAULT = {
    "nz_g": Source("nz_pilot", -1.0),  # accelerations/n-pilot-z-norm: -1 in level flight
    "stick_pitch_lbf": Source("elevator_cmd", -32.0),  # fcs/elevator-cmd-norm: -1 = full aft
}
#: JSBSim properties behind the default captions.
JSBSIM_PROPERTIES = {"nz_pilot": "accelerations/n-pilot-z-norm", "elevator_cmd": "fcs/elevator-cmd-norm"}
#: X-Plane DATA defaults: index 4 ("Mach, VVI, g-load") slot 4 = normal g-load; index 8
#: ("joystick aileron/elevator/rudder") slot 0 = yoke pitch ratio, + aft.
XPLANE_DATA_DEFAULT = {"nz_g": Source((4, 4)), "stick_pitch_lbf": Source((8, 0), 32.0)}
#: X-Plane RREF defaults: the ids a client subscribes with (see :func:`rref_request`).
XPLANE_RREF_DEFAULT = {
    "nz_g": Source(0),
    "stick_pitch_lbf": Source(1, 32.0),
    "t_s": Source(2),
    "paused": Source(3),
}
#: The datarefs the RREF bridge subscribes to, by id, with their units and sign conventions
#: (X-Plane's DataRefs.txt): ``g_nrml`` [G], the normal load factor, +1 in level flight and +
#: when the seat pushes the pilot up (a pull); ``yoke_pitch_ratio`` [-1..1], the pilot's pitch
#: input, -1 full down (push), +1 full up (pull), taken as -32..+32 lbf (+ aft, the default
#: stick law's end: an assumption for the F-16 models, to be checked at each facility);
#: ``total_running_time_sec`` [s], X-Plane's clock (float32); ``paused`` (0 or 1).
XPLANE_RREF_DATAREFS = {
    0: "sim/flightmodel/forces/g_nrml",
    1: "sim/cockpit2/controls/yoke_pitch_ratio",
    2: "sim/time/total_running_time_sec",
    3: "sim/time/paused",
}


def jsbsim_output_xml(host: str, port: int, rate_hz: float) -> str:
    """A JSBSim output directive that streams the default captions to ``host:port`` over UDP
    (load it with ``FGFDMExec.set_output_directive(path)`` or ``<output file=...>``)."""
    props = "\n".join(f'  <property caption="{c}"> {p} </property>' for c, p in JSBSIM_PROPERTIES.items())
    return (
        '<?xml version="1.0"?>\n'
        f'<output name="{host}" type="SOCKET" protocol="UDP" port="{port}" rate="{rate_hz:g}">\n'
        f"{props}\n</output>\n"
    )


class JSBSimParser:
    """Parses JSBSim socket output datagrams into ``(t_s, nz_g, stick_pitch_lbf)``."""

    def __init__(self, mapping: dict[str, Source] | None = None) -> None:
        self.mapping = mapping or JSBSIM_DEFAULT
        self.columns: list[str] | None = None

    def feed(self, datagram: bytes) -> tuple[float, float, float] | None:
        text = datagram.decode("ascii", "replace").strip()
        if text.startswith("<LABELS>"):
            # JSBSim writes "<LABELS> ,Time,caption,...": an empty first label, dropped here.
            self.columns = [c.strip() for c in text[len("<LABELS>") :].split(",")]
            while self.columns and not self.columns[0]:
                self.columns.pop(0)
            missing = [s.key for s in self.mapping.values() if s.key not in self.columns]
            if missing:
                raise InputError(f"JSBSim output: no column(s) {missing}; its labels are {self.columns}")
            return None
        if text.startswith("<STATUS>") or self.columns is None:
            return None  # status lines; data before the labels cannot be read
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            return None
        if len(values) != len(self.columns):
            return None
        row = dict(zip(self.columns, values, strict=True))
        return (
            values[0],
            self.mapping["nz_g"].convert(row[self.mapping["nz_g"].key]),
            self.mapping["stick_pitch_lbf"].convert(row[self.mapping["stick_pitch_lbf"].key]),
        )


class XPlaneParser:
    """Parses X-Plane ``DATA`` or ``RREF`` datagrams into the values seen so far (``nz_g``,
    ``stick_pitch_lbf``, and from RREF ``t_s`` and ``paused``; X-Plane may send them in
    different packets). Datagrams of other kinds, and truncated records, are ignored."""

    def __init__(self, data: dict[str, Source] | None = None, rref: dict[str, Source] | None = None) -> None:
        self.data = data or XPLANE_DATA_DEFAULT
        self.rref = rref or XPLANE_RREF_DEFAULT
        self.values: dict[str, float] = {}
        self.last_kind = b""

    def feed(self, datagram: bytes) -> dict[str, float]:
        head, body = datagram[:4], datagram[5:]
        self.last_kind = head
        if head == b"DATA":
            for k in range(len(body) // 36):
                index, *vals = struct.unpack_from("<i8f", body, 36 * k)
                for name, src in self.data.items():
                    if src.key[0] == index:
                        self.values[name] = src.convert(vals[src.key[1]])
        elif head == b"RREF":
            for k in range(len(body) // 8):
                ident, val = struct.unpack_from("<if", body, 8 * k)
                for name, src in self.rref.items():
                    if src.key == ident:
                        self.values[name] = src.convert(val)
        return self.values


def rref_request(ident: int, dataref: str, freq_hz: int) -> bytes:
    """The ``RREF`` subscription a client sends to X-Plane (port 49000): int32 frequency,
    int32 id, the dataref's name in a 400-byte field (frequency 0 unsubscribes)."""
    name = dataref.encode()
    if len(name) >= 400:
        raise InputError(f"RREF dataref: expected a name under 400 bytes, got {len(name)}")
    return b"RREF\0" + struct.pack("<ii", freq_hz, ident) + name.ljust(400, b"\0")


class Bridge:
    """Receives a simulator's datagrams on ``listen`` and forwards each complete sample to
    the server at ``server`` as a wire-format input packet (sequence numbered). Run it with
    :meth:`run` (blocking) or :meth:`start` (a thread); :meth:`stop` ends it."""

    def __init__(
        self, listen: tuple[str, int], server: tuple[str, int], parse: Callable[[bytes], tuple | None]
    ):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(listen)
        self.sock.settimeout(0.1)
        self.server = server
        self.parse = parse
        self.seq = 0
        self.forwarded = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def run(self) -> None:
        while not self._stop.is_set():
            try:
                data, _ = self.sock.recvfrom(65536)
            except TimeoutError:
                continue
            sample = self.parse(data)
            if sample is None:
                continue
            t_s, nz_g, stick, *flags = sample
            self.seq += 1
            self.sock.sendto(pack_input(self.seq, t_s, nz_g, stick, flags[0] if flags else 0), self.server)
            self.forwarded += 1

    def start(self) -> Bridge:
        self._thread = threading.Thread(target=self.run, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """End the bridge (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        if self.sock.fileno() != -1:
            self.close_hook()
            self.sock.close()

    def close_hook(self) -> None:
        """What a bridge does before its socket closes (an X-Plane bridge unsubscribes)."""


def jsbsim_bridge(listen, server, mapping: dict[str, Source] | None = None) -> Bridge:
    """A bridge from JSBSim's socket output."""
    p = JSBSimParser(mapping)
    return Bridge(listen, server, p.feed)


def xplane_bridge(
    listen,
    server,
    clock: Callable[[], float] | None = None,
    xplane: tuple[str, int] | None = None,
    freq_hz: int = 100,
    stop_when_paused: bool = True,
) -> Bridge:
    """A bridge from X-Plane's native UDP output to ``coham serve --clock internal``.

    Parameters
    ----------
    listen, server : (host, port)
        Where the bridge receives, and the server's ``--listen``.
    clock : callable, optional
        Time stamps [s] for samples without X-Plane's clock (DATA output); default monotonic.
    xplane : (host, port), optional
        X-Plane's receiving address (port 49000): subscribe there with RREF to
        :data:`XPLANE_RREF_DATAREFS` at ``freq_hz`` [Hz] (X-Plane sends at most once per
        frame), and unsubscribe when the bridge stops. Without it the bridge only reads what
        X-Plane is set up to send to ``listen``.
    stop_when_paused : bool
        While X-Plane reports itself paused, set the soft-stop flag (the platform ramps to the
        safe state, and back when X-Plane runs again).

    A sample goes out for each datagram once both inputs have been seen.
    """
    import time

    p = XPlaneParser()
    now = clock or time.monotonic

    def parse(data: bytes):
        v = p.feed(data)
        if p.last_kind not in (b"DATA", b"RREF") or "nz_g" not in v or "stick_pitch_lbf" not in v:
            return None
        t_s = v["t_s"] if "t_s" in v else now()
        stop = stop_when_paused and v.get("paused", 0.0) >= 0.5
        return t_s, v["nz_g"], v["stick_pitch_lbf"], INPUT_FLAG_STOP if stop else 0

    bridge = Bridge(listen, server, parse)
    if xplane is not None:
        if not (1 <= int(freq_hz) <= 1000):
            raise InputError(f"RREF frequency: expected 1 to 1000 Hz, got {freq_hz!r}")

        def subscribe(freq: int) -> None:
            for ident, dataref in XPLANE_RREF_DATAREFS.items():
                bridge.sock.sendto(rref_request(ident, dataref, freq), xplane)

        subscribe(int(freq_hz))
        bridge.close_hook = lambda: subscribe(0)  # type: ignore[method-assign]
    return bridge
