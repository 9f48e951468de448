"""`coham serve` as a rig would meet it, end to end on loopback with the real binary: a host at
the wrong rate, a soft stop and resume (signal, input flag, control packet), a host already at
9 G, `--rate-hz auto`, a record under a file-size limit, and the command line's refusals."""

from __future__ import annotations

import json
import math
import os
import resource
import signal
import subprocess
import time

import coham
import pytest
from coham.serve import Client, binary
from coham.serve.wire import (
    FLAG_RATE_LEARNING,
    FLAG_REPEAT,
    FLAG_RESUMING,
    FLAG_STOP_REQUEST,
    FLAG_STOPPED,
    FLAG_STOPPING,
    FLAG_TIME_FAULT,
)

from tests.test_serve import free_port, serve, stop

#: Desdemona's limits (rad, rad/s, rad/s^2), from the core's own default config.
_P = coham.default_config("desdemona", "coham").platform
TILT_RATE = math.radians(_P.tilt_rate_max_deg_s)
TILT_ACC = math.radians(_P.tilt_acc_max_deg_s2)
YAW_RATE = math.radians(_P.yaw_rate_max_deg_s)
YAW_ACC = math.radians(_P.yaw_acc_max_deg_s2)
#: The 1.4 G baseline's arm rate on Desdemona [rad/s] (the core's steady state at 1 G, stick free).
BASE_OMEGA = coham.Cueing(0.01).step(1.0, 0.0)["omega_centrifuge_rad_s"]
SLACK = 1 + 1e-9  # the followers clip in radians, the limits are given in degrees


def check_limits(outs, cycles_per_answer: int | None = 1, dt: float = 0.01) -> None:
    """Every drive limit in every answer, and between consecutive answers no step in any rate:
    each rate moves by at most one cycle of its acceleration limit per cycle between them
    (``None``: as many cycles as the answers' server times say)."""
    for k, o in enumerate(outs):
        assert abs(o.cabin_rate_rad_s) <= TILT_RATE * SLACK, (k, o)
        assert abs(o.cabin_acc_rad_s2) <= TILT_ACC * SLACK, (k, o)
        assert 0 <= o.omega_centrifuge_rad_s <= YAW_RATE * SLACK, (k, o)
        assert abs(o.omega_dot_centrifuge_rad_s2) <= YAW_ACC * SLACK, (k, o)
        if k:
            p = outs[k - 1]
            n = round((o.t_s - p.t_s) / dt) if cycles_per_answer is None else cycles_per_answer
            assert abs(o.cabin_rate_rad_s - p.cabin_rate_rad_s) <= n * TILT_ACC * dt * SLACK, (k, p, o)
            assert abs(o.omega_centrifuge_rad_s - p.omega_centrifuge_rad_s) <= n * YAW_ACC * dt * SLACK, (
                k,
                o,
            )
            assert abs(o.theta_cabin_rad - p.theta_cabin_rad) <= n * TILT_RATE * dt * SLACK, (k, o)


def test_a_50_hz_host_against_a_100_hz_server_is_flagged_counted_and_ramped_safely(tmp_path):
    record = tmp_path / "live.csv"
    proc, listen, send = serve(
        "--clock", "input", "--rate-hz", "100", "--ramp-s", "2", "--record", str(record)
    )
    outs = []
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        # 3 s at the server's rate into a 3 G pull (the time check passes), sent back to back.
        for k in range(300):
            outs.append(c.step(0.01 * k, 1.0 + 2.0 * min(1.0, k / 150), 0.0))
        assert not any(o.status_flags & FLAG_TIME_FAULT for o in outs)
        # Then the host runs at 50 Hz: its stamps advance 0.02 s per sample, paced in real time.
        t0, faulty = time.monotonic(), []
        for k in range(1, 226):
            while time.monotonic() < t0 + 0.02 * k:
                time.sleep(0.001)
            faulty.append(c.step(2.99 + 0.02 * k, 3.0, 0.0))
        wall_s = time.monotonic() - t0
    err = stop(proc)
    assert all(o.status_flags & FLAG_TIME_FAULT for o in faulty), "flagged from the first 50 Hz sample"
    # Said once, with the measured rate and the fix.
    assert err.count("time fault at") == 1, err
    assert "a host at 50 Hz" in err and "--rate-hz 50" in err and "--rate-hz auto" in err, err
    counters = json.loads((tmp_path / "live.csv.json").read_text())["serve"]["counters"]
    assert counters["time_faults"] == len(faulty), counters
    # The platform: held, then ramped to the baseline and stopped, on the server's clock: the
    # server time advanced with the wall clock (within 10 %: a shared machine's scheduling),
    # not with the host's samples.
    t_server = faulty[-1].t_s - faulty[0].t_s
    assert 0.9 * wall_s < t_server < 1.1 * wall_s, (t_server, wall_s)
    end = faulty[-1]
    assert end.status_flags & FLAG_STOPPED and abs(end.g_sim_g - 1.4) < 0.01, end
    assert abs(end.omega_centrifuge_rad_s - BASE_OMEGA) < 1e-3
    # Every limit held; between answers as many cycles as the server's clock ran (two per 50 Hz
    # sample, more when the host was late on this shared machine), each within the limits.
    cycles = [o for o in faulty if not o.status_flags & FLAG_REPEAT]
    check_limits(outs, 1)
    check_limits(cycles, None)


def test_a_jump_a_clock_going_back_and_a_restarted_host_are_each_defined():
    """Each a defined behaviour: a jump and a clock that goes back are time faults lasting until
    1 s (100 samples) of correct stamps, then the resume ramp; lost samples (the host's seq
    says so) are not; a host restarting its counter and clock together is followed afresh."""
    proc, listen, send = serve("--clock", "input")
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        ok = [c.step(0.01 * k, 1.0, 0.0) for k in range(100)]
        c.seq += 2  # two samples lost on the way: stamps 0.03 s on, seq 3 on: fine
        ok.append(c.step(1.02, 1.0, 0.0))
        jump = [c.step(6.02 + 0.01 * k, 1.0, 0.0) for k in range(150)]  # 5 s skipped
        back = [c.step(0.01 * k, 1.0, 0.0) for k in range(150)]  # the clock back at 0
        c.seq = 0  # the host restarts: counter and clock from the start; its first 7 samples
        for k in range(7):  # are old by the last counter (dropped, unanswered) ...
            c.send(0.01 * k, 1.0, 0.0)
        restart = [c.step(0.01 * k, 1.0, 0.0) for k in range(7, 27)]  # ... the 8th resyncs
    err = stop(proc)
    assert not any(o.status_flags & FLAG_TIME_FAULT for o in ok)
    fault = [bool(o.status_flags & FLAG_TIME_FAULT) for o in jump]
    assert all(fault[:100]) and not any(fault[100:]), fault.index(False)
    assert jump[100].status_flags & FLAG_RESUMING or jump[100].status_flags & 0xFF0000 == 0
    fault = [bool(o.status_flags & FLAG_TIME_FAULT) for o in back]
    assert all(fault[:100]) and not any(fault[100:])
    assert "did not advance" in err and err.count("time fault at") == 2, err
    # The restart: 8 far-behind consecutive samples resync the gate (7 dropped), the stamps
    # start a new reference: no time fault.
    assert [o.in_seq for o in restart[:3]] == [8, 9, 10]
    assert not any(o.status_flags & FLAG_TIME_FAULT for o in restart), [hex(o.status_flags) for o in restart]
    assert "resyncs 1" in err, err


def test_stop_and_resume_by_signal_input_flag_and_control_packet():
    proc, listen, send = serve("--clock", "input", "--ramp-s", "2")
    outs = []
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        k = 0

        def run(n: int, flag: bool = False) -> list:
            nonlocal k
            got = []
            for _ in range(n):
                got.append(c.step(0.01 * k, 1.0 + 5.0 * min(1.0, k / 200), 10.0, stop=flag))
                k += 1
            outs.extend(got)
            return got

        run(400)  # into a 6 G pull (the simulator's G scaled, and Desdemona's reach)
        pulling = outs[-1].g_sim_g
        assert pulling > 2.0, outs[-1]
        # SIGUSR1: the operator's stop. The server takes it at the next sample.
        proc.send_signal(signal.SIGUSR1)
        time.sleep(0.2)
        got = run(600)
        assert got[0].status_flags & FLAG_STOP_REQUEST and got[0].status_flags & FLAG_STOPPING
        assert got[-1].status_flags & FLAG_STOPPED and abs(got[-1].g_sim_g - 1.4) < 0.01, got[-1]
        proc.send_signal(signal.SIGUSR2)
        time.sleep(0.2)
        got = run(600)
        assert got[0].status_flags & FLAG_RESUMING and not got[0].status_flags & FLAG_STOP_REQUEST
        assert abs(got[-1].g_sim_g - pulling) < 0.02 and got[-1].status_flags & 0xFF0000 == 0
        # The host's own stop flag, held for 6 s, then cleared.
        got = run(600, flag=True)
        assert got[-1].status_flags & FLAG_STOPPED, got[-1]
        got = run(600)
        assert abs(got[-1].g_sim_g - pulling) < 0.02
        # A control packet (latched until released), mid-ramp of a resume too.
        c.stop()
        time.sleep(0.1)
        got = run(100)
        assert all(o.status_flags & FLAG_STOPPING for o in got)
        c.release()
        time.sleep(0.1)
        got = run(101)  # halfway down (1 s of 2 s): back up in 1 s (the 100th cycle), running
        assert all(o.status_flags & FLAG_RESUMING for o in got[:99]), [hex(o.status_flags) for o in got]
        assert not got[-1].status_flags & 0xFF0000
        c.stop()
        time.sleep(0.1)
        assert run(600)[-1].status_flags & FLAG_STOPPED
    err = stop(proc)
    assert "control 3" in err, err
    check_limits(outs)


def test_a_host_already_at_9_g_gets_no_step_in_any_command():
    proc, listen, send = serve("--clock", "input")
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        outs = [c.step(0.01 * k, 9.0, 0.0) for k in range(700)]
    err = stop(proc)
    assert "far from the drive's start state" in err and "ramping in over 3 s" in err, err
    first = outs[0]
    # The first command is the baseline the drive is at, moved at most one cycle at the limits.
    assert abs(first.omega_centrifuge_rad_s - BASE_OMEGA) <= YAW_ACC * 0.01 * SLACK, first
    assert first.status_flags & FLAG_RESUMING
    check_limits(outs)
    # After the ramp: cueing the host (as far as Desdemona reaches) and no longer resuming.
    assert not outs[-1].status_flags & FLAG_RESUMING and outs[-1].g_sim_g > 2.5, outs[-1]


def test_rate_auto_learns_the_hosts_rate_and_holds_the_start_state_until_then(tmp_path):
    proc, listen, send = serve("--clock", "input", "--rate-hz", "auto", "--record", str(tmp_path / "a.csv"))
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        outs = [c.step(100.0 + 0.02 * k, 1.0, 0.0) for k in range(200)]
    err = stop(proc)
    learning = [o for o in outs if o.status_flags & FLAG_RATE_LEARNING]
    assert len(learning) == 20, [hex(o.status_flags) for o in outs[:25]]
    assert all(
        o.cabin_rate_rad_s == 0 and abs(o.omega_centrifuge_rad_s - BASE_OMEGA) < 1e-12 for o in learning
    )
    assert not any(o.status_flags & FLAG_TIME_FAULT for o in outs)
    assert "the host's rate is 50 Hz" in err, err
    meta = json.loads((tmp_path / "a.csv.json").read_text())
    assert meta["sample_rate_hz"] == 50.0 and meta["serve"]["rate_auto"] is True
    assert outs[-1].t_s == pytest.approx(0.02 * (200 - 20 - 1), abs=1e-9), "cycles x the learnt dt"


def test_a_record_past_the_file_size_limit_is_said_and_cueing_goes_on(tmp_path):
    """SIGXFSZ would have killed the server after 256 cycles; it is ignored and the failed
    write (EFBIG) is reported as a full disk is."""
    listen, send = free_port(), free_port()
    record = tmp_path / "big.csv"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, resource.RLIM_INFINITY))

    args = [str(binary()), "--listen", f"127.0.0.1:{listen}", "--send", f"127.0.0.1:{send}"]
    args += ["--report-s", "0", "--record", str(record), "--record-flush-ms", "10"]
    proc = subprocess.Popen(args, stderr=subprocess.PIPE, text=True, preexec_fn=limit)
    try:
        time.sleep(0.5)
        with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
            outs = [c.step(0.01 * k, 1.0, 0.0) for k in range(2000)]
        assert len(outs) == 2000
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, (proc.returncode, err)
    assert "file-size limit" in err and "cueing goes on" in err, err
    assert record.stat().st_size <= 64 * 1024


def run_binary(*args: str | bytes) -> subprocess.CompletedProcess:
    return subprocess.run([os.fsencode(str(binary())), *args], capture_output=True, timeout=20)


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (["--send", "127.0.0.1:0"], "port 0"),
        (["--send", "0.0.0.0:9"], "any address"),
        (["--send", "255.255.255.255:9"], "broadcast"),
        (["--rate-hz", "1e-300"], "--rate-hz: expected 1 to 100000 Hz (or auto), got 1e-300"),
        (["--rate-hz", "1" * 400], "--rate-hz: expected a number, got 400 characters"),
        (["--ramp-s", "0.5"], "--ramp-s: expected 1 to 5 s"),
        (["--start", "400,0"], "start state: arm rate 400 deg/s outside"),
        (["--start", "90,500"], "start state: cabin angle 500 deg outside"),
        (["--clock", "internal", "--rate-hz", "auto"], "only with --clock input"),
        ([b"--filter", b"co\xffham"], "argument 4 is not valid UTF-8"),
    ],
)
def test_the_command_line_refuses_with_a_short_error_line(args, expect):
    r = run_binary("--listen", "127.0.0.1:0", *args)
    err = r.stderr.decode()
    assert r.returncode == 2 and err.startswith("error: ") and expect in err, err
    assert len(err) < 300 and "panicked" not in err, err


def test_python_streaming_checks_time_stamps():
    c = coham.Cueing(0.01, nz_g=3.0)
    flags = [c.step(3.0, 0.0, t_s=0.01 * k)["status_flags"] for k in range(100)]
    assert not any(f & coham.cueing.TIME_FAULT for f in flags)
    # 50 Hz stamps into a 100 Hz cueing: flagged, held as a bad input, then the safe ramp.
    outs = [c.step(3.0, 0.0, t_s=0.99 + 0.02 * k) for k in range(1, 1500)]
    assert all(o["status_flags"] & coham.cueing.TIME_FAULT for o in outs)
    assert "time_fault" in coham.decode_flags(outs[0]["status_flags"])
    assert "input_fault" in coham.decode_flags(outs[0]["status_flags"])
    assert "safe_ramp" in coham.decode_flags(outs[-1]["status_flags"])
    assert outs[-1]["g_sim_g"] == pytest.approx(1.4, abs=0.01)
    # Without a stamp nothing is checked (a time fault is forgotten), and the next stamp only
    # sets the reference.
    assert not c.step(3.0, 0.0)["status_flags"] & coham.cueing.TIME_FAULT
    assert not c.step(3.0, 0.0, t_s=5000.0)["status_flags"] & coham.cueing.TIME_FAULT
    assert coham.decode_flags(FLAG_STOPPED | FLAG_TIME_FAULT) == ["time_fault", "stopped"]
