"""The corpus of realistic logs (coham.corpus) and the guarantees of coham-smooth and predictive
over every log of it, with default options: the CAZ kept wherever Rocket Man can follow the arm,
every drive limit, the cabin at the tilt acceleration limit on at most 2 % of the samples, every
output finite (issue: robust on the logs facilities record)."""

from __future__ import annotations

import json

import coham
import numpy as np
import pytest
from coham.cli import app
from coham.config import merge
from coham.corpus import CORPUS, generate, make_log
from coham.corpus.build import BY_NAME, G0_M_S2, LBF_N, band_noise, commanded_nz_g
from coham.corpus.score import find_logs, guarantees, onset_gains
from coham.io import read_table
from coham.logs import prepare_log
from typer.testing import CliRunner

RATES_HZ = {50.0, 60.0, 100.0, 120.0, 200.0, 500.0, 1000.0}


@pytest.fixture(scope="session")
def corpus_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("corpus")
    generate(d)
    return d


def test_the_corpus_covers_what_facilities_record(corpus_dir):
    assert len(CORPUS) >= 20
    assert {s.rate_hz for s in CORPUS} >= RATES_HZ
    assert {s.family for s in CORPUS} >= {"gentle", "hard", "dogfight", "sustained", "jsbsim"}
    assert {s.format for s in CORPUS} == {"plain", "facility", "tab", "parquet"}
    manifest = json.loads((corpus_dir / "corpus.json").read_text())
    assert set(manifest) == set(BY_NAME)
    for log in find_logs(corpus_dir):
        p = prepare_log(read_table(log.path), **log.read_options)
        duration_s = p.t_s[-1] - p.t_s[0]
        assert 100.0 <= duration_s <= 460.0, f"{log.name}: {duration_s:.0f} s"  # the canyon round: 7.5 min
        # The mean step of integer-ms stamps is off by up to 1 ms over the whole log.
        assert abs(p.dt_s - 1.0 / BY_NAME[log.name].rate_hz) <= 1e-3 / (p.t_s.size - 1) + 1e-12
    # Every ingredient is somewhere: noise, buffet, tremor, quantisation, dropouts, 9 G, push-overs.
    rec = [s.recorder for s in CORPUS]
    assert max(r.nz_noise_g for r in rec) >= 0.05 and min(r.nz_noise_g for r in rec if r.nz_noise_g) <= 0.005
    assert any(r.buffet_g_per_g > 0 for r in rec) and any(r.tremor_lbf > 0 for r in rec)
    assert any(r.nz_step_g >= 0.01 for r in rec) and any(r.stick_step_lbf >= 0.1 for r in rec)
    assert any(r.dropouts for r in rec)
    levels = [lvl for s in CORPUS for lvl, _, _ in s.segments]
    assert max(levels) >= 9.0 and min(levels) <= -1.0


def test_the_corpus_is_deterministic_and_the_exports_read_back():
    spec = BY_NAME["gentle-50hz-facility"]
    a, b = make_log(spec), make_log(spec)
    assert a.equals(b), "same spec, same numbers"
    assert not a.equals(make_log(BY_NAME["gentle-60hz-facility-ms"]))


@pytest.mark.parametrize(
    "name", ["gentle-50hz-facility", "gentle-60hz-facility-ms", "gentle-120hz-noisy-dropouts"]
)
def test_facility_exports_read_back_in_canonical_units(corpus_dir, name):
    spec = BY_NAME[name]
    ref = make_log(spec)
    p = prepare_log(read_table(corpus_dir / spec.file_name), **spec.read_options())
    kept = np.isfinite(p.nz_g)
    if spec.recorder.dropouts:  # bridged rows are NaN, the others the recorded samples
        assert (~kept).sum() > 0 and kept.sum() == len(ref)
    # Facility files round Nz to 0.001 m/s^2 and the stick to 0.001 N; ms time, 6-decimal s.
    assert np.abs(p.nz_g[kept] - ref.nz_g.to_numpy()).max() <= 0.0005 / G0_M_S2 + 1e-12
    assert np.abs(p.stick_pitch_lbf[kept] - ref.stick_pitch_lbf.to_numpy()).max() <= 0.0005 / LBF_N + 1e-6
    # Integer-ms time is put on the uniform grid the cueing runs on (at 60 Hz it steps by 16 and
    # 17 ms); time in seconds with 6 decimals is uniform within the readers' 1e-3 of a step.
    tol = 1e-9 if spec.format == "facility" else 1e-3 * p.dt_s
    assert np.abs(np.diff(p.t_s) - p.dt_s).max() < tol


def test_scripted_manoeuvres_are_c1_and_the_band_noise_is_in_band():
    nz = commanded_nz_g(((1.0, 0.5, 1.0), (5.0, 1.0, 1.0), (1.0, 1.0, 1.0)), 0.001)
    rate = np.diff(nz) / 0.001
    # Raised cosines: the rate is continuous (its largest jump is one sample's worth of the
    # peak acceleration), and peaks at pi/2 x 4 G / 1 s.
    assert np.abs(np.diff(rate)).max() < 0.05
    assert rate.max() == pytest.approx(np.pi / 2 * 4.0, rel=1e-3)
    from scipy import signal

    x = band_noise(np.random.default_rng(0), 200_000, 1000.0, (8.0, 15.0))
    assert np.sqrt(np.mean(x**2)) == pytest.approx(1.0, rel=1e-9)
    f, p = signal.welch(x, fs=1000.0, nperseg=4096)
    inside = p[(f >= 8) & (f <= 15)].sum()
    assert inside / p.sum() > 0.7, "most of its power in 8-15 Hz"


@pytest.fixture(scope="session")
def corpus_runs(corpus_dir):
    """Every log cued by Rocket Man on the conditioned input (the same arm the new filters use,
    the reference for 'the arm can be followed') and by coham-smooth and predictive with their
    default options, on Desdemona."""
    out = {}
    rm_cfg = merge(coham.default_config("desdemona", "rocketman"), {"conditioning": {"mode": "on"}})
    for log in find_logs(corpus_dir):
        df = read_table(log.path)
        runs = {"rocketman": coham.cue(df, config=rm_cfg, **log.read_options)}
        for f in ("coham-smooth", "predictive"):
            runs[f] = coham.cue(df, filter=f, platform="desdemona", **log.read_options)
        out[log.name] = runs
    return out


@pytest.mark.slow
@pytest.mark.parametrize("filter", ["coham-smooth", "predictive"])
def test_the_new_filters_keep_their_guarantees_on_every_corpus_log(corpus_runs, filter):
    plat = coham.default_config("desdemona").to_dict()["platform"]
    failures = []
    for name, runs in corpus_runs.items():
        g = guarantees(runs[filter], runs["rocketman"], plat)
        problems = []
        # Inside the CAZ wherever Rocket Man can follow the arm (1e-6 deg: the followers' rounding).
        if g["caz_excess_followable_deg"] > 1e-6:
            problems.append(f"beyond the CAZ by {g['caz_excess_followable_deg']:.3f} deg")
        if g["limit_violations"]:
            problems.append(f"{g['limit_violations']} drive-limit violations")
        if g["at_acc_limit_share"] > 0.02:
            problems.append(f"at the acceleration limit on {100 * g['at_acc_limit_share']:.1f} % of samples")
        if g["non_finite"]:
            problems.append(f"{g['non_finite']} non-finite values")
        if problems:
            failures.append(f"{name}: {'; '.join(problems)}")
    assert not failures, "\n".join(failures)


@pytest.mark.slow
def test_without_conditioning_the_corpus_makes_the_cabin_chatter(corpus_dir):
    """The guarantee test can fail: with the conditioning off, the same filters leave the CAZ or
    chatter on the noisy logs."""
    plat = coham.default_config("desdemona").to_dict()["platform"]
    off = {"conditioning": {"mode": "off"}}
    chattering = 0
    for name in ("gentle-50hz-facility", "hard-200hz-buffet"):
        log = next(x for x in find_logs(corpus_dir) if x.name == name)
        df = read_table(log.path)
        rm = coham.cue(
            df, config=merge(coham.default_config("desdemona", "rocketman"), off), **log.read_options
        )
        run = coham.cue(
            df, config=merge(coham.default_config("desdemona", "coham-smooth"), off), **log.read_options
        )
        g = guarantees(run, rm, plat)
        chattering += g["at_acc_limit_share"] > 0.05 or g["caz_excess_followable_deg"] > 0.01
    assert chattering == 2


@pytest.mark.slow
def test_the_new_filters_gain_on_every_log(corpus_runs):
    """Per G onset the new filters lower the peak cabin rate below Rocket Man's on every log (the
    gap closed towards the bound is the benchmark's: make bench-corpus, BENCHMARKS.md)."""
    for name, runs in corpus_runs.items():
        rm = coham.summarize(runs["rocketman"])
        for f in ("coham-smooth", "predictive"):
            o = onset_gains(coham.summarize(runs[f]), rm, None, None)
            assert o["onsets"] >= 2, name
            assert o["onset_peak_rate_ratio"] < 0.95, f"{name} {f}: {o['onset_peak_rate_ratio']:.2f}"


def test_corpus_score_reports_the_guarantees_for_a_folder_of_your_own_logs(corpus_dir, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "flight one.csv").write_bytes((corpus_dir / "hard-100hz.csv").read_bytes())
    r = CliRunner().invoke(app, ["corpus", "score", str(mine), "-o", str(tmp_path / "s.csv")])
    assert r.exit_code == 0, r.output
    assert "guarantees kept by coham-smooth, predictive on 1 logs" in " ".join(r.output.split())
    scores = read_table(tmp_path / "s.csv")
    assert list(scores["filter"]) == ["rocketman", "coham", "coham-smooth", "predictive"]
    assert (scores["log"] == "flight one").all()
    (mine / "notes.txt").write_text("not a log")
    (mine / "bad.csv").write_text("a,b\n1,2\n")
    r = CliRunner().invoke(app, ["corpus", "score", str(mine)])
    assert r.exit_code == 2 and "bad.csv" in r.output


def test_docs_list_the_corpus_as_it_is():
    from coham.corpus.build import markdown_table

    from tests.conftest import ROOT

    assert markdown_table() in (ROOT / "docs" / "corpus.md").read_text()
