"""Score filters over a folder of logs: the guarantees (CAZ kept where the arm can be followed,
every drive limit, no chatter at the tilt drive's acceleration limit, nothing non-finite) and,
with the bound, the gains (per-onset gap closed towards the acausal optimum).

The definitions, stated once here and in ``docs/corpus.md``:

- **Where the arm can be followed**: every sample outside Rocket Man's *excursions*, the spans
  where Rocket Man's own |mismatch| exceeds the CAZ, each widened by :data:`EXCUSE_BEFORE_S`
  before and :data:`EXCUSE_AFTER_S` after (a filter that leads may meet the edge before Rocket
  Man does, and needs time to come back). Rocket Man follows the true angle as fast as the tilt
  drive allows, so where even it leaves the CAZ, no causal filter can be asked to stay inside.
- **CAZ excess**: ``max(|mismatch| - caz)`` over those samples [deg]; kept when at most
  :data:`CAZ_TOL_DEG`.
- **At the acceleration limit**: the share of samples whose cabin acceleration is within 0.1 %
  of the tilt drive's limit (:data:`AT_LIMIT_REL`): a command that chatters sits there.
- **Per-onset gap closed**: the median over onsets (Rocket Man's peak rate at least
  :data:`MIN_RM_PEAK_DEG_S`) of ``(RM - filter) / (RM - bound)``, for the peak cabin rate and
  for the peak ``|Omega theta_dot|``, the bound solved for the same log, platform and input
  conditioning (:func:`coham.bound.solve_bound` on Rocket Man's run).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coham.errors import InputError
from coham.filters import canonical

#: Seconds before and after a Rocket Man excursion beyond the CAZ where a filter is excused.
EXCUSE_BEFORE_S = 1.0
EXCUSE_AFTER_S = 2.0
#: A CAZ excess up to this is "inside" [deg] (the followers' rounding, 1e-9 deg of it).
CAZ_TOL_DEG = 1e-6
#: A sample is "at the acceleration limit" when |acc| >= (1 - this) x the limit.
AT_LIMIT_REL = 1e-3
#: Relative slack on the drive limits for the limit check (f64 rounding of the followers).
LIMIT_RTOL = 1e-9
#: Onsets whose Rocket Man peak rate is below this are left out of the per-onset medians
#: (1.4 -> 1.5 G onsets where a still cabin does as well as anything).
MIN_RM_PEAK_DEG_S = 5.0
#: Log suffixes a folder scan picks up.
LOG_SUFFIXES = (".csv", ".parquet")


@dataclass(frozen=True)
class LogFile:
    """A log to score: its path, a name for the tables and how to read it."""

    path: Path
    name: str
    read_options: Mapping[str, Any]
    family: str = "yours"


def find_logs(folder: str | Path, read_options: Mapping[str, Any] | None = None) -> list[LogFile]:
    """The logs of ``folder``: the corpus manifest's (``corpus.json``) with their read options,
    then every other ``.csv`` / ``.parquet`` file, read with ``read_options``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: expected a folder of logs")
    manifest: dict[str, Any] = {}
    mpath = folder / "corpus.json"
    if mpath.exists():
        try:
            manifest = json.loads(mpath.read_text())
        except ValueError as e:
            raise InputError(f"{mpath}: not valid JSON ({e})") from None
    by_file = {v["file"]: (k, v) for k, v in manifest.items()}
    logs = []
    for p in sorted(folder.iterdir()):
        if p.suffix not in LOG_SUFFIXES or p.name.endswith(".tmp"):
            continue
        if p.name in by_file:
            name, entry = by_file[p.name]
            logs.append(LogFile(p, name, dict(entry.get("read_options", {})), entry.get("family", "corpus")))
        else:
            logs.append(LogFile(p, p.stem, dict(read_options or {})))
    if not logs:
        raise InputError(f"{folder}: no .csv or .parquet logs in it")
    return logs


def excused_mask(t_s: np.ndarray, rm_mismatch_deg: np.ndarray, caz_deg: np.ndarray) -> np.ndarray:
    """Samples inside (or near) a Rocket Man excursion beyond the CAZ (see the module's doc)."""
    out = np.abs(rm_mismatch_deg) > caz_deg + CAZ_TOL_DEG
    if not out.any():
        return out
    dt = float((t_s[-1] - t_s[0]) / max(t_s.size - 1, 1))
    before, after = int(math.ceil(EXCUSE_BEFORE_S / dt)), int(math.ceil(EXCUSE_AFTER_S / dt))
    idx = np.flatnonzero(out)
    # Widen each excursion: a sample is excused if an excursion sample lies within
    # [i - after, i + before].
    mask = np.zeros(t_s.size + 1, dtype=np.int64)
    np.add.at(mask, np.clip(idx - before, 0, t_s.size), 1)
    np.add.at(mask, np.clip(idx + after + 1, 0, t_s.size), -1)
    return np.cumsum(mask)[:-1] > 0


def guarantees(run: pd.DataFrame, rm: pd.DataFrame, platform: Mapping[str, float]) -> dict[str, Any]:
    """The guarantee measures of one run against Rocket Man's run of the same log and platform
    (``platform``: the config's ``[platform]`` section as a dict)."""
    t = run["t_s"].to_numpy()
    caz = run["caz_deg"].to_numpy()
    mism = run["mismatch_deg"].to_numpy()
    excused = excused_mask(t, rm["mismatch_deg"].to_numpy(), rm["caz_deg"].to_numpy())
    followable = ~excused
    excess = np.abs(mism) - caz
    acc = np.abs(run["cabin_acc_deg_s2"].to_numpy())
    rate = np.abs(run["cabin_rate_deg_s"].to_numpy())
    theta = run["theta_cabin_deg"].to_numpy()
    omega_deg_s = np.degrees(np.abs(run["omega_centrifuge_rad_s"].to_numpy()))
    omega_dot_deg_s2 = np.degrees(np.abs(run["omega_dot_centrifuge_rad_s2"].to_numpy()))
    acc_max = float(platform["tilt_acc_max_deg_s2"])
    rate_max = float(platform["tilt_rate_max_deg_s"])

    def over(x: np.ndarray, lim: float) -> int:
        return int(np.count_nonzero(x > lim * (1 + LIMIT_RTOL) + 1e-12)) if math.isfinite(lim) else 0

    numeric = run.select_dtypes(include=[np.number]).to_numpy(dtype=float)
    at_limit = acc >= (1 - AT_LIMIT_REL) * acc_max if math.isfinite(acc_max) else np.zeros(t.size, bool)
    yaw_acc_max = float(platform["yaw_acc_max_deg_s2"])
    yaw_at_limit = (
        omega_dot_deg_s2 >= (1 - AT_LIMIT_REL) * yaw_acc_max
        if math.isfinite(yaw_acc_max)
        else np.zeros(t.size, bool)
    )
    return {
        "max_abs_mismatch_deg": float(np.max(np.abs(mism))),
        "caz_excess_followable_deg": float(max(np.max(excess[followable]), 0.0)) if followable.any() else 0.0,
        "time_beyond_caz_followable_s": float(
            np.count_nonzero(excess[followable] > CAZ_TOL_DEG) * (t[1] - t[0])
        ),
        "excused_share": float(np.mean(excused)),
        "limit_violations": over(rate, rate_max)
        + over(acc, acc_max)
        + over(omega_deg_s, float(platform["yaw_rate_max_deg_s"]))
        + over(omega_dot_deg_s2, yaw_acc_max)
        + int(
            np.count_nonzero(
                (theta < platform["tilt_min_deg"] - 1e-9) | (theta > platform["tilt_max_deg"] + 1e-9)
            )
        ),
        "at_acc_limit_share": float(np.mean(at_limit)),
        "yaw_at_acc_limit_share": float(np.mean(yaw_at_limit)),
        "non_finite": int(np.count_nonzero(~np.isfinite(numeric[:, _finite_columns(run)]))),
    }


def _finite_columns(run: pd.DataFrame) -> np.ndarray:
    """Numeric columns that must be finite (every output column but ``nz_raw_g``-style inputs,
    which the log may legitimately hold as NaN for a bridged gap)."""
    cols = run.select_dtypes(include=[np.number]).columns
    return np.array([c not in ("nz_g", "stick_pitch_lbf", "nz_raw_g") for c in cols], dtype=bool)


def onset_gains(
    summary: Mapping[str, Any],
    rm_summary: Mapping[str, Any],
    bound_rate_onsets: list[dict] | None,
    bound_cor_onsets: list[dict] | None,
) -> dict[str, float | None]:
    """Per-onset medians: peak rate / RM, peak |Omega theta_dot| / RM, and the gap closed for
    both (when the bound's onsets are given)."""
    from coham.metrics import gap_closed

    ratio_rate, ratio_cor, gap_rate, gap_cor = [], [], [], []
    for i, (o, r) in enumerate(zip(summary["onsets"], rm_summary["onsets"], strict=True)):
        if r["peak_cabin_rate_deg_s"] < MIN_RM_PEAK_DEG_S:
            continue
        ratio_rate.append(o["peak_cabin_rate_deg_s"] / r["peak_cabin_rate_deg_s"])
        if r["peak_coriolis_deg_s2"] > 0:
            ratio_cor.append(o["peak_coriolis_deg_s2"] / r["peak_coriolis_deg_s2"])
        if bound_rate_onsets is not None:
            g = gap_closed(
                r["peak_cabin_rate_deg_s"], o["peak_cabin_rate_deg_s"], bound_rate_onsets[i]["bound"]
            )
            if g is not None:
                gap_rate.append(g)
        if bound_cor_onsets is not None:
            g = gap_closed(r["peak_coriolis_deg_s2"], o["peak_coriolis_deg_s2"], bound_cor_onsets[i]["bound"])
            if g is not None:
                gap_cor.append(g)

    def med(v: list[float]) -> float | None:
        return float(np.median(v)) if v else None

    return {
        "onsets": len(ratio_rate),
        "onset_peak_rate_ratio": med(ratio_rate),
        "onset_peak_coriolis_ratio": med(ratio_cor),
        "gap_closed_rate": med(gap_rate),
        "gap_closed_coriolis": med(gap_cor),
    }


def read_log(log: LogFile) -> pd.DataFrame:
    """The log's table as read (the options are applied by :func:`coham.cue`)."""
    from coham.io import read_table

    return read_table(log.path)


def score_log(
    log: LogFile,
    filters: Iterable[str],
    platform: str = "desdemona",
    config: Mapping[str, Any] | None = None,
    bound: bool = False,
    cue_options: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """One row per filter (Rocket Man first, the reference, and the bound's row with ``bound``)
    for ``log``: its guarantees and per-onset gains. ``config`` overrides the platform's
    defaults (nested dict) for every filter alike; ``cue_options`` are passed to
    :func:`coham.cue` over the log's own read options."""
    from coham.config import default_config, merge
    from coham.cueing import cue
    from coham.metrics import summarize

    df = read_log(log)
    options = {**log.read_options, **(cue_options or {})}
    cfg = merge(default_config(platform), dict(config or {}))
    filters = list(dict.fromkeys(["rocketman", *(canonical(f) for f in filters)]))  # rm: rocketman
    runs, times = {}, {}
    for f in filters:
        t0 = time.perf_counter()
        runs[f] = cue(df, config=cfg.with_filter(f), source=str(log.path), **options)
        times[f] = time.perf_counter() - t0
    rm = runs["rocketman"]
    plat = cfg.to_dict()["platform"]
    summaries = {f: summarize(r) for f, r in runs.items()}
    b_rate = b_cor = None
    bound_row: dict[str, Any] | None = None
    if bound:
        from coham.bound import solve_bound

        caz = (cfg.caz.g_sim_g, cfg.caz.half_width_deg)
        t0 = time.perf_counter()
        path, info = solve_bound(rm, "peak-rate", tilt=cfg.platform, caz=caz)
        _, info_c = solve_bound(rm, "peak-coriolis", tilt=cfg.platform, caz=caz)
        b_rate, b_cor = info["onsets"], info_c["onsets"]
        bs = summarize(path)
        bound_row = {
            "log": log.name,
            "family": log.family,
            "filter": "bound",
            "rate_hz": 1.0 / float(runs["rocketman"]["t_s"].diff().median()),
            "samples": len(rm),
            "peak_cabin_rate_deg_s": bs["peak_cabin_rate_deg_s"],
            "peak_coriolis_deg_s2": float(info_c["bound"]),
            "max_abs_mismatch_deg": bs["max_abs_mismatch_deg"],
            **onset_gains(bs, summaries["rocketman"], None, None),
            "gap_closed_rate": 1.0,
            "gap_closed_coriolis": 1.0,
            "bound_solve_s": time.perf_counter() - t0,
        }
    rows = []
    for f in filters:
        s = summaries[f]
        rows.append(
            {
                "log": log.name,
                "family": log.family,
                "filter": f,
                "rate_hz": 1.0 / float(rm["t_s"].diff().median()),
                "samples": len(rm),
                "peak_cabin_rate_deg_s": s["peak_cabin_rate_deg_s"],
                "peak_coriolis_deg_s2": s["peak_coriolis_deg_s2"],
                **guarantees(runs[f], rm, plat),
                **onset_gains(s, summaries["rocketman"], b_rate, b_cor),
                "fault_samples": s["fault_samples"],
                "safe_ramp_samples": s["flag_counts"]["safe_ramp"],
                "filter_fallback_samples": s["flag_counts"]["filter_fallback"],
                "cue_s": times[f],
            }
        )
    if bound_row is not None:
        rows.append(bound_row)
    return rows


def score(
    logs: Iterable[LogFile],
    filters: Iterable[str],
    platform: str = "desdemona",
    config: Mapping[str, Any] | None = None,
    bound: bool = False,
    cue_options: Mapping[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """:func:`score_log` over ``logs``: one table, a row per log and filter."""
    rows: list[dict[str, Any]] = []
    filters = list(filters)
    for log in logs:
        if progress:
            progress(log.name)
        rows += score_log(log, filters, platform, config, bound, cue_options)
    return pd.DataFrame(rows)
