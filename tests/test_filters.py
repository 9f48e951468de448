"""The filters beyond the paper (coham-smooth, predictive): golden vectors from their independent
references, the predictive solver against Clarabel on the same horizon problems, and properties
over random flight-like logs on every platform preset."""

from __future__ import annotations

import sys
import tomllib

import coham
import numpy as np
import pytest
from coham import _core
from coham.config import PLATFORMS
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.conftest import GOLDEN, ROOT, examples, golden

sys.path.insert(0, str(ROOT / "tools"))
import reference_predictive  # noqa: E402
import synthetic  # noqa: E402

NEW_FILTERS = ("coham-smooth", "predictive")


@pytest.mark.parametrize(
    "filter,platform,prefix",
    [
        ("coham-smooth", "ideal", "smooth"),
        ("coham-smooth", "desdemona", "smooth"),
        ("predictive", "desdemona", "predictive"),
    ],
)
def test_new_filters_match_their_references(filter, platform, prefix):
    cfg = tomllib.loads((GOLDEN / "cue_pulls_new_filters.toml").read_text())
    name = f"cue_pulls_{filter}.csv" if platform == "ideal" else f"cue_pulls_{platform}_{filter}.csv"
    ref = golden(name)
    # The case's own [caz] (3 deg, so that the guard acts) is its config.
    config = coham.config.merge(coham.default_config(platform, filter), {"caz": cfg["caz"]})
    out = coham.cue(ref[["t_s", "nz_g", "stick_pitch_lbf"]], config=config)
    tol = {
        "_deg": cfg[f"{prefix}_tolerance_deg"],
        "_deg_s": cfg[f"{prefix}_tolerance_deg_s"],
        "_deg_s2": cfg[f"{prefix}_tolerance_deg_s2"],
    }
    checked = 0
    for col in ("theta_cmd_deg", "theta_cabin_deg", "mismatch_deg", "cabin_rate_deg_s", "cabin_acc_deg_s2"):
        unit = next(s for s in ("_deg_s2", "_deg_s", "_deg") if col.endswith(s))
        err = np.abs(out[col].to_numpy() - ref[col].to_numpy())
        assert err.max() <= tol[unit], f"{filter} on {platform}: {col} off by {err.max():.3g}"
        checked += 1
    assert checked == 5


def test_predictive_solver_agrees_with_clarabel_on_the_same_problems():
    """Every 10th horizon problem the core solves on a pull log, re-solved by Clarabel in the
    textbook formulation (tools/reference_predictive.py): the plans agree to 1e-4 deg and the
    objectives to 1e-6 relative plus 1e-5 (the core stops at residuals and a mean
    complementarity of 1e-9, Clarabel at 1e-10)."""
    t, nz, stick = synthetic.pull_sequence([3.0, 7.0, 5.0, 4.0], 0.01)
    cfg = coham.default_config("desdemona", "predictive").to_dict()
    problems = _core.predictive_trace(cfg, 0.01, nz, stick, 10)
    assert len(problems) > 50
    tube_active = 0
    for pb in problems:
        assert pb["converged"], f"core solver did not converge: {pb['iterations']} iterations"
        ref = reference_predictive.solve_problem(pb)
        assert ref["status"] == "Solved"
        de = np.max(np.abs(np.asarray(pb["deviation_deg"]) - ref["e"]))
        dv = np.max(np.abs(np.asarray(pb["rate_deg_s"]) - ref["v"]))
        assert de < 1e-4 and dv < 1e-3, (de, dv)
        ours = reference_predictive.objective(
            pb, pb["rate_step_deg_s"], pb["deviation_deg"], pb["rate_deg_s"]
        )
        theirs = reference_predictive.objective(pb, ref["a"], ref["e"], ref["v"])
        assert abs(ours - theirs) <= 1e-5 + 1e-6 * abs(theirs), (ours, theirs)
        tube_active += np.max(np.abs(ref["e"]) - np.asarray(pb["caz_deg"])) > -1e-3
    assert tube_active > 5, "the problems must include ones where the tube is active"


def test_solve_horizon_refuses_bad_problems_by_name():
    t, nz, stick = synthetic.pull_sequence([3.0], 0.02)
    pb = _core.predictive_trace(
        coham.default_config("desdemona", "predictive").to_dict(), 0.02, nz, stick, 1
    )[0]
    pb["omega_rad_s"] = pb["omega_rad_s"][:-1]
    with pytest.raises(ValueError, match="omega_rad_s"):
        _core.solve_horizon(pb)


def flight_like_log(seed: int, dt: float, n_pulls: int, onset_s: tuple[float, float]) -> dict:
    """Random pulls (peaks 1.5-8 G, onsets, holds, releases, gaps), the stick leading a
    second-order aircraft, with tremor: the kind of log a pilot produces."""
    rng = np.random.default_rng(seed)
    peaks = rng.uniform(1.5, 8.0, n_pulls)
    t, nz, stick = synthetic.pull_sequence(
        list(peaks),
        dt,
        onset_s=float(rng.uniform(*onset_s)),
        hold_s=float(rng.uniform(0.5, 3.0)),
        release_s=float(rng.uniform(*onset_s)),
        gap_s=float(rng.uniform(2.0, 6.0)),
        lead_in_s=2.0,
        tremor_lbf=0.3,
        seed=seed,
    )
    return {"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick}


@settings(max_examples=examples(12), suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1), platform=st.sampled_from(PLATFORMS), dt=st.sampled_from([0.01, 1 / 120])
)
def test_every_filter_stays_within_the_drive_limits_on_every_preset(seed, platform, dt):
    log = flight_like_log(seed, dt, 3, (0.3, 2.0))
    p = coham.default_config(platform).platform
    for f in coham.config.FILTERS:
        out = coham.cue(log, filter=f, platform=platform)
        num = out.drop(columns=["status_flags"]).to_numpy()
        assert np.isfinite(num).all(), f
        # Limits, with 1e-9 relative slack for the final multiply by dt.
        assert out.cabin_rate_deg_s.abs().max() <= p.tilt_rate_max_deg_s * (1 + 1e-9), f
        assert out.cabin_acc_deg_s2.abs().max() <= p.tilt_acc_max_deg_s2 * (1 + 1e-9), f
        assert np.degrees(out.omega_dot_centrifuge_rad_s2.abs().max()) <= p.yaw_acc_max_deg_s2 * (1 + 1e-9), f


@settings(max_examples=examples(12), suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), platform=st.sampled_from(PLATFORMS))
def test_new_filters_stay_inside_the_caz_where_the_arm_can_be_followed(seed, platform):
    """Pulls with onsets of 1-2 s (an F-16's ordinary onsets, scaled to the simulator's G): the
    arm's motion can be followed by the tilt drive (Rocket Man stays within 3 deg), and then
    coham-smooth and predictive keep the cabin inside the 5 deg CAZ, sample by sample. (Faster,
    reversing onsets can put even the acausal optimum outside the CAZ on assumed drive limits:
    see test_bound and docs/filters.md.)"""
    log = flight_like_log(seed, 0.01, 3, (1.0, 2.0))
    rm = coham.cue(log, filter="rocketman", platform=platform)
    assume(rm.mismatch_deg.abs().max() <= 3.0)  # a log this platform's drive can follow
    for f in NEW_FILTERS:
        out = coham.cue(log, filter=f, platform=platform)
        worst = out.mismatch_deg.abs().max()
        assert worst <= 5.0 + 1e-9, f"{f} on {platform}: mismatch {worst:.3f} deg"


@pytest.mark.parametrize("filter", NEW_FILTERS)
def test_new_filters_keep_a_caz_that_narrows_with_g_on_the_ideal_platform(filter):
    """The CAZ table narrows from 5 deg at 1.4 G to 2 deg at 2.5 G: sample by sample the
    mismatch stays inside the CAZ at that sample's G (coham-smooth's low-passed deviation alone
    would lag the narrowing)."""
    log = flight_like_log(5, 0.01, 4, (0.8, 1.2))
    caz = {"caz": {"g_sim_g": [1.4, 2.5], "half_width_deg": [5.0, 2.0]}}
    out = coham.cue(log, filter=filter, platform="ideal", config=caz)
    excess = (out.mismatch_deg.abs() - out.caz_deg).max()
    assert out.caz_deg.min() < 3.0, "the log reaches the narrow part of the table"
    assert excess <= 1e-9, f"{filter}: {excess:.4f} deg beyond the CAZ"


def test_new_filters_lower_the_cross_coupling_on_a_pull_log():
    """On a plain pull log on Desdemona's limits, both new filters cut the RMS cabin rate and the
    peak Omega*theta_dot below Rocket Man's, and predictive's per-onset peak Omega*theta_dot
    (median over onsets) below coham-smooth's. (Its whole-run peak ties with coham-smooth's
    here, 35.9 vs 35.8 deg/s^2: both are set by the tube guard on the same onset.)"""
    log = flight_like_log(7, 0.01, 4, (1.0, 1.5))
    s = {
        f: coham.summarize(coham.cue(log, filter=f, platform="desdemona"))
        for f in ("rocketman", *NEW_FILTERS)
    }
    for f in NEW_FILTERS:
        assert s[f]["rms_cabin_rate_deg_s"] < 0.7 * s["rocketman"]["rms_cabin_rate_deg_s"]
        assert s[f]["peak_coriolis_deg_s2"] < s["rocketman"]["peak_coriolis_deg_s2"]
    per_onset = {f: np.median([o["peak_coriolis_deg_s2"] for o in s[f]["onsets"]]) for f in NEW_FILTERS}
    assert per_onset["predictive"] < 0.9 * per_onset["coham-smooth"], per_onset


def test_coham_smooth_never_commands_more_acceleration_than_rocket_man_on_the_ideal_platform():
    """The C1 lookup removes the clamp corners that make the paper's COHAM spike (acceleration
    below 5 Hz, the bandwidth the summary states)."""
    log = flight_like_log(11, 0.01, 4, (1.0, 1.5))
    s = {
        f: coham.summarize(coham.cue(log, filter=f, platform="ideal"))
        for f in ("rocketman", "coham", "coham-smooth")
    }
    assert s["coham"]["peak_cabin_acc_deg_s2"] > s["rocketman"]["peak_cabin_acc_deg_s2"], (
        "the paper's corners"
    )
    assert s["coham-smooth"]["peak_cabin_acc_deg_s2"] <= s["rocketman"]["peak_cabin_acc_deg_s2"]


def test_return_to_true_alignment_in_steady_flight():
    """With return_after_s set, a long level stretch brings coham-smooth back to true alignment
    at the return rate."""
    t = np.arange(0, 60, 0.01)
    log = {"t_s": t, "nz_g": np.ones_like(t), "stick_pitch_lbf": np.zeros_like(t)}
    out = coham.cue(
        log, filter="coham-smooth", platform="desdemona", config={"coham_smooth": {"return_after_s": 10.0}}
    )
    u = out.u_cmd_deg.to_numpy()
    margin = coham.default_config().coham_smooth.nominal_margin_deg
    assert u[int(9.9 / 0.01)] == pytest.approx(5.0 - margin, abs=1e-9), "full lead before the return starts"
    # 4.7 deg at 0.3 deg/s: back at alignment ~15.7 s later.
    assert abs(u[int(30 / 0.01)]) < 1e-9
    assert np.abs(np.diff(u)).max() / 0.01 <= 0.3 * (1 + 1e-9), "at the return rate, 0.3 deg/s"


@pytest.mark.parametrize("platform", ["desdemona", "ideal"])
def test_no_filter_beats_the_bound(platform):
    """The bound is at or below every filter that stays inside the CAZ, on the measure it
    optimises, whole run and per onset (per-onset window optima)."""
    from coham.bound import solve_bound

    log = flight_like_log(3, 0.01, 3, (1.0, 1.5))
    rm = coham.cue(log, filter="rocketman", platform=platform)
    cfg = coham.default_config(platform)
    for objective, key in (("peak-rate", "peak_cabin_rate_deg_s"), ("peak-coriolis", "peak_coriolis_deg_s2")):
        _, info = solve_bound(rm, objective, tilt=cfg.platform, caz=5.0)
        checked = 0
        for f in coham.config.FILTERS:
            out = coham.cue(log, filter=f, platform=platform)
            if out.mismatch_deg.abs().max() > 5.0 + 1e-9:
                continue  # outside the tube: not a path the bound optimises over
            s = coham.summarize(out)
            # 1e-6 relative: the solvers' tolerances (HiGHS 1e-7 absolute).
            assert info["bound"] <= s[key] * (1 + 1e-6) + 1e-7, (objective, f)
            for o, b in zip(s["onsets"], info["onsets"], strict=True):
                assert b["bound"] <= o[key] * (1 + 1e-6) + 1e-7, (objective, f, o["t_peak_s"])
            checked += 1
        assert checked >= 3, "RM, coham-smooth and predictive are inside the tube here"
