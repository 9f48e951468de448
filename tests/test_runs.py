"""One run format: cue outputs, bounds and simulate runs read the same way by every command."""

from __future__ import annotations

import json
from pathlib import Path

import coham
import numpy as np
import pandas as pd
import pytest
from coham.cli import app
from coham.errors import InputError
from coham.io import read_meta
from coham.runs import combine, read_runs
from typer.testing import CliRunner

EXAMPLE = Path(__file__).parents[1] / "python" / "coham" / "data" / "example_pulls.csv"
runner = CliRunner()


def cli(*args: str):
    r = runner.invoke(app, list(args))
    return r


@pytest.fixture(scope="module")
def cue_pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("pair")
    for f in ("rm", "coham"):
        assert cli("cue", str(EXAMPLE), "-o", str(d / f"{f}.parquet"), "--filter", f).exit_code == 0
    return d / "rm.parquet", d / "coham.parquet"


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    path = tmp_path_factory.mktemp("sim") / "pulls.parquet"
    r = cli("simulate", "-o", str(path), "--scenario", "pulls", "--filters", "rocketman,coham,coham-smooth")
    assert r.exit_code == 0, r.output
    return path


def test_cue_outputs_read_as_runs_and_combine(cue_pair):
    runs = read_runs(cue_pair)
    assert [(r.label, r.filter) for r in runs] == [("rocketman", "rocketman"), ("coham", "coham")]
    df = combine(runs)
    log = pd.read_csv(EXAMPLE)
    np.testing.assert_array_equal(df["nz_cg_g"], log["nz_g"])  # the log's Nz stands for the aircraft's
    for r in runs:
        prefix = "rm" if r.filter == "rocketman" else "coham"
        np.testing.assert_array_equal(df[f"{prefix}_theta_cabin_deg"], r.data["theta_cabin_deg"])


@pytest.mark.jsbsim
def test_simulate_run_has_the_cue_format_per_filter(flight):
    runs = read_runs([flight])
    assert [r.filter for r in runs] == ["rocketman", "coham", "coham-smooth"]
    log = {
        "t_s": runs[0].data["t_s"],
        "nz_g": runs[0].data["nz_g"],
        "stick_pitch_lbf": runs[0].data["stick_pitch_lbf"],
    }
    for r in runs:
        cued = coham.cue(log, filter=r.filter)
        assert list(r.data.columns) == list(cued.columns), "the same column names, in the same order"
        for c in ("theta_cabin_deg", "cabin_rate_deg_s", "mismatch_deg", "g_sim_g"):
            np.testing.assert_allclose(r.data[c], cued[c], rtol=0, atol=1e-9, err_msg=f"{r.filter} {c}")


@pytest.mark.jsbsim
def test_summary_and_compare_take_a_simulate_run(flight, cue_pair):
    r = cli("summary", str(flight), "--json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert set(doc) == {"rocketman", "coham", "coham-smooth"}
    assert doc["coham"]["peak_cabin_rate_deg_s"] < doc["rocketman"]["peak_cabin_rate_deg_s"]
    r = cli("compare", str(flight), "--json")
    assert r.exit_code == 0, r.output
    assert set(json.loads(r.output)["runs"]) == {"rocketman", "coham", "coham-smooth"}
    r = cli("compare", str(flight), str(cue_pair[0]))
    assert r.exit_code == 2 and "runs of different logs" in r.output


def test_runs_of_different_logs_are_refused(cue_pair, tmp_path):
    log = pd.read_csv(EXAMPLE)
    log.loc[100, "nz_g"] += 0.5  # another log of the same length and times
    other = tmp_path / "other.csv"
    log.to_csv(other, index=False)
    assert cli("cue", str(other), "-o", str(tmp_path / "o.parquet")).exit_code == 0
    with pytest.raises(InputError, match="different input files"):
        read_runs([cue_pair[0], tmp_path / "o.parquet"])
    short = tmp_path / "short.csv"
    pd.read_csv(EXAMPLE).iloc[:500].to_csv(short, index=False)
    assert cli("cue", str(short), "-o", str(tmp_path / "s.parquet")).exit_code == 0
    with pytest.raises(InputError, match="different lengths"):
        read_runs([cue_pair[0], tmp_path / "s.parquet"])


def test_a_raw_log_is_not_a_run():
    r = cli("summary", str(EXAMPLE))
    assert r.exit_code == 2 and "not a cueing run" in r.output and "cued first" in r.output


def test_report_and_figures_of_a_recorded_log(cue_pair, tmp_path):
    out = tmp_path / "report.html"
    r = cli("report", *map(str, cue_pair), "-o", str(out))
    assert r.exit_code == 0, r.output
    page = out.read_text()
    meta = read_meta(cue_pair[0])
    assert meta["input"]["sha256"][:12] in page, "the page names its input by hash"
    assert "rm.parquet" in page and "coham.parquet" in page
    r = cli("figures", *map(str, cue_pair), "-o", str(tmp_path / "figs"))
    assert r.exit_code == 0, r.output
    assert len(list((tmp_path / "figs").glob("*.png"))) >= 8
    r = cli("report", str(cue_pair[1]), "-o", str(tmp_path / "one.html"))
    assert r.exit_code == 0, r.output  # any set of runs: one COHAM run alone too
    assert meta["input"]["sha256"][:12] in (tmp_path / "one.html").read_text()
    r = cli("report", str(cue_pair[1]), "-o", str(cue_pair[1]))
    assert r.exit_code == 2 and "onto one of its runs" in r.output
