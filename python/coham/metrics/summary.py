"""Run and per-onset summaries of a cueing output: cabin rate and acceleration, the cross-coupled
product ``Omega*theta_dot`` (paper Eq. holly) and the G-vector mismatch against the CAZ.

A G onset is a stretch where ``g_sim_g`` rises above ``onset_threshold_g`` (with hysteresis and
a minimum duration: :mod:`coham.metrics.onsets`); its window starts ``pad_before_s`` earlier and
ends ``pad_after_s`` later, so COHAM's lead before and lag after the peak are counted, but stops
at the midpoint to a neighbouring onset.

**Acceleration on a stated bandwidth.** The backward-difference acceleration of a path with a
corner grows without limit as the sample time shrinks (a rate step Δv shows as Δv/dt), so its
peak says more about the sample rate than about the motion. ``peak_cabin_acc_deg_s2`` is the peak
of the acceleration below :data:`ACC_BANDWIDTH_HZ` (a first-order low-pass applied forward and
backward: zero phase, no overshoot): it converges as dt shrinks (tested). Rate discontinuities are reported
separately: ``max_rate_step_deg_s`` is the largest change of cabin rate from one sample to the
next, which tends to the largest jump of the rate as dt shrinks and to 0 for a smooth path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from coham import _core
from coham._core import FLAG_NAMES
from coham.errors import ConfigError, InputError
from coham.io import numeric_column
from coham.metrics.onsets import HYSTERESIS_G, MIN_DURATION_S, find_onsets

#: The summary keys, per run and per onset.
METRIC_KEYS: tuple[str, ...] = (
    "peak_cabin_rate_deg_s",
    "rms_cabin_rate_deg_s",
    "peak_cabin_acc_deg_s2",
    "max_rate_step_deg_s",
    "peak_coriolis_deg_s2",
    "rms_coriolis_deg_s2",
    "max_abs_mismatch_deg",
    "time_at_caz_limit_s",
    "time_beyond_caz_s",
)
#: Human labels with units, for tables and reports.
METRIC_LABELS: dict[str, str] = {
    "peak_cabin_rate_deg_s": "peak cabin rate [deg/s]",
    "rms_cabin_rate_deg_s": "RMS cabin rate [deg/s]",
    "peak_cabin_acc_deg_s2": "peak cabin acceleration < 5 Hz [deg/s²]",
    "max_rate_step_deg_s": "largest rate step [deg/s]",
    "peak_coriolis_deg_s2": "peak |Ω·θ̇| [deg/s²]",
    "rms_coriolis_deg_s2": "RMS Ω·θ̇ [deg/s²]",
    "max_abs_mismatch_deg": "max |mismatch| [deg]",
    "time_at_caz_limit_s": "time at CAZ limit [s]",
    "time_beyond_caz_s": "time beyond CAZ [s]",
}
#: Measures where lower is better and "gap closed" towards a bound means something.
GAP_KEYS: tuple[str, ...] = (
    "peak_cabin_rate_deg_s",
    "rms_cabin_rate_deg_s",
    "peak_coriolis_deg_s2",
    "rms_coriolis_deg_s2",
)
REQUIRED = ("t_s", "g_sim_g", "cabin_rate_deg_s", "coriolis_deg_s2", "mismatch_deg")
#: A sample is "at the CAZ limit" when |mismatch| >= caz - this [deg] (rounding of the clamp),
#: "beyond" it when |mismatch| > caz + this.
CAZ_LIMIT_TOL_DEG = 0.01
#: Bandwidth of ``peak_cabin_acc_deg_s2`` [Hz].
ACC_BANDWIDTH_HZ = 5.0


def band_limited_acc_deg_s2(rate_deg_s: np.ndarray, dt_s: float) -> np.ndarray:
    """Cabin acceleration below :data:`ACC_BANDWIDTH_HZ` [deg/s^2] from the cabin rate (along
    the last axis: one run, or one row per run).

    The backward-difference acceleration (the run starts at rest), smoothed by a first-order
    low-pass with its corner at :data:`ACC_BANDWIDTH_HZ` applied forward and backward (what
    ``scipy.signal.filtfilt`` does with constant padding; run by ``_core.filtfilt_first_order``,
    so that no command imports ``scipy.signal`` for it): zero phase, and a non-negative kernel,
    so the smoothed peak never overshoots the raw one (a Butterworth would, by a few percent, at
    every acceleration step).
    The corner is lowered to 0.4 x the sample rate when the log is sampled too slowly for it.
    """
    rate = np.asarray(rate_deg_s, dtype=float)
    acc = np.diff(rate, prepend=0.0, axis=-1)
    acc /= dt_s  # in place: one array fewer for a 10^7-sample run
    fc = min(ACC_BANDWIDTH_HZ, 0.4 / dt_s)
    a = math.exp(-2.0 * math.pi * fc * dt_s)
    if acc.shape[-1] <= 9:
        return acc  # too short to filter; such a log has no meaningful acceleration peak
    # Constant padding: the edge value continues (a run starts and ends in its own state).
    flat = np.ascontiguousarray(acc.reshape(-1, acc.shape[-1]))
    out = _core.filtfilt_first_order(flat.ravel(), flat.shape[0], a)
    return out.reshape(acc.shape)


class _Samples:
    """The per-sample quantities the measures reduce, computed once for whole runs (rows) and
    reduced over any window of samples, so the onsets' windows cost only their reductions."""

    def __init__(
        self, rate: np.ndarray, acc_bl: np.ndarray, cor: np.ndarray, mism: np.ndarray, caz: np.ndarray
    ) -> None:
        mism = np.abs(mism)
        self.abs_rate, self.rate_sq = np.abs(rate), rate**2
        self.abs_acc = np.abs(acc_bl, out=acc_bl)  # acc_bl is this call's own array
        # |rate[k] - rate[k-1]|; the first sample's step (to itself) is 0 and is left out.
        self.step = np.abs(np.diff(rate, axis=-1))
        self.abs_cor, self.cor_sq = np.abs(cor), cor**2
        self.abs_mism = mism
        self.at_limit = mism >= caz - CAZ_LIMIT_TOL_DEG
        self.beyond = mism > caz + CAZ_LIMIT_TOL_DEG

    def metrics(self, rows: Any, lo: int, hi: int, dt_s: float) -> dict[str, np.ndarray]:
        """:data:`METRIC_KEYS` of the ``rows`` (runs) over samples ``lo`` to ``hi`` (exclusive)."""
        w = (rows, slice(lo, hi))
        return {
            "peak_cabin_rate_deg_s": np.max(self.abs_rate[w], axis=-1),
            "rms_cabin_rate_deg_s": np.sqrt(np.mean(self.rate_sq[w], axis=-1)),
            "peak_cabin_acc_deg_s2": np.max(self.abs_acc[w], axis=-1),
            "max_rate_step_deg_s": np.max(self.step[rows, lo : hi - 1], axis=-1, initial=0.0),
            "peak_coriolis_deg_s2": np.max(self.abs_cor[w], axis=-1),
            "rms_coriolis_deg_s2": np.sqrt(np.mean(self.cor_sq[w], axis=-1)),
            "max_abs_mismatch_deg": np.max(self.abs_mism[w], axis=-1),
            "time_at_caz_limit_s": np.count_nonzero(self.at_limit[w], axis=-1) * dt_s,
            "time_beyond_caz_s": np.count_nonzero(self.beyond[w], axis=-1) * dt_s,
        }


def _row(metrics: dict[str, np.ndarray], i: int) -> dict[str, float]:
    return {k: float(v[i]) for k, v in metrics.items()}


def check_settings(
    caz_deg: float = 5.0,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
    hysteresis_g: float = HYSTERESIS_G,
) -> None:
    """A summary's settings, each refused naming it (and its option) and what it takes:
    ``inf`` or NaN would otherwise end deep in the onset search."""
    checks = (
        ("caz_deg (--caz-deg)", caz_deg, "a CAZ half-width above 0 [deg]", lambda v: v > 0),
        ("onset_threshold_g (--onset-threshold-g)", onset_threshold_g, "a finite G level [G]", None),
        ("pad_before_s", pad_before_s, "a time >= 0 [s]", lambda v: v >= 0),
        ("pad_after_s", pad_after_s, "a time >= 0 [s]", lambda v: v >= 0),
        ("hysteresis_g", hysteresis_g, "a G band >= 0 [G]", lambda v: v >= 0),
    )
    for name, value, want, ok in checks:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{name}: expected {want}, got {value!r}") from None
        if not math.isfinite(v) or (ok is not None and not ok(v)):
            raise ConfigError(f"{name}: expected {want}, got {value!r}")


def summarize(
    df: pd.DataFrame,
    caz_deg: float = 5.0,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
    source: str = "summary",
    hysteresis_g: float = HYSTERESIS_G,
    min_duration_s: float = MIN_DURATION_S,
) -> dict[str, Any]:
    """Summary of a ``coham cue`` output, for the whole run and for each G onset.

    Parameters
    ----------
    df : DataFrame
        Output of :func:`coham.cue` (or a file it wrote, or a ``coham bound`` path).
    caz_deg : float
        CAZ half-width [deg] for the CAZ measures, used only when the run has no ``caz_deg``
        column (every ``coham cue`` output has one: the CAZ at each sample's G).
    onset_threshold_g : float
        Simulator G-level [G] above which a G onset is counted (default 1.5, 0.1 G above the
        1.4 G baseline).
    pad_before_s, pad_after_s : float
        Window padding around each onset [s].
    source : str
        What error messages call the run (its file name).
    hysteresis_g, min_duration_s : float
        The onset trigger's band [G] and shortest onset [s] (:func:`coham.metrics.find_onsets`).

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
            f"{source}: missing column(s) {', '.join(missing)}; expected the output of `coham cue`"
        )
    check_settings(caz_deg, onset_threshold_g, pad_before_s, pad_after_s, hysteresis_g)
    if len(df) < 2:
        raise InputError(f"{source}: expected at least 2 samples, got {len(df)}")
    t, g, rate, cor, mism = (
        numeric_column(df, c, source)
        for c in ("t_s", "g_sim_g", "cabin_rate_deg_s", "coriolis_deg_s2", "mismatch_deg")
    )
    caz = numeric_column(df, "caz_deg", source) if "caz_deg" in df else np.full(t.size, float(caz_deg))
    if "status_flags" in df:
        raw_flags = numeric_column(df, "status_flags", source)
        bad = np.flatnonzero((raw_flags < 0) | (raw_flags != np.round(raw_flags)) | (raw_flags >= 2**32))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{source}: column status_flags row {i + 1}: expected flag bits (an integer "
                f"0 to 2^32 - 1), got {raw_flags[i]}"
            )
        flags = raw_flags.astype(np.uint32)
    else:
        flags = np.zeros(t.size, np.uint32)
    (out,) = summarize_runs(
        t,
        g[None],
        rate[None],
        cor[None],
        mism[None],
        caz[None],
        flags[None],
        onset_threshold_g=onset_threshold_g,
        pad_before_s=pad_before_s,
        pad_after_s=pad_after_s,
        hysteresis_g=hysteresis_g,
        min_duration_s=min_duration_s,
    )
    return out


def summarize_runs(
    t_s: np.ndarray,
    g_sim_g: np.ndarray,
    cabin_rate_deg_s: np.ndarray,
    coriolis_deg_s2: np.ndarray,
    mismatch_deg: np.ndarray,
    caz_deg: np.ndarray,
    status_flags: np.ndarray,
    arm_group: np.ndarray | None = None,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
    hysteresis_g: float = HYSTERESIS_G,
    min_duration_s: float = MIN_DURATION_S,
) -> list[dict[str, Any]]:
    """:func:`summarize` of many runs of one log at once, each measure vectorised over the runs.

    ``t_s`` is the log's time (samples,); the other arrays hold one run per row (runs, samples),
    as :func:`coham.cueing.cue_batch` returns them. ``arm_group[i]`` (optional) names the first
    run with the same arm as run ``i``: their ``g_sim_g`` rows are equal, so their onsets are
    found once. Returns one :func:`summarize` dict per run, equal to it (tested).
    """
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"summarize_runs: t_s: expected at least 2 samples in one row, got shape {t.shape}")
    named = {
        "g_sim_g": g_sim_g,
        "cabin_rate_deg_s": cabin_rate_deg_s,
        "coriolis_deg_s2": coriolis_deg_s2,
        "mismatch_deg": mismatch_deg,
        "caz_deg": caz_deg,
        "status_flags": status_flags,
    }
    arrays = {k: np.asarray(v) for k, v in named.items()}
    n_runs = arrays["cabin_rate_deg_s"].shape[0] if arrays["cabin_rate_deg_s"].ndim == 2 else -1
    for k, a in arrays.items():
        if a.shape != (n_runs, t.size) or n_runs < 1:
            raise InputError(
                f"summarize_runs: {k}: expected shape (runs, {t.size}) like cabin_rate_deg_s, "
                f"one row per run, got {a.shape}"
            )
    g = arrays["g_sim_g"].astype(float, copy=False)
    rate, cor, mism, caz = (
        arrays[k].astype(float, copy=False)
        for k in ("cabin_rate_deg_s", "coriolis_deg_s2", "mismatch_deg", "caz_deg")
    )
    flags = arrays["status_flags"].astype(np.uint32, copy=False)
    groups = np.arange(n_runs) if arm_group is None else np.asarray(arm_group)
    if groups.shape != (n_runs,) or not np.all((groups >= 0) & (groups <= np.arange(n_runs))):
        raise InputError(
            f"summarize_runs: arm_group: expected {n_runs} indices, each of a run at or before "
            f"its own (as cue_batch gives), got {groups.tolist()}"
        )
    dt_s = float((t[-1] - t[0]) / (t.size - 1))
    samples = _Samples(rate, band_limited_acc_deg_s2(rate, dt_s), cor, mism, caz)
    whole = samples.metrics(slice(None), 0, t.size, dt_s)
    # Only the bits that are set anywhere need counting.
    present = int(np.bitwise_or.reduce(flags, axis=None)) if flags.size else 0
    zero = np.zeros(n_runs, dtype=np.int64)
    flag_counts = {
        name: np.count_nonzero(flags >> bit & 1, axis=-1) if present >> bit & 1 else zero
        for bit, name in enumerate(FLAG_NAMES)
    }
    outs: list[dict[str, Any]] = []
    for i in range(n_runs):
        out: dict[str, Any] = _row(whole, i)
        out["duration_s"] = float(t[-1] - t[0] + dt_s)
        out["samples"] = int(t.size)
        out["fault_samples"] = int(np.count_nonzero(flags[i] & 1))
        out["flag_counts"] = {name: int(c[i]) for name, c in flag_counts.items()}
        outs.append(out)
    for lead in np.unique(groups):
        members = np.flatnonzero(groups == lead)
        # All runs in one group (the usual sweep): a view, not a copy, of each window.
        rows = slice(None) if members.size == n_runs else members
        gl = g[lead]
        onsets: list[list[dict[str, Any]]] = [[] for _ in members]
        for lo, hi, pk in find_onsets(
            t, gl, onset_threshold_g, pad_before_s, pad_after_s, hysteresis_g, min_duration_s
        ):
            m = samples.metrics(rows, lo, hi, dt_s)
            for j in range(members.size):
                o = {
                    "t_start_s": float(t[lo]),
                    "t_end_s": float(t[hi - 1]),
                    "t_peak_s": float(t[pk]),
                    "peak_g_sim_g": float(gl[pk]),
                }
                o.update(_row(m, j))
                onsets[j].append(o)
        for j, i in enumerate(members):
            outs[i]["onsets"] = onsets[j]
    return outs


def _ratio(b: float, a: float) -> float | None:
    return b / a if a else None


def compare(a: dict[str, Any], b: dict[str, Any]) -> dict[str, float | None]:
    """Ratios ``b / a`` of the run metrics (e.g. COHAM over Rocket Man); None where ``a`` is 0."""
    return {k: _ratio(b[k], a[k]) for k in METRIC_KEYS}


def gap_closed(reference: float, value: float, bound: float) -> float | None:
    """How much of the gap from ``reference`` (Rocket Man) to ``bound`` a filter closes:
    ``(reference - value) / (reference - bound)``; 1 = at the bound, 0 = no better than the
    reference, None when the bound is not below the reference."""
    gap = reference - bound
    return (reference - value) / gap if gap > 1e-12 else None


def onset_ratios(a: dict[str, Any], b: dict[str, Any], key: str = "peak_cabin_rate_deg_s") -> list[float]:
    """Per-onset ratios ``b / a`` of ``key`` over the onsets both runs share (the same log gives
    the same onsets), skipping onsets where ``a`` is 0."""
    return [ob[key] / oa[key] for oa, ob in zip(a["onsets"], b["onsets"], strict=False) if oa[key] > 0]


def median_or_none(values: list[float]) -> float | None:
    """Median of a list, None when it is empty."""
    return float(np.median(values)) if values else None


def json_safe(x: Any) -> Any:
    """``x`` with every NaN or infinity replaced by None (strict JSON)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    return x
