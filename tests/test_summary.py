"""Summary measures on signals whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from coham.metrics import compare, excursions, find_onsets, g_peaks, summarize


def synthetic_output(dt=0.01):
    t = np.arange(0, 30, dt)
    g = 1.4 + 1.0 * np.exp(-(((t - 10) / 1.5) ** 2)) + 0.5 * np.exp(-(((t - 22) / 1.0) ** 2))
    rate = 10.0 * np.sin(2 * np.pi * t / 10.0)
    return pd.DataFrame(
        {
            "t_s": t,
            "g_sim_g": g,
            "cabin_rate_deg_s": rate,
            "cabin_acc_deg_s2": np.gradient(rate, dt),
            "coriolis_deg_s2": 2.0 * rate,
            "mismatch_deg": np.clip(6 * np.sin(2 * np.pi * t / 15), -5, 5),
            "status_flags": np.where(t > 29, 1, 0).astype(np.uint32),
        }
    )


def test_run_metrics_known_values():
    s = summarize(synthetic_output())
    assert s["peak_cabin_rate_deg_s"] == pytest.approx(10.0, abs=1e-3)
    assert s["rms_cabin_rate_deg_s"] == pytest.approx(10 / np.sqrt(2), rel=1e-3)
    assert s["peak_coriolis_deg_s2"] == pytest.approx(20.0, abs=2e-3)
    assert s["peak_cabin_acc_deg_s2"] == pytest.approx(10 * 2 * np.pi / 10, rel=1e-3)
    assert s["max_abs_mismatch_deg"] == 5.0
    # |mismatch| = |6 sin(2 pi t / 15)| clipped at 5: at the limit (within 0.01 deg) where
    # |sin| >= 4.99 / 6, a fraction 1 - (2 / pi) asin(4.99 / 6) of the two full periods.
    exact_s = 30 * (1 - 2 / np.pi * np.arcsin(4.99 / 6))
    assert s["time_at_caz_limit_s"] == pytest.approx(exact_s, abs=8 * 0.01)  # 8 crossings, +-dt each
    assert s["fault_samples"] == 99 and s["flag_counts"]["input_fault"] == 99


def test_two_onsets_with_their_peaks():
    df = synthetic_output()
    s = summarize(df)
    assert [round(o["t_peak_s"]) for o in s["onsets"]] == [10, 22]
    assert s["onsets"][0]["peak_g_sim_g"] == pytest.approx(2.4, abs=1e-3)
    assert s["onsets"][0]["t_start_s"] < 10 - 2


def test_close_onsets_are_split_at_the_midpoint():
    t = np.arange(0, 20, 0.1)
    g = np.where((t > 5) & (t < 6), 2.0, 1.4) + np.where((t > 8) & (t < 9), 2.0, 0.0)
    (a0, b0, _), (a1, b1, _) = find_onsets(t, g)
    assert b0 == a1 and t[a1] == pytest.approx(7.0, abs=0.11), "split midway between the pulls"
    assert t[a0] == pytest.approx(3.1, abs=0.11) and t[b1 - 1] == pytest.approx(11.9, abs=0.11)


def test_schmitt_trigger_on_a_hand_built_trace():
    x = np.array([1.0, 1.52, 1.56, 1.5, 1.46, 1.44, 1.6, 1.7, 1.44, 1.0])
    # Up above 1.55, down below 1.45: 1.52 does not arm; 1.5 and 1.46 keep it on; 1.44 ends it.
    assert excursions(x, 1.5, 0.1) == [(2, 5), (6, 8)]
    assert excursions(x, 1.5, 0.0) == [(1, 3), (6, 8)]  # the plain threshold of old
    assert excursions(x, 1.5, 0.1, min_samples=3) == [(2, 5)]
    assert excursions(np.array([]), 1.5) == []
    assert excursions(np.array([2.0, np.nan, 2.0]), 1.5) == [(0, 1), (2, 3)], "NaN ends an excursion"


def test_noise_does_not_split_a_sustained_turn_or_invent_onsets():
    rng = np.random.default_rng(3)
    t = np.arange(0, 40, 0.01)
    g = 1.4 + 4.6 * np.clip((t - 5) / 2, 0, 1) * np.clip((30 - t) / 2, 0, 1)  # 6 G from 7 to 28 s
    g = g + np.where((t > 12) & (t < 12.5), -4.5, 0.0)  # a dip to 1.5 G mid-turn: unloads, but...
    noisy = g + rng.uniform(-0.02, 0.02, t.size)
    plain = find_onsets(t, noisy, hysteresis_g=0.0, min_duration_s=0.0)
    assert len(plain) >= 3, "without hysteresis the noise at the dip splits the turn"
    onsets = find_onsets(t, noisy)
    assert len(onsets) == 1, "with it the turn is one onset (the dip stays above 1.45 G)"
    # A level turn grazing the threshold with noise is no onset at all.
    assert find_onsets(t, np.full(t.size, 1.5) + rng.uniform(-0.02, 0.02, t.size)) == []
    # One noisy 6 G turn for the aircraft: one peak.
    assert len(g_peaks(1.0 + 5.0 * np.clip((t - 5) / 2, 0, 1) + rng.uniform(-0.02, 0.02, t.size))) == 1


def test_short_blips_are_not_onsets():
    t = np.arange(0, 10, 0.01)
    g = np.full(t.size, 1.4)
    g[300:310] = 2.0  # 0.1 s: a spike, below the 0.25 s minimum
    g[600:700] = 2.0  # 1 s: an onset
    onsets = find_onsets(t, g)
    assert len(onsets) == 1 and 600 <= onsets[0][2] < 700


def test_compare_ratios():
    a = summarize(synthetic_output())
    b = dict(a, peak_cabin_rate_deg_s=5.0)
    assert compare(a, b)["peak_cabin_rate_deg_s"] == pytest.approx(0.5, abs=1e-3)


def test_peak_acceleration_converges_as_the_sample_time_shrinks():
    """A rate step of 10 deg/s: the raw backward-difference acceleration grows as 1/dt; the
    summary's band-limited one converges (to 10 x 2 pi x 5 Hz / 2 = 157.1 deg/s^2, the peak of
    the symmetric exponential kernel), and the rate step shows as the 10 deg/s discontinuity."""
    from coham.metrics import band_limited_acc_deg_s2

    peaks = []
    for dt in (0.02, 0.01, 0.001, 0.0002):
        t = np.arange(0, 3, dt)
        rate = np.where(t >= 1.0, 10.0, 0.0)
        df = pd.DataFrame(
            {
                "t_s": t,
                "g_sim_g": np.full(t.size, 1.4),
                "cabin_rate_deg_s": rate,
                "coriolis_deg_s2": rate,
                "mismatch_deg": np.zeros(t.size),
            }
        )
        s = summarize(df)
        peaks.append(s["peak_cabin_acc_deg_s2"])
        assert s["max_rate_step_deg_s"] == pytest.approx(10.0)
        assert band_limited_acc_deg_s2(rate, dt).max() == s["peak_cabin_acc_deg_s2"]
    assert peaks[-1] == pytest.approx(10 * 2 * np.pi * 5 / 2, rel=2e-3)
    assert abs(peaks[-2] - peaks[-1]) < abs(peaks[0] - peaks[-1]), "converging"


def test_caz_measures_use_the_per_sample_caz():
    """With a caz_deg column (every cue output has one), time at and beyond the CAZ follow it."""
    dt = 0.01
    t = np.arange(0, 10, dt)
    df = pd.DataFrame(
        {
            "t_s": t,
            "g_sim_g": np.full(t.size, 1.4),
            "cabin_rate_deg_s": np.zeros(t.size),
            "coriolis_deg_s2": np.zeros(t.size),
            "mismatch_deg": np.full(t.size, 3.0),
            "caz_deg": np.where(t < 5, 3.0, 2.0),
        }
    )
    s = summarize(df, caz_deg=99.0)
    assert s["time_at_caz_limit_s"] == pytest.approx(10.0)
    assert s["time_beyond_caz_s"] == pytest.approx(5.0)
