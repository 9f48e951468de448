"""Physics and properties of cueing through the Python API."""

from __future__ import annotations

import coham
import numpy as np
import pandas as pd
import pytest
from coham.cueing import FLAG_NAMES
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import examples


def level(seconds: float = 10.0, dt: float = 0.01) -> pd.DataFrame:
    t = np.arange(0, seconds, dt)
    return pd.DataFrame({"t_s": t, "nz_g": np.ones_like(t), "stick_pitch_lbf": np.zeros_like(t)})


@pytest.mark.parametrize("filter,theta", [("rocketman", 44.415), ("coham", 49.415)])
def test_level_flight_is_baseline_with_zero_rate(filter, theta):
    out = coham.cue(level(), filter=filter)
    assert np.allclose(out.g_sim_g, 1.4, atol=1e-12)
    assert np.allclose(out.theta_cabin_deg, theta, atol=1e-3)
    assert np.all(out.cabin_rate_deg_s == 0.0)
    assert np.all(out.coriolis_deg_s2 == 0.0)


def test_coham_leads_then_lags_through_a_pull(pull_log):
    out = coham.cue(pull_log, filter="coham", platform="ideal")
    rm = coham.cue(pull_log, filter="rocketman", platform="ideal")
    # Before the pull: 5 deg beyond true; at the plateau: 5 deg short; never beyond the CAZ.
    assert out.mismatch_deg.iloc[100] == pytest.approx(5.0, abs=1e-9)
    plateau = out[(out.t_s > 6.0) & (out.t_s < 7.4)]  # stick holds 4-7.5 s, Nz lags ~0.3 s
    assert np.allclose(plateau.mismatch_deg, -5.0, atol=1e-6)
    assert out.mismatch_deg.abs().max() <= 5.0 + 1e-9
    # G-lead runs ahead of the actual G (stick leads Nz).
    i_lead = int(np.argmax(out.g_lead_g.to_numpy() > 1.6))
    i_act = int(np.argmax(out.g_act_g.to_numpy() > 1.6))
    assert i_lead < i_act
    # COHAM rotates the cabin less: smaller RMS rate and total travel.
    assert np.sqrt(np.mean(out.cabin_rate_deg_s**2)) < np.sqrt(np.mean(rm.cabin_rate_deg_s**2))
    assert np.sum(np.abs(np.diff(out.theta_cabin_deg))) < np.sum(np.abs(np.diff(rm.theta_cabin_deg)))


def test_desdemona_limits_hold(pull_log):
    cfg = coham.default_config("desdemona")
    out = coham.cue(pull_log, config=cfg)
    p = cfg.platform
    assert out.cabin_rate_deg_s.abs().max() <= p.tilt_rate_max_deg_s * (1 + 1e-9)
    assert out.cabin_acc_deg_s2.abs().max() <= p.tilt_acc_max_deg_s2 * (1 + 1e-9)
    assert np.degrees(out.omega_centrifuge_rad_s.max()) <= p.yaw_rate_max_deg_s * (1 + 1e-9)
    assert np.degrees(out.omega_dot_centrifuge_rad_s2.abs().max()) <= p.yaw_acc_max_deg_s2 * (1 + 1e-9)


def test_config_overrides_change_the_result(pull_log):
    base = coham.cue(pull_log, platform="ideal")
    narrow = coham.cue(pull_log, platform="ideal", config={"caz": {"half_width_deg": [2.0, 2.0]}})
    assert narrow.mismatch_deg.abs().max() == pytest.approx(2.0, abs=1e-9)
    assert base.mismatch_deg.abs().max() == pytest.approx(5.0, abs=1e-9)


def test_streaming_holds_and_flags_bad_samples():
    c = coham.Cueing(0.01)
    good = c.step(1.0, 0.0)
    bad = c.step(float("nan"), 0.0)
    assert "input_fault" in coham.decode_flags(bad["status_flags"])
    assert bad["theta_cabin_deg"] == pytest.approx(good["theta_cabin_deg"], abs=1e-12)
    for _ in range(100):
        bad = c.step(float("inf"), float("nan"))
    assert "safe_ramp" in coham.decode_flags(bad["status_flags"])
    assert all(np.isfinite(v) for v in bad.values())
    assert FLAG_NAMES[0] == "input_fault"


@settings(max_examples=examples(40))
@given(
    st.lists(
        st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(-200, 200)),
        min_size=1,
        max_size=300,
    )
)
def test_any_sample_stream_gives_finite_in_limit_commands(samples):
    c = coham.Cueing(0.01, filter="coham", platform="desdemona")
    p = c.config.platform
    for nz, stick in samples:
        o = c.step(nz, stick)
        assert all(np.isfinite(v) for v in o.values())
        assert abs(o["cabin_rate_deg_s"]) <= p.tilt_rate_max_deg_s * (1 + 1e-9)
        assert abs(o["cabin_acc_deg_s2"]) <= p.tilt_acc_max_deg_s2 * (1 + 1e-9)
        assert abs(o["u_cmd_deg"]) <= 5.0 + 1e-12


@settings(max_examples=examples(25))
@given(
    st.lists(st.floats(-3.0, 6.0), min_size=2, max_size=400),
    st.lists(st.floats(-30, 45), min_size=2, max_size=400),
)
def test_mismatch_never_beyond_caz_on_ideal_platform(nz, stick):
    n = min(len(nz), len(stick))
    t = np.arange(n) * 0.01
    out = coham.cue({"t_s": t, "nz_g": nz[:n], "stick_pitch_lbf": stick[:n]}, platform="ideal")
    assert out.mismatch_deg.abs().max() <= 5.0 + 1e-9


# --- many configurations over one log: cue_batch ---------------------------------------------


def batch_configs() -> list[coham.CueConfig]:
    """Every filter, two CAZ widths, a slower tilt drive, and a second arm (another radius)."""
    cfgs = [coham.default_config("desdemona", f) for f in coham._core.FILTERS]
    base = coham.default_config("desdemona", "coham")
    cfgs.append(base.replace(caz={"half_width_deg": [3.0, 3.0]}))
    cfgs.append(base.replace(platform={"tilt_rate_max_deg_s": 10.0}))
    cfgs.append(base.replace(platform={"arm_radius_m": 6.0}))
    cfgs.append(coham.default_config("nastar", "coham-smooth"))
    return cfgs


def test_cue_batch_equals_cue_bit_for_bit(pull_log):
    cfgs = batch_configs()
    # Every column every filter produces, and the flags.
    common = [c for c in coham.OUTPUT_COLUMNS if all(c in coham.output_columns(k.filter) for k in cfgs)]
    b = coham.cue_batch(pull_log, cfgs, columns=[*common, "status_flags"])
    assert b.columns["g_sim_g"].shape == (len(cfgs), len(pull_log))
    # The arm is shared by the Desdemona configurations of the paper's filters (unconditioned,
    # mode auto), and by coham-smooth and predictive (conditioned); not by the other radius or
    # NASTAR.
    assert tuple(coham._core.FILTERS) == ("rocketman", "coham", "coham-smooth", "predictive")
    assert b.arm_group.tolist() == [0, 0, 2, 2, 0, 0, 6, 7]
    for i, cfg in enumerate(cfgs):
        ref = coham.cue(pull_log, config=cfg)
        for c in [*common, "status_flags"]:
            assert np.array_equal(b.columns[c][i], ref[c].to_numpy()), (i, cfg.filter, c)
    # Head-frame columns, when asked for, too.
    b = coham.cue_batch(pull_log, cfgs[:2], columns=["alpha_y_deg_s2", "f_head_z_m_s2"])
    ref = coham.cue(pull_log, config=cfgs[1])
    assert np.array_equal(b.columns["f_head_z_m_s2"][1], ref["f_head_z_m_s2"].to_numpy())
    assert np.array_equal(b.frame(1)["alpha_y_deg_s2"].to_numpy(), ref["alpha_y_deg_s2"].to_numpy())


def test_cue_batch_holds_faults_like_cue(pull_log):
    log = pull_log.copy()
    log.loc[100:160, "nz_g"] = 40.0  # implausible, longer than the fault hold: ramps to safe input
    b = coham.cue_batch(log, batch_configs()[:3])
    for i, cfg in enumerate(batch_configs()[:3]):
        ref = coham.cue(log, config=cfg)
        assert np.array_equal(b.columns["status_flags"][i], ref["status_flags"].to_numpy())
        assert np.array_equal(b.columns["mismatch_deg"][i], ref["mismatch_deg"].to_numpy())
    assert np.all(np.isfinite(b.columns["cabin_rate_deg_s"]))
    assert np.all(b.columns["status_flags"][:, 100:161] & 1)  # flagged as input faults


@pytest.mark.parametrize(
    ("configs", "columns", "needle"),
    [
        ([], ("g_sim_g",), "non-empty sequence"),
        ([{"filter": "coham"}], ("theta_cabin_rad",), "'theta_cabin_rad' is not an output column"),
        ([{"filter": "coham"}, {"filter": "rocketman"}], ("g_max_unf_g",), "filter rocketman (configs[1])"),
        ([{"filter": "coham"}, {"platform": {"arm_radius_m": -1.0}}], ("g_sim_g",), "configs[1]"),
    ],
)
def test_cue_batch_refusals_name_the_item(pull_log, configs, columns, needle):
    with pytest.raises(coham.ConfigError) as e:
        coham.cue_batch(pull_log, configs, columns=columns)
    assert needle in str(e.value)


def test_cue_batch_refuses_a_bare_string_and_empty_core_calls(pull_log):
    with pytest.raises(coham.ConfigError, match="got the string 'g_sim_g'"):
        coham.cue_batch(pull_log, [{"filter": "coham"}], columns="g_sim_g")
    with pytest.raises(ValueError, match="configs: expected at least one configuration"):
        coham._core.cue_batch([], 0.01, np.ones(10), np.zeros(10), ["g_sim_g"])


def test_summarize_runs_checks_shapes_naming_the_argument(pull_log):
    b = coham.cue_batch(pull_log, [{"filter": "coham"}, {"filter": "rocketman"}])
    cols = [b.columns[c] for c in coham.cueing.SUMMARY_COLUMNS]
    assert len(coham.summarize_runs(b.t_s, *cols, arm_group=b.arm_group)) == 2
    short = [cols[0], cols[1][:, :-1], *cols[2:]]
    with pytest.raises(coham.InputError, match=r"cabin_rate_deg_s: expected shape \(runs, 2000\)"):
        coham.summarize_runs(b.t_s, *short)
    with pytest.raises(coham.InputError, match="mismatch_deg"):
        coham.summarize_runs(b.t_s, *cols[:3], cols[3][0], *cols[4:])
    with pytest.raises(coham.InputError, match="t_s: expected at least 2 samples"):
        coham.summarize_runs(b.t_s[:1], *(c[:, :1] for c in cols))
    with pytest.raises(coham.InputError, match="arm_group: expected 2 indices"):
        coham.summarize_runs(b.t_s, *cols, arm_group=np.array([1, 0]))
