"""The data of the bound problem: a cued run's arm motion, the tilt drive's limits, the CAZ tube,
and the sparse rows of one window of samples.

The decision variable of every window is the mismatch ``y_k = theta_k - theta_true_k`` [deg]
(not the cabin angle itself): it is O(CAZ), so the solvers' absolute feasibility tolerances act
on small numbers. Rates and accelerations are the core's backward differences,
``v_k = (theta_k - theta_{k-1})/dt`` and ``a_k = (v_k - v_{k-1})/dt`` with ``v_0 = 0`` (every run
starts at rest), so in ``y``:

    v_k = (y_k - y_{k-1})/dt + vt_k,            vt_k = (theta_true_k - theta_true_{k-1})/dt
    a_k = (y_k - 2 y_{k-1} + y_{k-2})/dt^2 + at_k,  at_k = (vt_k - vt_{k-1})/dt

with ``vt_0 = 0``; at the run's first samples ``a_1 = v_1/dt`` (``y_{-1} = y_0``, at rest).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import sparse

from coham import _core
from coham.cueing import output_columns
from coham.errors import ConfigError, InputError
from coham.filters import PREFIXES, known
from coham.io import INPUT_COLUMNS
from coham.logs import uniform_dt_s
from coham.perception.head import HEAD_COLUMNS

#: Columns :func:`solve_bound` needs in a cued run.
REQUIRED_COLUMNS: tuple[str, ...] = (
    "t_s",
    "theta_true_deg",
    "omega_centrifuge_rad_s",
    "omega_dot_centrifuge_rad_s2",
    "g_act_g",
    "g_sim_g",
)


@dataclass(frozen=True)
class TiltLimits:
    """The cabin tilt drive's limits; ``inf`` means no limit.

    Parameters
    ----------
    tilt_min_deg, tilt_max_deg : float
        Tilt range [deg].
    tilt_rate_max_deg_s : float
        Tilt rate limit [deg/s], > 0.
    tilt_acc_max_deg_s2 : float
        Tilt acceleration limit [deg/s^2], > 0.
    """

    tilt_min_deg: float
    tilt_max_deg: float
    tilt_rate_max_deg_s: float
    tilt_acc_max_deg_s2: float

    def as_dict(self) -> dict[str, float]:
        return {
            "tilt_min_deg": self.tilt_min_deg,
            "tilt_max_deg": self.tilt_max_deg,
            "tilt_rate_max_deg_s": self.tilt_rate_max_deg_s,
            "tilt_acc_max_deg_s2": self.tilt_acc_max_deg_s2,
        }


_TILT_FIELDS = ("tilt_min_deg", "tilt_max_deg", "tilt_rate_max_deg_s", "tilt_acc_max_deg_s2")


def tilt_limits(tilt: str | Mapping[str, float] | object) -> TiltLimits:
    """The tilt limits a caller means.

    Parameters
    ----------
    tilt : str, mapping or object
        A platform preset name (``"desdemona"``, ``"ideal"``, ...; its limits come from
        :func:`coham.default_config`), a mapping with the four fields of :class:`TiltLimits`, or an
        object with them as attributes (a :class:`coham.config.PlatformConfig`, a
        :class:`TiltLimits`).

    Returns
    -------
    TiltLimits

    Raises
    ------
    ConfigError
        Unknown platform, missing field, or a value out of range (named).
    """
    if isinstance(tilt, str):
        from coham.config import default_config

        tilt = default_config(tilt).platform
    if isinstance(tilt, Mapping):
        missing = [f for f in _TILT_FIELDS if f not in tilt]
        if missing:
            raise ConfigError(f"tilt: missing field(s) {', '.join(missing)}")
        values = {f: tilt[f] for f in _TILT_FIELDS}
    else:
        missing = [f for f in _TILT_FIELDS if not hasattr(tilt, f)]
        if missing:
            raise ConfigError(
                f"tilt: expected a platform name, a mapping or a PlatformConfig; "
                f"{type(tilt).__name__} has no field(s) {', '.join(missing)}"
            )
        values = {f: getattr(tilt, f) for f in _TILT_FIELDS}
    out = {}
    for f, v in values.items():
        try:
            out[f] = float(v)
        except (TypeError, ValueError):
            raise ConfigError(f"tilt field `{f}`: expected a number, got {v!r}") from None
        if math.isnan(out[f]):
            raise ConfigError(f"tilt field `{f}`: expected a number, got NaN")
    if not out["tilt_min_deg"] < out["tilt_max_deg"]:
        raise ConfigError(
            f"tilt fields `tilt_min_deg` < `tilt_max_deg` expected, got "
            f"{out['tilt_min_deg']} and {out['tilt_max_deg']}"
        )
    for f in ("tilt_rate_max_deg_s", "tilt_acc_max_deg_s2"):
        if not out[f] > 0.0:
            raise ConfigError(f"tilt field `{f}`: expected a number greater than zero (or inf), got {out[f]}")
    return TiltLimits(**out)


@dataclass(frozen=True)
class Caz:
    """The CAZ half-width: a constant, or a clamped piecewise-linear table of simulator G."""

    g_sim_g: tuple[float, ...] | None
    half_width_deg: tuple[float, ...]

    def evaluate_deg(self, g_act_g: np.ndarray) -> np.ndarray:
        """Half-width [deg] at each sample's ``g_act_g`` [G] (clamped ``np.interp``)."""
        if self.g_sim_g is None:
            return np.full(np.shape(g_act_g), self.half_width_deg[0])
        return np.interp(g_act_g, self.g_sim_g, self.half_width_deg)

    def as_dict(self) -> dict[str, object]:
        if self.g_sim_g is None:
            return {"kind": "constant", "half_width_deg": self.half_width_deg[0]}
        return {"kind": "table", "g_sim_g": list(self.g_sim_g), "half_width_deg": list(self.half_width_deg)}


def caz_spec(caz: float | Sequence | Mapping) -> Caz:
    """The CAZ a caller means.

    Parameters
    ----------
    caz : float, pair of sequences, or mapping
        A constant half-width [deg] (> 0), or a G-dependent table: ``(g_sim_g, half_width_deg)``
        or ``{"g_sim_g": [...], "half_width_deg": [...]}``, G points [G] strictly increasing,
        half-widths [deg] > 0, evaluated with clamped ``np.interp`` at the run's ``g_act_g``.

    Raises
    ------
    ConfigError
        Malformed table or a value out of range.
    """
    if isinstance(caz, bool):
        raise ConfigError(f"caz: expected a half-width [deg] or a table, got {caz!r}")
    if isinstance(caz, int | float | np.floating | np.integer):
        c = float(caz)
        if not (math.isfinite(c) and c > 0.0):
            raise ConfigError(f"caz: expected a half-width greater than zero [deg], got {caz!r}")
        return Caz(None, (c,))
    if isinstance(caz, Mapping):
        if set(caz) != {"g_sim_g", "half_width_deg"}:
            raise ConfigError(f"caz: expected keys g_sim_g and half_width_deg, got {sorted(caz)}")
        g, w = caz["g_sim_g"], caz["half_width_deg"]
    elif isinstance(caz, Sequence) and len(caz) == 2:
        g, w = caz
    else:
        raise ConfigError(
            f"caz: expected a number [deg] or a table (g_sim_g points, half_width_deg points), got {caz!r}"
        )
    try:
        g_arr = np.asarray(g, dtype=float).ravel()
        w_arr = np.asarray(w, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ConfigError("caz table: expected numbers in g_sim_g and half_width_deg") from None
    if g_arr.size < 2 or g_arr.size != w_arr.size:
        raise ConfigError(
            f"caz table: expected g_sim_g and half_width_deg of the same length >= 2, "
            f"got {g_arr.size} and {w_arr.size}"
        )
    if not np.all(np.isfinite(g_arr)) or not np.all(np.diff(g_arr) > 0):
        raise ConfigError(f"caz table: g_sim_g must be finite and strictly increasing, got {g_arr.tolist()}")
    if not np.all(np.isfinite(w_arr)) or not np.all(w_arr > 0):
        raise ConfigError(f"caz table: half_width_deg must be finite and > 0, got {w_arr.tolist()}")
    return Caz(tuple(g_arr.tolist()), tuple(w_arr.tolist()))


@dataclass(frozen=True)
class RunData:
    """The arm's side of a cued run, as the bound problem uses it (arrays of length ``n``)."""

    t_s: np.ndarray
    dt_s: float
    theta_true_deg: np.ndarray
    omega_rad_s: np.ndarray
    omega_dot_rad_s2: np.ndarray
    g_act_g: np.ndarray
    g_sim_g: np.ndarray
    #: Backward difference of theta_true [deg/s], 0 at sample 0.
    vt_deg_s: np.ndarray
    #: Backward difference of vt [deg/s^2] (so at_1 = vt_1/dt).
    at_deg_s2: np.ndarray

    @property
    def n(self) -> int:
        return int(self.t_s.size)

    def slice(self, lo: int, hi: int) -> RunData:
        """Samples ``[lo, hi)`` (their ``vt``, ``at`` as in the whole run)."""
        return RunData(
            self.t_s[lo:hi],
            self.dt_s,
            self.theta_true_deg[lo:hi],
            self.omega_rad_s[lo:hi],
            self.omega_dot_rad_s2[lo:hi],
            self.g_act_g[lo:hi],
            self.g_sim_g[lo:hi],
            self.vt_deg_s[lo:hi],
            self.at_deg_s2[lo:hi],
        )


def run_data(run: pd.DataFrame) -> RunData:
    """Check a cued run and take the columns the bound needs.

    Raises
    ------
    InputError
        A missing column, fewer than 3 samples, non-finite values (column and row named) or a
        non-uniform ``t_s``.
    """
    if not isinstance(run, pd.DataFrame):
        raise InputError(f"bound: expected a DataFrame of a cued run, got {type(run).__name__}")
    missing = [c for c in REQUIRED_COLUMNS if c not in run.columns]
    if missing:
        prefixed = any(str(c).startswith(tuple(f"{p}_" for p in PREFIXES.values())) for c in run.columns)
        hint = " (a `coham simulate` run? take one filter with run_from_simulation first)" if prefixed else ""
        raise InputError(
            f"bound: missing column(s) {', '.join(missing)}; expected the output of `coham cue`{hint}"
        )
    if len(run) < 3:
        raise InputError(f"bound: expected at least 3 samples, got {len(run)}")
    cols = {}
    for c in REQUIRED_COLUMNS:
        try:
            a = run[c].to_numpy(dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"bound: column {c}: expected numbers") from None
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"bound: column {c} row {bad[0]}: expected a finite number, got {a[bad[0]]}")
        cols[c] = a
    t = cols["t_s"]
    dt = uniform_dt_s(t, "bound")
    th = cols["theta_true_deg"]
    vt = np.concatenate(([0.0], np.diff(th) / dt))
    at = np.concatenate(([0.0], np.diff(vt) / dt))
    return RunData(
        t_s=t,
        dt_s=dt,
        theta_true_deg=th,
        omega_rad_s=cols["omega_centrifuge_rad_s"],
        omega_dot_rad_s2=cols["omega_dot_centrifuge_rad_s2"],
        g_act_g=cols["g_act_g"],
        g_sim_g=cols["g_sim_g"],
        vt_deg_s=vt,
        at_deg_s2=at,
    )


@dataclass(frozen=True)
class Window:
    """A window of samples: variables ``y[vlo:hi]``, objective over the rates of ``[olo, hi)``.

    ``start`` is ``"rest"`` (``vlo == 0``: the run's own start, ``v_0 = 0``, free position),
    ``"free"`` (the two head samples ``vlo, vlo+1`` free: a relaxation, ``olo = vlo + 2``) or
    ``"fixed"`` (the head samples fixed to ``head_y_deg``, the previous segment's end state).
    """

    vlo: int
    olo: int
    hi: int
    start: str
    head_y_deg: tuple[float, float] | None = None

    @property
    def m(self) -> int:
        return self.hi - self.vlo


def window(lo: int, hi: int, start: str = "free", head_y_deg=None) -> Window:
    """The window whose objective covers the rates of samples ``[lo, hi)``.

    At ``lo < 2`` the window reaches back to the run's first sample, which starts at rest.
    """
    if lo < 2:
        return Window(0, max(lo, 1), hi, "rest")
    if start == "fixed":
        return Window(lo - 2, lo, hi, "fixed", tuple(float(v) for v in head_y_deg))
    return Window(lo - 2, lo, hi, "free")


@dataclass(frozen=True)
class Rows:
    """Sparse rows of one window in ``y`` (local columns ``0..m-1``).

    ``rate`` (``m-1`` rows) gives ``v_k - vt_k`` for ``k = vlo+1 .. hi-1``; ``acc`` gives
    ``a_k - at_k`` for ``k = vlo+2 .. hi-1`` (``k = 1 .. hi-1`` at a rest start).
    """

    rate: sparse.csr_matrix
    rate_k: np.ndarray
    acc: sparse.csr_matrix
    acc_k: np.ndarray


def window_rows(win: Window, dt_s: float) -> Rows:
    m = win.m
    i = np.arange(1, m)
    rr = np.repeat(np.arange(m - 1), 2)
    rc = np.stack((i - 1, i), axis=1).ravel()
    rv = np.tile([-1.0 / dt_s, 1.0 / dt_s], m - 1)
    rate = sparse.csr_matrix((rv, (rr, rc)), shape=(m - 1, m))
    j = np.arange(2, m)
    n2 = j.size
    ar = np.repeat(np.arange(n2), 3)
    ac = np.stack((j - 2, j - 1, j), axis=1).ravel()
    av = np.tile(np.array([1.0, -2.0, 1.0]) / dt_s**2, n2)
    acc_k = j + win.vlo
    if win.start == "rest":
        # a_1 = v_1/dt: the row (y_1 - y_0)/dt^2, with y_{-1} = y_0.
        ar = np.concatenate(([0, 0], ar + 1))
        ac = np.concatenate(([0, 1], ac))
        av = np.concatenate(([-1.0 / dt_s**2, 1.0 / dt_s**2], av))
        n2 += 1
        acc_k = np.concatenate(([1], acc_k))
    acc = sparse.csr_matrix((av, (ar, ac)), shape=(n2, m))
    return Rows(rate, i + win.vlo, acc, acc_k)


def y_bounds_deg(
    run: RunData, lim: TiltLimits, caz_deg: np.ndarray, widen_deg: float, lo: int, hi: int
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of ``y`` on ``[lo, hi)``: the tube widened by ``widen_deg``, within the tilt range."""
    th = run.theta_true_deg[lo:hi]
    c = caz_deg[lo:hi] + widen_deg
    return np.maximum(-c, lim.tilt_min_deg - th), np.minimum(c, lim.tilt_max_deg - th)


#: Feasibility tolerances of a returned path: tube and tilt range [deg]; rate [deg/s] and
#: acceleration [deg/s^2] as ``FEAS_ABS + FEAS_REL * limit``. (HiGHS meets its rows to 1e-7;
#: Clarabel's paths are solved with the limits tightened by 1e-7 relative, see ``solve``.)
FEAS_TUBE_DEG = 1e-6
FEAS_ABS = 1e-6
FEAS_REL = 1e-7


def violations(
    run: RunData,
    lim: TiltLimits,
    caz_deg: np.ndarray,
    widen_deg: float,
    theta_deg: np.ndarray,
    lo: int = 0,
    hi: int | None = None,
) -> dict[str, float]:
    """Largest violations of a cabin path on samples ``[lo, hi)``: of the tube widened by
    ``widen_deg`` and the tilt range [deg], of the rate limit [deg/s] and of the acceleration
    limit [deg/s^2] (backward differences, at rest before sample 0); 0 where none."""
    hi = run.n if hi is None else hi
    th = np.asarray(theta_deg, dtype=float)
    full_v = np.concatenate(([0.0], np.diff(th) / run.dt_s))
    full_a = np.concatenate(([0.0], np.diff(full_v) / run.dt_s))
    mis = th[lo:hi] - run.theta_true_deg[lo:hi]
    c = caz_deg[lo:hi] + widen_deg
    v, a = full_v[lo:hi], full_a[lo:hi]
    return {
        "tube_deg": float(max(0.0, np.max(np.abs(mis) - c))),
        "range_deg": float(
            max(0.0, np.max(lim.tilt_min_deg - th[lo:hi]), np.max(th[lo:hi] - lim.tilt_max_deg))
        ),
        "rate_deg_s": float(max(0.0, np.max(np.abs(v)) - lim.tilt_rate_max_deg_s)),
        "acc_deg_s2": float(max(0.0, np.max(np.abs(a)) - lim.tilt_acc_max_deg_s2)),
    }


def within_tolerance(viol: dict[str, float], lim: TiltLimits) -> bool:
    """Are the violations of :func:`violations` within the stated tolerances?"""
    r, a = lim.tilt_rate_max_deg_s, lim.tilt_acc_max_deg_s2
    return (
        viol["tube_deg"] <= FEAS_TUBE_DEG
        and viol["range_deg"] <= FEAS_TUBE_DEG
        and viol["rate_deg_s"] <= FEAS_ABS + (FEAS_REL * r if math.isfinite(r) else 0.0)
        and viol["acc_deg_s2"] <= FEAS_ABS + (FEAS_REL * a if math.isfinite(a) else 0.0)
    )


def path_frame(
    run: pd.DataFrame, theta_deg: np.ndarray, platform: Mapping[str, object] | None = None
) -> pd.DataFrame:
    """A cued run's columns for the cabin path ``theta_deg`` [deg], computed by the core.

    Copies the arm's columns of ``run`` (``t_s``, ``nz_g``, ``stick_pitch_lbf``, ``g_demand_g``,
    ``g_act_g``, ``g_sim_g``, ``omega_centrifuge_rad_s``, ``omega_dot_centrifuge_rad_s2``,
    ``theta_true_deg``, ``a_t_misalignment_deg``, ``g_lead_g``: those present) and recomputes the
    cabin's: ``theta_cmd_deg = theta_cabin_deg = theta``, ``mismatch_deg``, ``cabin_rate_deg_s``,
    ``cabin_acc_deg_s2`` (backward differences, at rest at sample 0), and from the core's own
    functions (``_core.cabin_motion``) Holly's ``alpha_x/y/z_deg_s2``, ``coriolis_deg_s2``
    (``Omega [rad/s] * theta_dot [deg/s]``) and the head's motion (``omega_head_*``,
    ``f_head_*``) on ``platform`` (``arm_radius_m``, ``head_offset_m``, ``tilt_axis``; Desdemona's
    4 m, 0 m and pitch where absent); ``u_cmd_deg = theta - theta_true`` and ``status_flags = 0``
    (uint32). Filter-specific columns
    (``g_max_unf_g``, ``g_max_filt_g``, ``u_coham_deg``) are not carried over.
    """
    t = run["t_s"].to_numpy(dtype=float)
    dt = float((t[-1] - t[0]) / (t.size - 1))
    th = np.asarray(theta_deg, dtype=float)
    th_true = run["theta_true_deg"].to_numpy(dtype=float)
    om = run["omega_centrifuge_rad_s"].to_numpy(dtype=float)
    om_dot = run["omega_dot_centrifuge_rad_s2"].to_numpy(dtype=float)
    v = np.concatenate(([0.0], np.diff(th) / dt))
    a = np.concatenate(([0.0], np.diff(v) / dt))
    # Holly's accelerations, the cross-coupled product and the head's motion from the core's own
    # functions (those of every cueing sample), on the run's platform.
    p = platform or {}
    m = _core.cabin_motion(
        np.radians(th),
        np.radians(v),
        np.radians(a),
        np.ascontiguousarray(om),
        np.ascontiguousarray(om_dot),
        float(p.get("arm_radius_m", 4.0)),
        float(p.get("head_offset_m", 0.0)),
        str(p.get("tilt_axis", "pitch")),
    )
    computed = {
        "theta_cmd_deg": th,
        "theta_cabin_deg": th,
        "mismatch_deg": th - th_true,
        "cabin_rate_deg_s": v,
        "cabin_acc_deg_s2": a,
        **{f"alpha_{x}_deg_s2": np.degrees(m[f"alpha_{x}_rad_s2"]) for x in "xyz"},
        "coriolis_deg_s2": np.degrees(m["coriolis_rad_s2"]),
        "u_cmd_deg": th - th_true,
        **{c: m[c] for c in HEAD_COLUMNS},
    }
    # The columns of every filter's run, in file order; not the run's CAZ column (the bound's
    # CAZ is its own argument and may differ from the one the run was cued with).
    order = INPUT_COLUMNS + tuple(c for c in output_columns("rocketman") if c != "caz_deg")
    out = {}
    for col in order:
        if col in computed:
            out[col] = computed[col]
        elif col in run.columns:
            out[col] = run[col].to_numpy(copy=True)
    out["status_flags"] = np.zeros(t.size, dtype=np.uint32)
    return pd.DataFrame(out, index=run.index.copy())


def run_from_simulation(df: pd.DataFrame, prefix: str = "rm") -> pd.DataFrame:
    """One filter's cued run out of a ``coham simulate`` run file.

    Parameters
    ----------
    df : DataFrame
        A ``coham simulate`` output: flight columns and, per filter, the ``coham cue`` columns
        under the filter's prefix (:data:`coham.filters.PREFIXES`: ``rm_``, ``coham_``,
        ``smooth_``, ``predictive_``).
    prefix : str
        The filter's prefix (``"rm"``, ``"coham"``, ``"smooth"``, ``"predictive"``), or its
        name or alias (``"coham-smooth"``).

    Returns
    -------
    DataFrame
        ``t_s``, ``nz_g`` (from ``nz_pilot_g``, the Nz the cueing was given), ``stick_pitch_lbf``
        and the prefixed columns without their prefix.

    Raises
    ------
    InputError
        Missing ``t_s``, ``nz_pilot_g`` or any column with the prefix.
    """
    if not isinstance(df, pd.DataFrame):
        raise InputError(f"run_from_simulation: expected a DataFrame, got {type(df).__name__}")
    name = known(prefix) if prefix not in PREFIXES.values() else None
    tag = f"{PREFIXES[name] if name else prefix}_"
    cols = [c for c in df.columns if isinstance(c, str) and c.startswith(tag)]
    if not cols:
        have = [p for p in PREFIXES.values() if any(str(c).startswith(f"{p}_") for c in df.columns)]
        raise InputError(
            f"run_from_simulation: no column starts with {tag!r}; expected a `coham simulate` run "
            f"(prefixes {', '.join(p + '_' for p in PREFIXES.values())}; this one has "
            f"{', '.join(p + '_' for p in have) or 'none'})"
        )
    for c in ("t_s", "nz_pilot_g"):
        if c not in df.columns:
            raise InputError(f"run_from_simulation: missing column {c}; expected a `coham simulate` run")
    out = {"t_s": df["t_s"].to_numpy(), "nz_g": df["nz_pilot_g"].to_numpy()}
    if "stick_pitch_lbf" in df.columns:
        out["stick_pitch_lbf"] = df["stick_pitch_lbf"].to_numpy()
    for c in cols:
        out[c[len(tag) :]] = df[c].to_numpy()
    return pd.DataFrame(out, index=df.index.copy())
