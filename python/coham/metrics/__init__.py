"""Coriolis and alignment measures of cueing runs."""

from coham.metrics.summary import METRIC_KEYS, METRIC_LABELS, compare, find_onsets, summarize

__all__ = ["METRIC_KEYS", "METRIC_LABELS", "compare", "find_onsets", "summarize"]
