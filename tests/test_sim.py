"""Closed-loop simulation with the JSBSim F-16 (marked ``jsbsim``)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from coham.adapters.jsbsim_f16 import F16, PROPERTIES
from coham.cli import app
from coham.errors import ConfigError
from coham.sim import load_scenario, simulate
from coham.sim.loop import g_peaks
from coham.sim.scenario import scenario_from_dict
from typer.testing import CliRunner

pytestmark = pytest.mark.jsbsim
DT = 1 / 120


def doublet_nz_range(patched: bool) -> float:
    """Nz swing under a +-0.3 aileron doublet with the stock FCS closing the pitch loop."""
    ac = F16(DT, patched=patched, fbw_override=False)
    ac.trim()
    nz = []
    for k in range(360):
        t = k * DT
        ac.command(0.0, 0.3 if t < 0.5 else (-0.3 if t < 1.0 else 0.0), ac.trim_throttle_norm)
        ac.step()
        nz.append(ac.read()["nz_cg_g"])
    return max(nz) - min(nz)


def test_flaperon_fix_decouples_roll_from_nz():
    assert doublet_nz_range(patched=False) > 2.0, "the stock model shows the bug (DOMAIN.md §4)"
    assert doublet_nz_range(patched=True) < 0.1


def test_trim_and_unit_table():
    ac = F16(DT)
    s = ac.trim(400.0, 3000.0)
    assert s["nz_cg_g"] == pytest.approx(1.0, abs=0.01) and s["nz_pilot_g"] == pytest.approx(1.0, abs=0.01)
    assert s["airspeed_true_kt"] == pytest.approx(400.0, abs=0.5)
    assert s["altitude_ft"] == pytest.approx(3000.0, abs=1.0)
    assert {f for f, _, _ in PROPERTIES} >= {"nz_cg_g", "bank_deg", "lat_deg", "lon_deg"}


def level() -> pd.DataFrame:
    sc = scenario_from_dict(
        {
            "name": "level",
            "airspeed_kt": 400.0,
            "altitude_ft": 3000.0,
            "lead_in_s": 30.0,
            "phase": [{"pulls_g": [1.0], "onset_s": 1.0, "hold_s": 0.0, "release_s": 1.0, "gap_s": 0.0}],
        }
    )
    return simulate(sc)[0]


def test_level_flight_reads_1_g_and_gives_zero_cabin_rate():
    df = level()
    assert np.abs(df.nz_cg_g - 1.0).max() < 0.02
    assert np.abs(df.altitude_ft - 3000.0).max() < 20.0
    for f in ("rm", "coham"):
        assert np.abs(df[f"{f}_g_sim_g"] - 1.4).max() < 0.005
        assert df[f"{f}_cabin_rate_deg_s"].abs().max() < 0.05  # trimmed Nz varies by ~1e-3 G


@pytest.fixture(scope="module")
def pulls():
    return simulate(load_scenario("pulls"))


def test_control_law_holds_3_5_7_g_on_the_plateau(pulls):
    df, _ = pulls
    t, nz = df.t_s.to_numpy(), df.nz_cg_g.to_numpy()
    sc = load_scenario("pulls")
    ph = sc.phases[0]
    period = ph.onset_s + ph.hold_s + ph.release_s + ph.gap_s
    for i, peak in enumerate(ph.pulls_g):
        hold0 = sc.lead_in_s + i * period + ph.onset_s
        plateau = (t > hold0 + 1.0) & (t < hold0 + ph.hold_s)  # after the first second of the hold
        assert np.abs(nz[plateau] - peak).max() < 0.2, (
            f"{peak} G: max error {np.abs(nz[plateau] - peak).max():.3f}"
        )


def test_platform_limits_never_exceeded(pulls):
    df, _ = pulls
    for f in ("rm", "coham"):
        assert df[f"{f}_cabin_rate_deg_s"].abs().max() <= 90.0 * (1 + 1e-9)
        assert df[f"{f}_cabin_acc_deg_s2"].abs().max() <= 90.0 * (1 + 1e-9)
        assert np.degrees(df[f"{f}_omega_centrifuge_rad_s"].max()) <= 155.0 * (1 + 1e-9)
        assert np.degrees(df[f"{f}_omega_dot_centrifuge_rad_s2"].abs().max()) <= 45.0 * (1 + 1e-9)
    np.testing.assert_array_equal(df.rm_omega_centrifuge_rad_s, df.coham_omega_centrifuge_rad_s)


@pytest.fixture(scope="module")
def canyon():
    return simulate(load_scenario("canyon"), seed=7)


def test_canyon_g_statistics(canyon):
    df, s = canyon
    peaks = np.array(s["g_peaks_g"])
    extremes = peaks[peaks > 6.0]
    assert len(extremes) == 2 and np.all(np.abs(extremes - 7.0) < 0.7), peaks
    rest = peaks[peaks <= 6.0]
    assert len(rest) >= 10 and np.all((rest > 2.5) & (rest < 5.6)), rest
    below = np.concatenate(([0], (df.nz_cg_g.to_numpy() < 2.0).astype(int), [0]))
    edges = np.flatnonzero(np.diff(below))
    assert (edges[1::2] - edges[::2]).max() * DT > 150.0, "a long low-G cruise back"
    assert 7 * 60 < df.t_s.iloc[-1] < 9 * 60
    for key in ("rm", "coham"):
        assert {"peak_cabin_rate_deg_s", "onsets"} <= set(s[key])
    assert s["coham"]["rms_cabin_rate_deg_s"] < s["rm"]["rms_cabin_rate_deg_s"]


def test_same_seed_same_run(canyon):
    a, _ = simulate(load_scenario("pulls"), seed=3)
    b, _ = simulate(load_scenario("pulls"), seed=3)
    c, _ = simulate(load_scenario("pulls"), seed=4)
    pd.testing.assert_frame_equal(a, b)
    assert not np.array_equal(a.nz_cg_g, c.nz_cg_g)


def test_cli_simulate(tmp_path):
    out = tmp_path / "run.parquet"
    r = CliRunner().invoke(app, ["simulate", "--scenario", "onset", "--seed", "1", "-o", str(out)])
    assert r.exit_code == 0, r.output
    df = pd.read_parquet(out)
    for col in (
        "t_s",
        "nz_cg_g",
        "nz_pilot_g",
        "stick_pitch_lbf",
        "stick_roll_lbf",
        "airspeed_true_kt",
        "altitude_ft",
        "bank_deg",
        "lat_deg",
        "lon_deg",
        "rm_theta_cabin_deg",
        "coham_theta_cabin_deg",
        "coham_u_cmd_deg",
        "coham_mismatch_deg",
    ):
        assert col in df.columns, col
    s = json.loads(out.with_suffix(".json").read_text())
    assert set(s) >= {"rm", "coham", "g_peaks_g", "realtime_factor"}
    assert s["g_peaks_g"] and s["realtime_factor"] > 1


@pytest.mark.parametrize(
    "doc,needle",
    [
        ({"name": "x", "airspeed_kt": 400.0, "altitude_ft": 3000.0, "phase": []}, "at least one"),
        (
            {
                "name": "x",
                "airspeed_kt": 400.0,
                "altitude_ft": 3000.0,
                "wind": 1,
                "phase": [{"pulls_g": [3.0], "onset_s": 1.0, "hold_s": 1.0, "release_s": 1.0, "gap_s": 1.0}],
            },
            "wind",
        ),
        (
            {
                "name": "x",
                "airspeed_kt": 400.0,
                "altitude_ft": 3000.0,
                "phase": [{"pulls_g": [12.0], "onset_s": 1.0, "hold_s": 1.0, "release_s": 1.0, "gap_s": 1.0}],
            },
            "9 G",
        ),
        (
            {
                "name": "x",
                "airspeed_kt": 400.0,
                "altitude_ft": 3000.0,
                "phase": [{"pulls_g": [3.0], "onset_s": 0.0, "hold_s": 1.0, "release_s": 1.0, "gap_s": 1.0}],
            },
            "onset_s",
        ),
        (
            {
                "name": "x",
                "airspeed_kt": 90.0,
                "altitude_ft": 3000.0,
                "phase": [{"pulls_g": [3.0], "onset_s": 1.0, "hold_s": 1.0, "release_s": 1.0, "gap_s": 1.0}],
            },
            "airspeed",
        ),
    ],
)
def test_bad_scenarios_name_the_field(doc, needle):
    with pytest.raises(ConfigError, match=needle):
        scenario_from_dict(doc)


def test_g_peaks():
    assert g_peaks(np.array([1.0, 2.5, 3.0, 2.1, 1.0, 4.0, 1.0])) == [3.0, 4.0]
