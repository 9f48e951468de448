"""A facility engineer's log through every filter in one command (`coham cue LOG --filter all`),
`coham.cue` taking a path, and `compare` labelling what differs besides the filter."""

from __future__ import annotations

import json

import coham
import numpy as np
import pandas as pd
import pytest
from coham.cli import app, example_log_path
from coham.filters import NAMES
from coham.io import read_run, read_table
from coham.metrics.comparison import RATIO_KEYS, compare_runs
from typer.testing import CliRunner


@pytest.fixture(scope="module")
def every(tmp_path_factory):
    out = tmp_path_factory.mktemp("every")
    r = CliRunner().invoke(app, ["cue", str(example_log_path()), "--filter", "all", "-o", str(out)])
    assert r.exit_code == 0, r.output
    return out, r.output


def test_every_filter_and_the_bound_in_one_command(every):
    out, text = every
    stem = example_log_path().stem
    for name in (*NAMES, "bound-peak-rate"):
        df, meta = read_run(out / f"{stem}_{name}.parquet")
        assert meta["filter"] == name and meta["input"]["path"] == str(example_log_path())
        assert len(df) == len(read_table(example_log_path()))
    c = json.loads((out / "comparison.json").read_text())
    assert c["reference"] == "rocketman" and list(c["runs"])[0] == "rocketman"
    assert set(c["runs"]) == {*NAMES, "bound-peak-rate"}
    assert set(c["gap_closed"]) == {"coham", "coham-smooth", "predictive"}
    # The table printed, the report of every run, and what differs (the paper's filters raw,
    # the new ones and the bound conditioned by default).
    assert "every filter and the bound on desdemona" in text
    html = (out / "report.html").read_text()
    for name in (*NAMES, "bound-peak-rate"):
        assert name in html
    assert any("differ in input handling" in d for d in c["differences"])


def test_the_bound_of_every_filter_is_solved_as_coham_bound_solves_it(every, tmp_path):
    out, _ = every
    r = CliRunner().invoke(app, ["bound", str(example_log_path()), "-o", str(tmp_path / "b.parquet")])
    assert r.exit_code == 0, r.output
    a, _ = read_run(tmp_path / "b.parquet")
    b, _ = read_run(out / f"{example_log_path().stem}_bound-peak-rate.parquet")
    np.testing.assert_array_equal(a["theta_cabin_deg"].to_numpy(), b["theta_cabin_deg"].to_numpy())


def test_filter_all_wants_a_directory(tmp_path):
    r = CliRunner().invoke(
        app, ["cue", str(example_log_path()), "--filter", "all", "-o", str(tmp_path / "x.csv")]
    )
    assert r.exit_code != 0 and "expected a directory" in r.output


def test_cue_takes_a_path_as_the_command_line_does(tmp_path):
    path = example_log_path()
    by_path = coham.cue(path, filter="coham-smooth")
    by_frame = coham.cue(read_table(path), filter="coham-smooth")
    pd.testing.assert_frame_equal(by_path, by_frame)
    pd.testing.assert_frame_equal(coham.cue(str(path)), coham.cue(read_table(path)))
    with pytest.raises(coham.InputError, match="nowhere.csv"):
        coham.cue(tmp_path / "nowhere.csv")


def _run(filter, conditioning="auto", platform="desdemona"):
    log = read_table(example_log_path())
    cfg = coham.default_config(platform, filter).replace(conditioning={"mode": conditioning})
    out = coham.cue(log, config=cfg)
    meta = {"filter": filter, "platform": {"name": platform}, "config": cfg.to_dict()}
    return filter, out, meta


def test_compare_puts_the_reference_first_and_names_what_differs():
    runs = [_run("predictive"), _run("coham", platform="nastar"), _run("rocketman")]
    c = compare_runs(runs)
    assert list(c["runs"]) == ["rocketman", "coham", "predictive"]  # reference, then registry order
    assert c["described"]["coham"] == {"platform": "nastar", "input": "raw"}
    assert c["described"]["predictive"] == {"platform": "desdemona", "input": "conditioned 5/5 Hz"}
    assert [d.split(" (")[0] for d in c["differences"]] == [
        "the runs differ in platforms",
        "the runs differ in input handling",
    ]
    same = compare_runs([_run("rocketman", "on"), _run("coham-smooth", "on")])
    assert same["differences"] == []


def test_compare_leaves_out_ratios_that_say_nothing():
    c = compare_runs([_run("rocketman"), _run("coham")])
    for k, r in c["ratios"]["coham"].items():
        assert (r is not None) == (k in RATIO_KEYS), k  # mismatch, CAZ times: no ratio to RM
    # A reference near zero: no ratio (the ideal platform's Rocket Man has no mismatch at all).
    near = compare_runs([_run("rocketman", platform="ideal"), _run("coham", platform="ideal")])
    assert near["ratios"]["coham"]["max_abs_mismatch_deg"] is None


def test_summary_and_compare_print_markdown_csv_and_json(every):
    out, _ = every
    runs = sorted(str(p) for p in out.glob("*.parquet"))
    runner = CliRunner()
    md = runner.invoke(app, ["compare", *runs, "--format", "markdown"])
    assert md.exit_code == 0, md.output
    rows = [line for line in md.output.splitlines() if line.startswith("| ")]
    assert rows[0].startswith(
        "| measure | rocketman (ref) | coham | coham-smooth | predictive | bound-peak-rate"
    )
    assert any(r.startswith("| input | raw |") for r in rows)
    csv_out = runner.invoke(app, ["compare", *runs, "--format", "csv"])
    assert csv_out.exit_code == 0 and "\nmeasure,rocketman (ref),coham,coham ratio," in csv_out.output
    rate = next(line for line in csv_out.output.splitlines() if line.startswith("peak cabin rate"))
    cells = rate.split(",")
    assert all(c == "" or float(c) >= 0 for c in cells[1:]), rate  # numbers only, ratios apart
    js = runner.invoke(app, ["summary", runs[0], "--format", "json"])
    assert js.exit_code == 0 and "peak_cabin_rate_deg_s" in json.loads(js.output)
    one = runner.invoke(app, ["summary", runs[0], "--format", "csv"])
    assert one.exit_code == 0 and "\nmeasure,value\npeak cabin rate [deg/s]," in one.output
    bad = runner.invoke(app, ["summary", runs[0], "--format", "xml"])
    assert bad.exit_code == 2 and "--format: expected one of table, markdown, csv, json" in bad.output


def test_sweep_pareto_prints_its_front_in_every_format(tmp_path):
    from coham.sweep import load, sweep

    from tests.test_sweep import spec_file

    sp = load(spec_file(tmp_path, '"coham.lp2_natural_freq_rad_s" = [0.5, 2.0]', '["coham"]'))
    sweep(sp, tmp_path / "res.parquet", workers=1)
    runner = CliRunner()
    base = ["sweep-pareto", str(tmp_path / "res.parquet"), "-o", str(tmp_path / "p.png")]
    md = runner.invoke(app, [*base, "--format", "markdown"])
    assert md.exit_code == 0 and "| filter | coham.lp2_natural_freq_rad_s |" in md.output, md.output
    js = runner.invoke(app, [*base, "--format", "json"])
    assert js.exit_code == 0, js.output
    front = json.loads(js.output[: js.output.rindex("]") + 1])
    assert front and all(r["filter"] == "coham" for r in front)
