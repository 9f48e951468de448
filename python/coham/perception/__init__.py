"""What the pilot feels: vestibular perception and motion sickness from the head's motion
(docs/perception.md). Three models, one input (head angular velocity and specific force in head
axes x forward, y left, z up, :mod:`coham.perception.head`):

- ``canal``: the semicircular canals of Telban & Cardullo (2005), linear, per axis
  (:mod:`coham.perception.canal`), with Benson's (1989) thresholds; for a cueing run also the
  cross-coupled (Coriolis) illusion: the canals' response to Holly's cross-coupled head
  acceleration, a rotation about axes the cabin is not turning about;
- ``observer``: a Merfeld-type observer of spatial orientation (Rader, Oman & Merfeld 2009
  parameters; core ``perception::Observer``): perceived angular velocity and tilt, and for a run
  the perceived misalignment of the G-vector in the cabin's tilt plane;
- ``svc``: the 6-DoF subjective-vertical-conflict model IN1 (Inoue et al. 2023; Wada & Bos 2025;
  core ``perception::Svc``): the conflict and the motion sickness incidence MSI [%].

No public dose-response data exist for passive Coriolis stimulation in centrifuges, so the
absolute MSI is indicative only; what the numbers are for is comparing filters on one flight.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coham.errors import InputError
from coham.logs import uniform_dt_s
from coham.perception import canal as canal_model
from coham.perception.head import HEAD_COLUMNS, head_columns, platform_of, up_in_head

#: The columns of a cueing run :func:`perceive_run` reads besides ``t_s`` (the head's motion
#: from the core, and the cabin and arm for the cross-coupled illusion and the start).
PERCEIVE_COLUMNS: tuple[str, ...] = (
    "theta_cabin_deg",
    "cabin_rate_deg_s",
    "omega_centrifuge_rad_s",
    *HEAD_COLUMNS,
)

MODELS = ("canal", "observer", "svc", "all")

#: Perception metrics of :func:`metrics` (also in ``coham summary``).
METRIC_KEYS = (
    "peak_perceived_cross_coupled_deg_s",
    "time_above_threshold_s",
    "max_perceived_mismatch_deg",
    "final_msi_pct",
)
METRIC_LABELS = {
    "peak_perceived_cross_coupled_deg_s": "peak perceived cross-coupled rotation [deg/s]",
    "time_above_threshold_s": "time above canal threshold [s]",
    "max_perceived_mismatch_deg": "max perceived G-vector mismatch [deg]",
    "final_msi_pct": "predicted MSI at the end [%]",
}


def _model(model: str) -> set[str]:
    if model not in MODELS:
        raise InputError(f"--model: expected one of {', '.join(MODELS)}, got {model!r}")
    return {"canal", "observer", "svc"} if model == "all" else {model}


def perceive_motion(
    motion: pd.DataFrame,
    model: str = "all",
    *,
    run: pd.DataFrame | None = None,
    tilt_axis: str | None = None,
    observer_params: dict[str, float] | None = None,
    svc_params: dict[str, float] | None = None,
    params: dict[str, float] | None = None,
) -> pd.DataFrame:
    """Perception of head motion (``t_s`` and :data:`HEAD_COLUMNS`). With the cueing ``run``
    it came from (and its ``tilt_axis``) the run-only columns are added: the cross-coupled
    illusion, the perceived mismatch, and the true vertical for the SVC model's start.
    ``params``: the ``[perception]`` section (:func:`params_of`; its defaults otherwise);
    ``observer_params`` / ``svc_params`` override single model parameters by their short
    names (``k_f``, ``tau_i_s``, ...)."""
    from coham import _core

    missing = [c for c in ("t_s", *HEAD_COLUMNS) if c not in motion.columns]
    if missing:
        raise InputError(
            f"missing column(s) {', '.join(missing)}; a head-motion file needs t_s, "
            + ", ".join(HEAD_COLUMNS)
        )
    t = motion["t_s"].to_numpy(float)
    dt = uniform_dt_s(t, "perception")
    w = tuple(np.ascontiguousarray(motion[c].to_numpy(float)) for c in HEAD_COLUMNS[:3])
    f = tuple(np.ascontiguousarray(motion[c].to_numpy(float)) for c in HEAD_COLUMNS[3:])
    for name, col in zip(HEAD_COLUMNS, (*w, *f), strict=True):
        if not np.all(np.isfinite(col)):
            raise InputError(f"{name}: non-finite values")
    models = _model(model)
    out: dict[str, np.ndarray] = {"t_s": t}
    is_run = run is not None and tilt_axis is not None
    pp = dict(params or {})
    observer = {k.removeprefix("observer_"): v for k, v in pp.items() if k.startswith("observer_")}
    observer.update(observer_params or {})
    svc = {k.removeprefix("svc_"): v for k, v in pp.items() if k.startswith("svc_")}
    svc.update(svc_params or {})
    if "canal" in models:
        p = canal_model.canals(w, dt, params=pp)
        for axis, col in zip("xyz", p, strict=True):
            out[f"canal_omega_{axis}_rad_s"] = col
        if is_run:
            th = np.radians(run["theta_cabin_deg"].to_numpy(float))
            cc_in = canal_model.cross_coupled_head_rad_s(
                th,
                np.radians(run["cabin_rate_deg_s"].to_numpy(float)),
                run["omega_centrifuge_rad_s"].to_numpy(float),
                dt,
                tilt_axis,
            )
            cc = canal_model.canals(cc_in, dt, adapted=False, params=pp)
            out["perceived_cross_coupled_deg_s"] = np.degrees(np.sqrt(sum(c * c for c in cc)))
            illusion = cc
        else:
            illusion = p
        out["above_threshold"] = canal_model.above_threshold(
            illusion, canal_model.thresholds_deg_s(pp)
        ).astype(np.int8)
        if "observer" not in models:
            for axis, col in zip("xyz", p, strict=True):
                out[f"perceived_omega_{axis}_rad_s"] = col
    if "observer" in models:
        o = _core.observer_block(dt, *w, *f, observer or None)
        for axis in "xyz":
            out[f"perceived_omega_{axis}_rad_s"] = o[f"omega_hat_{axis}_rad_s"]
        ux, uy, uz = (o[f"up_hat_{a}_m_s2"] for a in "xyz")
        out["perceived_pitch_deg"] = np.degrees(np.arctan2(ux, np.hypot(uy, uz)))
        out["perceived_roll_deg"] = np.degrees(np.arctan2(uy, uz))
        if is_run:
            # The perceived up in the cabin's tilt plane, signed like mismatch_deg
            # (+ = cabin tilted further than the G-vector): atan2(-up_Ky, up_Kz).
            up_ky = ux if tilt_axis == "pitch" else uy
            out["perceived_mismatch_deg"] = np.degrees(np.arctan2(-up_ky, uz))
    if "svc" in models:
        up0 = None
        if is_run:
            up0 = tuple(
                float(v[0]) for v in up_in_head(np.radians(run["theta_cabin_deg"].iloc[:1]), tilt_axis)
            )
        s = _core.svc_block(dt, *w, *f, svc or None, up0)
        out["conflict_m_s2"] = s["conflict_m_s2"]
        out["msi_pct"] = s["msi_pct"]
    return pd.DataFrame(out)


def params_of(meta: dict[str, Any] | None, override: dict[str, Any] | None = None) -> dict[str, float]:
    """The ``[perception]`` section a run is perceived with: the core's defaults, then what its
    provenance's config records, then ``override`` (a ``--config`` file's section)."""
    from coham.config import default_config

    p = dict(default_config().to_dict()["perception"])
    recorded = ((meta or {}).get("config") or {}).get("perception") or {}
    for layer in (recorded, override or {}):
        p.update({k: float(v) for k, v in layer.items() if k in p and v is not None})
    return p


def perceive_run(
    run: pd.DataFrame, meta: dict[str, Any] | None, model: str = "all", params: dict[str, Any] | None = None
) -> tuple[pd.DataFrame, str]:
    """Perception of one filter's cueing run; returns the perceived columns and where the head
    motion came from (the run's core columns, or computed by the core from its columns).
    ``params`` override the run's recorded ``[perception]`` section (:func:`params_of`)."""
    motion, source = head_columns(run, meta)
    axis = str(platform_of(meta).get("tilt_axis", "pitch"))
    pp = params_of(meta, params)
    return perceive_motion(motion, model, run=run.reset_index(drop=True), tilt_axis=axis, params=pp), source


def perceive_table(
    df: pd.DataFrame,
    meta: dict[str, Any] | None,
    model: str = "all",
    where: str = "input",
    params: dict[str, Any] | None = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Perception of a whole file's table: a cueing run (its columns plus the perceived ones), a
    simulate run (each filter's perceived columns under its prefix), or a generic head-motion
    file (``t_s`` and the perceived columns). Returns the table and the ``perception`` record."""
    from coham import runs as runs_mod

    info: dict[str, Any] = {"model": model}
    if runs_mod.MARKER in df.columns or runs_mod._prefixed_filters(df):
        rs = runs_mod.split(df, meta, where)
        out = df.reset_index(drop=True).copy()
        sources = {}
        for r in rs:
            p, src = perceive_run(r.data, meta, model, params)
            sources[r.filter] = src
            cols = p.drop(columns="t_s")
            if len(rs) > 1 or runs_mod._prefixed_filters(df):
                cols = cols.add_prefix(f"{runs_mod.prefix_of(r.filter)}_")
            out = pd.concat([out.drop(columns=[c for c in cols.columns if c in out]), cols], axis=1)
        info["input_kind"] = "run"
        info["head_motion"] = sources
        info["tilt_axis"] = str(platform_of(meta).get("tilt_axis", "pitch"))
        info["parameters"] = params_of(meta, params)
        return out, info
    info["parameters"] = params_of(None, params)
    p = perceive_motion(df, model, params=info["parameters"])
    info["input_kind"] = "head motion"
    info["head_motion"] = "the file's columns"
    return p, info


def perceive_file(
    path: str | Path, model: str = "all", params: dict[str, Any] | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """:func:`perceive_table` of a file, with the provenance record to write beside the result:
    the input's record (a run stays a run) with ``perception`` added, or a new record."""
    from coham import provenance
    from coham.io import read_run

    df, meta = read_run(path)
    from coham.runs import MARKER, _prefixed_filters, check_finite, check_unique, split

    if MARKER in df.columns or _prefixed_filters(df):  # a run: refused as `summary` refuses it
        check_unique(Path(path), df)
        for r in split(df, meta, path):
            check_finite(r)
    out, info = perceive_table(df, meta, model, str(path), params)
    rate = 1.0 / uniform_dt_s(df["t_s"].to_numpy(float), "perception")
    if meta is not None and info["input_kind"] == "run":
        new = dict(meta)
        new["derived_from"] = {"path": str(path), "sha256": provenance.sha256_file(path)}
        new["perception"] = info
        return out, new
    return out, provenance.make("perception", None, None, path, rate, perception=info)


def metrics(p: pd.DataFrame, dt_s: float | None = None) -> dict[str, float | None]:
    """Peak perceived cross-coupled rotation [deg/s], time above threshold [s], max |perceived
    mismatch| [deg] and the final MSI [%] of a perceived table (None where a column is absent)."""
    if dt_s is None:
        dt_s = uniform_dt_s(p["t_s"].to_numpy(float), "perception")

    def peak(col: str) -> float | None:
        return float(np.max(np.abs(p[col].to_numpy(float)))) if col in p and len(p) else None

    return {
        "peak_perceived_cross_coupled_deg_s": peak("perceived_cross_coupled_deg_s"),
        "time_above_threshold_s": float(p["above_threshold"].to_numpy().sum() * dt_s)
        if "above_threshold" in p
        else None,
        "max_perceived_mismatch_deg": peak("perceived_mismatch_deg"),
        "final_msi_pct": float(p["msi_pct"].iloc[-1]) if "msi_pct" in p and len(p) else None,
    }


__all__ = [
    "METRIC_KEYS",
    "MODELS",
    "PERCEIVE_COLUMNS",
    "metrics",
    "perceive_file",
    "perceive_motion",
    "perceive_run",
    "perceive_table",
]
