"""Failure handling of the command line, kept as a regression suite of the attacks that once
gave tracebacks: every failure is one ``error: ...`` line and exit status 2, nothing already
written is lost, SIGTERM cleans up, memory is checked before it is allocated, and the JSBSim
model cache heals itself."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from coham.adapters import jsbsim_f16
from coham.errors import ConfigError, InputError, OutputError
from coham.io import read_meta, write_table
from coham.memory import check_memory
from coham.sim.scenario import MAX_DURATION_S, load_scenario, scenario_from_dict

EXAMPLE = Path(__file__).parents[1] / "python" / "coham" / "data" / "example_pulls.csv"


def coham(*args: str, cwd: Path | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    """The real console entry point in a child process (the wrapper under test is ``main``)."""
    return subprocess.run(
        [sys.executable, "-c", "from coham.cli import main; main()", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, **(env or {})},
        timeout=120,
    )


def assert_clean_error(r: subprocess.CompletedProcess, *needles: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith("error: "), r.stderr
    for n in needles:
        assert n in r.stderr, (n, r.stderr)


def test_output_onto_a_folder_is_refused_and_nothing_is_written(tmp_path):
    (tmp_path / "out.csv").mkdir()
    r = coham("cue", str(EXAMPLE), "-o", str(tmp_path / "out.csv"))
    assert_clean_error(r, "out.csv: is a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_output_into_an_impossible_folder_names_the_output(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = coham("cue", str(EXAMPLE), "-o", str(blocker / "sub" / "out.csv"))
    assert_clean_error(r, str(blocker / "sub" / "out.csv"), "cannot write into")


def test_a_failed_write_keeps_the_earlier_table_and_its_sidecar(tmp_path, monkeypatch):
    out = tmp_path / "run.csv"
    first = pd.DataFrame({"a": [1.0, 2.0]})
    write_table(first, out, {"filter": "coham", "n": 1})
    import coham.io as io

    def broken_replace(tmp, path):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(io, "replace_into", broken_replace)
    with pytest.raises(OutputError, match=r"run\.csv: could not write it: No space left on device"):
        write_table(pd.DataFrame({"a": [9.0]}), out, {"filter": "rocketman", "n": 2})
    assert pd.read_csv(out)["a"].tolist() == [1.0, 2.0]
    assert read_meta(out) == {"filter": "coham", "n": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.csv.json"]


def test_summary_names_the_bad_cell(tmp_path):
    run = tmp_path / "run.csv"
    assert coham("cue", str(EXAMPLE), "-o", str(run)).returncode == 0
    df = pd.read_csv(run)
    df["cabin_rate_deg_s"] = df["cabin_rate_deg_s"].astype(object)
    df.loc[41, "cabin_rate_deg_s"] = "abc"
    df.to_csv(run, index=False)
    assert_clean_error(coham("summary", str(run)), str(run), "column cabin_rate_deg_s row 42", "'abc'")


def test_non_utf8_log_is_an_error_not_a_traceback(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"t_s,nz_g,stick_pitch_lbf\n0,1,0\n0.01,1\xff,0\n")
    assert_clean_error(coham("cue", str(bad), "-o", str(tmp_path / "o.csv")), "bad.csv")


def test_resample_that_would_not_fit_is_refused_with_the_number(tmp_path):
    r = coham("cue", str(EXAMPLE), "-o", str(tmp_path / "o.csv"), "--resample", "1e8")
    assert_clean_error(r, "9,359,000,001 samples", "GiB")
    assert not list(tmp_path.iterdir())


def test_check_memory_refuses_only_what_does_not_fit():
    check_memory(1e5, "small")  # 50 MB: fits on any machine that runs the tests
    with pytest.raises(InputError, match=r"huge: 1,000,000,000,000 samples would need about"):
        check_memory(1e12, "huge")


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"lead_in_s": "x"}, "`lead_in_s` must be a number"),
        ({"lead_in_s": float("inf")}, "`lead_in_s` must be a number"),
        ({"lead_in_s": float("nan")}, "`lead_in_s` must be a number"),
        ({"lead_in_s": -1.0}, "`lead_in_s` must be a number"),
        ({"phase": [{"pulls_g": [4.0], "onset_s": 1, "hold_s": 1e9, "release_s": 1, "gap_s": 1}]}, "hold_s"),
        ({"phase": [{"kind": "random", "duration_s": 1e9}]}, "duration_s"),
    ],
)
def test_bad_scenario_values_name_the_field(change, needle):
    doc = {
        "name": "x",
        "airspeed_kt": 400.0,
        "altitude_ft": 15000.0,
        "phase": [{"pulls_g": [4.0], "onset_s": 1.0, "hold_s": 1.0, "release_s": 1.0, "gap_s": 1.0}],
        **change,
    }
    with pytest.raises(ConfigError, match=needle):
        scenario_from_dict(doc)


def test_longest_accepted_scenario_is_checked_against_memory():
    sc = load_scenario("pulls")
    # The longest accepted phases, a thousand rounds of them at 1 kHz: refused before allocating.
    with pytest.raises(InputError, match="samples would need about"):
        sc.profile(1e-3, rounds=int(1e5 * MAX_DURATION_S / sc.round_duration_s()))


@pytest.mark.parametrize("args", [["--seed", "-1"], ["--rounds", "0"]])
def test_simulate_refuses_bad_numbers_before_flying(tmp_path, args):
    r = coham("simulate", "-o", str(tmp_path / "s.parquet"), *args)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "Invalid value for '--" in r.stderr


def test_a_closed_pipe_ends_with_exit_status_0(tmp_path):
    run = tmp_path / "run.csv"
    assert coham("cue", str(EXAMPLE), "-o", str(run)).returncode == 0
    cmd = [sys.executable, "-c", "from coham.cli import main; main()", "summary", str(run)]
    producer = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    producer.stdout.read(10)
    producer.stdout.close()  # the reader goes away, as `| head -c 10` does
    _, err = producer.communicate(timeout=60)
    assert producer.returncode == 0, err
    assert b"Traceback" not in err


def test_a_closed_pipe_on_json_output_ends_with_exit_status_0(tmp_path):
    run = tmp_path / "run.csv"
    assert coham("cue", str(EXAMPLE), "-o", str(run)).returncode == 0
    cmd = [sys.executable, "-c", "from coham.cli import main; main()", "summary", str(run), "--json"]
    producer = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    producer.stdout.close()  # the reader is gone before anything is written (`| :`)
    _, err = producer.communicate(timeout=60)
    assert producer.returncode == 0, err
    assert b"Traceback" not in err


def test_an_unexpected_exception_is_one_line_and_debug_shows_the_traceback(tmp_path):
    # A file the reader cannot parse at all reaches the last-resort handler as a bug would.
    # (The command imports its reader when it runs: patch it where it is defined.)
    script = (
        "import coham.cli as c, coham.runs as runs\n"
        "def boom(*a, **k):\n    raise ZeroDivisionError('kaboom')\n"
        "runs.read_runs = boom\n"
        "c.main()\n"
    )
    run = tmp_path / "r.csv"
    run.write_text("t_s\n0\n")
    args = [sys.executable, "-c", script, "summary", str(run)]
    r = subprocess.run(args, capture_output=True, text=True, timeout=60)
    assert_clean_error(r, "internal error (ZeroDivisionError: kaboom)", "COHAM_DEBUG=1")
    r = subprocess.run(
        args, capture_output=True, text=True, timeout=60, env={**os.environ, "COHAM_DEBUG": "1"}
    )
    assert r.returncode == 2 and "Traceback" in r.stderr


def test_sigterm_mid_write_leaves_no_temporary_file(tmp_path):
    n = 1_500_000  # a CSV this long takes seconds to write on any machine: time to hit it
    t = np.arange(n) * 0.001
    big = tmp_path / "big.parquet"
    pd.DataFrame({"t_s": t, "nz_g": 1.0 + (np.sin(t) > 0), "stick_pitch_lbf": 0.0}).to_parquet(big)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    cmd = [
        sys.executable,
        "-c",
        "from coham.cli import main; main()",
        "cue",
        str(big),
        "-o",
        str(out_dir / "o.csv"),
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not any(p.name.endswith(".tmp") for p in out_dir.iterdir()):
        assert proc.poll() is None, "finished before the write could be interrupted"
        assert time.monotonic() < deadline
        time.sleep(0.005)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert b"Traceback" not in err
    assert list(out_dir.iterdir()) == []


# -- the JSBSim model cache -----------------------------------------------------------------


def test_jsbsim_missing_gives_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "jsbsim", None)  # `import jsbsim` raises ImportError
    with pytest.raises(jsbsim_f16.AircraftError, match=r"pip install 'coham\[sim\]'"):
        jsbsim_f16.patched_root()


@pytest.mark.jsbsim
def test_model_cache_is_keyed_by_the_patch_and_heals_when_damaged(tmp_path):
    root = jsbsim_f16.patched_root(tmp_path)
    model = root / "aircraft" / "f16" / "f16.xml"
    digest = jsbsim_f16.hashlib.sha256(model.read_bytes()).hexdigest()
    assert root.name.endswith(digest[:16]), "the folder is named by the patched model's hash"
    manifest = json.loads((root / jsbsim_f16.MANIFEST).read_text())
    assert manifest["aircraft/f16/f16.xml"] == digest
    good = model.read_bytes()
    model.write_bytes(good[: len(good) // 2])  # a truncated cache, as a full disk leaves it
    assert jsbsim_f16.patched_root(tmp_path) == root
    assert model.read_bytes() == good
    engine = next((root / "engine").iterdir())
    engine.write_text("edited")
    assert jsbsim_f16.patched_root(tmp_path) == root
    assert engine.read_text() != "edited"
    assert [p.name for p in tmp_path.iterdir()] == [root.name], "no temporary folders left"


@pytest.mark.jsbsim
def test_unwritable_model_cache_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(jsbsim_f16.AircraftError, match="set COHAM_CACHE to a writable folder"):
        jsbsim_f16.patched_root(blocker / "cache")


def test_help_keeps_units_and_has_readable_placeholders():
    r = coham("cue", "--help")
    assert r.returncode == 0
    assert 't_s="stamp [ms]"' in r.stdout and "[columns]" in r.stdout, "brackets survive"
    assert "-o, --output PATH" in r.stdout and "--filter TEXT" in r.stdout
    assert "<str>" not in r.stdout
    r = coham("summary", "--help")
    assert "CAZ half-width [deg]" in r.stdout and "--caz-deg NUMBER" in r.stdout


def test_a_read_only_home_caches_the_model_in_the_temporary_directory(tmp_path, monkeypatch):
    """Without $COHAM_CACHE and with a home that cannot be written (a service account, a locked
    CI runner: `make test-env` runs the suite so), the derived model goes to this user's folder in
    the temporary directory. (Root may write a mode-555 folder, so the home's check is made to
    answer as it does for another user.)"""
    import os

    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.delenv("COHAM_CACHE", raising=False)
    monkeypatch.setenv("HOME", str(home))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path / "tmp"))
    assert jsbsim_f16.cache_dir() == home / ".cache" / "coham"  # writable: the usual place
    monkeypatch.setattr(jsbsim_f16.os, "access", lambda path, mode: False)
    mine = tmp_path / "tmp" / f"coham-cache-{os.getuid()}"
    assert jsbsim_f16.cache_dir() == mine and mine.stat().st_mode & 0o777 == 0o700
    mine.chmod(0o777)  # another user could write into it: not used
    other = jsbsim_f16.cache_dir()
    assert other != mine and other.parent == tmp_path / "tmp" and other.stat().st_mode & 0o077 == 0
    monkeypatch.setenv("COHAM_CACHE", str(tmp_path / "mine"))
    assert jsbsim_f16.cache_dir() == tmp_path / "mine"
