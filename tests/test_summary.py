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
