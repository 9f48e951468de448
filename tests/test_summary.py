"""Summary measures on signals whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from coham.metrics import compare, find_onsets, summarize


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
    assert 0 < s["time_at_caz_limit_s"] < 30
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
