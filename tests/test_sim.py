"""Closed-loop simulation with the JSBSim F-16 (marked ``jsbsim``)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from coham.adapters.jsbsim_f16 import F16, PROPERTIES
from coham.cli import app
from coham.errors import ConfigError
from coham.metrics import g_peaks
from coham.sim import engagement, load_scenario, simulate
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
    # README: the stock model swings Nz from -1.25 to +3.97 G (5.22 G), the fixed one by less
    # than 0.05 G (0.048 measured): both as stated, to their printed digits.
    assert doublet_nz_range(patched=False) == pytest.approx(3.97 + 1.25, abs=0.01), "the bug (physics.md §4)"
    assert doublet_nz_range(patched=True) < 0.05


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


def test_canyon_onsets_are_the_aircraft_g_peaks(canyon):
    df, s = canyon
    assert len(s["g_peaks_g"]) >= 12
    for prefix in ("rm", "coham"):
        assert len(s[prefix]["onsets"]) == len(s["g_peaks_g"]), (prefix, s["g_peaks_g"])
        peak_times = [o["t_peak_s"] for o in s[prefix]["onsets"]]
        assert peak_times == sorted(peak_times)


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


# --- dogfight: the random engagement -----------------------------------------------------------


@pytest.fixture(scope="module")
def dogfights():
    sc = load_scenario("dogfight")
    return {seed: simulate(sc, seed=seed)[0] for seed in (1, 2)}


def test_dogfight_flies_inside_the_envelope_with_margins(dogfights):
    sc = load_scenario("dogfight")
    for seed, df in dogfights.items():
        assert 3 * 60 <= df.t_s.iloc[-1] <= 4 * 60, seed
        # simulate() raises when the envelope is left; these are the margins kept inside it.
        assert df.airspeed_true_kt.min() > 400.0, (seed, df.airspeed_true_kt.min())
        assert df.airspeed_true_kt.max() < 600.0, (seed, df.airspeed_true_kt.max())
        assert np.abs(df.altitude_ft - sc.altitude_ft).max() < 1500.0, seed
        assert df.altitude_ft.iloc[-1] == pytest.approx(sc.altitude_ft, abs=500.0), "back at the reference"


def test_dogfight_same_seed_same_run_different_seed_different_run(dogfights, tmp_path):
    out = tmp_path / "dogfight.parquet"
    r = CliRunner().invoke(app, ["simulate", "--scenario", "dogfight", "--seed", "1", "-o", str(out)])
    assert r.exit_code == 0, r.output
    again = pd.read_parquet(out)
    a = dogfights[1]
    pd.testing.assert_frame_equal(again.select_dtypes("number"), a.select_dtypes("number"))
    b = dogfights[2]
    assert not np.array_equal(a.nz_target_g, b.nz_target_g[: len(a)])
    assert not np.array_equal(a.nz_cg_g, b.nz_cg_g[: len(a)])


def test_dogfight_without_seed_draws_the_default_seed():
    sc = load_scenario("dogfight")
    assert sc.default_seed == 1
    nominal = sc.profile(DT)
    np.testing.assert_array_equal(nominal[1], sc.profile(DT)[1])
    # The same engagement as --seed 1 (the seed adds only stick tremor in the pilot).
    for x, y in zip(nominal[:3], sc.profile(DT, seed=1)[:3], strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(nominal[1], sc.profile(DT, seed=2)[1])


def test_dogfight_contains_its_manoeuvres(dogfights):
    for seed, df in dogfights.items():
        flown = engagement.pulls(df)
        peaks = np.array([p.peak_g for p in flown])
        assert len(flown) >= 20, seed
        assert peaks.min() < 3.0 and (peaks > 7.0).sum() >= 3, (seed, peaks)
        # The sustained 9 G turn, entered from a high airspeed.
        t, nz = df.t_s.to_numpy(), df.nz_cg_g.to_numpy()
        assert engagement.longest_above_s(df, 8.5) >= 3.0, seed
        entry = np.flatnonzero(nz >= 8.5)[0]
        assert df.airspeed_true_kt.iloc[entry] > 480.0, seed
        # Reversals: the turn flips between consecutive pulls after < 1.5 s below 2 G.
        rev = engagement.reversals(flown, max_unload_s=1.5)
        assert len(rev) >= 5, (seed, rev)
        for i in rev:
            assert flown[i].turn_sign == -flown[i - 1].turn_sign
            assert flown[i].start_s - flown[i - 1].stop_s < 1.5
        # Push-overs below 0.5 G, wings level.
        pushes = engagement.push_overs(df, threshold_g=0.5)
        assert pushes and min(low for _, low, _ in pushes) < 0.0, (seed, pushes)
        assert max(bank for _, _, bank in pushes) < 10.0, (seed, pushes)
        # Fast onsets: the flown Nz rises by more than 10 G/s somewhere (over 0.1 s).
        k = int(round(0.1 / DT))
        assert ((nz[k:] - nz[:-k]) / (t[k:] - t[:-k])).max() > 10.0, seed


def test_random_phase_profile():
    sc = load_scenario("dogfight")
    ph = sc.phases[0]
    for seed in range(5):
        t, nz, turn, _ = sc.profile(DT, seed=seed)
        assert t[-1] == pytest.approx(sc.lead_in_s + ph.duration_s, abs=DT)
        assert ph.push_g[0] - 1e-12 <= nz.min() and nz.max() <= ph.sustained_g + 1e-12
        at_9 = engagement.excursions(nz >= ph.sustained_g - 1e-9)
        assert len(at_9) == 1 and (at_9[0][1] - at_9[0][0]) * DT >= ph.sustained_hold_s[0] - DT
        assert np.all(turn[nz < 1.0] == 0.0), "push-overs are flown wings level"
        assert engagement.excursions(nz < 1.0), "at least one push-over (sustained_push)"
    # Two rounds: a new engagement in the second.
    t, nz, _, _ = sc.profile(DT, rounds=2, seed=3)
    n = int(round(ph.duration_s / DT))
    first = nz[int(round(sc.lead_in_s / DT)) :][:n]
    assert not np.array_equal(first, nz[-n:])


def test_early_release_stops_before_the_peak():
    doc = {
        "name": "x",
        "airspeed_kt": 400.0,
        "altitude_ft": 3000.0,
        "phase": [
            {
                "kind": "random",
                "duration_s": 60.0,
                "peak_g": [6.0, 6.0],
                "onset_s": [1.0, 1.0],
                "hold_s": [2.0, 2.0],
                "release_s": [1.0, 1.0],
                "gap_s": [2.0, 2.0],
                "p_early_release": 1.0,
                "early_release_frac": [0.5, 0.5],
            }
        ],
    }
    nz = scenario_from_dict(doc).profile(DT, seed=0)[1]
    # Half the raised-cosine onset reaches half the increment, then releases at once.
    assert nz.max() == pytest.approx(1.0 + 5.0 * 0.5, abs=1e-3)
    near_peak = engagement.excursions(nz > 3.4)
    assert len(near_peak) >= 5 and max(b - a for a, b in near_peak) * DT < 0.2, "no hold"


def test_engagement_detectors():
    t = np.arange(12) * 0.5
    df = pd.DataFrame(
        {
            "t_s": t,
            "nz_cg_g": [1.0, 3.0, 4.0, 1.5, 5.0, 1.0, 1.0, 1.0, 6.0, 1.0, 0.2, 1.0],
            "nz_target_g": [1.0, 3.0, 4.0, 1.0, 5.0, 1.0, 1.0, 1.0, 6.0, 1.0, 0.0, 1.0],
            "bank_deg": [0.0, 60.0, 70.0, 0.0, -70.0, 0.0, 0.0, 0.0, -70.0, 0.0, 2.0, 0.0],
        }
    )
    flown = engagement.pulls(df)
    assert [(p.peak_g, p.turn_sign) for p in flown] == [(4.0, 1.0), (5.0, -1.0), (6.0, -1.0)]
    assert engagement.reversals(flown, max_unload_s=1.5) == [1]  # the third turns the same way
    assert engagement.reversals(flown, max_unload_s=0.4) == []
    assert engagement.push_overs(df) == [(5.0, 0.2, 2.0)]
    assert engagement.longest_above_s(df, 3.0) == 1.0


def _random(**fields):
    phase = {
        "kind": "random",
        "duration_s": 100.0,
        "peak_g": [2.0, 8.0],
        "onset_s": [0.3, 2.0],
        "hold_s": [0.5, 4.0],
        "release_s": [0.3, 1.5],
        "gap_s": [0.5, 4.0],
    }
    phase.update(fields)
    return {"name": "x", "airspeed_kt": 480.0, "altitude_ft": 10000.0, "phase": [phase]}


SUSTAINED = {"sustained_g": 9.0, "sustained_hold_s": [4.0, 5.0], "sustained_extend_s": 12.0}


@pytest.mark.parametrize(
    "doc,needle",
    [
        (_random(kind="randm"), "`kind`"),
        (_random(p_flip=0.5), "p_flip"),
        (_random(duration_s=-1.0), "`duration_s`"),
        (_random(peak_g=[2.0, 12.0]), "`peak_g`.*9 G"),
        (_random(onset_s=[2.0, 1.0]), "`onset_s`.*min <= max"),
        (_random(onset_s=1.0), "`onset_s`.*range"),
        (_random(hold_s=[0.5, "long"]), "`hold_s`"),
        (_random(p_reversal=1.5), "`p_reversal`.*probability"),
        (_random(p_reversal=0.3), "`reversal_gap_s`.*p_reversal"),
        (_random(p_early_release=0.3, early_release_frac=[0.5, 1.5]), "`early_release_frac`"),
        (_random(p_push=0.2, push_hold_s=[0.3, 1.0]), "`push_g`.*p_push"),
        (_random(p_push=0.2, push_g=[-1.0, 1.0], push_hold_s=[0.3, 1.0]), "`push_g`.*below 1 G"),
        (_random(p_push=0.2, push_g=[-4.0, 0.0], push_hold_s=[0.3, 1.0]), "`push_g`.*-3 G"),
        (_random(sustained_hold_s=[4.0, 5.0]), "need `sustained_g`"),
        (_random(**{**SUSTAINED, "sustained_g": 9.5, "sustained_at": [0.3, 0.7]}), "`sustained_g`"),
        (_random(**SUSTAINED), "`sustained_at`"),
        (_random(**SUSTAINED, sustained_at=[0.05, 0.7]), "`sustained_at`.*sustained_extend_s"),
        (_random(**SUSTAINED, sustained_at=[0.3, 0.99]), "`sustained_at`.*duration_s"),
        (_random(**SUSTAINED, sustained_at=[0.3, 0.7], sustained_push="yes"), "`sustained_push`"),
        (_random(**SUSTAINED, sustained_at=[0.3, 0.7], sustained_push=True), "`push_g`.*sustained_push"),
        (
            _random(
                **{**SUSTAINED, "sustained_extend_s": 5.0},
                sustained_at=[0.3, 0.7],
                sustained_push=True,
                push_g=[-1.0, 0.0],
                push_hold_s=[0.3, 1.5],
            ),
            "`sustained_extend_s`.*push-over",
        ),
        ({**_random(), "default_seed": -1}, "`default_seed`"),
        ({**_random(), "default_seed": 1.5}, "`default_seed`"),
        (
            {
                "name": "x",
                "airspeed_kt": 400.0,
                "altitude_ft": 3000.0,
                "phase": [
                    {
                        "pulls_g": [3.0],
                        "onset_s": 1.0,
                        "hold_s": 1.0,
                        "release_s": 1.0,
                        "gap_s": 1.0,
                        "p_push": 0.1,
                    }
                ],
            },
            "p_push",
        ),
    ],
)
def test_bad_random_phases_name_the_field(doc, needle):
    with pytest.raises(ConfigError, match=needle):
        scenario_from_dict(doc)


def test_pull_phases_read_as_before():
    doc = {
        "name": "x",
        "airspeed_kt": 400.0,
        "altitude_ft": 3000.0,
        "phase": [{"pulls_g": [3.0, 5.0], "onset_s": 1.0, "hold_s": 2.0, "release_s": 1.0, "gap_s": 4.0}],
    }
    plain = scenario_from_dict(doc)
    explicit = scenario_from_dict({**doc, "phase": [{**doc["phase"][0], "kind": "pulls"}]})
    assert plain == explicit and plain.default_seed == 0
    assert plain.round_duration_s() == 2 * 8.0


def test_simulate_cues_the_filters_asked_for(tmp_path):
    """`--filters` cues any set of filters on the same flight, under their prefixes; the bound
    takes the simulate run as it is."""
    out = tmp_path / "s.parquet"
    r = CliRunner().invoke(
        app, ["simulate", "--scenario", "pulls", "--filters", "rm,coham-smooth,predictive", "-o", str(out)]
    )
    assert r.exit_code == 0, r.output
    df = pd.read_parquet(out)
    for prefix in ("rm", "smooth", "predictive"):
        assert f"{prefix}_theta_cabin_deg" in df
    assert "coham_theta_cabin_deg" not in df
    summary = json.loads(out.with_suffix(".json").read_text())
    assert set(summary) >= {"rm", "smooth", "predictive"}
    assert summary["predictive"]["peak_coriolis_deg_s2"] < summary["rm"]["peak_coriolis_deg_s2"]
    b = tmp_path / "b.parquet"
    r = CliRunner().invoke(app, ["bound", str(out), "-o", str(b)])
    assert r.exit_code == 0, r.output
    bad = CliRunner().invoke(
        app, ["simulate", "--scenario", "pulls", "--filters", "rm,washout", "-o", str(out)]
    )
    assert bad.exit_code == 2 and "washout" in bad.output
