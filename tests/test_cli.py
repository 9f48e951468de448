"""The command line: cue, summary, compare, demo; bad input gets clear errors, no partial files."""

from __future__ import annotations

import json
import os

import numpy as np
import pandas as pd
import pytest
from coham.cli import app
from coham.metrics import METRIC_KEYS
from typer.testing import CliRunner

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def run_wide(*args):
    """For a test that reads a table's cells: the console width fixed at 200 (tables adapt to the
    terminal's width or $COLUMNS, read when the console is made, which differs between machines;
    messages never wrap)."""
    from coham.cli_common import console

    saved = console._width  # None: the terminal's or $COLUMNS
    console.width = 200
    try:
        return run(*args)
    finally:
        console._width = saved


@pytest.fixture()
def log_csv(tmp_path, pull_log):
    p = tmp_path / "log.csv"
    pull_log.to_csv(p, index=False)
    return p


def test_cue_csv_and_summary_json(tmp_path, log_csv):
    out = tmp_path / "out.csv"
    r = run("cue", log_csv, "-o", out, "--filter", "coham")
    assert r.exit_code == 0, r.output
    df = pd.read_csv(out)
    for col in (
        "t_s",
        "g_sim_g",
        "omega_centrifuge_rad_s",
        "theta_true_deg",
        "theta_cabin_deg",
        "mismatch_deg",
        "cabin_rate_deg_s",
        "cabin_acc_deg_s2",
        "alpha_x_deg_s2",
        "alpha_y_deg_s2",
        "alpha_z_deg_s2",
        "coriolis_deg_s2",
        "g_lead_g",
        "g_max_unf_g",
        "g_max_filt_g",
        "u_cmd_deg",
    ):
        assert col in df.columns, col
    r = run("summary", out, "--json")
    assert r.exit_code == 0, r.output
    s = json.loads(r.output)
    for k in METRIC_KEYS:
        assert k in s and all(k in o for o in s["onsets"])
    assert len(s["onsets"]) == 1
    assert s["max_abs_mismatch_deg"] == pytest.approx(df.mismatch_deg.abs().max(), rel=1e-12)
    assert s["samples"] == len(df)


def test_outputs_get_normal_file_modes(tmp_path, log_csv):
    out = tmp_path / "o.csv"
    assert run("cue", log_csv, "-o", out).exit_code == 0
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask, "not the 0600 of a temporary file"


def test_cue_parquet_rocketman_and_compare(tmp_path, log_csv):
    rm, co = tmp_path / "rm.parquet", tmp_path / "co.parquet"
    assert run("cue", log_csv, "-o", rm, "--filter", "rocketman").exit_code == 0
    assert run("cue", log_csv, "-o", co).exit_code == 0
    df = pd.read_parquet(rm)
    assert "g_max_filt_g" not in df and "theta_cabin_deg" in df
    r = run("compare", rm, co, "--json")
    assert r.exit_code == 0, r.output
    c = json.loads(r.output)
    assert c["reference"] == "rocketman", "labels come from the files' provenance"
    assert c["ratios"]["coham"]["rms_cabin_rate_deg_s"] < 1.0
    assert c["ratios"]["rocketman"]["peak_cabin_rate_deg_s"] == 1.0


def test_cue_with_config_file(tmp_path, log_csv):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[caz]\nhalf_width_deg = [3.0, 3.0]\n")
    out = tmp_path / "o.csv"
    assert run("cue", log_csv, "-o", out, "--platform", "ideal", "--config", cfg).exit_code == 0
    assert pd.read_csv(out).mismatch_deg.abs().max() == pytest.approx(3.0, abs=1e-6)


def write(tmp_path, df, name="bad.csv"):
    p = tmp_path / name
    df.to_csv(p, index=False)
    return p


@pytest.mark.parametrize(
    "mutate,needles",
    [
        (lambda d: d.drop(columns=["stick_pitch_lbf"]), ["missing column", "stick_pitch_lbf"]),
        (lambda d: d.assign(t_s=d.t_s.where(d.index != 50, d.t_s[48])), ["t_s", "row 51", "increase"]),
        (
            lambda d: d.assign(t_s=d.t_s + (d.index >= 100) * 0.005),
            ["t_s", "row 101", "uniform", "--resample"],
        ),
        (lambda d: d.assign(nz_g=d.nz_g.where(d.index != 7, np.nan)), ["nz_g", "row 8", "finite"]),
        (lambda d: d.assign(nz_g=d.nz_g * 9.80665), ["nz_g", "m/s^2", "9.80665"]),
        (
            lambda d: d.assign(nz_g=d.nz_g.astype(object).where(d.index != 3, "x")),
            ["nz_g", "row 4", "number"],
        ),
        (lambda d: d.iloc[:1], ["at least 2 samples"]),
    ],
)
def test_bad_input_is_named_and_leaves_no_partial_file(tmp_path, pull_log, mutate, needles):
    bad = write(tmp_path, mutate(pull_log.copy()))
    out = tmp_path / "out.csv"
    out.write_text("earlier result\n")
    r = run("cue", bad, "-o", out)
    assert r.exit_code == 2
    for n in needles:
        assert n in r.output, (n, r.output)
    assert out.read_text() == "earlier result\n", "an earlier output must survive a failed run"
    assert not list(tmp_path.glob(".out.csv.*")), "no temporary file left behind"


def test_resample_repairs_jittered_time(tmp_path, pull_log):
    jitter = pull_log.assign(t_s=pull_log.t_s + 0.002 * np.sin(np.arange(len(pull_log))))
    bad = write(tmp_path, jitter)
    out = tmp_path / "o.csv"
    assert run("cue", bad, "-o", out).exit_code == 2
    r = run("cue", bad, "-o", out, "--resample", 100)
    assert r.exit_code == 0, r.output
    assert np.allclose(np.diff(pd.read_csv(out).t_s), 0.01)


def test_unknown_extension_and_missing_file(tmp_path, log_csv):
    r = run("cue", log_csv, "-o", tmp_path / "out.xlsx")
    assert r.exit_code == 2 and ".csv or .parquet" in r.output
    r = run("cue", tmp_path / "nope.csv", "-o", tmp_path / "o.csv")
    assert r.exit_code == 2 and "no such file" in r.output


def test_summary_of_a_non_cue_file(tmp_path, log_csv):
    r = run("summary", log_csv)
    assert r.exit_code == 2 and "output of `coham cue`" in r.output


def test_demo_log_writes_both_platforms(tmp_path):
    r = run("demo", "--log", "-o", tmp_path)
    assert r.exit_code == 0, r.output
    for p in ("ideal", "desdemona"):
        for f in ("rocketman", "coham"):
            assert (tmp_path / f"{p}_{f}.csv").exists()
    assert "Rocket Man vs COHAM" in r.output


def test_every_filter_bound_and_compare_with_gap_closed(tmp_path, log_csv):
    """cue with each filter, the bound, then compare them all: labels from provenance, the
    bound at or below every filter on its own measure, gap closed between 0 and 1 for a filter
    that beats Rocket Man, strict JSON."""
    paths = []
    for f in ("rm", "coham", "coham-smooth", "predictive"):
        p = tmp_path / f"{f}.parquet"
        r = run("cue", log_csv, "-o", p, "--filter", f)
        assert r.exit_code == 0, r.output
        paths.append(p)
    b = tmp_path / "bound.csv"
    r = run("bound", log_csv, "-o", b, "--objective", "peak-rate")
    assert r.exit_code == 0, r.output
    meta = json.loads((tmp_path / "bound.csv.json").read_text())
    assert meta["filter"] == "bound-peak-rate" and meta["input"]["sha256"]
    assert meta["bound"]["bound"] <= meta["bound"]["achieved"] * (1 + 1e-9)
    r = run("compare", *paths, b, "--json")
    assert r.exit_code == 0, r.output
    assert "NaN" not in r.output
    c = json.loads(r.output)
    assert set(c["runs"]) == {"rocketman", "coham", "coham-smooth", "predictive", "bound-peak-rate"}
    assert c["reference"] == "rocketman" and c["bound"] == "bound-peak-rate"
    peak = {k: s["peak_cabin_rate_deg_s"] for k, s in c["runs"].items()}
    assert peak["bound-peak-rate"] <= min(peak.values()) + 1e-6
    g = c["gap_closed"]["predictive"]["whole_run"]["peak_cabin_rate_deg_s"]
    assert 0.0 < g < 1.0
    table = run_wide("compare", *paths, b)
    words = table.output.replace("│", " ").split()
    assert table.exit_code == 0 and "closed," in words and "[deg/s]" in words, "units in brackets survive"


def test_bound_on_a_run_compares_with_the_runs_of_its_log(tmp_path, log_csv):
    """README's workflow: cue, bound on the cued run, compare. The bound keeps the log as its
    input and names the run it was read from."""
    rm, b = tmp_path / "rm.parquet", tmp_path / "bound.parquet"
    assert run("cue", log_csv, "-o", rm, "--filter", "rm").exit_code == 0
    r = run("bound", rm, "-o", b)
    assert r.exit_code == 0, r.output
    from coham.io import read_meta

    meta, rm_meta = read_meta(b), read_meta(rm)
    assert meta["input"] == rm_meta["input"] and meta["derived_from"]["path"] == str(rm)
    r = run("compare", rm, b, "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["bound"].startswith("bound-")


def test_compare_refuses_runs_of_different_logs(tmp_path, log_csv, pull_log):
    a, b = tmp_path / "a.parquet", tmp_path / "b.parquet"
    other = tmp_path / "other.csv"
    pull_log.assign(nz_g=pull_log.nz_g * 1.1).to_csv(other, index=False)
    assert run("cue", log_csv, "-o", a).exit_code == 0
    assert run("cue", other, "-o", b, "--filter", "rm").exit_code == 0
    r = run("compare", a, b)
    assert r.exit_code == 2 and "different input files" in r.output


def test_config_precedence_cli_over_file_over_preset(tmp_path, log_csv):
    """Explicit CLI flags > the file's fields > the preset the file names > Desdemona; the run
    records what ran."""
    cfg = tmp_path / "n.toml"
    cfg.write_text('preset = "nastar"\nfilter = "coham-smooth"\n[platform]\ntilt_acc_max_deg_s2 = 50.0\n')
    out = tmp_path / "o.parquet"
    assert run("cue", log_csv, "-o", out, "--config", cfg).exit_code == 0
    from coham.io import read_run

    df, meta = read_run(out)
    assert meta["filter"] == "coham-smooth" and meta["platform"]["name"] == "nastar"
    assert meta["platform"]["arm_radius_m"] == 7.6, "the file's preset"
    assert meta["platform"]["tilt_acc_max_deg_s2"] == 50.0, "the file's field over its preset"
    assert df.cabin_acc_deg_s2.abs().max() <= 50.0 * (1 + 1e-9)
    assert (
        run("cue", log_csv, "-o", out, "--config", cfg, "--platform", "ideal", "--filter", "rm").exit_code
        == 0
    )
    _, meta = read_run(out)
    assert meta["filter"] == "rocketman" and meta["platform"]["name"] == "ideal", "CLI over the file"
    assert meta["platform"]["tilt_acc_max_deg_s2"] == 50.0, "the file's fields still apply"


def test_cue_refuses_to_write_onto_its_input(log_csv):
    r = run("cue", log_csv, "-o", log_csv)
    assert r.exit_code == 2 and "onto the input" in r.output


def facility_log(tmp_path, pull_log, header=("Zeit [ms]", "Nz pilot", "Fstick [N]")):
    """pull_log as a facility writes it: semicolons, decimal commas, ms, N, its own headers."""
    p = tmp_path / "facility.csv"
    rows = [";".join(header)]
    for t, nz, s in zip(pull_log.t_s, pull_log.nz_g, pull_log.stick_pitch_lbf, strict=True):
        rows.append(f"{round(t * 1000)};{nz!r};{s * 4.4482216152605!r}".replace(".", ","))
    p.write_text("\r\n".join(rows) + "\r\n", encoding="utf-8-sig")
    return p


def test_cue_facility_log_with_map_and_config_columns(tmp_path, pull_log):
    log = facility_log(tmp_path, pull_log)
    ref = tmp_path / "ref.csv"
    assert run("cue", write(tmp_path, pull_log, "plain.csv"), "-o", ref).exit_code == 0
    out = tmp_path / "o.csv"
    r = run("cue", log, "-o", out)
    assert r.exit_code == 2 and "missing column(s) t_s, nz_g" in r.output, r.output
    r = run("cue", log, "-o", out, "--map", "t_s=Zeit [ms]", "--map", 'nz_g="Nz pilot"')
    assert r.exit_code == 0, r.output
    got, want = pd.read_csv(out), pd.read_csv(ref)
    np.testing.assert_allclose(got.t_s, want.t_s, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.stick_pitch_lbf, want.stick_pitch_lbf, rtol=1e-9)
    np.testing.assert_allclose(got.theta_cabin_deg, want.theta_cabin_deg, rtol=0, atol=1e-6)
    opts = json.loads((tmp_path / "o.csv.json").read_text())["input_options"]
    assert opts["columns"] == {"t_s": "Zeit [ms]", "nz_g": "Nz pilot", "stick_pitch_lbf": "Fstick [N]"}
    assert opts["units"] == {"t_s": "ms", "nz_g": "g", "stick_pitch_lbf": "N"}
    assert opts["csv"] == {"sep": ";", "decimal": ","} and opts["gaps"] == "refuse"
    cfg = tmp_path / "c.toml"
    cfg.write_text('[columns]\nt_s = "Zeit [ms]"\nnz_g = "no such header"\n')
    r = run("cue", log, "-o", out, "--config", cfg)
    assert r.exit_code == 2 and "nz_g='no such header': no such column" in r.output, r.output
    r = run("cue", log, "-o", out, "--config", cfg, "--map", "nz_g=Nz pilot")
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "o.csv.json").read_text())["input_options"]["mapping"] == {
        "t_s": "Zeit [ms]",
        "nz_g": "Nz pilot",
    }, "the CLI's --map over the config's [columns]"
    r = run("cue", log, "-o", out, "--map", "nzg=Nz pilot")
    assert r.exit_code == 2 and "--map: unknown column(s) 'nzg'; expected one of t_s, nz_g" in r.output
    r = run("cue", facility_log(tmp_path, pull_log, ("t [ms]", "nz", "stick [kp]")), "-o", out)
    assert r.exit_code == 2 and "stick_pitch_lbf ('stick [kp]'): unknown unit 'kp'" in r.output, r.output


def test_cue_nz_units_gaps_and_prefilter_options(tmp_path, pull_log):
    from coham.io import read_run

    high = write(tmp_path, pull_log.assign(nz_g=pull_log.nz_g + 7.0), "high.csv")  # sustained 8 G
    out = tmp_path / "o.parquet"
    r = run("cue", high, "-o", out)
    assert r.exit_code == 0 and "warning:" in r.output and "--nz-units" in r.output, r.output
    r = run("cue", high, "-o", out, "--nz-units", "g")
    # The unit warning is gone (the log's peaks above input_limits.nz_max_g are still reported).
    assert r.exit_code == 0 and "--nz-units" not in r.output and "m/s" not in r.output, r.output
    assert "have Nz above input_limits.nz_max_g" in " ".join(r.output.split())
    r = run(
        "cue",
        write(tmp_path, pull_log.assign(nz_g=pull_log.nz_g * 9.80665), "ms2.csv"),
        "-o",
        out,
        "--nz-units",
        "m/s2",
    )
    assert r.exit_code == 0, r.output
    np.testing.assert_allclose(pd.read_parquet(out).nz_g, pull_log.nz_g, rtol=1e-12)
    gappy = write(tmp_path, pull_log.drop(index=range(500, 505)), "gappy.csv")
    r = run("cue", gappy, "-o", out)
    assert r.exit_code == 2 and "row 501" in r.output and "--gaps bridge" in r.output, r.output
    r = run("cue", gappy, "-o", out, "--gaps", "bridge", "--nz-prefilter-hz", "5")
    assert r.exit_code == 0, r.output
    df, meta = read_run(out)
    assert len(df) == len(pull_log)
    np.testing.assert_array_equal(np.flatnonzero(df.status_flags.to_numpy() & 1), np.arange(500, 505))
    opts = meta["input_options"]
    assert opts["gaps"] == "bridge" and opts["bridged_samples"] == 5 and opts["nz_prefilter_hz"] == 5.0
    assert "nz_raw_g" in df
