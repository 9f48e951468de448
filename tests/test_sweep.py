"""`coham sweep` on Dask: a real cluster (a scheduler and two worker processes started here)
gives the default engine's rows; a row is `coham cue` + `coham summary` of its configuration;
a killed sweep resumes without losing or repeating a run; a killed worker loses nothing."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import coham
import pandas as pd
import pytest
from coham.errors import ConfigError, InputError
from coham.metrics import METRIC_KEYS, summarize
from coham.sweep import expand, load, read_results, sweep
from coham.sweep.spec import parse

EXAMPLE = Path(__file__).parents[1] / "python" / "coham" / "data" / "example_pulls.csv"
COHAM = [sys.executable, "-c", "from coham.cli import main; main()"]


def spec_file(tmp_path: Path, grid: str, filters: str = '["coham", "coham-smooth"]') -> Path:
    short = tmp_path / "short.csv"
    if not short.exists():
        pd.read_csv(EXAMPLE).iloc[:2500].to_csv(short, index=False)  # 25 s: fast runs
    p = tmp_path / "spec.toml"
    p.write_text(
        f'[sweep]\ninputs = ["short.csv"]\nfilters = {filters}\nplatform = "desdemona"\n[grid]\n{grid}\n'
    )
    return p


GRID = '"caz.half_width_deg" = [3.0, 5.0]\n"coham.lp2_natural_freq_rad_s" = [0.5, 1.0, 2.0]'
#: A field every filter reads (16 runs with the two filters of spec_file).
EIGHT_CAZ = '"caz.half_width_deg" = [3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5]'


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ({"sweep": {"inputs": [], "filters": ["coham"]}}, "needs inputs, scenarios"),
        ({"sweep": {"inputs": ["nope.csv"]}}, "no such file 'nope.csv'"),
        ({"sweep": {"scenarios": [{"name": "canyon"}], "filters": ["x"]}}, "unknown filter 'x'"),
        (
            {"sweep": {"scenarios": [{"name": "canyon"}]}, "grid": {"coham.nope": [1.0]}},
            "unknown config field 'coham.nope'",
        ),
        (
            {"sweep": {"scenarios": [{"name": "canyon"}]}, "grid": {"coham.lp2_damping": []}},
            "grid.coham.lp2_damping",
        ),
        (
            {"sweep": {"scenarios": [{"name": "canyon"}]}, "random": {"coham.lp2_damping": [0.5, 2.0]}},
            "n = 0",
        ),
        ({"sweep": {"scenarios": [{"name": "canyon", "seeds": [-1]}]}}, "seeds"),
        ({"sweep": {"scenarios": [{"name": "canyon"}], "speed": 1}}, "unknown field(s) ['speed']"),
    ],
)
def test_bad_specs_name_the_field(doc, needle, tmp_path):
    with pytest.raises(ConfigError) as e:
        parse(doc, "spec.toml", tmp_path)
    assert needle in str(e.value)


def test_grid_and_random_points_and_stable_ids(tmp_path):
    sp = parse(
        {
            "sweep": {"inputs": [str(EXAMPLE)], "filters": ["coham"]},
            "grid": {"coham.lp2_damping": [0.7, 1.0]},
            "random": {"n": 3, "seed": 5, "coham.lp2_natural_freq_rad_s": [0.5, 2.0]},
        },
        "s",
        tmp_path,
    )
    runs = expand(sp, {str(EXAMPLE): "abc"})
    assert len(runs) == 6 and len({r.run_id for r in runs}) == 6
    assert all(0.5 <= r.params["coham.lp2_natural_freq_rad_s"] <= 2.0 for r in runs)
    assert [r.run_id for r in expand(sp, {str(EXAMPLE): "abc"})] == [r.run_id for r in runs], "stable"
    assert expand(sp, {str(EXAMPLE): "abd"})[0].run_id != runs[0].run_id, "a changed input is a new run"


def test_a_row_is_cue_and_summary_of_its_config(tmp_path):
    sp = load(spec_file(tmp_path, GRID))
    r = sweep(sp, tmp_path / "res.parquet", workers=2, batch_size=4)
    # COHAM: 2 CAZ x 3 LP2 frequencies; coham-smooth does not read [coham]: 2 CAZ only.
    assert (r["runs"], r["skipped"], r["batches"]) == (8, 0, 2)
    runs, onsets = read_results(tmp_path / "res.parquet")
    assert len(runs) == 8 and runs["run_id"].is_unique
    smooth = runs[runs["filter"] == "coham-smooth"]
    assert sorted(smooth["caz.half_width_deg"]) == [3.0, 5.0]
    assert smooth["coham.lp2_natural_freq_rad_s"].isna().all(), "a field it does not read: NaN"
    assert set(runs["worker"]) <= {"0", "1"} and len(set(runs["worker"])) >= 1
    row = runs[(runs["filter"] == "coham") & (runs["caz.half_width_deg"] == 3.0)].iloc[0]
    cfg = coham.default_config("desdemona", "coham").replace(
        caz={"half_width_deg": [3.0, 3.0]},
        coham={"lp2_natural_freq_rad_s": row["coham.lp2_natural_freq_rad_s"]},
    )
    s = summarize(coham.cue(pd.read_csv(tmp_path / "short.csv"), config=cfg))
    for k in METRIC_KEYS:
        assert row[k] == s[k], k
    mine = onsets[onsets["run_id"] == row["run_id"]]
    assert len(mine) == len(s["onsets"]) == row["onsets"]
    meta = json.loads((tmp_path / "res.parquet" / "sweep.json").read_text())
    assert meta["runs"] == 8 and meta["inputs"][str(tmp_path / "short.csv")]["sha256"]
    with pytest.raises(InputError, match="--resume extends it"):
        sweep(sp, tmp_path / "res.parquet", workers=1)
    assert sweep(sp, tmp_path / "res.parquet", workers=1, resume=True)["skipped"] == 8


@pytest.fixture()
def cluster(tmp_path):
    """A Dask scheduler and two worker processes, as on a lab's machines."""
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    sched = subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--port", "0", "--scheduler-file", str(sched_file),
         "--dashboard-address", ":0", "--no-show"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while not sched_file.exists():
        assert time.monotonic() < deadline, "the scheduler did not start"
        time.sleep(0.1)
    address = json.loads(sched_file.read_text())["address"]
    workers = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dask",
                "worker",
                address,
                "--nthreads",
                "1",
                "--name",
                f"w{k}",
                "--no-nanny",
                "--no-dashboard",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )  # fmt: skip
        for k in range(2)
    ]
    from distributed import Client

    with Client(address, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    yield address, workers
    for p in [*workers, sched]:
        p.kill()
        p.wait()


def test_a_real_cluster_gives_the_default_engines_rows(cluster, tmp_path):
    address, _ = cluster
    sp = load(spec_file(tmp_path, GRID))
    sweep(sp, tmp_path / "local.parquet", workers=2, batch_size=2)
    sweep(sp, tmp_path / "remote.parquet", scheduler=address, batch_size=2)
    a, ao = read_results(tmp_path / "local.parquet")
    b, bo = read_results(tmp_path / "remote.parquet")
    assert set(b["worker"]) == {"w0", "w1"}, "both workers of the cluster ran batches"
    pd.testing.assert_frame_equal(a.drop(columns="worker"), b.drop(columns="worker"))
    pd.testing.assert_frame_equal(ao, bo)


def _parts(out: Path) -> int:
    return len(list((out / "runs").glob("part-*.parquet")))


def test_a_killed_worker_loses_nothing(cluster, tmp_path):
    address, workers = cluster
    spec = spec_file(tmp_path, EIGHT_CAZ)
    out = tmp_path / "res.parquet"
    driver = subprocess.Popen(
        [*COHAM, "sweep", str(spec), "-o", str(out), "--scheduler", address, "--batch-size", "1"]
    )
    deadline = time.monotonic() + 120
    while _parts(out) < 2:
        assert time.monotonic() < deadline and driver.poll() is None, "no progress"
        time.sleep(0.02)
    workers[0].kill()  # mid-sweep: its batch in flight is retried on the other worker
    assert driver.wait(timeout=300) == 0
    runs, _ = read_results(out)
    assert len(runs) == 16 and runs["run_id"].is_unique


def test_resume_after_a_kill_neither_loses_nor_repeats(tmp_path):
    spec = spec_file(tmp_path, EIGHT_CAZ)
    out = tmp_path / "res.parquet"
    driver = subprocess.Popen(
        [*COHAM, "sweep", str(spec), "-o", str(out), "--workers", "1", "--batch-size", "1"]
    )
    deadline = time.monotonic() + 120
    while _parts(out) < 3:
        assert time.monotonic() < deadline and driver.poll() is None, "no progress"
        time.sleep(0.02)
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    before = _parts(out)
    assert 3 <= before < 16, before
    r = subprocess.run(
        [*COHAM, "sweep", str(spec), "-o", str(out), "--workers", "1", "--resume"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    runs, onsets = read_results(out)
    assert len(runs) == 16 and runs["run_id"].is_unique
    assert not onsets.duplicated(["run_id", "onset"]).any()


def test_pareto_front_and_figure(tmp_path):
    from coham.cli import app
    from coham.sweep.pareto import pareto_figure, pareto_front
    from typer.testing import CliRunner

    d = pd.DataFrame(
        {
            "filter": ["coham"] * 5,
            "a.x": [1, 2, 3, 4, 5],
            "m": [1.0, 2.0, 2.0, 3.0, 0.5],
            "r": [9.0, 5.0, 6.0, 4.0, 9.5],
        }
    )
    assert pareto_front(d, "m", "r")["a.x"].tolist() == [5, 1, 2, 4], "dominated (3) left out"
    fig = pareto_figure(d, "m", "r")
    assert fig.axes[0].get_xlabel() == "m"
    with pytest.raises(KeyError, match="no measure 'nope'"):
        pareto_figure(d, "nope", "r")
    sp = load(spec_file(tmp_path, '"coham.lp2_natural_freq_rad_s" = [0.5, 2.0]', '["coham"]'))
    sweep(sp, tmp_path / "res.parquet", workers=1)
    r = CliRunner().invoke(
        app, ["sweep-pareto", str(tmp_path / "res.parquet"), "-o", str(tmp_path / "p.png")]
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "p.png").stat().st_size > 10_000 and "Pareto front" in r.output


def test_optuna_search_runs_on_the_cluster_and_resumes(tmp_path):
    short = tmp_path / "short.csv"
    pd.read_csv(EXAMPLE).iloc[:2500].to_csv(short, index=False)

    def spec(trials: int) -> Path:
        p = tmp_path / "opt.toml"
        p.write_text(
            '[sweep]\ninputs = ["short.csv"]\nfilters = ["coham-smooth"]\n'
            f"[optuna]\ntrials = {trials}\nseed = 3\nparallel = 2\n"
            'objectives = ["peak_cabin_rate_deg_s", "max_abs_mismatch_deg"]\n'
            '"caz.half_width_deg" = [3.0, 6.0]\n"coham_smooth.acc_reserve_norm" = [0.0, 0.5]\n'
        )
        return p

    out = tmp_path / "opt.parquet"
    r = sweep(load(spec(8)), out, workers=1)
    assert (r["runs"], r["batches"]) == (8, 8)
    runs, _ = read_results(out)
    assert sorted(runs["trial"]) == list(range(8)) and runs["run_id"].is_unique
    assert runs["caz.half_width_deg"].between(3.0, 6.0).all()
    assert (runs["max_abs_mismatch_deg"] <= runs["caz.half_width_deg"] + 1e-6).all(), (
        "coham-smooth keeps its CAZ"
    )
    first = runs.set_index("trial")
    r = sweep(load(spec(10)), out, workers=1, resume=True)
    assert (r["skipped"], r["batches"]) == (8, 2)
    runs, _ = read_results(out)
    assert sorted(runs["trial"]) == list(range(10))
    pd.testing.assert_frame_equal(runs.set_index("trial").loc[first.index], first, check_like=True)
    # A trial lost (its part removed, as a kill between batches would): the resumed study runs
    # one more, so the results again hold `trials` trials.
    lost = runs[runs["trial"] == 2]["run_id"].iloc[0]
    for part in (out / "runs").glob("part-*.parquet"):
        if lost in set(pd.read_parquet(part)["run_id"]):
            part.unlink()
    r = sweep(load(spec(10)), out, workers=1, resume=True)
    assert (r["skipped"], r["batches"]) == (9, 1)
    runs, _ = read_results(out)
    assert len(runs) == 10 and sorted(runs["trial"]) == [0, 1, *range(3, 11)]
    with pytest.raises(ConfigError, match=r"\[optuna\] searches on its own"):
        parse(
            {
                "sweep": {"inputs": [str(short)]},
                "grid": {"coham.lp2_damping": [1.0]},
                "optuna": {"trials": 2},
            },
            "s",
            tmp_path,
        )
    with pytest.raises(ConfigError, match="optuna.objectives"):
        parse(
            {
                "sweep": {"inputs": [str(short)]},
                "optuna": {"trials": 2, "objectives": ["x"], "caz.half_width_deg": [3.0, 5.0]},
            },
            "s",
            tmp_path,
        )


def test_sweep_report_of_chosen_runs(tmp_path):
    from coham.cli import app
    from coham.io import read_meta
    from typer.testing import CliRunner

    sp = load(spec_file(tmp_path, '"caz.half_width_deg" = [3.0, 5.0]', '["coham"]'))
    sweep(sp, tmp_path / "res.parquet", workers=1)
    runs, _ = read_results(tmp_path / "res.parquet")
    rid = runs.sort_values("max_abs_mismatch_deg")["run_id"].iloc[0]
    out = tmp_path / "rep.html"
    r = CliRunner().invoke(
        app, ["sweep-report", str(tmp_path / "res.parquet"), "--run-id", rid, "-o", str(out)]
    )
    assert r.exit_code == 0, r.output
    files = sorted((tmp_path / "rep_runs").glob("*.parquet"))
    assert [f.name.split("-")[0] for f in files] == ["coham", "rocketman"]
    chosen = next(f for f in files if f.name.startswith("coham"))
    meta = read_meta(chosen)
    assert meta["sweep_run"] == rid and meta["config"]["caz"]["half_width_deg"] == [3.0, 3.0]
    redone = summarize(pd.read_parquet(chosen))
    assert redone["peak_cabin_rate_deg_s"] == runs.set_index("run_id").loc[rid, "peak_cabin_rate_deg_s"]
    assert chosen.name in out.read_text()


def test_spec_refusals_and_duplicate_runs(tmp_path):
    base = {"sweep": {"inputs": [str(EXAMPLE)], "filters": ["coham"]}}
    with pytest.raises(ConfigError, match=r"caz.half_width_deg.*45"):
        parse({**base, "grid": {"caz.half_width_deg": [3.0, 50.0]}}, "s", tmp_path)
    with pytest.raises(ConfigError, match="x list"):
        parse({**base, "grid": {"caz.g_sim_g": [1.0]}}, "s", tmp_path)
    with pytest.raises(ConfigError, match=r"in both \[grid\] and \[random\]"):
        parse(
            {
                **base,
                "grid": {"coham.lp2_damping": [1.0]},
                "random": {"n": 2, "coham.lp2_damping": [0.5, 2.0]},
            },
            "s",
            tmp_path,
        )
    with pytest.raises(ConfigError, match=r"expected \[low, high\]"):
        parse({**base, "random": {"n": 2, "coham.lp2_damping": [0.5, 2.0, 3.0]}}, "s", tmp_path)
    with pytest.raises(ConfigError, match="random.n"):
        parse({**base, "random": {"n": True, "coham.lp2_damping": [0.5, 2.0]}}, "s", tmp_path)
    with pytest.raises(ConfigError, match="in quotes"):
        parse({**base, "grid": {"coham": {"lp2_damping": [1.0]}}}, "s", tmp_path)
    copy = tmp_path / "copy.csv"
    copy.write_bytes(EXAMPLE.read_bytes())
    sp = parse(
        {"sweep": {"inputs": [str(EXAMPLE), str(copy)], "filters": ["rm", "rocketman", "coham"]},
         "grid": {"coham.lp2_damping": [0.7, 0.7, 1.0]}},
        "s", tmp_path,
    )  # fmt: skip
    assert sp.filters == ("rocketman", "coham")
    digest = "same content"
    runs = expand(sp, {str(EXAMPLE): digest, str(copy): digest})
    # COHAM x two distinct damping values (0.7 twice is one point), Rocket Man once: it does not
    # read [coham], so the field is not crossed with it; the copy adds nothing (same content).
    assert len(runs) == 3 and len({r.run_id for r in runs}) == 3
    assert [(r.filter, r.params, r.not_read) for r in runs if r.filter == "rocketman"] == [
        ("rocketman", {}, ("coham.lp2_damping",))
    ]


def test_perception_measures_in_the_rows(tmp_path):
    from coham.perception import METRIC_KEYS as PERCEPTION_KEYS
    from coham.perception import metrics, perceive_run

    short = tmp_path / "short.csv"
    pd.read_csv(EXAMPLE).iloc[:2500].to_csv(short, index=False)
    doc = {
        "sweep": {"inputs": [str(short)], "filters": ["coham"], "perception": True},
        "grid": {"caz.half_width_deg": [3.0, 5.0]},
    }
    sp = parse(doc, "s", tmp_path)
    sweep(sp, tmp_path / "res.parquet", workers=1)
    runs, _ = read_results(tmp_path / "res.parquet")
    assert all(k in runs.columns for k in PERCEPTION_KEYS)
    row = runs[runs["caz.half_width_deg"] == 3.0].iloc[0]
    cfg = coham.default_config("desdemona", "coham").replace(caz={"half_width_deg": [3.0, 3.0]})
    out = coham.cue(pd.read_csv(short), config=cfg)
    p, _ = perceive_run(out, {"platform": {"name": "desdemona", **cfg.to_dict()["platform"]}})
    for k, v in metrics(p).items():
        assert row[k] == pytest.approx(v, rel=1e-12), k
    with pytest.raises(ConfigError, match="sweep.perception"):
        parse({"sweep": {"inputs": [str(short)], "perception": "yes"}}, "s", tmp_path)


def test_the_batched_task_gives_the_rows_of_one_run_at_a_time(tmp_path, monkeypatch):
    """run_batch cues runs of one input together (the core's batch, the vectorised summary):
    its rows and onset rows equal run_one's, value for value, over two inputs, two arms and
    every filter, in the batch's order."""
    from coham.sweep import engine
    from coham.sweep.engine import run_batch, run_one

    monkeypatch.setattr(engine, "CUE_CHUNK", 5)  # chunks that split an input's runs
    spec_file(tmp_path, "")
    other = tmp_path / "other.csv"
    pd.read_csv(EXAMPLE).iloc[2500:5000].assign(t_s=lambda d: d.t_s - d.t_s.iloc[0]).to_csv(
        other, index=False
    )
    doc = {
        "sweep": {"inputs": [str(tmp_path / "short.csv"), str(other)], "filters": list(coham._core.FILTERS)},
        "grid": {"platform.arm_radius_m": [6.0, 9.0], "caz.half_width_deg": [3.0, 5.0]},
    }
    sp = parse(doc, "s", tmp_path)
    runs = expand(sp, {i: i for i in sp.inputs})
    assert len(runs) == 2 * 4 * 4
    assert runs[5].filter != "predictive"
    perceived = dataclasses.replace(runs[5], perception=True)
    runs = runs[::2] + runs[1::2] + [perceived]  # interleave the inputs; one with perception
    logs = {r.input: r.input for r in runs}
    rows, onsets = run_batch(runs, logs)
    one = [run_one(r, logs[r.input]) for r in runs]
    assert [r["run_id"] for r in rows] == [r.run_id for r in runs]
    for row, (ref, _) in zip(rows, one, strict=True):
        assert row == ref
    assert onsets == [o for _, ons in one for o in ons] and len(onsets) > len(runs)


def test_sweeps_it_cannot_hold_are_refused_with_their_size(tmp_path):
    """Issue 21: a sweep's [random] n or grid was unbounded (the driver grew by ~93 MB/s with no
    output). Sizes past MAX_RUNS are refused before any point is built, saying how many."""
    from coham.sweep.spec import MAX_RUNS

    base = {"sweep": {"scenarios": [{"name": "canyon", "seeds": [1, 2]}], "filters": ["coham", "rm"]}}
    with pytest.raises(ConfigError, match=r"4,000,000,000,000 runs \(1,000,000,000,000 random samples"):
        parse({**base, "random": {"n": 10**12, "caz.half_width_deg": [3.0, 6.0]}}, "s", tmp_path)
    grid = {
        "caz.half_width_deg": [3.0 + 0.001 * k for k in range(1000)],
        "platform.tilt_acc_max_deg_s2": list(range(10, 210)),
    }
    with pytest.raises(
        ConfigError, match=r"800,000 runs \(1000 x 200 grid points, 2 filter\(s\), 2 input\(s\)\)"
    ):
        parse({**base, "grid": grid}, "s", tmp_path)
    with pytest.raises(ConfigError, match="optuna.trials"):
        parse({**base, "optuna": {"trials": MAX_RUNS + 1, "caz.half_width_deg": [3.0, 6.0]}}, "s", tmp_path)
    # At the limit's side: a sweep that fits is taken.
    assert parse({**base, "grid": {"caz.half_width_deg": [3.0, 4.0]}}, "s", tmp_path).grid


def test_a_field_is_crossed_only_with_the_filters_that_read_it(tmp_path):
    """Issue 23: a field of a section some filters list as their own (the core's registry,
    coham.filters) varies only their runs: a sweep of coham_smooth.* does not multiply Rocket
    Man's or COHAM's runs; a shared section (caz) is crossed with every filter. In a filter's
    row a swept field it does not read is NaN, and its config keeps the default."""
    from collections import Counter

    import numpy as np
    from coham.filters import NAMES, reads
    from coham.sweep.engine import run_batch
    from coham.sweep.spec import points_of, swept

    short = tmp_path / "short.csv"
    pd.read_csv(EXAMPLE).iloc[:600].to_csv(short, index=False)
    doc = {
        "sweep": {"inputs": [str(short)], "filters": list(NAMES)},
        "grid": {"caz.half_width_deg": [3.0, 5.0], "coham_smooth.guard_margin_deg": [0.05, 0.1, 0.2]},
        "random": {"n": 4, "seed": 1, "predictive.tube_margin_deg": [0.0, 0.5]},
    }
    sp = parse(doc, "s", tmp_path)
    runs = expand(sp, {str(short): "digest"})
    assert Counter(r.filter for r in runs) == {
        "rocketman": 2,
        "coham": 2,
        "coham-smooth": 6,
        "predictive": 24,
    }
    defaults = {f: coham.default_config("desdemona", f).to_dict() for f in NAMES}
    for r in runs:
        assert set(r.params) == {k for k in swept(sp) if reads(r.filter, k)}
        assert set(r.not_read) == set(swept(sp)) - set(r.params)
        for k in r.not_read:
            section, _, name = k.partition(".")
            assert r.config[section][name] == defaults[r.filter][section][name]
    # Every filter's points from the registry alone: the grid of the fields it reads, times the
    # random samples if it reads a random field.
    for f in NAMES:
        g = np.prod([len(v) for k, v in sp.grid.items() if reads(f, k)])
        n = sp.random_n if any(reads(f, k) for k in sp.random_ranges) else 1
        assert len(points_of(sp, f)) == g * n, f
    rm = [r for r in runs if r.filter == "rocketman"]
    rows, _ = run_batch(rm, {str(short): str(short)})
    for row in rows:
        assert np.isnan(row["coham_smooth.guard_margin_deg"]) and np.isnan(row["predictive.tube_margin_deg"])
        assert row["caz.half_width_deg"] in (3.0, 5.0)
    # A field none of the sweep's filters reads is refused, naming those that do.
    with pytest.raises(
        ConfigError,
        match=r"coham_smooth.guard_margin_deg: none of the sweep's filters \(rocketman, coham\) reads "
        r"\[coham_smooth\]; it is read by coham-smooth, predictive",
    ):
        parse(
            {"sweep": {"inputs": [str(short)], "filters": ["rm", "coham"]},
             "grid": {"coham_smooth.guard_margin_deg": [0.1]}},
            "s", tmp_path,
        )  # fmt: skip
    # The size check counts each filter's own points.
    base = {"sweep": {"scenarios": [{"name": "canyon", "seeds": [1, 2]}], "filters": ["rm", "coham-smooth"]}}
    grid = {
        "caz.half_width_deg": [3.0 + 0.001 * k for k in range(1000)],
        "coham_smooth.guard_margin_deg": [0.001 * k for k in range(200)],
    }
    with pytest.raises(
        ConfigError,
        match=r"402,000 runs \(1000 x 200 grid points, 2 filter\(s\) \(points of the fields each reads: "
        r"rocketman 1,000\), 2 input\(s\)\)",
    ):
        parse({**base, "grid": grid}, "s", tmp_path)


def test_optuna_searches_each_filter_over_the_fields_it_reads(tmp_path):
    """A filter that reads none of an [optuna] search's fields has one configuration: it runs
    one trial (its defaults), not `trials` copies of it."""
    short = tmp_path / "short.csv"
    pd.read_csv(EXAMPLE).iloc[:600].to_csv(short, index=False)
    p = tmp_path / "opt.toml"
    p.write_text(
        '[sweep]\ninputs = ["short.csv"]\nfilters = ["rm", "coham-smooth"]\n'
        '[optuna]\ntrials = 3\nseed = 1\nparallel = 1\n"coham_smooth.acc_reserve_norm" = [0.0, 0.5]\n'
    )
    r = sweep(load(p), tmp_path / "opt.parquet", workers=1)
    assert (r["runs"], r["batches"]) == (4, 4)
    runs, _ = read_results(tmp_path / "opt.parquet")
    assert sorted(runs.groupby("filter").size().items()) == [("coham-smooth", 3), ("rocketman", 1)]
    assert runs[runs["filter"] == "rocketman"]["coham_smooth.acc_reserve_norm"].isna().all()
    assert runs[runs["filter"] == "coham-smooth"]["coham_smooth.acc_reserve_norm"].between(0.0, 0.5).all()
