"""The CAZ from data: tilt-detection protocol, trials, thresholds, the CAZ table, planning.

Synthetic trials come from the model the fit assumes (coham.experiment.tilt.simulate_trials),
with known thresholds, so recovery, coverage and the bias of ignoring censoring can be checked.
"""

from __future__ import annotations

import json
import math
import sqlite3

import coham
import numpy as np
import pandas as pd
import pytest
from coham.cli import app
from coham.config import default_config, load_config
from coham.errors import InputError
from coham.experiment import tilt, tilt_power, tilt_protocol, tilt_report
from coham.experiment.csvio import import_files, to_csv
from coham.experiment.schema import MIGRATIONS, SCHEMA_VERSION
from coham.experiment.storage import APPLICATION_ID, Store
from coham.io import read_run
from typer.testing import CliRunner

runner = CliRunner()
CELL = ("pitch", "static", 1.0)


def study(rng, n=10, mu=5.0, sd=1.0, **kw) -> pd.DataFrame:
    """One simulated study of ``n`` subjects in one cell, subject thresholds N(mu, sd)."""
    subjects = {f"S{i + 1}": {CELL: rng.normal(mu, sd)} for i in range(n)}
    df = tilt.simulate_trials(rng, subjects, **kw)
    df.attrs["truth"] = {s: cells[CELL] for s, cells in subjects.items()}
    return df


def write_trials(df: pd.DataFrame, path):
    path.write_text(to_csv("tilt_trials", tilt.import_rows(df)))
    return path


@pytest.fixture
def two_g_db(tmp_path):
    """A database with 8 subjects, pitch and roll at 1 G (static) and 1.4 G (centrifuge)."""
    rng = np.random.default_rng(3)
    subjects = {
        f"S{i + 1}": {
            (ax, c, g): rng.normal(5.0 - 1.5 * (g - 1) - (ax == "roll"), 1.0)
            for ax in ("pitch", "roll")
            for c, g in (("static", 1.0), ("centrifuge", 1.4))
        }
        for i in range(8)
    }
    df = tilt.simulate_trials(rng, subjects, trials_per_cell=10, direction_error=0.05)
    db = tmp_path / "tilt.db"
    with Store.open(db, create=True) as s:
        import_files(s, [write_trials(df, tmp_path / "tilt_trials.csv")])
    return db


# -- thresholds ---------------------------------------------------------------------------


def test_thresholds_are_recovered_within_their_intervals_at_the_nominal_rate():
    """60 studies of 10 subjects: the population threshold's 95 % interval covers the truth in
    about 95 % of them (at least 3 binomial SDs below 95 %, so a fair test fails rarely), and
    the estimate is unbiased to within its spread over studies."""
    rng = np.random.default_rng(7)
    n_studies, covered, estimates = 60, 0, []
    for k in range(n_studies):
        subjects = tilt.subject_thresholds(study(rng), "psychometric")
        pop = tilt.population_thresholds(subjects, n_boot=200, seed=k)[0]
        covered += pop.ci_low_deg <= 5.0 <= pop.ci_high_deg
        estimates.append(pop.threshold_deg)
    tolerance = 3 * math.sqrt(0.95 * 0.05 / n_studies)
    assert 0.95 - tolerance <= covered / n_studies <= 1.0
    assert abs(np.mean(estimates) - 5.0) < 3 * np.std(estimates) / math.sqrt(n_studies) + 0.05


def test_censoring_is_in_the_likelihood_and_ignoring_it_would_bias_low():
    """Thresholds near the maximum tilt: about half the trials are not detected. A fit that
    drops them is biased low by more than a degree; ours is not."""
    rng = np.random.default_rng(11)
    ours, naive = [], []
    for _ in range(10):
        df = study(rng, n=8, mu=8.0, sd=1.0, spread_deg=3.0, max_tilt_deg=9.0)
        assert 0.2 < df.loc[~df["catch"], "censored"].mean() < 0.8
        for s, sdf in df.groupby("subject"):
            truth = df.attrs["truth"][s]
            ours.append(tilt.fit_subject(sdf).thresholds_deg[CELL] - truth)
            naive.append(tilt.fit_subject(sdf, censoring=False).thresholds_deg[CELL] - truth)
    assert abs(np.mean(ours)) < 3 * np.std(ours) / math.sqrt(len(ours))  # no bias to 3 standard errors
    assert np.mean(naive) < -1.0


def test_non_detected_trials_are_censored_at_the_maximum_tilt():
    df = tilt.derive(
        pd.DataFrame(
            [
                ["S1", "B1", 1, "static", "pitch", 1.0, 1, 0.5, 10.0, 4.0, 1, 1],  # 2 deg, on the ramp
                ["S1", "B1", 2, "static", "pitch", 1.0, 1, 0.5, 10.0, 25.0, 1, 1],  # during the hold
                ["S1", "B1", 3, "static", "pitch", 1.0, -1, 0.5, 10.0, None, 0, 0],  # not detected
                ["S1", "B1", 4, "static", "roll", 1.0, 1, 0.0, 0.0, 3.0, 1, -1],  # catch: false alarm
            ],
            columns=tilt._COLUMNS,
        )
    )
    assert df["angle_deg"].tolist() == [2.0, 10.0, 10.0, 0.0]
    assert df["censored"].tolist() == [False, False, True, False]
    assert df["catch"].tolist() == [False, False, False, True]
    assert tilt.outcome_kind(df).tolist() == [0, 1, 2, 3]
    # Each trial's outcome probabilities sum to one (kind 0 is a density: integrate it).
    loc, scale, g, lam, top = 4.0, 1.5, 0.05, 0.02, 10.0
    a = np.linspace(0, top, 20001)
    lik = lambda k, x: tilt.trial_likelihood(  # noqa: E731
        np.full(len(x), k), x, np.full(len(x), top), np.full(len(x), loc), scale, g, lam
    )
    assert np.trapezoid(lik(0, a), a) + lik(2, a[:1])[0] == pytest.approx(1.0, abs=1e-6)
    # kind 1 ("at most the maximum") is the ramp's whole mass: it and no press add to 1
    assert lik(1, a[:1])[0] + lik(2, a[:1])[0] == pytest.approx(1.0)


def test_direction_errors_are_counted_and_handled_both_ways():
    """Wrong directions reported in 30 % of the true detections: counted per cell; the median
    without them uses fewer trials; the fit counting them as detections recovers the threshold,
    and counting them as censored (the detection had not come yet) gives higher ones."""
    rng = np.random.default_rng(5)
    df = study(rng, n=8, direction_error=0.3, false_alarm=0.0)
    errors = df[~df["catch"] & (df["detected"] == 1) & (df["reported_direction"] != df["direction"])]
    assert len(errors) > 10 and df["direction_error"].sum() == len(errors)
    med = tilt.subject_thresholds(df, "median")
    assert sum(t.extra["n_direction_errors"] for t in med) == len(errors)
    detected = tilt.population_thresholds(tilt.subject_thresholds(df, "psychometric"), 100)[0]
    as_detected = [t.threshold_deg for t in tilt.subject_thresholds(df, "psychometric")]
    as_censored = [
        t.threshold_deg for t in tilt.subject_thresholds(df, "psychometric", direction_errors="censored")
    ]
    assert detected.ci_low_deg <= 5.0 <= detected.ci_high_deg
    assert np.median(as_censored) > np.median(as_detected) + 0.2


def test_catch_trials_give_the_false_alarm_rate_and_the_fit_accounts_for_them():
    """20 % false alarms (spontaneous presses, uniform over the tilt): the catch trials
    measure the rate, the fit estimates it, and the threshold is still recovered."""
    rng = np.random.default_rng(2)
    df = study(rng, n=10, false_alarm=0.2, catch_per_subject=10, trials_per_cell=16, mu=8.0)
    fa = tilt.false_alarms(df)[0]
    assert fa["n_catch"] == 100 and 0.1 < fa["false_alarm_rate"] < 0.3
    fits = tilt.subject_thresholds(df, "psychometric")
    assert 0.1 < np.mean([t.extra["false_alarm_fit"] for t in fits]) < 0.3
    pop = tilt.population_thresholds(fits, 200)[0]
    assert pop.ci_low_deg <= 8.0 <= pop.ci_high_deg
    # catch trials are not thresholds: they are left out of every cell's trial count
    assert pop.n_trials == 10 * 16


def test_thresholds_command_json_table_figure(two_g_db, tmp_path):
    r = runner.invoke(app, ["experiment", "thresholds", str(two_g_db), "--json", "--boot", "200"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    keys = {"axis", "condition", "g_level_g", "method", "threshold_deg", "ci_low_deg", "ci_high_deg"}
    assert keys | {"n_subjects", "n_trials"} <= set(doc["thresholds"][0])
    assert {t["method"] for t in doc["thresholds"]} == set(tilt.METHODS)
    assert len(doc["thresholds"]) == 3 * 4 and len(doc["subjects"]) == 3 * 4 * 8
    assert {t["n_subjects"] for t in doc["thresholds"]} == {8}
    fig = tmp_path / "thr.png"
    r = runner.invoke(
        app, ["experiment", "thresholds", str(two_g_db), "--method", "median", "--figure", str(fig)]
    )
    assert r.exit_code == 0, r.output
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Tilt-detection thresholds" in r.output and "false alarm" in r.output
    r = runner.invoke(
        app, ["experiment", "thresholds", str(two_g_db), "--format", "markdown", "--boot", "50"]
    )
    assert r.exit_code == 0 and "| pitch | static | 1 | median |" in r.output
    r = runner.invoke(app, ["experiment", "thresholds", str(two_g_db), "--method", "mean"])
    assert r.exit_code == 2 and "--method" in r.output


# -- the CAZ table ------------------------------------------------------------------------


def test_caz_table_round_trips_into_a_cueing_run(two_g_db, tmp_path):
    out = tmp_path / "caz.toml"
    r = runner.invoke(
        app, ["experiment", "thresholds", str(two_g_db), "--boot", "300", "--caz-table", str(out), "--json"]
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    text = out.read_text()
    assert text.startswith("# CAZ table") and "# margin: the lower bound of the 95%" in text
    cfg = load_config(out, filter="coham-smooth")
    expected = []
    for g in (1.0, 1.4):
        lows = [
            t["ci_low_deg"]
            for t in doc["thresholds"]
            if t["method"] == "psychometric" and t["g_level_g"] == g
        ]
        expected.append(math.floor(min(lows) * 100) / 100)
    assert cfg.caz.g_sim_g == (1.0, 1.4) and cfg.caz.half_width_deg == tuple(expected)
    t = np.arange(0, 20, 0.01)
    log = {"t_s": t, "nz_g": 1 + 4 * np.clip(np.sin(t / 3), 0, None), "stick_pitch_lbf": 10 * np.sin(t / 3)}
    run = coham.cue(log, filter="coham-smooth", config=cfg)
    assert np.isfinite(run["theta_cabin_deg"]).all()
    assert run["caz_deg"].max() <= max(expected) + 1e-9 and run["caz_deg"].min() >= min(expected) - 1e-9
    # Margins stated in degrees or as a fraction of the threshold.
    r = runner.invoke(
        app,
        ["experiment", "thresholds", str(two_g_db), "--caz-table", str(out), "--margin-deg", "1", "--json"],
    )
    thr = {
        g: min(
            t["threshold_deg"]
            for t in json.loads(r.stdout)["thresholds"]
            if t["method"] == "psychometric" and t["g_level_g"] == g
        )
        for g in (1.0, 1.4)
    }
    assert load_config(out).caz.half_width_deg == tuple(
        math.floor((thr[g] - 1) * 100) / 100 for g in (1.0, 1.4)
    )
    r = runner.invoke(
        app, ["experiment", "thresholds", str(two_g_db), "--caz-table", str(out), "--margin-frac", "0.2"]
    )
    assert r.exit_code == 0, r.output
    assert "times 0.8" in out.read_text()
    r = runner.invoke(
        app, ["experiment", "thresholds", str(two_g_db), "--caz-table", str(out), "--margin-deg", "30"]
    )
    assert r.exit_code == 2 and "leaves no CAZ" in r.output


def test_one_g_level_gives_a_flat_table_and_one_subject_needs_a_stated_margin():
    rng = np.random.default_rng(1)
    res = tilt.analyse(study(rng, n=1), n_boot=50)
    with pytest.raises(coham.CohamError, match="no confidence interval"):
        tilt_report.caz_points(res)
    g, w, _ = tilt_report.caz_points(res, margin_frac=0.25)
    assert g == [1.0, 2.0] and w[0] == w[1] > 0
    default_config("desdemona", "coham-smooth").replace(caz={"g_sim_g": g, "half_width_deg": w})


# -- import and export ------------------------------------------------------------------

HEADER = (
    "subject,session,trial,condition,axis,g_level_g,direction,tilt_rate_deg_s,max_tilt_deg,"
    "response_time_s,detected,reported_direction"
)
GOOD = "S1,B1,1,static,pitch,1.0,+1,0.4,20.0,12.5,1,+1"


@pytest.mark.parametrize(
    "row,column,needle",
    [
        ("S1,B1,2,static,yaw,1.0,+1,0.4,20.0,12.5,1,+1", "5 (axis)", "expected one of pitch, roll"),
        ("S1,B1,2,static,pitch,0.5,+1,0.4,20.0,12.5,1,+1", "6 (g_level_g)", "G-level 1-15"),
        ("S1,B1,2,static,pitch,1.0,2,0.4,20.0,12.5,1,+1", "7 (direction)", "expected +1 or -1"),
        ("S1,B1,2,static,pitch,1.0,+1,0.0,20.0,12.5,1,+1", "9 (max_tilt_deg)", "catch trial"),
        ("S1,B1,2,static,pitch,1.0,+1,0.4,20.0,12.5,,+1", "11 (detected)", "not yet run"),
        ("S1,B1,2,static,pitch,1.0,+1,0.4,20.0,12.5,0,0", "10 (response_time_s)", "empty when detected is 0"),
        ("S1,B1,2,static,pitch,1.0,+1,0.4,20.0,,1,+1", "10 (response_time_s)", "when detected is 1"),
        ("S1,B1,2,static,pitch,1.0,+1,0.4,20.0,12.5,1,0", "12 (reported_direction)", "expected +1 or -1"),
        ("S1,B1,2,static,pitch,1.0,+1,0.4,20.0,,0,+1", "12 (reported_direction)", "expected 0"),
        ("S1,B1,2,Static Tilt,pitch,1.0,+1,0.4,20.0,,0,0", "4 (condition)", "lower-case name"),
        ("S1,B1,1,static,pitch,1.0,+1,0.4,20.0,,0,0", "3 (trial)", "again (first at line 2)"),
    ],
)
def test_import_errors_name_file_line_and_column(tmp_path, row, column, needle):
    f = tmp_path / "tilt_trials.csv"
    f.write_text(f"{HEADER}\n{GOOD}\n{row}\n")
    with Store.open(tmp_path / "e.db", create=True) as s:
        with pytest.raises(InputError) as e:
            import_files(s, [f])
        assert f"{f}: line 3, column {column}" in str(e.value) and needle in str(e.value)
        assert s.query("SELECT COUNT(*) n FROM tilt_trial")[0]["n"] == 0  # all or nothing


def test_export_import_round_trip_and_replace(two_g_db, tmp_path):
    assert runner.invoke(app, ["experiment", "export", str(two_g_db), str(tmp_path / "out")]).exit_code == 0
    fresh = tmp_path / "fresh.db"
    r = runner.invoke(app, ["experiment", "init", str(fresh)])
    assert "schema version 4" in r.output
    r = runner.invoke(app, ["experiment", "import", str(fresh), str(tmp_path / "out" / "tilt_trials.csv")])
    assert r.exit_code == 0 and "imported 352 tilt_trials" in r.output, r.output
    assert runner.invoke(app, ["experiment", "export", str(fresh), str(tmp_path / "again")]).exit_code == 0
    a, b = (tmp_path / d / "tilt_trials.csv" for d in ("out", "again"))
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() == (tmp_path / "tilt_trials.csv").read_bytes()  # the file first imported
    r = runner.invoke(app, ["experiment", "import", str(fresh), str(a)])
    assert r.exit_code == 2 and "tilt_trials S1/B1 trial 1 is already in the database" in r.output
    assert runner.invoke(app, ["experiment", "import", str(fresh), str(a), "--replace"]).exit_code == 0


def test_a_version_2_database_migrates_keeping_its_data(tmp_path):
    p = tmp_path / "v2.db"
    con = sqlite3.connect(p)
    con.executescript(
        MIGRATIONS[0][1]
        + ";"
        + MIGRATIONS[1][1]
        + f";PRAGMA user_version = 2; PRAGMA application_id = {APPLICATION_ID};"
    )
    con.execute("INSERT INTO subject (code) VALUES ('S1')")
    con.commit()
    con.close()
    r = runner.invoke(app, ["experiment", "init", str(p)])
    assert r.exit_code == 0 and "from schema version 2 to 4" in r.output
    with Store.open(p) as s:
        assert s.version == SCHEMA_VERSION == 4
        assert s.query("SELECT code FROM subject") == [{"code": "S1"}]
        assert s.query("PRAGMA application_id")[0]["application_id"] == APPLICATION_ID
        s.record_tilt_trial(
            "S1", "B1", 1, **dict(zip(HEADER.split(",")[3:], GOOD.split(",")[3:], strict=True))
        )


# -- the protocol -----------------------------------------------------------------------


@pytest.mark.parametrize("platform", ["desdemona", "NASTAR"])  # presets in any case (issue 24)
def test_protocol_command_files_stay_within_the_platform_limits(tmp_path, platform):
    r = runner.invoke(
        app,
        ["experiment", "tilt-protocol", "-o", str(tmp_path), "-n", "2", "--repeats", "1", "--rates", "0.4,2",
         "--catch-frac", "0.2", "--yaw-rate-deg-s", "40", "--platform", platform, "--rate-hz", "10",
         "--format", "csv", "--max-tilt-deg", "15"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    trials = pd.read_csv(tmp_path / "tilt_trials.csv")
    assert len(trials) == 2 * 3 * (2 * 2 * 2 + 2) and (trials["max_tilt_deg"] == 0).sum() == 2 * 3 * 2
    assert trials[["response_time_s", "detected", "reported_direction"]].isna().all().all()
    # counterbalanced: the two subjects fly the blocks in different orders
    first = trials[trials["trial"] == 1].groupby("subject")["condition"].first()
    assert first["S1"] != first["S2"]
    lim = default_config(platform).platform
    files = sorted((tmp_path / "commands").glob("*.csv"))
    assert len(files) == len(trials)
    for f in files:
        df, meta = read_run(f)
        assert meta["filter"] == "tilt-protocol" and meta["platform"]["name"] == platform.lower()
        t = df["t_s"].to_numpy()
        for col in ("theta_cabin_deg", "roll_cabin_deg"):
            rate = np.gradient(df[col].to_numpy(), t)
            assert np.abs(rate).max() <= lim.tilt_rate_max_deg_s, (f, col)
            assert np.abs(np.gradient(rate, t)).max() <= lim.tilt_acc_max_deg_s2, (f, col)
        w_deg = np.degrees(df["omega_centrifuge_rad_s"].to_numpy())
        assert (
            w_deg.max() <= lim.yaw_rate_max_deg_s
            and np.abs(np.gradient(w_deg, t)).max() <= lim.yaw_acc_max_deg_s2
        )
        assert df["omega_centrifuge_rad_s"].iloc[[0, -1]].tolist() == [0.0, 0.0]  # from and to rest
        trial = meta["trial"]
        off = df["tilt_offset_deg"].abs().max()
        assert off == pytest.approx(float(trial["max_tilt_deg"]))
        g = float(trial["g_level_g"])
        assert df["g_sim_g"].max() == pytest.approx(g, abs=1e-9)
        steady = df[df["g_sim_g"] > g - 1e-9] if g > 1 else df
        assert np.allclose(steady["theta_true_deg"], np.degrees(coham._core.theta_true_from_g_rad(g)))
        assert set(df["axis"]) == {trial["axis"]}
    # the trial list, responses filled in, imports as it is
    trials["detected"] = 0
    trials["reported_direction"] = 0
    trials["direction"] = trials["direction"].map("{:+d}".format)
    trials.to_csv(tmp_path / "tilt_trials.csv", index=False)
    with Store.open(tmp_path / "e.db", create=True) as s:
        assert import_files(s, [tmp_path / "tilt_trials.csv"]).counts == {"tilt_trials": len(trials)}


def test_protocol_refuses_what_the_platform_cannot_fly(tmp_path):
    r = runner.invoke(
        app, ["experiment", "tilt-protocol", "-o", str(tmp_path), "--platform", "nastar", "--rates", "70"]
    )
    assert r.exit_code == 2 and "platform.tilt_rate_max_deg_s = 60" in r.output
    r = runner.invoke(app, ["experiment", "tilt-protocol", "-o", str(tmp_path), "--g-levels", "1,9"])
    assert r.exit_code == 2 and "platform.yaw_rate_max_deg_s" in r.output
    assert not (tmp_path / "tilt_trials.csv").exists()


def test_protocol_is_seeded_and_balanced():
    a = tilt_protocol.make_trials(3, seed=4)
    assert a == tilt_protocol.make_trials(3, seed=4) and a != tilt_protocol.make_trials(3, seed=5)
    real = [t for t in a if not t.catch]
    for s in ("S1", "S2", "S3"):
        mine = [(t.axis, t.direction, t.g_level_g) for t in real if t.subject == s]
        assert len(set(mine)) == 2 * 2 * 2 and all(mine.count(c) == 3 for c in set(mine))


# -- planning -----------------------------------------------------------------------------


def test_power_agrees_with_the_noncentral_t_where_thresholds_are_measured_exactly():
    """With a near-perfect observer (spread 0.01 deg, no lapses, no false alarms) every subject's
    measured slope is its true one, drawn N(effect, slope_sd): the t-test of the slopes then has
    the textbook power of a one-sample t-test, P(|T| > t_crit) with T noncentral t with n - 1
    degrees of freedom and noncentrality effect / slope_sd x sqrt(n) (e.g. Cohen 1988, ch. 2).
    The simulated power must contain it in its 99 % Wilson interval (150 studies), and the
    subjects needed for 80 % are the fewest whose textbook power reaches 80 %."""
    from scipy import stats

    effect, sd, studies = -1.5, 2.0, 150
    a = tilt_power.Assumptions(
        g_effect_deg_per_g=effect, slope_sd_deg_per_g=sd, spread_deg=0.01, lapse=0.0, false_alarm=0.0
    )
    res = tilt_power.power_curve([4, 12, 20], [10], a, n_studies=studies, method="median", seed=1)
    textbook = {}
    for row in res["power"]:
        n = row["n_subjects"]
        nc, t_crit = abs(effect) / sd * math.sqrt(n), stats.t.ppf(0.975, n - 1)
        textbook[n] = stats.nct.sf(t_crit, n - 1, nc) + stats.nct.cdf(-t_crit, n - 1, nc)
        lo, hi = tilt_power.wilson(round(row["power"] * studies), studies, z=2.576)
        assert lo <= textbook[n] <= hi, (n, row["power"], textbook[n])
    assert res["required_subjects"] == {"10": min(n for n, p in textbook.items() if p >= 0.8)}


def test_power_is_the_tests_size_without_an_effect():
    """No G effect: a study detects one only by chance, at the test's size alpha = 0.05 (its
    99 % Wilson interval over 200 studies contains it), and no subject count reaches 80 %."""
    a = tilt_power.Assumptions(g_effect_deg_per_g=0.0, slope_sd_deg_per_g=1.0)
    res = tilt_power.power_curve([3, 12], [10], a, n_studies=200, method="median", seed=1)
    for row in res["power"]:
        lo, hi = tilt_power.wilson(round(row["power"] * 200), 200, z=2.576)
        assert lo <= 0.05 <= hi, row
    assert res["required_subjects"] == {"10": None}


def test_power_interval_ends_and_a_figure_with_full_power(tmp_path):
    assert tilt_power.wilson(30, 30) == (pytest.approx(0.886, abs=1e-3), 1.0)
    assert tilt_power.wilson(0, 30)[0] == 0.0
    res = tilt_power.power_curve(
        [3, 40], [10], tilt_power.Assumptions(g_effect_deg_per_g=-6.0), 5, method="median"
    )
    assert res["power"][-1]["power"] == 1.0
    assert tilt_power.power_figure(res, tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_power_command_json_and_figure(tmp_path):
    fig = tmp_path / "power.png"
    r = runner.invoke(
        app,
        ["experiment", "tilt-power", "--subjects", "4,8", "--trials", "8", "--studies", "5", "--json",
         "--figure", str(fig)],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert [x["n_subjects"] for x in doc["power"]] == [4, 8] and "8" in doc["required_subjects"]
    assert fig.read_bytes()[:4] == b"\x89PNG"
    r = runner.invoke(app, ["experiment", "tilt-power", "--subjects", "4,x"])
    assert r.exit_code == 2 and "--subjects" in r.output


def test_weibull_fit_agrees_with_the_gaussian_on_the_threshold(two_g_db):
    """The 50 % point does not depend much on the shape assumed for F."""
    with Store.open(two_g_db) as s:
        df = tilt.trials_frame(s)
    gauss = tilt.analyse(df, n_boot=0)["thresholds"]
    weibull = tilt.analyse(df, function="weibull", n_boot=0)["thresholds"]
    for a, b in zip(gauss, weibull, strict=True):
        assert (a["axis"], a["g_level_g"]) == (b["axis"], b["g_level_g"])
        assert abs(a["threshold_deg"] - b["threshold_deg"]) < 0.5
        assert a["ci_low_deg"] is None  # no resamples, no interval


def test_caz_table_axis_pitch_roll_or_the_minimum(two_g_db, tmp_path):
    """--axis pitch|roll takes that axis's thresholds only; min (the default) the minimum over
    both, as before the option."""
    with Store.open(two_g_db) as s:
        res = tilt.analyse(tilt.trials_frame(s), n_boot=100)
    g, both, _ = tilt_report.caz_points(res)
    assert tilt_report.caz_points(res, axis="min")[1] == both
    _, pitch, notes = tilt_report.caz_points(res, axis="pitch")
    _, roll, _ = tilt_report.caz_points(res, axis="roll")
    assert all("roll/" not in n for n in notes)
    assert both == [min(p, r) for p, r in zip(pitch, roll, strict=True)] and pitch != roll
    with pytest.raises(coham.CohamError, match="--axis: expected one of pitch, roll, min, got 'yaw'"):
        tilt_report.caz_points(res, axis="yaw")
    out = tmp_path / "caz.toml"
    r = runner.invoke(
        app,
        [
            "experiment",
            "thresholds",
            str(two_g_db),
            "--boot",
            "100",
            "--caz-table",
            str(out),
            "--axis",
            "roll",
        ],
    )
    assert r.exit_code == 0, r.output
    assert "roll axis only" in out.read_text()
    r = runner.invoke(app, ["experiment", "thresholds", str(two_g_db), "--axis", "roll"])
    assert r.exit_code == 2 and "--axis: only with --caz-table" in r.output
    r = runner.invoke(app, ["experiment", "thresholds", "--help"])
    assert "min (the minimum over both; the default" in " ".join(r.output.split())
