"""The head's motion in the rotating centrifuge, from a cueing run's columns, for runs written
before the core had the ``omega_head_*`` / ``f_head_*`` columns: computed by the core's ``head``
module itself (``crates/coham-core/src/head.rs``, docs/physics.md §6) over the run's arrays.

Head axes: x forward, y left, z up. Specific force ``f = a - g_vec`` ((0, 0, +g) at rest).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from coham import _core
from coham.errors import InputError

G0_M_S2 = 9.80665
#: The head-motion columns (a generic head-motion file has these and ``t_s``): the core's own,
#: in its order (x, y, z of the angular velocity, then of the specific force).
HEAD_COLUMNS = tuple(c for c in _core.OUTPUT_COLUMNS if c.startswith(("omega_head_", "f_head_")))
#: The run columns the head motion is computed from.
RUN_COLUMNS = (
    "theta_cabin_deg",
    "cabin_rate_deg_s",
    "cabin_acc_deg_s2",
    "omega_centrifuge_rad_s",
    "omega_dot_centrifuge_rad_s2",
)


def check_tilt_axis(tilt_axis: str) -> str:
    """``tilt_axis`` if it is one the core knows (``pitch``, ``roll``), else :class:`InputError`."""
    if tilt_axis not in ("pitch", "roll"):
        raise InputError(f"platform.tilt_axis: expected pitch or roll, got {tilt_axis!r}")
    return tilt_axis


def _arrays(*xs, like):
    return [np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), like.shape)) for x in xs]


def head_motion(
    theta_rad,
    theta_dot_rad_s,
    theta_ddot_rad_s2,
    omega_rad_s,
    omega_dot_rad_s2,
    radius_m: float,
    head_offset_m: float = 0.0,
    tilt_axis: str = "pitch",
) -> dict[str, np.ndarray]:
    """``omega_head_*`` [rad/s] and ``f_head_*`` [m/s^2] in head axes (see the module docs),
    computed by the core's ``head`` module (``_core.cabin_motion``)."""
    th = np.ascontiguousarray(theta_rad, dtype=float)
    m = _core.cabin_motion(
        th,
        *_arrays(theta_dot_rad_s, theta_ddot_rad_s2, omega_rad_s, omega_dot_rad_s2, like=th),
        float(radius_m),
        float(head_offset_m),
        check_tilt_axis(tilt_axis),
    )
    return {c: m[c] for c in HEAD_COLUMNS}


def up_in_head(theta_rad, tilt_axis: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The true "up" (vertical) as a unit vector in head axes for a cabin tilt (the core's)."""
    th = np.ascontiguousarray(theta_rad, dtype=float)
    zero = np.zeros_like(th)
    m = _core.cabin_motion(th, zero, zero, zero, zero, 1.0, 0.0, check_tilt_axis(tilt_axis))
    return (m["up_x"], m["up_y"], m["up_z"])


def platform_of(meta: dict[str, Any] | None) -> dict[str, Any]:
    """The run's platform section (arm radius, head offset, tilt axis) from its provenance; the
    core's defaults (Desdemona) for what it lacks."""
    p = dict(_core.default_config("desdemona", "coham")["platform"])
    cfg = (meta or {}).get("config") or {}
    p.update({k: v for k, v in (cfg.get("platform") or {}).items() if v is not None})
    return p


def head_columns(run: pd.DataFrame, meta: dict[str, Any] | None) -> tuple[pd.DataFrame, str]:
    """``t_s`` and the head-motion columns of a cueing run, and where they came from: the run's
    own columns (written by the core) or computed here from ``RUN_COLUMNS`` and the platform
    in its provenance."""
    if all(c in run.columns for c in HEAD_COLUMNS):
        return run[["t_s", *HEAD_COLUMNS]].reset_index(drop=True), "core columns"
    missing = [c for c in RUN_COLUMNS if c not in run.columns]
    if missing:
        raise InputError(f"run lacks {', '.join(missing)} (and the head columns): cannot derive head motion")
    p = platform_of(meta)
    d = np.pi / 180.0
    cols = head_motion(
        run["theta_cabin_deg"].to_numpy(float) * d,
        run["cabin_rate_deg_s"].to_numpy(float) * d,
        run["cabin_acc_deg_s2"].to_numpy(float) * d,
        run["omega_centrifuge_rad_s"].to_numpy(float),
        run["omega_dot_centrifuge_rad_s2"].to_numpy(float),
        float(p["arm_radius_m"]),
        float(p.get("head_offset_m", 0.0)),
        str(p.get("tilt_axis", "pitch")),
    )
    out = pd.DataFrame({"t_s": run["t_s"].to_numpy(float), **cols})
    return out, "computed by the core from the run's cabin and arm columns (coham.perception.head)"
