"""`coham serve` end to end on loopback: lockstep gives `coham cue`'s commands bit for bit,
the record is a run every command reads, bad packets are never answered."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
from pathlib import Path

import coham
import numpy as np
import pandas as pd
import pytest
from coham.metrics import summarize
from coham.runs import read_runs
from coham.serve import Client, start_server
from coham.serve.wire import pack_input

EXAMPLE = Path(__file__).parents[1] / "python" / "coham" / "data" / "example_pulls.csv"
DEG = math.degrees(1.0)  # the core's DEG_PER_RAD, bit for bit
#: Output packet field -> (cue column, factor from the packet's unit to the column's).
FIELDS = {
    "theta_cabin_rad": ("theta_cabin_deg", DEG),
    "cabin_rate_rad_s": ("cabin_rate_deg_s", DEG),
    "cabin_acc_rad_s2": ("cabin_acc_deg_s2", DEG),
    "omega_centrifuge_rad_s": ("omega_centrifuge_rad_s", 1.0),
    "omega_dot_centrifuge_rad_s2": ("omega_dot_centrifuge_rad_s2", 1.0),
    "mismatch_rad": ("mismatch_deg", DEG),
    "g_sim_g": ("g_sim_g", 1.0),
}


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(*args: str) -> tuple[subprocess.Popen, int, int]:
    listen, send = free_port(), free_port()
    proc = start_server(
        ["--listen", f"127.0.0.1:{listen}", "--send", f"127.0.0.1:{send}", "--report-s", "0", *args]
    )
    return proc, listen, send


def stop(proc) -> str:
    return proc.stop()


@pytest.mark.parametrize("filter", coham.filters.NAMES)  # every filter of the registry
def test_lockstep_gives_the_commands_of_coham_cue(filter, tmp_path):
    log = pd.read_csv(EXAMPLE).iloc[:3000]
    record = tmp_path / "live.csv"
    proc, listen, send = serve(
        "--clock", "input", "--rate-hz", "100", "--filter", filter, "--record", str(record)
    )
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        outs = [c.step(r.t_s, r.nz_g, r.stick_pitch_lbf) for r in log.itertuples()]
    err = stop(proc)
    ref = coham.cue(log, filter=filter)
    for field, (col, k) in FIELDS.items():
        got = np.array([getattr(o, field) for o in outs]) * k
        np.testing.assert_array_equal(got, ref[col].to_numpy(), err_msg=f"{filter}: {field}")
    assert [o.status_flags for o in outs] == ref.status_flags.tolist()
    assert [o.in_seq for o in outs] == list(range(1, len(log) + 1))
    # The record is a run in cue's format, with provenance: every command reads it.
    (run,) = read_runs([record])
    assert run.filter == filter and run.meta["serve"]["clock"] == "input"
    assert run.meta["serve"]["counters"]["valid"] == len(log)
    for col in ref.columns.drop("t_s"):
        np.testing.assert_array_equal(run.data[col].to_numpy(), ref[col].to_numpy(), err_msg=col)
    # t_s is the server's clock (cycles x dt); the host's time stamps are kept beside it.
    np.testing.assert_array_equal(run.data["host_t_s"].to_numpy(), log["t_s"].to_numpy())
    np.testing.assert_allclose(run.data["t_s"], log["t_s"] - log["t_s"].iloc[0], rtol=0, atol=1e-9)
    assert summarize(run.data)["peak_cabin_rate_deg_s"] == summarize(ref)["peak_cabin_rate_deg_s"]
    assert "valid 3000" in err


def test_bad_packets_are_never_answered_and_are_counted(tmp_path):
    proc, listen, send = serve("--clock", "input", "--record", str(tmp_path / "r.csv"))
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        first = c.step(0.0, 1.0, 0.0)
        good = pack_input(2, 0.01, 1.2, 0.0)
        c.send_raw(good[:-1])  # short
        c.send_raw(b"XXXX" + good[4:])  # magic
        c.send_raw(good[:30] + bytes([good[30] ^ 1]) + good[31:])  # checksum
        c.send_raw(pack_input(1, 0.0, 1.0, 0.0))  # duplicate of the first
        c.send_raw(pack_input(0, 0.0, 1.0, 0.0))  # older
        assert c.receive(timeout_s=0.5) is None, "no answer to any of them"
        c.seq = 1
        second = c.step(0.01, 1.2, 0.0)
    stop(proc)
    assert (first.in_seq, second.in_seq) == (1, 2) and second.seq == first.seq + 1
    meta = json.loads((tmp_path / "r.csv.json").read_text())
    counters = meta["serve"]["counters"]
    assert (counters["valid"], counters["malformed"], counters["duplicate"], counters["out_of_order"]) == (
        2,
        3,
        1,
        1,
    )


def test_config_errors_name_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[platform]\narm_radius_m = 500.0\n")
    r = subprocess.run(
        [sys.executable, "-c", "from coham.cli import main; main()", "serve", "--config", str(bad)],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 2 and "platform.arm_radius_m" in r.stderr and "0.1 to 100 m" in r.stderr


def test_lockstep_is_coham_cue_with_the_conditioning_on_for_the_paper_filters(tmp_path):
    """The core's input conditioning applies in the server exactly as in `coham cue`: Rocket Man
    with `[conditioning] mode = "on"` answers bit for bit what `cue` gives with that config (the
    new filters are conditioned by default, the test above)."""
    log = pd.read_csv(EXAMPLE).iloc[:1500]
    cfg = tmp_path / "on.toml"
    cfg.write_text('filter = "rocketman"\n[conditioning]\nmode = "on"\nnz_cutoff_hz = 3.0\n')
    proc, listen, send = serve("--clock", "input", "--rate-hz", "100", "--config", str(cfg))
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        outs = [c.step(r.t_s, r.nz_g, r.stick_pitch_lbf) for r in log.itertuples()]
    stop(proc)
    config = coham.config.merge(
        coham.default_config("desdemona", "rocketman"), {"conditioning": {"mode": "on", "nz_cutoff_hz": 3.0}}
    )
    ref = coham.cue(log, config=config)
    assert not np.array_equal(ref["nz_cued_g"].to_numpy(), log["nz_g"].to_numpy()), "conditioned"
    for field, (col, k) in FIELDS.items():
        got = np.array([getattr(o, field) for o in outs]) * k
        np.testing.assert_array_equal(got, ref[col].to_numpy(), err_msg=field)
