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
from coham.filters import known
from coham.metrics.summary import GAP_KEYS, METRIC_KEYS, gap_closed, median_or_none, onset_ratios, summarize

#: Per-onset measures compared run by run.
ONSET_KEYS = ("peak_cabin_rate_deg_s", "peak_coriolis_deg_s2")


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
    summaries = {lab: summarize(df) for lab, df, _ in runs}
    ref = summaries[reference]
    out: dict[str, Any] = {"reference": reference, "runs": summaries, "ratios": {}, "onset_ratio_median": {}}
    for lab, s in summaries.items():
        out["ratios"][lab] = {k: (s[k] / ref[k] if ref[k] else None) for k in METRIC_KEYS}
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
