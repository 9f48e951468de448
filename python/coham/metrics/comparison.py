"""Any number of runs of one log side by side: each run's summary, its ratios to a reference run
(Rocket Man by default), per-onset ratios, and, when one of the runs is the acausal bound
(``coham bound``), how much of the gap from the reference to the bound each filter closes:
``gap closed = (reference - filter) / (reference - bound)`` (1 = at the bound, 0 = no better
than the reference).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from coham.errors import InputError
from coham.filters import BY_NAME, known
from coham.metrics.summary import GAP_KEYS, METRIC_KEYS, gap_closed, median_or_none, onset_ratios, summarize

#: Per-onset measures compared run by run.
ONSET_KEYS = ("peak_cabin_rate_deg_s", "peak_coriolis_deg_s2")
#: The measures a filter reduces relative to the reference (the cabin's motion and the
#: cross-coupling): their ratios are given. The mismatch and the time at or beyond the CAZ are
#: not (Rocket Man aligns by construction: its mismatch is only what the drive cannot follow, so
#: a ratio to it says nothing).
RATIO_KEYS = (
    "peak_cabin_rate_deg_s",
    "rms_cabin_rate_deg_s",
    "peak_cabin_acc_deg_s2",
    "max_rate_step_deg_s",
    "peak_coriolis_deg_s2",
    "rms_coriolis_deg_s2",
)
#: A ratio whose reference is below this fraction of the largest run's value is left out (the
#: reference is near zero: the ratio would be noise).
NEAR_ZERO = 0.01


def input_handling(meta: dict[str, Any] | None) -> str:
    """How a run's input was handled, in words, from its provenance: conditioned (the cut-offs)
    or raw, and a prefilter or resampling where the log was read with one."""
    m = meta or {}
    cfg = m.get("config") or {}
    cond = cfg.get("conditioning") or {}
    mode = cond.get("mode", "auto")
    info = BY_NAME.get(str(m.get("filter")))
    on = mode == "on" or (mode == "auto" and info is not None and not info.paper)
    cut = "/".join(f"{float(cond.get(k, 5.0)):g}" for k in ("nz_cutoff_hz", "stick_cutoff_hz"))
    parts = [f"conditioned {cut} Hz" if on else "raw"]
    opts = m.get("input_options") or {}
    if opts.get("nz_prefilter_hz"):
        parts.append(f"prefilter {opts['nz_prefilter_hz']} Hz")
    if opts.get("resample_hz"):
        parts.append(f"resampled {opts['resample_hz']} Hz")
    return ", ".join(parts)


def describe(meta: dict[str, Any] | None) -> dict[str, str]:
    """``platform`` (its preset name, or the arm radius and tilt limits where none is named) and
    ``input`` (:func:`input_handling`) of a run, from its provenance ("unknown" without one)."""
    if not meta:
        return {"platform": "unknown", "input": "unknown"}
    p = meta.get("platform") or {}
    name = p.get("name") or f"{p.get('arm_radius_m', '?')} m arm"
    return {"platform": str(name), "input": input_handling(meta)}


def is_bound(label: str) -> bool:
    """Is this run a ``coham bound`` path (filter ``bound-<objective>``)?"""
    return label.startswith("bound-")


def compare_runs(
    runs: list[tuple[str, pd.DataFrame, dict[str, Any] | None]], reference: str | None = None
) -> dict[str, Any]:
    """Compare runs of one log.

    Parameters
    ----------
    runs : list of (label, DataFrame, provenance or None)
        The runs, e.g. from :func:`coham.io.read_run`; labels must be unique.
    reference : str, optional
        Label of the reference run; default: the first run labelled ``rocketman`` (or an alias
        of it, ``rm``), else the first run.

    Returns
    -------
    dict
        ``reference``; ``runs``: per label its ``summary``; ``ratios``: per label the run
        measures over the reference's; ``onset_ratio_median``: per label and onset measure the
        median over onsets of the ratio to the reference; ``bound``: the bound's label or None;
        ``gap_closed``: per filter label, whole-run (:data:`GAP_KEYS`) and per-onset median gap
        closed towards the bound (per-onset bounds from the bound run's provenance when it has
        them, else from its path).
    """
    labels = [r[0] for r in runs]
    if len(set(labels)) != len(labels):
        raise InputError(f"compare: run labels must be unique, got {labels}")
    if len(runs) < 2:
        raise InputError("compare: expected at least two runs of the same log")
    n = {len(df) for _, df, _ in runs}
    if len(n) != 1:
        raise InputError(f"compare: the runs have different lengths {sorted(n)}: not runs of one log")
    hashes = {
        (m.get("input") or {}).get("sha256") for _, _, m in runs if m and (m.get("input") or {}).get("sha256")
    }
    if len(hashes) > 1:
        raise InputError("compare: the runs were made from different input files (their sha256 differ)")
    if reference is None:
        reference = next((lab for lab in labels if known(lab) == "rocketman"), labels[0])
    if reference not in labels:
        raise InputError(f"compare: no run labelled {reference!r} (runs: {', '.join(labels)})")
    # The reference first, then the filters in the registry's order, then the others (bounds)
    # in the order given.
    order = {name: i for i, name in enumerate(BY_NAME)}
    runs = sorted(runs, key=lambda r: (r[0] != reference, order.get(known(r[0]) or "", len(order))))
    summaries = {lab: summarize(df) for lab, df, _ in runs}
    ref = summaries[reference]
    largest = {k: max(abs(float(s[k])) for s in summaries.values()) for k in METRIC_KEYS}
    out: dict[str, Any] = {"reference": reference, "runs": summaries, "ratios": {}, "onset_ratio_median": {}}
    out["described"] = {lab: describe(m) for lab, _, m in runs}
    out["differences"] = _differences(out["described"])
    for lab, s in summaries.items():
        out["ratios"][lab] = {
            k: (
                s[k] / ref[k]
                if k in RATIO_KEYS and ref[k] and abs(ref[k]) >= NEAR_ZERO * largest[k]
                else None
            )
            for k in METRIC_KEYS
        }
        out["onset_ratio_median"][lab] = {k: median_or_none(onset_ratios(ref, s, k)) for k in ONSET_KEYS}
    bound = next((lab for lab in labels if is_bound(lab)), None)
    out["bound"] = bound
    out["gap_closed"] = {}
    if bound is not None:
        bmeta = next(m for lab, _, m in runs if lab == bound) or {}
        b_onsets = _bound_onsets(bmeta, summaries[bound])
        for lab, s in summaries.items():
            if lab in (bound, reference):
                continue
            whole = {k: gap_closed(ref[k], s[k], summaries[bound][k]) for k in GAP_KEYS}
            per = {}
            for k in ONSET_KEYS:
                vals = []
                for o, r, b in zip(s["onsets"], ref["onsets"], b_onsets, strict=False):
                    if b.get(k) is not None:
                        g = gap_closed(r[k], o[k], b[k])
                        if g is not None:
                            vals.append(g)
                per[k] = median_or_none(vals)
            out["gap_closed"][lab] = {"whole_run": whole, "onset_median": per}
    return out


def _differences(described: dict[str, dict[str, str]]) -> list[str]:
    """What differs between the runs besides their filter, one sentence per aspect (empty when
    they share platform and input handling)."""
    out = []
    for aspect, what in (("platform", "platforms"), ("input", "input handling")):
        groups: dict[str, list[str]] = {}
        for lab, d in described.items():
            groups.setdefault(d[aspect], []).append(lab)
        if len(groups) > 1:
            by = "; ".join(f"{', '.join(labs)}: {value}" for value, labs in groups.items())
            out.append(f"the runs differ in {what} ({by}), so a ratio compares more than the filters")
    return out


def _bound_onsets(meta: dict[str, Any], path_summary: dict[str, Any]) -> list[dict[str, Any]]:
    """Per-onset bounds: the certified window optima stored by ``coham bound`` when present
    (matched by onset order), else the bound path's own per-onset values."""
    stored = (meta.get("bound") or {}).get("onsets")
    if stored and len(stored) == len(path_summary["onsets"]):
        return [{k: o.get(k) for k in ONSET_KEYS} for o in stored]
    return path_summary["onsets"]


def onset_peak_table(comparison: dict[str, Any], key: str = "peak_cabin_rate_deg_s") -> pd.DataFrame:
    """One row per onset: its time, peak G and every run's value of ``key``."""
    runs = comparison["runs"]
    ref = runs[comparison["reference"]]
    rows = []
    for i, o in enumerate(ref["onsets"]):
        row = {"t_peak_s": o["t_peak_s"], "peak_g_sim_g": o["peak_g_sim_g"]}
        for lab, s in runs.items():
            row[lab] = s["onsets"][i][key] if i < len(s["onsets"]) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)
