"""The acausal bound (coham.bound): feasibility of the returned path sample by sample, the bound
against Rocket Man and COHAM, a known answer, two independent LP formulations, the infeasible
tube, per-onset bounds and the input errors.

Tolerances: a path meets the tube and tilt range to ``FEAS_TUBE_DEG`` (1e-6 deg) and the rate
and acceleration limits to ``FEAS_ABS + FEAS_REL * limit`` (1e-6 + 1e-7 x limit, in deg/s and
deg/s^2): HiGHS meets its rows to 1e-7, and Clarabel's paths are solved with the limits
tightened by 1e-7. Comparisons of a bound with a filter's value allow 1e-9 relative.
"""

from __future__ import annotations

import doctest
import math
import subprocess
import sys
from pathlib import Path

import coham
import numpy as np
import pandas as pd
import pytest
from coham.bound import (
    MEASURE_KEYS,
    OBJECTIVES,
    measure,
    path_frame,
    peak_rate_bound_rate_form,
    run_from_simulation,
    solve_bound,
    tilt_limits,
)
from coham.bound.problem import FEAS_ABS, FEAS_REL, FEAS_TUBE_DEG
from coham.errors import ConfigError, InputError

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import synthetic  # noqa: E402

EXAMPLE = ROOT / "python" / "coham" / "data" / "example_pulls.csv"
CAZ_DEG = 5.0
#: Relative slack of "bound <= a filter's value" (solver tolerances are far below it).
CMP_REL = 1e-9
#: achieved <= bound * (1 + this): a peak objective's second stage keeps the peak within
#: peak_rel_tol = 1e-6 of the segment's optimum; an RMS path pays for its acceleration weight
#: (lambda = 1e-3 s^2) and its segment joins: measured 4.5e-4 (rate) and 9e-5 (Coriolis) on
#: the example log.
GAP_TOL = {"peak": 2e-6, "rms": 1e-3}
#: The columns copied unchanged from the run into the path.
COPIED = (
    "t_s",
    "nz_g",
    "stick_pitch_lbf",
    "g_demand_g",
    "g_act_g",
    "g_sim_g",
    "omega_centrifuge_rad_s",
    "omega_dot_centrifuge_rad_s2",
    "theta_true_deg",
    "a_t_misalignment_deg",
    "g_lead_g",
)


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str], pd.DataFrame]:
    log = pd.read_csv(EXAMPLE)
    return {
        (f, p): coham.cue(log, filter=f, platform=p)
        for f in ("rocketman", "coham")
        for p in ("desdemona", "ideal")
    }


_SOLVED: dict = {}


def solved(runs, objective: str, platform: str):
    """``solve_bound`` on the example log's RM run, once per (objective, platform)."""
    key = (objective, platform)
    if key not in _SOLVED:
        _SOLVED[key] = solve_bound(runs[("rocketman", platform)], objective, tilt=platform, caz=CAZ_DEG)
    return _SOLVED[key]


def filter_value(run: pd.DataFrame, objective: str) -> float:
    """The objective's measure of a filter's run, computed here from its columns."""
    col = "cabin_rate_deg_s" if objective.endswith("rate") else "coriolis_deg_s2"
    x = run[col].to_numpy()
    return float(np.max(np.abs(x)) if objective.startswith("peak") else np.sqrt(np.mean(x**2)))


def assert_feasible(path: pd.DataFrame, run: pd.DataFrame, platform, caz_deg) -> None:
    """Sample-by-sample feasibility, computed here from the path's angles (not its columns)."""
    lim = tilt_limits(platform)
    t = path["t_s"].to_numpy()
    dt = (t[-1] - t[0]) / (t.size - 1)
    th = path["theta_cabin_deg"].to_numpy()
    th_true = run["theta_true_deg"].to_numpy()
    v = np.concatenate(([0.0], np.diff(th) / dt))
    a = np.concatenate(([0.0], np.diff(v) / dt))
    caz = np.broadcast_to(np.asarray(caz_deg, dtype=float), th.shape)
    assert np.all(np.abs(th - th_true) <= caz + FEAS_TUBE_DEG), np.max(np.abs(th - th_true) - caz)
    assert np.all(th >= lim.tilt_min_deg - FEAS_TUBE_DEG) and np.all(th <= lim.tilt_max_deg + FEAS_TUBE_DEG)
    if math.isfinite(lim.tilt_rate_max_deg_s):
        assert np.max(np.abs(v)) <= lim.tilt_rate_max_deg_s * (1 + FEAS_REL) + FEAS_ABS
    if math.isfinite(lim.tilt_acc_max_deg_s2):
        assert np.max(np.abs(a)) <= lim.tilt_acc_max_deg_s2 * (1 + FEAS_REL) + FEAS_ABS
    # The columns say the same as the angles, and the run starts at rest.
    np.testing.assert_allclose(path["cabin_rate_deg_s"], v, rtol=0, atol=1e-9)
    np.testing.assert_allclose(path["cabin_acc_deg_s2"], a, rtol=0, atol=1e-7)
    assert path["cabin_rate_deg_s"].iloc[0] == 0.0 and path["cabin_acc_deg_s2"].iloc[0] == 0.0
    np.testing.assert_allclose(path["mismatch_deg"], th - th_true, rtol=0, atol=1e-12)


def test_path_columns_are_computed_as_the_core_does(runs):
    for (filt, plat), run in runs.items():
        path = path_frame(run, run["theta_cabin_deg"].to_numpy())
        for col in (
            "mismatch_deg",
            "cabin_rate_deg_s",
            "alpha_y_deg_s2",
            "alpha_z_deg_s2",
            "coriolis_deg_s2",
        ):
            np.testing.assert_allclose(path[col], run[col], rtol=0, atol=1e-9, err_msg=f"{filt} {plat} {col}")
        for col in ("cabin_acc_deg_s2", "alpha_x_deg_s2"):
            np.testing.assert_allclose(path[col], run[col], rtol=0, atol=1e-7, err_msg=f"{filt} {plat} {col}")


@pytest.mark.parametrize("platform", ["desdemona", "ideal"])
@pytest.mark.parametrize("objective", list(OBJECTIVES))
def test_path_is_feasible_sample_by_sample(runs, objective, platform):
    rm = runs[("rocketman", platform)]
    path, info = solved(runs, objective, platform)
    assert_feasible(path, rm, platform, CAZ_DEG)
    assert info["tube_violation_deg"] == 0.0
    assert info["filter"] == f"bound-{objective}" and info["objective"] == objective
    assert not any("fallback" in k for k in info["statuses"]), info["statuses"]
    for col in COPIED:
        if col in rm:
            np.testing.assert_array_equal(path[col].to_numpy(), rm[col].to_numpy(), err_msg=col)
    np.testing.assert_array_equal(path["theta_cmd_deg"], path["theta_cabin_deg"])
    np.testing.assert_allclose(path["u_cmd_deg"], path["mismatch_deg"], rtol=0, atol=0)
    assert path["status_flags"].dtype == np.uint32 and not path["status_flags"].any()
    assert not {"g_max_unf_g", "g_max_filt_g", "u_coham_deg"} & set(path.columns)
    assert info["tilt"] == tilt_limits(platform).as_dict() and info["caz_min_deg"] == CAZ_DEG


@pytest.mark.parametrize("objective", list(OBJECTIVES))
def test_bound_is_at_or_below_rocket_man_and_coham(runs, objective):
    # The arm does not depend on the cabin: every run of the log shares theta_true.
    for plat in ("desdemona", "ideal"):
        np.testing.assert_array_equal(
            runs[("rocketman", plat)]["theta_true_deg"], runs[("coham", plat)]["theta_true_deg"]
        )
    for filt, plat in (("rocketman", "desdemona"), ("rocketman", "ideal"), ("coham", "ideal")):
        run = runs[(filt, plat)]
        # Only a run inside the tube is a feasible point of the problem.
        assert np.max(np.abs(run["mismatch_deg"])) <= CAZ_DEG + 1e-9, (filt, plat)
        _, info = solved(runs, objective, plat)
        value = filter_value(run, objective)
        assert info["bound"] <= value * (1 + CMP_REL), (filt, plat, info["bound"], value)
    # On Desdemona COHAM leaves the tube (the literal algorithm, README), so no claim is made there.
    assert np.max(np.abs(runs[("coham", "desdemona")]["mismatch_deg"])) > CAZ_DEG


@pytest.mark.parametrize("objective", list(OBJECTIVES))
def test_certified_bound_is_at_most_the_achieved_value_and_close_to_it(runs, objective):
    for plat in ("desdemona", "ideal"):
        path, info = solved(runs, objective, plat)
        assert info["achieved"] == pytest.approx(measure(path, objective), rel=1e-12)
        assert info["bound"] > 0
        assert info["bound"] <= info["achieved"] * (1 + CMP_REL)
        assert info["achieved"] <= info["bound"] * (1 + GAP_TOL[OBJECTIVES[objective][0]]), info["gap_rel"]


@pytest.mark.parametrize("objective", ["peak-rate", "rms-rate"])
def test_decomposed_bound_brackets_the_whole_log_optimum(runs, objective):
    """The whole-log optimum (no decomposition) lies between the certified bound and the
    stitched path's value."""
    rm = runs[("rocketman", "desdemona")]
    _, whole = solve_bound(rm, objective, tilt="desdemona", decompose=False, onsets=False)
    _, info = solved(runs, objective, "desdemona")
    assert info["bound"] <= whole["bound"] * (1 + 1e-8)
    assert whole["bound"] <= info["achieved"] * (1 + 1e-8)


@pytest.mark.parametrize("platform", ["desdemona", "ideal"])
def test_two_lp_formulations_agree(runs, platform):
    """Mismatch variables with banded rows and HiGHS's simplex, against rate variables with
    dense cumulative rows and Clarabel's interior point, on the example log at 5 Hz."""
    dec = runs[("rocketman", platform)].iloc[::20].reset_index(drop=True)
    alt = peak_rate_bound_rate_form(dec, tilt=platform, caz=CAZ_DEG)
    assert alt["status"] in ("Solved", "AlmostSolved")
    _, info = solve_bound(dec, "peak-rate", tilt=platform, caz=CAZ_DEG, onsets=False)
    _, whole = solve_bound(dec, "peak-rate", tilt=platform, caz=CAZ_DEG, decompose=False, onsets=False)
    assert info["bound"] == pytest.approx(alt["bound"], rel=0.01)
    assert info["achieved"] == pytest.approx(alt["bound"], rel=0.01)
    # The same discrete problem, so in fact far closer than 1 %.
    assert whole["bound"] == pytest.approx(alt["bound"], rel=1e-6)
    # The rate form's own path is feasible too.
    v = alt["rate_deg_s"]
    theta = alt["theta0_deg"] + np.concatenate(([0.0], np.cumsum(v[1:]) * 0.2))
    assert v[0] == 0.0 and np.max(np.abs(v)) <= alt["bound"] * (1 + 1e-6)
    assert np.max(np.abs(theta - dec["theta_true_deg"])) <= CAZ_DEG + 1e-5


def test_rate_form_refuses_a_long_run(runs):
    with pytest.raises(InputError, match="decimate"):
        peak_rate_bound_rate_form(runs[("rocketman", "ideal")], tilt="ideal")


def _ramp_run(delta_deg: float, duration_s: float, dt_s: float = 0.01, omega_rad_s: float = 2.0):
    n = int(round(duration_s / dt_s)) + 1
    t = np.arange(n) * dt_s
    return pd.DataFrame(
        {
            "t_s": t,
            "theta_true_deg": 50.0 + delta_deg * t / t[-1],
            "omega_centrifuge_rad_s": np.full(n, omega_rad_s),
            "omega_dot_centrifuge_rad_s2": np.zeros(n),
            "g_act_g": np.full(n, 2.0),
            "g_sim_g": np.full(n, 2.0),
        }
    )


@pytest.mark.parametrize("delta_deg,caz_deg", [(30.0, 5.0), (12.0, 1.0)])
def test_known_answer_taut_string_on_a_linear_ramp(delta_deg, caz_deg):
    """theta_true rises by delta over T: the least peak rate is (delta - 2c)/T (the straight
    line from the top of the tube to its bottom), the least RMS rate that times sqrt((n-1)/n)
    (v_0 = 0 is one of the n samples), and the Coriolis ones Omega times those."""
    run = _ramp_run(delta_deg, 4.0)
    n = len(run)
    t_total = run["t_s"].iloc[-1]
    rate = (delta_deg - 2 * caz_deg) / t_total
    expect = {
        "peak-rate": rate,
        "peak-coriolis": 2.0 * rate,
        "rms-rate": rate * math.sqrt((n - 1) / n),
        "rms-coriolis": 2.0 * rate * math.sqrt((n - 1) / n),
    }
    for objective, value in expect.items():
        path, info = solve_bound(run, objective, tilt="ideal", caz=caz_deg)
        assert info["bound"] == pytest.approx(value, rel=1e-6), objective
        assert_feasible(path, run, "ideal", caz_deg)
    # A ramp inside the tube's width needs no motion at all.
    path, info = solve_bound(_ramp_run(1.5, 4.0), "peak-rate", tilt="ideal", caz=1.0)
    assert info["bound"] == 0.0 and info["achieved"] <= 1e-6


@pytest.fixture(scope="module")
def hard_pull() -> pd.DataFrame:
    """A 9 G pull with a 0.5 s onset: Desdemona's 90 deg/s^2 cannot follow it within 0.2 deg."""
    t, nz, stick = synthetic.pull_sequence(
        [9.0, 5.0], 0.01, onset_s=0.5, hold_s=1.0, release_s=0.5, gap_s=3.0, lead_in_s=2.0
    )
    return coham.cue(pd.DataFrame({"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick}), "rocketman", "desdemona")


@pytest.mark.parametrize("objective", ["peak-rate", "rms-rate"])
def test_infeasible_tube_is_widened_by_the_least_violation(hard_pull, objective):
    path, info = solve_bound(hard_pull, objective, tilt="desdemona", caz=0.2)
    widen = info["tube_violation_deg"]
    assert widen > 0
    assert 0 < info["tube_violation_bound_deg"] <= widen <= info["tube_violation_bound_deg"] + 2e-6
    assert_feasible(path, hard_pull, "desdemona", 0.2 + widen)
    # The widening is used: the path does leave the narrow tube.
    assert np.max(np.abs(path["mismatch_deg"])) > 0.2 + 0.5 * widen
    assert info["bound"] <= info["achieved"] * (1 + CMP_REL)


def test_example_log_with_tiny_caz_is_widened_too(runs):
    """On the example log 0.2 deg is still feasible on Desdemona; 0.02 deg is not."""
    _, info = solve_bound(
        runs[("rocketman", "desdemona")], "peak-rate", tilt="desdemona", caz=0.2, onsets=False
    )
    assert info["tube_violation_deg"] == 0.0
    path, info = solve_bound(runs[("rocketman", "desdemona")], "peak-rate", tilt="desdemona", caz=0.02)
    assert info["tube_violation_deg"] > 0
    assert_feasible(path, runs[("rocketman", "desdemona")], "desdemona", 0.02 + info["tube_violation_deg"])


@pytest.mark.parametrize("objective", ["peak-rate", "peak-coriolis", "rms-rate"])
def test_per_onset_bounds_are_below_rocket_man_per_onset(runs, objective):
    rm = runs[("rocketman", "desdemona")]
    path, info = solved(runs, objective, "desdemona")
    summ = coham.summarize(rm, caz_deg=CAZ_DEG)
    assert len(info["onsets"]) == len(summ["onsets"]) == 8
    keys = ["peak_cabin_rate_deg_s", "peak_coriolis_deg_s2"] if objective.startswith("peak") else []
    keys.append(MEASURE_KEYS[objective])
    for ob, orm in zip(info["onsets"], summ["onsets"], strict=True):
        for k in ("t_start_s", "t_end_s", "t_peak_s"):
            assert ob[k] == orm[k]
        for k in keys:
            assert ob[k] <= orm[k] * (1 + CMP_REL), (k, ob[k], orm[k])
        # The returned path is feasible in the window, so no lower than the window's bound.
        assert ob["bound"] <= ob["achieved"] * (1 + CMP_REL)
    path_summ = coham.summarize(path, caz_deg=CAZ_DEG)
    for ob, op in zip(info["onsets"], path_summ["onsets"], strict=True):
        if objective.startswith("peak"):
            assert ob["peak_cabin_rate_deg_s"] <= op["peak_cabin_rate_deg_s"] * (1 + CMP_REL)
            assert ob["peak_coriolis_deg_s2"] <= op["peak_coriolis_deg_s2"] * (1 + CMP_REL)


def test_g_dependent_caz(runs):
    rm = runs[("rocketman", "desdemona")]
    table = ([1.4, 3.0], [5.0, 2.0])
    path, info = solve_bound(rm, "peak-rate", tilt="desdemona", caz=table, onsets=False)
    caz = np.interp(rm["g_act_g"], *table)
    assert_feasible(path, rm, "desdemona", caz)
    assert info["caz"] == {"kind": "table", "g_sim_g": [1.4, 3.0], "half_width_deg": [5.0, 2.0]}
    assert info["caz_min_deg"] == pytest.approx(caz.min()) and info["caz_max_deg"] == 5.0
    # A narrower tube cannot make the bound smaller.
    assert info["bound"] >= solved(runs, "peak-rate", "desdemona")[1]["bound"] * (1 - 1e-9)
    same = solve_bound(
        rm, "peak-rate", tilt="desdemona", caz={"g_sim_g": [1.0, 9.0], "half_width_deg": [5.0, 5.0]}
    )
    assert same[1]["bound"] == pytest.approx(solved(runs, "peak-rate", "desdemona")[1]["bound"], rel=1e-9)


def test_run_from_simulation_strips_the_prefix(runs):
    rm, co = runs[("rocketman", "desdemona")], runs[("coham", "desdemona")]
    sim = pd.DataFrame({"t_s": rm["t_s"], "nz_cg_g": rm["nz_g"] * 0.99, "nz_pilot_g": rm["nz_g"]})
    sim["stick_pitch_lbf"] = rm["stick_pitch_lbf"]
    for prefix, run in (("rm", rm), ("coham", co)):
        for c in run.columns:
            if c not in ("t_s", "nz_g", "stick_pitch_lbf"):
                sim[f"{prefix}_{c}"] = run[c]
    back = run_from_simulation(sim, "coham")
    pd.testing.assert_frame_equal(back[list(co.columns)], co, check_dtype=True)
    with pytest.raises(InputError, match="run_from_simulation"):
        solve_bound(sim, "peak-rate")
    with pytest.raises(InputError, match="no column starts with 'xx_'"):
        run_from_simulation(sim, "xx")


def test_errors_name_what_was_expected(runs):
    rm = runs[("rocketman", "desdemona")]
    with pytest.raises(ConfigError, match="objective: expected one of peak-rate"):
        solve_bound(rm, "peak-jerk")
    with pytest.raises(InputError, match="missing column.*omega_centrifuge_rad_s"):
        solve_bound(rm.drop(columns=["omega_centrifuge_rad_s"]))
    bad_t = rm.copy()
    bad_t.loc[100, "t_s"] += 0.004
    # Rows counted from 1, as every log and run error counts them (index 100 is row 101).
    with pytest.raises(InputError, match=r"column t_s row 101 \(t_s = "):
        solve_bound(bad_t)
    nan = rm.copy()
    nan.loc[7, "theta_true_deg"] = np.nan
    with pytest.raises(InputError, match="column theta_true_deg row 7"):
        solve_bound(nan)
    with pytest.raises(ConfigError, match="g_sim_g must be finite and strictly increasing"):
        solve_bound(rm, caz=([3.0, 1.4], [2.0, 5.0]))
    with pytest.raises(ConfigError, match="caz: expected a half-width greater than zero"):
        solve_bound(rm, caz=0.0)
    lim = tilt_limits("desdemona").as_dict()
    with pytest.raises(ConfigError, match="tilt field `tilt_acc_max_deg_s2`"):
        solve_bound(rm, tilt={**lim, "tilt_acc_max_deg_s2": -1.0})
    with pytest.raises(ConfigError, match="missing field.*tilt_rate_max_deg_s"):
        solve_bound(rm, tilt={k: v for k, v in lim.items() if k != "tilt_rate_max_deg_s"})
    with pytest.raises(ConfigError, match="platform"):
        solve_bound(rm, tilt="centrifuge-x")
    with pytest.raises(ConfigError, match="acc_weight_s2"):
        solve_bound(rm, "rms-rate", acc_weight_s2=-1.0)


def test_docstring_example_runs():
    result = doctest.testmod(coham.bound.solve, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_solving_prints_nothing():
    """A library call must not write to the caller's stdout (HiGHS prints a banner by default)."""
    code = (
        "import numpy as np, pandas as pd; from coham.bound import solve_bound; n = 401; "
        "t = np.arange(n) * 0.01; one = np.ones(n); "
        "run = pd.DataFrame({'t_s': t, 'theta_true_deg': 50 + 20 * t / t[-1], "
        "'omega_centrifuge_rad_s': 2 * one, 'omega_dot_centrifuge_rad_s2': 0 * one, "
        "'g_act_g': 2 * one, 'g_sim_g': 2 * one}); "
        "solve_bound(run, 'peak-rate', tilt='ideal'); solve_bound(run, 'rms-rate', tilt='ideal')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "" and out.stderr == ""
