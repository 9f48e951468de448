"""Objective measures of rounds with an attached run (``coham cue`` or ``coham simulate``
output): aircraft G-peak distributions above 2 G (the paper discards all data below 2 G) per
subject and day, and cabin rotation and rotation rate per condition (the paper's boxplots)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from coham.errors import InputError
from coham.experiment.storage import Store
from coham.io import read_table

G_PEAK_THRESHOLD_G = 2.0


def _column(df, names: list[str], path: str) -> np.ndarray:
    for n in names:
        if n in df.columns:
            return df[n].to_numpy(dtype=float)
    raise InputError(f"{path}: none of the columns {', '.join(names)}")


def _stats(x: np.ndarray) -> dict[str, float]:
    if x.size == 0:
        return {"n": 0}
    q = np.percentile(x, [25, 50, 75])
    return {
        "n": int(x.size),
        "p25": float(q[0]),
        "median": float(q[1]),
        "p75": float(q[2]),
        "max": float(x.max()),
    }


def objective_measures(store: Store, base: Path | None = None) -> dict[str, Any]:
    """``{"g_peaks": {subject: {day: stats}}, "cabin": {condition: {"rotation_deg": stats,
    "rate_deg_s": stats}}}`` over the rounds with a run attached."""
    rows = store.query(
        "SELECT j.code subject, s.day, r.number, r.condition, r.run_path FROM round r JOIN session s "
        "ON s.id = r.session_id JOIN subject j ON j.id = s.subject_id WHERE r.run_path IS NOT NULL "
        "ORDER BY j.code, s.day, r.number"
    )
    g: dict[str, dict[str, list[np.ndarray]]] = {}
    cabin: dict[str, dict[str, list[np.ndarray]]] = {}
    for r in rows:
        path = Path(r["run_path"])
        if base is not None and not path.is_absolute():
            path = base / path
        df = read_table(path)
        c = r["condition"]
        nz = _column(df, ["nz_cg_g", "nz_g"], str(path))
        theta = _column(df, [f"{c}_theta_cabin_deg", "theta_cabin_deg"], str(path))
        rate = _column(df, [f"{c}_cabin_rate_deg_s", "cabin_rate_deg_s"], str(path))
        g.setdefault(r["subject"], {}).setdefault(r["day"], []).append(nz[nz > G_PEAK_THRESHOLD_G])
        cab = cabin.setdefault(c, {"rotation_deg": [], "rate_deg_s": []})
        cab["rotation_deg"].append(np.abs(theta))
        cab["rate_deg_s"].append(np.abs(rate))
    return {
        "g_peaks": {s: {d: _stats(np.concatenate(v)) for d, v in days.items()} for s, days in g.items()},
        "cabin": {c: {k: _stats(np.concatenate(v)) for k, v in m.items()} for c, m in cabin.items()},
        "rounds_with_runs": len(rows),
    }
