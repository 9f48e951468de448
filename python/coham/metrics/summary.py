"""Run and per-onset summaries of a cueing output: cabin rate and acceleration, the
cross-coupled product ``Omega*theta_dot`` (paper Eq. holly) and the G-vector mismatch.

A G onset is a stretch where ``g_sim_g`` rises above ``onset_threshold_g``; its window starts
``pad_before_s`` earlier and ends ``pad_after_s`` later, so COHAM's lead before and lag after
the peak are counted, but stops at the midpoint to a neighbouring onset.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from coham._core import FLAG_NAMES
from coham.errors import InputError

#: The summary keys, per run and per onset.
METRIC_KEYS: tuple[str, ...] = (
    "peak_cabin_rate_deg_s",
    "rms_cabin_rate_deg_s",
    "peak_cabin_acc_deg_s2",
    "peak_coriolis_deg_s2",
    "max_abs_mismatch_deg",
    "time_at_caz_limit_s",
)
#: Human labels with units, for tables and reports.
METRIC_LABELS: dict[str, str] = {
    "peak_cabin_rate_deg_s": "peak cabin rate [deg/s]",
    "rms_cabin_rate_deg_s": "RMS cabin rate [deg/s]",
    "peak_cabin_acc_deg_s2": "peak cabin acceleration [deg/s²]",
    "peak_coriolis_deg_s2": "peak |Ω·θ̇| [deg/s²]",
    "max_abs_mismatch_deg": "max |mismatch| [deg]",
    "time_at_caz_limit_s": "time at CAZ limit [s]",
}
REQUIRED = ("t_s", "g_sim_g", "cabin_rate_deg_s", "cabin_acc_deg_s2", "coriolis_deg_s2", "mismatch_deg")
#: A sample is "at the CAZ limit" when |mismatch| >= caz - this [deg] (rounding of the clamp).
CAZ_LIMIT_TOL_DEG = 0.01


def _metrics(df: pd.DataFrame, dt_s: float, caz_deg: float) -> dict[str, float]:
    rate = df["cabin_rate_deg_s"].to_numpy(dtype=float)
    mism = np.abs(df["mismatch_deg"].to_numpy(dtype=float))
    return {
        "peak_cabin_rate_deg_s": float(np.max(np.abs(rate))),
        "rms_cabin_rate_deg_s": float(np.sqrt(np.mean(rate**2))),
        "peak_cabin_acc_deg_s2": float(np.max(np.abs(df["cabin_acc_deg_s2"].to_numpy(dtype=float)))),
        "peak_coriolis_deg_s2": float(np.max(np.abs(df["coriolis_deg_s2"].to_numpy(dtype=float)))),
        "max_abs_mismatch_deg": float(np.max(mism)),
        "time_at_caz_limit_s": float(np.count_nonzero(mism >= caz_deg - CAZ_LIMIT_TOL_DEG) * dt_s),
    }


def find_onsets(
    t_s: np.ndarray,
    g_sim_g: np.ndarray,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
) -> list[tuple[int, int, int]]:
    """Onset windows as ``(start, stop, peak)`` sample indices (``stop`` exclusive).

    Each excursion above the threshold is padded, but never past the midpoint to the next or
    previous excursion, so close pulls stay separate onsets.
    """
    above = np.asarray(g_sim_g) > onset_threshold_g
    edges = np.flatnonzero(np.diff(np.concatenate(([0], above.astype(np.int8), [0]))))
    spans = list(zip(edges[::2], edges[1::2], strict=True))
    out = []
    for i, (a, b) in enumerate(spans):
        lo = int(np.searchsorted(t_s, t_s[a] - pad_before_s))
        hi = int(np.searchsorted(t_s, t_s[b - 1] + pad_after_s, side="right"))
        if i > 0:
            lo = max(lo, (spans[i - 1][1] + a) // 2)
        if i + 1 < len(spans):
            hi = min(hi, (b + spans[i + 1][0]) // 2)
        out.append((lo, hi, lo + int(np.argmax(g_sim_g[lo:hi]))))
    return out


def summarize(
    df: pd.DataFrame,
    caz_deg: float = 5.0,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
) -> dict[str, Any]:
    """Summary of a ``coham cue`` output, for the whole run and for each G onset.

    Parameters
    ----------
    df : DataFrame
        Output of :func:`coham.cue` (or a file it wrote).
    caz_deg : float
        CAZ half-width [deg] for ``time_at_caz_limit_s``.
    onset_threshold_g : float
        Simulator G-level [G] above which a G onset is counted (default 1.5, 0.1 G above the
        1.4 G baseline).
    pad_before_s, pad_after_s : float
        Window padding around each onset [s].

    Returns
    -------
    dict
        :data:`METRIC_KEYS` for the run, plus ``duration_s``, ``samples``, ``fault_samples``,
        ``flag_counts`` (samples with each status flag set) and ``onsets``: a list of dicts
        with the same keys and ``t_start_s``, ``t_end_s``, ``t_peak_s``, ``peak_g_sim_g``.
    """
    missing = [c for c in REQUIRED if c not in df.columns]
    if missing:
        raise InputError(
            f"summary: missing column(s) {', '.join(missing)}; expected the output of `coham cue`"
        )
    if len(df) < 2:
        raise InputError(f"summary: expected at least 2 samples, got {len(df)}")
    t = df["t_s"].to_numpy(dtype=float)
    dt_s = float((t[-1] - t[0]) / (t.size - 1))
    g = df["g_sim_g"].to_numpy(dtype=float)
    out: dict[str, Any] = _metrics(df, dt_s, caz_deg)
    out["duration_s"] = float(t[-1] - t[0] + dt_s)
    out["samples"] = int(t.size)
    if "status_flags" in df:
        flags = df["status_flags"].to_numpy().astype(np.uint32)
    else:
        flags = np.zeros(t.size, np.uint32)
    out["fault_samples"] = int(np.count_nonzero(flags & 1))
    out["flag_counts"] = {
        name: int(np.count_nonzero(flags >> bit & 1)) for bit, name in enumerate(FLAG_NAMES)
    }
    onsets = []
    for lo, hi, pk in find_onsets(t, g, onset_threshold_g, pad_before_s, pad_after_s):
        o = {
            "t_start_s": float(t[lo]),
            "t_end_s": float(t[hi - 1]),
            "t_peak_s": float(t[pk]),
            "peak_g_sim_g": float(g[pk]),
        }
        o.update(_metrics(df.iloc[lo:hi], dt_s, caz_deg))
        onsets.append(o)
    out["onsets"] = onsets
    return out


def compare(a: dict[str, Any], b: dict[str, Any]) -> dict[str, float]:
    """Ratios ``b / a`` of the run metrics (e.g. COHAM over Rocket Man); NaN where ``a`` is 0."""
    return {k: (b[k] / a[k] if a[k] else float("nan")) for k in METRIC_KEYS}
