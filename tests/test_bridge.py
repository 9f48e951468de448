"""Bridges from real simulators to `coham serve`: JSBSim's socket output from a real JSBSim
process, X-Plane's DATA and RREF packets built to the published layout."""

from __future__ import annotations

import socket
import struct
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest
from coham.errors import InputError
from coham.serve import Client
from coham.serve.bridge import JSBSimParser, XPlaneParser, jsbsim_bridge, rref_request, xplane_bridge

from tests.test_serve import serve, stop


def test_jsbsim_lines_are_parsed_by_caption():
    p = JSBSimParser()
    assert p.feed(b"0.1, -1.0, 0.0\n") is None, "data before the labels cannot be read"
    assert p.feed(b"<LABELS> ,Time,nz_pilot,elevator_cmd\n") is None
    assert p.feed(b"   0.5,  -3.5,  -0.25\n") == (0.5, 3.5, 8.0)
    assert p.feed(b"<STATUS>paused") is None
    with pytest.raises(InputError, match="nz_pilot"):
        JSBSimParser().feed(b"<LABELS> ,Time,other\n")


def test_xplane_data_and_rref_packets():
    p = XPlaneParser()
    g_load = struct.pack("<i8f", 4, 0.8, -999, 120.0, -999, 4.5, 0.1, 0.0, -999)
    yoke = struct.pack("<i8f", 8, 0.5, 0.0, 0.0, -999, -999, -999, -999, -999)
    assert p.feed(b"DATA\0" + g_load) == {"nz_g": pytest.approx(4.5)}
    assert p.feed(b"DATA\0" + yoke + g_load) == {"nz_g": pytest.approx(4.5), "stick_pitch_lbf": 16.0}
    q = XPlaneParser()
    assert q.feed(b"RREF\0" + struct.pack("<ifif", 0, 2.5, 1, -0.25)) == {
        "nz_g": 2.5,
        "stick_pitch_lbf": -8.0,
    }
    req = rref_request(0, "sim/flightmodel/forces/g_nrml", 50)
    assert len(req) == 413 and req.startswith(b"RREF\0") and struct.unpack_from("<ii", req, 5) == (50, 0)


class FakeXPlane:
    """X-Plane's side of the RREF protocol, as its UDP reference describes it: takes 413-byte
    ``RREF\\0`` requests (int32 frequency, int32 id, the dataref's name in 400 bytes) on its
    receiving port and answers each frame with ``RREF,`` and (int32 id, float32 value) records,
    little-endian, for every subscribed id, to the address the request came from."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)
        self.subscribed: dict[int, tuple[str, int]] = {}
        self.client = None

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def take_requests(self, n: int) -> None:
        for _ in range(n):
            data, self.client = self.sock.recvfrom(1024)
            assert len(data) == 413 and data[:5] == b"RREF\0", data[:16]
            freq, ident = struct.unpack_from("<ii", data, 5)
            name = data[13:].rstrip(b"\0").decode()
            assert b"\0" not in data[13:].rstrip(b"\0"), "one name, zero-padded to 400 bytes"
            if freq == 0:
                self.subscribed.pop(ident, None)
            else:
                self.subscribed[ident] = (name, freq)

    def frame(self, values: dict[str, float]) -> None:
        """One frame: every subscribed dataref's value, by name, in one datagram."""
        body = b"".join(struct.pack("<if", i, values[name]) for i, (name, _) in self.subscribed.items())
        self.sock.sendto(b"RREF," + body, self.client)


def test_xplane_rref_stream_drives_the_server_and_paused_is_a_soft_stop(tmp_path):
    """A synthesised X-Plane session with the real packet layout: the bridge subscribes, X-Plane
    streams a pull at 50 frames/s (float32 values), pauses, runs again; the server (internal
    clock, as for X-Plane) cues the pull, ramps to the safe state while paused and back after."""
    from coham.serve.bridge import XPLANE_RREF_DATAREFS
    from coham.serve.wire import FLAG_RESUMING, FLAG_STOP_REQUEST, FLAG_STOPPED

    record = tmp_path / "xp.csv"
    proc, listen, send = serve(
        "--clock",
        "internal",
        "--rate-hz",
        "100",
        "--ramp-s",
        "1",
        "--watchdog-ms",
        "200",
        "--record",
        str(record),
    )
    xp = FakeXPlane()
    bridge = xplane_bridge(("127.0.0.1", 0), ("127.0.0.1", listen), xplane=xp.address, freq_hz=50).start()
    outs = []
    try:
        xp.take_requests(4)
        assert {i: n for i, (n, _) in xp.subscribed.items()} == XPLANE_RREF_DATAREFS
        assert {f for _, f in xp.subscribed.values()} == {50}
        assert xp.client == bridge.address, "X-Plane answers where the request came from"
        with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
            t0 = time.monotonic()
            for k in range(500):  # 10 s: 2 s level, a pull, paused from 5 s to 8 s, running on
                t = 0.02 * k
                pull = min(1.0, max(0.0, (t - 2.0) / 1.5))
                xp.frame(
                    {
                        "sim/flightmodel/forces/g_nrml": 1.0 + 4.0 * pull,
                        "sim/cockpit2/controls/yoke_pitch_ratio": 0.5 * pull,  # + = pull (aft)
                        "sim/time/total_running_time_sec": 1234.5 + t,
                        "sim/time/paused": 1.0 if 5.0 <= t < 8.0 else 0.0,
                    }
                )
                while time.monotonic() < t0 + 0.02 * (k + 1):
                    while (o := c.receive(timeout_s=0.001)) is not None:
                        outs.append((time.monotonic() - t0, o))
    finally:
        bridge.stop()
        err = stop(proc)
    xp.take_requests(4)
    assert xp.subscribed == {}, "stopping the bridge unsubscribes (frequency 0)"
    assert bridge.forwarded == 500, err
    at = lambda t: next(o for s, o in outs if s >= t)  # noqa: E731
    pulling = at(4.9)
    assert pulling.g_sim_g > 2.0 and not pulling.status_flags & FLAG_STOP_REQUEST, pulling
    assert at(5.2).status_flags & FLAG_STOP_REQUEST, "paused: the stop flag"
    assert at(7.9).status_flags & FLAG_STOPPED and abs(at(7.9).g_sim_g - 1.4) < 0.01, at(7.9)
    assert at(8.2).status_flags & FLAG_RESUMING, "running again: the resume ramp"
    assert abs(outs[-1][1].g_sim_g - pulling.g_sim_g) < 0.05, outs[-1]
    # Sign conventions, as the server was given them: +g_nrml is +G (5 G in the pull), + yoke
    # (up, a pull) is + stick (aft): 0.5 -> 16 lbf; X-Plane's own clock is the host time.
    rec = pd.read_csv(record)
    held = rec[(rec.host_t_s > 1234.5 + 4.0) & (rec.host_t_s < 1234.5 + 4.9)]
    assert len(held) > 50 and np.allclose(held.nz_g, 5.0) and np.allclose(held.stick_pitch_lbf, 16.0)
    assert (rec.g_lead_g[rec.stick_pitch_lbf > 15] > rec.g_lead_g.iloc[0]).all(), "a pull leads with + G"


@pytest.mark.jsbsim
def test_a_real_jsbsim_process_drives_the_server(tmp_path):
    """JSBSim's own socket output, from a JSBSim process flying the F-16 into a pull, through
    the bridge to the server (lockstep): every output step gets a command."""
    proc, listen, send = serve("--clock", "input", "--rate-hz", "60", "--record", str(tmp_path / "live.csv"))
    bridge = jsbsim_bridge(("127.0.0.1", 0), ("127.0.0.1", listen)).start()
    script = textwrap.dedent(
        f"""
        import pathlib
        from coham.adapters.jsbsim_f16 import F16
        from coham.serve.bridge import jsbsim_output_xml
        xml = pathlib.Path({str(tmp_path / "out.xml")!r})
        xml.write_text(jsbsim_output_xml("127.0.0.1", {bridge.address[1]}, 60))
        ac = F16(1 / 120)
        assert ac.fdm.set_output_directive(str(xml))
        ac.trim()
        for k in range(360):  # 3 s: level, then a pull
            ac.command(-0.08 if k > 120 else 0.0, 0.0, ac.trim_throttle_norm)
            ac.step()
        """
    )
    try:
        with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
            fly = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
            assert fly.returncode == 0, fly.stderr
            outs = []
            while (o := c.receive(timeout_s=1.0)) is not None:
                outs.append(o)
    finally:
        time.sleep(0.2)
        bridge.stop()
        err = stop(proc)
    assert bridge.forwarded >= 150, bridge.forwarded  # 3 s at 60 Hz, after the labels
    assert len(outs) == bridge.forwarded, err
    assert [o.in_seq for o in outs] == list(range(1, len(outs) + 1))
    assert max(o.g_sim_g for o in outs) > 1.5, "the pull reached the simulator"
