"""The acausal optimal cabin path and its certified bound: window problems, the decomposition of a
log at quiet spans, and :func:`solve_bound`.

See ``docs/bound.md`` for the formulation and why the certified value is a lower bound.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import sparse

from coham.bound.problem import (
    RunData,
    TiltLimits,
    Window,
    caz_spec,
    path_frame,
    run_data,
    tilt_limits,
    violations,
    window,
    window_rows,
    within_tolerance,
    y_bounds_deg,
)
from coham.bound.solvers import LP_SOLVER, QP_SOLVER, HighsLP, Result, clarabel_qp
from coham.errors import ConfigError
from coham.metrics.summary import find_onsets

#: objective name -> (kind, measure): "peak" minimises max_k |w_k v_k|, "rms" sum_k (w_k v_k)^2;
#: w_k = 1 for "rate" [deg/s], |Omega_k| [rad/s] for "coriolis" (Omega * theta_dot [deg/s^2]).
OBJECTIVES: dict[str, tuple[str, str]] = {
    "peak-rate": ("peak", "rate"),
    "peak-coriolis": ("peak", "coriolis"),
    "rms-rate": ("rms", "rate"),
    "rms-coriolis": ("rms", "coriolis"),
}
#: The summary measure (``coham.summarize`` key, or ``rms_coriolis_deg_s2``) of each objective.
MEASURE_KEYS: dict[str, str] = {
    "peak-rate": "peak_cabin_rate_deg_s",
    "peak-coriolis": "peak_coriolis_deg_s2",
    "rms-rate": "rms_cabin_rate_deg_s",
    "rms-coriolis": "rms_coriolis_deg_s2",
}
#: The tube is widened by the minimised violation plus this [deg], so that the solvers'
#: feasibility tolerances (1e-7 in HiGHS) cannot make the widened tube infeasible again.
WIDEN_MARGIN_DEG = 1e-6
#: Absolute slack [objective unit] added to the peak cap of the second (lexicographic) stage.
PEAK_ABS_TOL = 1e-9
#: Clarabel's paths are solved with the rate and acceleration limits tightened by this
#: (relative) and the tube by ``QP_MARGIN_DEG``, so that the interior point's tolerance does not
#: leak out as a violation of the true limits.
QP_MARGIN_REL = 1e-7
QP_MARGIN_DEG = 1e-7


def measure_values(path: pd.DataFrame, objective: str) -> np.ndarray:
    """Per-sample values whose peak or RMS an objective measures: ``cabin_rate_deg_s`` [deg/s]
    or ``coriolis_deg_s2`` [deg/s^2]."""
    col = "cabin_rate_deg_s" if OBJECTIVES[objective][1] == "rate" else "coriolis_deg_s2"
    return path[col].to_numpy(dtype=float)


def measure(path: pd.DataFrame, objective: str, lo: int = 0, hi: int | None = None) -> float:
    """The objective's measure of a cued run (or a bound path) on samples ``[lo, hi)``: peak
    ``|.|`` or RMS (mean over the samples, as :func:`coham.summarize`) [deg/s or deg/s^2]."""
    x = measure_values(path, objective)[lo:hi]
    if OBJECTIVES[objective][0] == "peak":
        return float(np.max(np.abs(x)))
    return float(np.sqrt(np.mean(x**2)))


@dataclass
class _Setup:
    run: RunData
    lim: TiltLimits
    caz_deg: np.ndarray
    acc_weight_s2: float
    statuses: Counter

    def weights(self, measure_name: str, k: np.ndarray) -> np.ndarray:
        if measure_name == "rate":
            return np.ones(k.size)
        return np.abs(self.run.omega_rad_s[k])


def _bounds(st: _Setup, win: Window, widen_deg: float) -> tuple[np.ndarray, np.ndarray]:
    lb, ub = y_bounds_deg(st.run, st.lim, st.caz_deg, widen_deg, win.vlo, win.hi)
    if win.start == "fixed":
        lb[:2] = ub[:2] = win.head_y_deg
    return lb, ub


def _limit_rows(st: _Setup, rows, rate_sel: slice | None):
    """Ranged rows of the rate limit (on ``rate_sel``) and of the acceleration limit."""
    mats, lo, hi = [], [], []
    r_max, a_max = st.lim.tilt_rate_max_deg_s, st.lim.tilt_acc_max_deg_s2
    run = st.run
    if rate_sel is not None and math.isfinite(r_max):
        d = rows.rate[rate_sel]
        if d.shape[0]:
            vt = run.vt_deg_s[rows.rate_k[rate_sel]]
            mats.append(d)
            lo.append(-r_max - vt)
            hi.append(r_max - vt)
    if math.isfinite(a_max):
        at = run.at_deg_s2[rows.acc_k]
        mats.append(rows.acc)
        lo.append(-a_max - at)
        hi.append(a_max - at)
    return mats, lo, hi


def _peak_lp(st: _Setup, win: Window, widen_deg: float, measure_name: str) -> HighsLP:
    """min p over ``|w_k v_k| <= p`` (``k`` in ``[olo, hi)``), the tube and the drive limits.

    Columns: ``y`` (``m``) then ``p``. A fixed head is passed as equal column bounds.
    """
    rows = window_rows(win, st.run.dt_s)
    m = win.m
    j0 = win.olo - win.vlo - 1
    k_obj = rows.rate_k[j0:]
    w = st.weights(measure_name, k_obj)
    wvt = w * st.run.vt_deg_s[k_obj]
    d_obj = sparse.diags(w) @ rows.rate[j0:]
    ones = sparse.csr_matrix(np.ones((k_obj.size, 1)))
    mats = [sparse.hstack([d_obj, -ones]), sparse.hstack([d_obj, ones])]
    lo = [np.full(k_obj.size, -np.inf), -wvt]
    hi = [-wvt, np.full(k_obj.size, np.inf)]
    r_max = st.lim.tilt_rate_max_deg_s
    # For the rate, p <= rate limit covers the objective rows; only the head's rate needs a row.
    sel = slice(0, j0) if measure_name == "rate" else slice(0, None)
    lm, ll, lh = _limit_rows(st, rows, sel)
    for mat in lm:
        mats.append(sparse.hstack([mat, sparse.csr_matrix((mat.shape[0], 1))]))
    lo += ll
    hi += lh
    lb, ub = _bounds(st, win, widen_deg)
    p_hi = r_max if measure_name == "rate" else np.inf
    cost = np.zeros(m + 1)
    cost[-1] = 1.0
    return HighsLP(
        cost,
        sparse.vstack(mats, format="csc"),
        np.concatenate(lo),
        np.concatenate(hi),
        np.concatenate((lb, [0.0])),
        np.concatenate((ub, [p_hi])),
    )


def _phase1(st: _Setup, win: Window) -> float:
    """The least widening of the tube [deg] that makes the window feasible (its largest tube
    violation, minimised), with the drive limits and the tilt range kept hard."""
    rows = window_rows(win, st.run.dt_s)
    m = win.m
    c = st.caz_deg[win.vlo : win.hi]
    eye = sparse.identity(m, format="csr")
    ones = sparse.csr_matrix(np.ones((m, 1)))
    mats = [sparse.hstack([eye, -ones]), sparse.hstack([eye, ones])]
    lo = [np.full(m, -np.inf), -c]
    hi = [c, np.full(m, np.inf)]
    lm, ll, lh = _limit_rows(st, rows, slice(0, None))
    for mat in lm:
        mats.append(sparse.hstack([mat, sparse.csr_matrix((mat.shape[0], 1))]))
    lo += ll
    hi += lh
    th = st.run.theta_true_deg[win.vlo : win.hi]
    lb, ub = st.lim.tilt_min_deg - th, st.lim.tilt_max_deg - th
    if win.start == "fixed":
        lb[:2] = ub[:2] = win.head_y_deg
    cost = np.zeros(m + 1)
    cost[-1] = 1.0
    lp = HighsLP(
        cost,
        sparse.vstack(mats, format="csc"),
        np.concatenate(lo),
        np.concatenate(hi),
        np.concatenate((lb, [0.0])),
        np.concatenate((ub, [np.inf])),
    )
    res = lp.solve()
    st.statuses[f"HiGHS phase 1: {res.status}"] += 1
    if res.x is None:  # pragma: no cover - the widened problem is always feasible
        raise RuntimeError(f"HiGHS: the tube-violation LP did not solve ({res.status})")
    return max(0.0, res.objective)


def _qp(
    st: _Setup,
    win: Window,
    widen_deg: float,
    measure_name: str,
    acc_weight_s2: float,
    cap: float | None = None,
    margin: bool = False,
) -> Result:
    """min ``sum_k (w_k v_k)^2 + lambda sum_k a_k^2`` over the window (Clarabel).

    The rates ``v`` and accelerations ``a`` are variables beside ``y``, tied to it by the
    difference equations (equality rows, scaled by dt and dt^2 to O(1) coefficients), so the
    objective is diagonal and the limits are plain bounds. (Written in ``y`` alone, the
    objective carries a large constant that cancels against its linear term and the interior
    point stalls; in the cabin angle itself, the lambda term makes the Hessian ill-conditioned.)
    ``cap`` bounds ``|w_k v_k| <= cap`` on the objective's samples (the lexicographic second
    stage of a peak objective). ``margin`` tightens the limits and the tube slightly (for a path
    that must meet them exactly). Returns the result with ``x`` = ``y`` on the window (head
    included) and ``objective`` = the minimised ``sum_k (w_k v_k)^2 + lambda sum_k a_k^2`` (the
    lesser of Clarabel's primal and dual values) [unit^2].
    """
    run = st.run
    dt = run.dt_s
    rows = window_rows(win, dt)
    m = win.m
    nv, na = rows.rate.shape[0], rows.acc.shape[0]
    j0 = win.olo - win.vlo - 1
    k_obj = rows.rate_k[j0:]
    w = st.weights(measure_name, k_obj)
    vt = run.vt_deg_s[rows.rate_k]
    at = run.at_deg_s2[rows.acc_k]
    lb, ub = _bounds(st, win, widen_deg)
    v_hi = np.full(nv, st.lim.tilt_rate_max_deg_s)
    if cap is not None:
        with np.errstate(divide="ignore"):
            v_hi[j0:] = np.minimum(v_hi[j0:], cap / w)
    a_hi = np.full(na, st.lim.tilt_acc_max_deg_s2)
    if margin:
        v_hi *= 1.0 - QP_MARGIN_REL
        a_hi *= 1.0 - QP_MARGIN_REL
        room = ub - lb > 4 * QP_MARGIN_DEG
        lb = np.where(room, lb + QP_MARGIN_DEG, lb)
        ub = np.where(room, ub - QP_MARGIN_DEG, ub)
    # D1 y - v = -vt and D2 y - a = -at, scaled by dt and dt^2.
    d1, d2 = rows.rate * dt, rows.acc * dt**2
    rhs1, rhs2 = -vt * dt, -at * dt**2
    first = 0
    if win.start == "fixed":
        first = 2
        head = np.asarray(win.head_y_deg)
        rhs1 = rhs1 - d1[:, :2] @ head
        rhs2 = rhs2 - d2[:, :2] @ head
        d1, d2 = d1[:, 2:], d2[:, 2:]
        lb, ub = lb[2:], ub[2:]
    nf = m - first
    a_eq = sparse.bmat(
        [[d1, -dt * sparse.identity(nv), None], [d2, None, -(dt**2) * sparse.identity(na)]],
        format="csc",
    )
    norm = 1.0 / max(1, k_obj.size)
    p_v = np.zeros(nv)
    p_v[j0:] = w**2
    p_diag = 2.0 * norm * np.concatenate((np.zeros(nf), p_v, np.full(na, acc_weight_s2)))
    res = clarabel_qp(
        p_diag,
        a_eq,
        np.concatenate((rhs1, rhs2)),
        np.concatenate((lb, -v_hi, -a_hi)),
        np.concatenate((ub, v_hi, a_hi)),
    )
    st.statuses[f"Clarabel: {res.status}"] += 1
    if res.x is None:
        return res
    y = np.empty(m)
    y[first:] = res.x[:nf]
    if first:
        y[:2] = win.head_y_deg
    return Result(res.status, y, res.objective / norm)


def quiet_segments(
    theta_true_deg: np.ndarray,
    dt_s: float,
    quiet_s: float = 2.0,
    quiet_tol_deg: float = 0.5,
    max_segment_s: float = 120.0,
) -> list[tuple[int, int]]:
    """Split a log at quiet spans: ``[(start, stop), ...]`` covering ``0 .. n`` (``stop`` exclusive).

    A quiet span is a stretch of at least ``quiet_s`` [s] over which ``theta_true`` stays within
    a band of ``quiet_tol_deg`` [deg]; the log is split at the middle of each. A segment longer
    than ``max_segment_s`` [s] is split again at its quietest point (least band of ``theta_true``
    over ``quiet_s``) in its middle half.
    """
    n = theta_true_deg.size
    w = max(2, int(round(quiet_s / dt_s)))
    if n < 2 * w + 6:
        return [(0, n)]
    view = np.lib.stride_tricks.sliding_window_view(theta_true_deg, w)
    band = view.max(axis=1) - view.min(axis=1)  # band[i] covers samples [i, i + w)
    quiet = band <= quiet_tol_deg
    edges = np.flatnonzero(np.diff(np.concatenate(([0], quiet.astype(np.int8), [0]))))
    cuts = [(a + (b - 1) + w) // 2 for a, b in zip(edges[::2], edges[1::2], strict=True)]
    cuts = sorted({c for c in cuts if 3 <= c <= n - 3})
    bounds = [0, *cuts, n]
    max_n = max(4 * w, int(round(max_segment_s / dt_s)))
    out: list[tuple[int, int]] = []
    stack = list(zip(bounds[:-1], bounds[1:], strict=True))[::-1]
    while stack:
        s, e = stack.pop()
        if e - s > max_n:
            a, b = s + (e - s) // 4, e - (e - s) // 4 - w
            c = a + int(np.argmin(band[a:b])) + w // 2
            stack += [(c, e), (s, c)]
        else:
            out.append((s, e))
    return out


def certificate_pieces(
    n: int, onset_windows: list[tuple[int, int]], segments: list[tuple[int, int]]
) -> list[tuple[int, int, str]]:
    """A partition of ``0 .. n`` for the certificate: ``[(start, stop, kind), ...]``.

    Each onset window is a piece of its own (``kind = "onset"``), so its free-start optimum is
    both a term of the certified bound and the onset's own bound; the stretches between onset
    windows (``"between"``) are split further at the segments' cuts (quiet spans).
    """
    cuts = sorted({s for s, _ in segments} | {0})
    pieces: list[tuple[int, int, str]] = []
    pos = 0

    def between(a: int, b: int) -> None:
        inner = [c for c in cuts if a < c < b]
        for lo, hi in zip([a, *inner], [*inner, b], strict=True):
            pieces.append((lo, hi, "between"))

    for lo, hi in sorted(onset_windows):
        if lo > pos:
            between(pos, lo)
        pieces.append((lo, hi, "onset"))
        pos = hi
    if pos < n:
        between(pos, n)
    return pieces


def _platform_fields(tilt: object) -> dict[str, object]:
    """The arm radius, head offset and tilt axis of what ``tilt`` names (a preset, a mapping or a
    platform config), for the path's head-frame columns; what it lacks is left to the defaults."""
    if isinstance(tilt, str):
        from coham.config import default_config

        tilt = default_config(tilt).platform
    keys = ("arm_radius_m", "head_offset_m", "tilt_axis")
    if isinstance(tilt, Mapping):
        return {k: tilt[k] for k in keys if k in tilt}
    return {k: getattr(tilt, k) for k in keys if hasattr(tilt, k)}


def solve_bound(
    run: pd.DataFrame,
    objective: str = "peak-rate",
    tilt: Any = "desdemona",
    caz: Any = 5.0,
    *,
    acc_weight_s2: float = 1e-3,
    decompose: bool = True,
    quiet_s: float = 2.0,
    quiet_tol_deg: float = 0.5,
    max_segment_s: float = 120.0,
    lookahead_s: float = 6.0,
    peak_rel_tol: float = 1e-6,
    onsets: bool = True,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The acausal optimal cabin tilt path of a cued run, and a certified lower bound on the
    objective for any cabin path inside the CAZ tube and the tilt drive's limits.

    Every path is sampled at the log's own rate and meets, sample by sample: the tube
    ``|theta_k - theta_true_k| <= CAZ_k``, the tilt range, ``|v_k| <=`` rate limit and
    ``|a_k| <=`` acceleration limit, with the core's backward differences and a start at rest
    (``v_0 = 0``) at a free position.

    Objectives (``w_k = 1`` for a rate, ``|Omega_k|`` [rad/s] for Coriolis):

    - ``"peak-rate"``: min max_k ``|v_k|`` [deg/s] (LP, HiGHS);
    - ``"peak-coriolis"``: min max_k ``|Omega_k v_k|`` [deg/s^2] (LP, HiGHS);
    - ``"rms-rate"``: min sum_k ``v_k^2 + lambda a_k^2`` (QP, Clarabel), reported as the RMS rate
      [deg/s];
    - ``"rms-coriolis"``: min sum_k ``(Omega_k v_k)^2 + lambda a_k^2`` (QP), reported as the RMS
      of ``Omega v`` [deg/s^2].

    A minimax LP is degenerate: only the worst samples are pinned and the simplex returns a
    vertex, a bang-bang path. The path returned for a peak objective is therefore
    lexicographic: the peak is fixed at its optimum (times ``1 + peak_rel_tol``, plus 1e-9),
    then, among those paths, the one of least ``sum_k (w_k v_k)^2 + lambda sum_k a_k^2``
    (Clarabel): unique and smooth. (The total variation ``sum |v_k|``, as an LP, stays
    degenerate: every monotone stretch has the same.)

    **Decomposition.** The log is split at quiet spans (``theta_true`` within ``quiet_tol_deg``
    for ``quiet_s``); the segments are solved in order, each from the previous one's end state
    (angle and rate: two samples fixed), so the stitched path is feasible at full rate. An RMS
    path looks ``lookahead_s`` into the next segment (kept only up to its own end) so that it
    ends where the next one wants to start. The *certified bound* comes from a partition of the
    log into pieces (each onset window, and the stretches between, split at the quiet spans),
    each solved with a *free* start: each is a relaxation of the whole problem restricted to its
    samples, so the max of the pieces' optima (peak) or the root of their summed squares over the
    log's samples (RMS, computed with ``lambda = 0``) is a lower bound on the objective of every
    feasible path. It holds up to the solvers' tolerances: HiGHS's simplex (1e-7 absolute) and
    Clarabel's (1e-9 relative; the lesser of its primal and dual objective is used). A piece on
    which a constant path fits in the tube has optimum 0 and is not solved.

    **Infeasible tube.** If the tube cannot be met with the drive's limits (a tiny CAZ), the
    largest tube violation is first minimised (an LP: the least widening) and the tube widened
    by it (+1e-6 deg, so that solver tolerances cannot make it infeasible again); everything is
    then solved for the widened tube. ``info["tube_violation_deg"]`` is that widening and
    ``info["tube_violation_bound_deg"]`` a certified lower bound on the least violation any path
    must have.

    Parameters
    ----------
    run : DataFrame
        A cued run (:func:`coham.cue` or a file written by ``coham cue``): ``t_s`` (uniform)
        [s], ``theta_true_deg`` [deg], ``omega_centrifuge_rad_s`` [rad/s],
        ``omega_dot_centrifuge_rad_s2`` [rad/s^2], ``g_act_g`` and ``g_sim_g`` [G]. For a
        ``coham simulate`` run use :func:`coham.bound.run_from_simulation` first.
    objective : str
        One of :data:`OBJECTIVES`.
    tilt : str, mapping or PlatformConfig
        The tilt limits: a platform preset name, or the fields ``tilt_min_deg``,
        ``tilt_max_deg`` [deg], ``tilt_rate_max_deg_s`` [deg/s], ``tilt_acc_max_deg_s2``
        [deg/s^2] (``inf`` for none); see :func:`coham.bound.tilt_limits`.
    caz : float or table
        CAZ half-width [deg], or ``(g_sim_g points [G], half_width_deg points [deg])``, evaluated
        with clamped ``np.interp`` at the run's ``g_act_g``.
    acc_weight_s2 : float
        ``lambda`` [s^2]: the weight of ``sum a_k^2`` [deg^2/s^4] against ``sum (w_k v_k)^2``
        in the QPs that make the path (not in the bound). Default 1e-3 s^2: it rounds the path's
        corners over ~30 ms and costs ~5e-4 of RMS rate.
    decompose : bool
        Split at quiet spans (default). ``False`` solves the whole log as one problem, whose
        optimum is then the bound (exact, but slow and memory-hungry on long logs).
    quiet_s, quiet_tol_deg, max_segment_s : float
        Quiet span length [s] and band [deg]; longest segment [s] (see :func:`quiet_segments`).
    lookahead_s : float
        How far [s] an RMS path segment looks into the next one.
    peak_rel_tol : float
        Relative slack of the peak in the second stage of a peak objective.
    onsets : bool
        Also bound each G onset window (``info["onsets"]``).
    onset_threshold_g, pad_before_s, pad_after_s : float
        The onset windows, as :func:`coham.metrics.find_onsets` (same defaults as
        :func:`coham.summarize`) [G, s, s].

    Returns
    -------
    path : DataFrame
        The run's columns for the optimal path (see :func:`coham.bound.path_frame`).
    info : dict
        ``filter`` (``"bound-<objective>"``), ``objective``, ``measure`` (its summary key),
        ``unit``, ``bound`` (certified lower bound), ``achieved`` (the returned path's value),
        ``gap_rel`` (``achieved / bound - 1``), ``tube_violation_deg``,
        ``tube_violation_bound_deg``, ``segments`` (the path's segments: ``t_start_s``,
        ``t_end_s``, ``samples``, ``achieved`` and, for a peak objective, ``fixed_start``: the
        segment's optimum from its start state), ``n_segments``, ``certificate`` (the pieces:
        ``t_start_s``, ``t_end_s``, ``samples``, ``kind``, ``value``: peak, or RMS over the
        piece), ``solve_time_s``, ``solvers`` (``lp``, ``qp``: names and versions),
        ``statuses`` (counts of each solver status), ``tilt`` (the four limits), ``caz`` (its
        specification), ``caz_min_deg``, ``caz_max_deg``, ``acc_weight_s2``, ``peak_rel_tol``,
        ``lookahead_s``, ``dt_s``, ``samples``, ``onsets`` (list of dicts: ``t_start_s``,
        ``t_end_s``, ``t_peak_s``, ``peak_g_sim_g``, ``bound`` and ``achieved`` of the objective
        in the window and, for a peak objective, ``peak_cabin_rate_deg_s`` and
        ``peak_coriolis_deg_s2``, each the window's own bound; for an RMS objective the
        measure's key, equal to ``bound``).

    Raises
    ------
    InputError
        A missing or malformed column of ``run``.
    ConfigError
        An unknown objective, or bad tilt limits, CAZ or options.

    Examples
    --------
    >>> import pandas as pd, coham
    >>> from importlib.resources import files
    >>> from coham.bound import solve_bound
    >>> log = pd.read_csv(files("coham") / "data" / "example_pulls.csv")
    >>> rm = coham.cue(log, filter="rocketman", platform="desdemona")
    >>> path, info = solve_bound(rm, "peak-rate", tilt="desdemona", caz=5.0)
    >>> round(info["bound"], 2), round(coham.summarize(rm)["peak_cabin_rate_deg_s"], 2)
    (10.33, 27.07)
    >>> info["bound"] <= info["achieved"] <= info["bound"] * (1 + 1e-6)
    True
    """
    t_start = time.perf_counter()
    if objective not in OBJECTIVES:
        raise ConfigError(f"objective: expected one of {', '.join(OBJECTIVES)}, got {objective!r}")
    kind, measure_name = OBJECTIVES[objective]
    for name, val, positive in (
        ("acc_weight_s2", acc_weight_s2, False),
        ("quiet_s", quiet_s, True),
        ("quiet_tol_deg", quiet_tol_deg, False),
        ("max_segment_s", max_segment_s, True),
        ("lookahead_s", lookahead_s, False),
        ("peak_rel_tol", peak_rel_tol, False),
    ):
        ok = isinstance(val, int | float) and not isinstance(val, bool) and math.isfinite(val)
        if not ok or (val <= 0 if positive else val < 0):
            raise ConfigError(
                f"{name}: expected a finite number {'> 0' if positive else '>= 0'}, got {val!r}"
            )
    rd = run_data(run)
    lim = tilt_limits(tilt)
    cz = caz_spec(caz)
    caz_deg = cz.evaluate_deg(rd.g_act_g)
    st = _Setup(rd, lim, caz_deg, float(acc_weight_s2), Counter())
    n = rd.n
    if decompose:
        segments = quiet_segments(rd.theta_true_deg, rd.dt_s, quiet_s, quiet_tol_deg, max_segment_s)
    else:
        segments = [(0, n)]
    segments = [(int(s), int(e)) for s, e in segments]
    onset_windows = []
    if onsets:
        onset_windows = [
            (int(lo), int(hi), int(pk))
            for lo, hi, pk in find_onsets(rd.t_s, rd.g_sim_g, onset_threshold_g, pad_before_s, pad_after_s)
        ]
    look_n = int(round(lookahead_s / rd.dt_s))

    # The path, segment by segment; solved again if the tube had to be widened on the way.
    y, seg_recs, widen_used = _path_pass(st, segments, kind, measure_name, 0.0, peak_rel_tol, look_n)
    widen = max(widen_used)
    if widen > 0 and min(widen_used) < widen:
        y, seg_recs, widen_used = _path_pass(st, segments, kind, measure_name, widen, peak_rel_tol, look_n)
        widen = max(widen_used)
    theta = rd.theta_true_deg + y
    path = path_frame(run, theta, _platform_fields(tilt))
    vals = measure_values(path, objective)

    # The certificate: free-start optima of a partition of the log, for the final tube.
    if decompose:
        pieces = certificate_pieces(n, [(lo, hi) for lo, hi, _ in onset_windows], segments)
    else:
        pieces = [(0, n, "whole")]
    values = {}
    if not decompose and kind == "peak":
        values[(0, n)] = seg_recs[0]["fixed"]  # the path's own first stage: the same LP
    for lo, hi, _ in pieces:
        if (lo, hi) not in values:
            values[(lo, hi)] = _free_value(st, window(lo, hi), widen, kind, measure_name)
    cert = [values[(lo, hi)] for lo, hi, _ in pieces]
    if kind == "peak":
        bound = float(max(cert))
        achieved = float(np.max(np.abs(vals)))
    else:
        bound = float(math.sqrt(sum(cert) / n))
        achieved = float(np.sqrt(np.mean(vals**2)))
    tube_violation_bound = 0.0
    if widen > 0:
        tube_violation_bound = max(_phase1(st, window(lo, hi)) for lo, hi, _ in pieces if hi - lo >= 2)

    def piece_value(v: float, lo: int, hi: int) -> float:
        return float(v) if kind == "peak" else float(math.sqrt(v / (hi - lo)))

    certificate_out = [
        {
            "t_start_s": float(rd.t_s[lo]),
            "t_end_s": float(rd.t_s[hi - 1]),
            "samples": int(hi - lo),
            "kind": k,
            "value": piece_value(values[(lo, hi)], lo, hi),
        }
        for lo, hi, k in pieces
    ]
    segments_out = []
    for (s, e), rec in zip(segments, seg_recs, strict=True):
        x = vals[s:e]
        d: dict[str, Any] = {"t_start_s": float(rd.t_s[s]), "t_end_s": float(rd.t_s[e - 1]), "samples": e - s}
        if kind == "peak":
            d["fixed_start"] = float(rec["fixed"])
            d["achieved"] = float(np.max(np.abs(x)))
        else:
            d["achieved"] = float(np.sqrt(np.mean(x**2)))
        segments_out.append(d)

    onset_list = []
    for lo, hi, pk in onset_windows:
        o: dict[str, Any] = {
            "t_start_s": float(rd.t_s[lo]),
            "t_end_s": float(rd.t_s[hi - 1]),
            "t_peak_s": float(rd.t_s[pk]),
            "peak_g_sim_g": float(rd.g_sim_g[pk]),
        }
        own = values.get((lo, hi))
        if own is None:
            own = _free_value(st, window(lo, hi), widen, kind, measure_name)
        o["bound"] = piece_value(own, lo, hi)
        o[MEASURE_KEYS[objective]] = o["bound"]
        if kind == "peak":
            other = "peak-coriolis" if objective == "peak-rate" else "peak-rate"
            o[MEASURE_KEYS[other]] = _free_value(st, window(lo, hi), widen, "peak", OBJECTIVES[other][1])
        o["achieved"] = measure(path, objective, lo, hi)
        onset_list.append(o)

    info: dict[str, Any] = {
        "filter": f"bound-{objective}",
        "objective": objective,
        "measure": MEASURE_KEYS[objective],
        "unit": "deg/s" if measure_name == "rate" else "deg/s^2",
        "bound": bound,
        "achieved": achieved,
        "gap_rel": (achieved / bound - 1.0) if bound > 0 else float("nan"),
        "tube_violation_deg": float(widen),
        "tube_violation_bound_deg": float(tube_violation_bound),
        "segments": segments_out,
        "n_segments": len(segments),
        "certificate": certificate_out,
        "solve_time_s": time.perf_counter() - t_start,
        "solvers": {"lp": LP_SOLVER, "qp": QP_SOLVER},
        "statuses": dict(st.statuses),
        "tilt": lim.as_dict(),
        "caz": cz.as_dict(),
        "caz_min_deg": float(np.min(caz_deg)),
        "caz_max_deg": float(np.max(caz_deg)),
        "acc_weight_s2": float(acc_weight_s2),
        "peak_rel_tol": float(peak_rel_tol),
        "lookahead_s": float(lookahead_s),
        "dt_s": rd.dt_s,
        "samples": n,
        "onsets": onset_list,
    }
    return path, info


def _constant_fits(st: _Setup, win: Window, widen: float) -> bool:
    """Does a constant cabin angle fit the (free) window's tube and tilt range?"""
    lb, ub = y_bounds_deg(st.run, st.lim, st.caz_deg, widen, win.vlo, win.hi)
    th = st.run.theta_true_deg[win.vlo : win.hi]
    return bool(np.max(th + lb) <= np.min(th + ub))


def _free_value(st: _Setup, win: Window, widen: float, kind: str, measure_name: str) -> float:
    """A window's optimum with a free start (or the run's own rest start): a lower bound on the
    window's peak [unit], or on its sum of squares [unit^2], for any feasible path.

    Exactly 0, unsolved, where a constant path fits (it has no rate at all)."""
    if win.hi - win.olo <= 0 or _constant_fits(st, win, widen):
        st.statuses["constant path fits (not solved)"] += 1
        return 0.0
    if kind == "peak":
        res = _peak_lp(st, win, widen, measure_name).solve()
        st.statuses[f"HiGHS: {res.status}"] += 1
        if res.x is None:  # pragma: no cover - feasible by construction of `widen`
            raise RuntimeError(f"HiGHS: a free-start window LP did not solve ({res.status})")
        return max(0.0, res.objective)
    res = _qp(st, win, widen, measure_name, 0.0)
    if res.x is None:  # pragma: no cover
        raise RuntimeError(f"Clarabel: a free-start window QP did not solve ({res.status})")
    return max(0.0, res.objective)


def _meets(st: _Setup, y: np.ndarray, y_win: np.ndarray, s: int, e: int, widen: float) -> bool:
    """Does a window's solution meet the tube and the limits on its samples ``[s, e)``, after
    the path ``y`` solved so far, within the stated tolerances?"""
    lo = max(0, s - 2)
    off = 0 if s < 2 else 2
    theta = st.run.theta_true_deg[lo:e] + np.concatenate((y[lo:s], y_win[off : off + e - s]))
    viol = violations(st.run.slice(lo, e), st.lim, st.caz_deg[lo:e], widen, theta, lo=s - lo)
    return within_tolerance(viol, st.lim)


def _path_pass(
    st: _Setup, segments, kind: str, measure_name: str, widen: float, peak_rel_tol: float, look_n: int
):
    """Solve the segments in order, each from the previous one's end state, widening the tube
    when a segment cannot be met. Returns the mismatch path ``y`` [deg], per-segment records and
    the widening each segment was solved with [deg]."""
    y = np.zeros(st.run.n)
    recs: list[dict[str, Any]] = []
    widen_used = []
    for j, (s, e) in enumerate(segments):
        rec: dict[str, Any] = {"fixed": float("nan")}
        if kind == "peak":
            win = window(s, e) if s < 2 else window(s, e, "fixed", y[s - 2 : s])
            while True:
                r_fix = _peak_lp(st, win, widen, measure_name).solve()
                st.statuses[f"HiGHS: {r_fix.status}"] += 1
                if r_fix.x is not None:
                    break
                widen = max(widen, _phase1(st, win) + WIDEN_MARGIN_DEG)
            rec["fixed"] = max(0.0, r_fix.objective)
            cap = rec["fixed"] * (1.0 + peak_rel_tol) + PEAK_ABS_TOL
            res = _qp(st, win, widen, measure_name, st.acc_weight_s2, cap=cap, margin=True)
            if res.x is None or not _meets(st, y, res.x, s, e, widen):
                st.statuses["fallback: LP vertex path"] += 1
                res = Result(r_fix.status, r_fix.x[:-1], r_fix.objective)
        else:
            # Look into the next segment (kept only up to this one's end), so that the path ends
            # where the next segment wants to start.
            e_look = min(segments[j + 1][1], e + look_n) if j + 1 < len(segments) else e
            win = window(s, e_look) if s < 2 else window(s, e_look, "fixed", y[s - 2 : s])
            while True:
                res = _qp(st, win, widen, measure_name, st.acc_weight_s2, margin=True)
                if res.x is None and "Infeasible" in res.status:
                    w_new = _phase1(st, win) + WIDEN_MARGIN_DEG
                    if w_new > widen:
                        widen = w_new
                        continue
                break
            if res.x is None or not _meets(st, y, res.x, s, e, widen):
                # Clarabel failed (or missed a limit): a peak-rate LP vertex keeps the path valid.
                st.statuses["fallback: LP vertex path"] += 1
                res = _peak_lp(st, win, widen, "rate").solve()
                if res.x is None:  # pragma: no cover
                    raise RuntimeError(f"HiGHS: the fallback path LP did not solve ({res.status})")
                res = Result(res.status, res.x[:-1], res.objective)
        off = 0 if s < 2 else 2
        y[s:e] = res.x[off : off + e - s]
        recs.append(rec)
        widen_used.append(widen)
    return y, recs, widen_used
