"""Bridges from real simulators to `coham serve`: JSBSim's socket output from a real JSBSim
process, X-Plane's DATA and RREF packets built to the published layout."""

from __future__ import annotations

import socket
import struct
import subprocess
import sys
import textwrap
import time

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


def test_xplane_bridge_forwards_to_the_server():
    proc, listen, send = serve("--clock", "input")
    bridge = xplane_bridge(("127.0.0.1", 0), ("127.0.0.1", listen)).start()
    try:
        with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
            xp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            for k in range(50):
                g = 1.0 + 0.05 * k
                xp.sendto(b"RREF\0" + struct.pack("<ifif", 0, g, 1, 0.1), bridge.address)
                out = c.receive(timeout_s=2.0)
                assert out is not None and out.in_seq == k + 1
            assert out.g_sim_g > 1.4
    finally:
        bridge.stop()
        stop(proc)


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
