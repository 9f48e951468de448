"""A second, independent formulation of the ``peak-rate`` bound, for cross-checking.

:func:`coham.bound.solve_bound` works in the mismatch angles ``y_k`` with banded rows and solves
the LPs with HiGHS's simplex, segment by segment. Here the variables are the **rates**
``v_1 .. v_{n-1}`` [deg/s], the start angle ``theta_0`` and the peak ``p``; the angles are the
dense cumulative sums ``theta_k = theta_0 + dt * sum_{i<=k} v_i``; the whole log is one LP, and
it is solved by **Clarabel** (an interior point, not a simplex). It is O(n^2) in memory, so it is
meant for short or decimated logs.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pandas as pd
from scipy import sparse

from coham.bound.problem import caz_spec, run_data, tilt_limits
from coham.bound.solvers import QP_OK, QP_SOLVER, clarabel
from coham.errors import InputError

#: Longest log [samples] the dense formulation accepts (its tube rows hold ~n^2 entries).
MAX_SAMPLES = 2000


def peak_rate_bound_rate_form(
    run: pd.DataFrame,
    tilt: Any = "desdemona",
    caz: Any = 5.0,
    max_samples: int = MAX_SAMPLES,
) -> dict[str, Any]:
    """min max_k ``|v_k|`` [deg/s] over the whole log, in rate variables, solved with Clarabel.

    The same problem as ``solve_bound(run, "peak-rate", tilt, caz, decompose=False)``: the tube
    ``|theta_k - theta_true_k| <= CAZ_k`` and the tilt range at every sample, ``|v_k| <=`` rate
    limit, ``|v_k - v_{k-1}| <= dt *`` acceleration limit, ``v_0 = 0`` (start at rest) and a free
    ``theta_0``.

    Parameters
    ----------
    run : DataFrame
        A cued run (see :func:`coham.bound.solve_bound`), at most ``max_samples`` long: decimate
        a long one (every m-th row is again a uniform run).
    tilt, caz
        As :func:`coham.bound.solve_bound`.
    max_samples : int
        Refuse longer runs (memory grows as n^2).

    Returns
    -------
    dict
        ``bound`` (the optimum [deg/s]), ``theta0_deg`` [deg], ``rate_deg_s`` (``v_0 .. v_{n-1}``
        [deg/s]), ``status``, ``solver``, ``solve_time_s``, ``samples``.

    Raises
    ------
    InputError
        A malformed run, or one longer than ``max_samples``.
    """
    t0 = time.perf_counter()
    rd = run_data(run)
    n = rd.n
    if n > max_samples:
        raise InputError(
            f"peak_rate_bound_rate_form: run has {n} samples, expected at most {max_samples} "
            f"(the dense formulation needs ~n^2 memory); decimate it, e.g. run.iloc[::10]"
        )
    lim = tilt_limits(tilt)
    c = caz_spec(caz).evaluate_deg(rd.g_act_g)
    dt = rd.dt_s
    th = rd.theta_true_deg
    ref = th[0]
    lo = np.maximum(th - c, lim.tilt_min_deg) - ref
    hi = np.minimum(th + c, lim.tilt_max_deg) - ref
    nv = n - 1
    # Columns: [theta_0 - ref, v_1 .. v_{n-1}, p]. Row k of the tube: theta_0 + dt * sum_{i<=k} v_i.
    cum = np.tril(np.ones((n, nv)), k=-1) * dt
    tube = sparse.hstack(
        [sparse.csr_matrix(np.ones((n, 1))), sparse.csr_matrix(cum), sparse.csr_matrix((n, 1))],
        format="csr",
    )
    eye = sparse.identity(nv, format="csr")
    pcol = sparse.csr_matrix(np.ones((nv, 1)))
    zcol = sparse.csr_matrix((nv, 1))
    peak_hi = sparse.hstack([zcol, eye, -pcol], format="csr")  # v - p <= 0
    peak_lo = sparse.hstack([zcol, -eye, -pcol], format="csr")  # -v - p <= 0
    blocks = [tube, -tube, peak_hi, peak_lo]
    rhs = [hi, -lo, np.zeros(nv), np.zeros(nv)]
    if math.isfinite(lim.tilt_acc_max_deg_s2):
        # v_k - v_{k-1}, with v_0 = 0 for the first.
        diff = sparse.diags([np.ones(nv), -np.ones(nv - 1)], [0, -1], format="csr")
        dcols = sparse.hstack([zcol, diff, zcol], format="csr")
        blocks += [dcols, -dcols]
        rhs += [np.full(nv, lim.tilt_acc_max_deg_s2 * dt)] * 2
    if math.isfinite(lim.tilt_rate_max_deg_s):
        prow = sparse.csr_matrix(([1.0], ([0], [nv + 1])), shape=(1, nv + 2))
        blocks.append(prow)
        rhs.append(np.array([lim.tilt_rate_max_deg_s]))
    a_mat = sparse.vstack(blocks, format="csc")
    b = np.concatenate(rhs)
    q = np.zeros(nv + 2)
    q[-1] = 1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    if hasattr(settings, "max_threads"):  # clarabel >= 0.10
        settings.max_threads = 1
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-9
    solver = clarabel.DefaultSolver(
        sparse.csc_matrix((nv + 2, nv + 2)), q, a_mat, b, [clarabel.NonnegativeConeT(int(b.size))], settings
    )
    sol = solver.solve()
    status = str(sol.status)
    x = np.asarray(sol.x, dtype=float)
    ok = status in QP_OK
    return {
        "bound": float(min(sol.obj_val, sol.obj_val_dual)) if ok else float("nan"),
        "theta0_deg": float(x[0] + ref) if ok else float("nan"),
        "rate_deg_s": np.concatenate(([0.0], x[1 : nv + 1])) if ok else None,
        "status": status,
        "solver": QP_SOLVER.replace("interior point, QDLDL", "interior point, QDLDL; as an LP"),
        "solve_time_s": time.perf_counter() - t0,
        "samples": n,
    }
