"""Coriolis and alignment measures of cueing runs."""

from coham.metrics.onsets import excursions, find_onsets, g_peaks
from coham.metrics.summary import (
    ACC_BANDWIDTH_HZ,
    GAP_KEYS,
    METRIC_KEYS,
    METRIC_LABELS,
    band_limited_acc_deg_s2,
    compare,
    gap_closed,
    json_safe,
    median_or_none,
    onset_ratios,
    summarize,
    summarize_runs,
)

__all__ = [
    "ACC_BANDWIDTH_HZ",
    "GAP_KEYS",
    "METRIC_KEYS",
    "METRIC_LABELS",
    "band_limited_acc_deg_s2",
    "compare",
    "excursions",
    "find_onsets",
    "g_peaks",
    "gap_closed",
    "json_safe",
    "median_or_none",
    "onset_ratios",
    "summarize",
    "summarize_runs",
]
