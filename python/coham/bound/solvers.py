"""Thin wrappers of the two solvers: HiGHS for LPs (dual simplex) and Clarabel for QPs (interior
point). Both take rows ``lo <= A x <= hi`` (either side may be infinite) and column bounds.

- HiGHS: Q. Huangfu and J. A. J. Hall, "Parallelizing the dual revised simplex method",
  Mathematical Programming Computation 10, 119-142 (2018).
- Clarabel: P. J. Goulart and Y. Chen, "Clarabel: An interior-point solver for conic programs
  with quadratic objectives", arXiv:2405.12762 (2024).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version

import numpy as np
from scipy import sparse

try:
    import highspy
except ImportError as exc:  # pragma: no cover - a dependency of the package
    raise ImportError("coham.bound needs highspy (pip install 'highspy>=1.7')") from exc
try:
    import clarabel
except ImportError as exc:  # pragma: no cover - a dependency of the package
    raise ImportError("coham.bound needs clarabel (pip install 'clarabel>=0.9')") from exc


def _version(dist: str) -> str:
    try:
        return version(dist)
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


LP_SOLVER = f"HiGHS {_version('highspy')} (dual simplex, devex pricing)"
QP_SOLVER = f"Clarabel {_version('clarabel')} (interior point, QDLDL)"
#: Clarabel statuses accepted as a solution ("AlmostSolved": the reduced tolerances, 5e-5).
QP_OK = ("Solved", "AlmostSolved")


def _new_highs():
    """A HiGHS instance. ``highspy.Highs()`` installs Python callbacks, which makes HiGHS print
    its banner on stdout once per process before any option can be set; the bare compiled class
    does not (a library must not write to a CLI's stdout). Falls back to the public class."""
    bare = getattr(getattr(highspy, "_core", None), "_Highs", None)
    return bare() if bare is not None else highspy.Highs()


@dataclass
class Result:
    status: str
    x: np.ndarray | None
    objective: float


class HighsLP:
    """min ``c @ x`` over ``col_lo <= x <= col_hi``, ``row_lo <= A x <= row_hi``."""

    def __init__(self, c, a_matrix, row_lo, row_hi, col_lo, col_hi):
        a = sparse.csc_matrix(a_matrix)
        a.sort_indices()
        h = _new_highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("solver", "simplex")
        h.setOptionValue("threads", 1)
        # Devex pricing: ~1/3 faster than the default dual steepest edge on these banded LPs.
        h.setOptionValue("simplex_dual_edge_weight_strategy", 1)
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = int(a.shape[1]), int(a.shape[0])
        lp.col_cost_ = np.asarray(c, dtype=np.float64)
        lp.col_lower_ = np.asarray(col_lo, dtype=np.float64)
        lp.col_upper_ = np.asarray(col_hi, dtype=np.float64)
        lp.row_lower_ = np.asarray(row_lo, dtype=np.float64)
        lp.row_upper_ = np.asarray(row_hi, dtype=np.float64)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = a.indptr.astype(np.int32)
        lp.a_matrix_.index_ = a.indices.astype(np.int32)
        lp.a_matrix_.value_ = a.data.astype(np.float64)
        status = h.passModel(lp)
        if status == highspy.HighsStatus.kError:  # pragma: no cover - a malformed model is a bug here
            raise RuntimeError("HiGHS refused the LP model")
        self._h = h

    def solve(self) -> Result:
        h = self._h
        h.run()
        st = h.getModelStatus()
        name = h.modelStatusToString(st)
        if st != highspy.HighsModelStatus.kOptimal:
            return Result(name, None, float("nan"))
        x = np.asarray(h.getSolution().col_value, dtype=float)
        return Result(name, x, float(h.getInfo().objective_function_value))


def clarabel_qp(p_diag, a_eq, b_eq, col_lo, col_hi, tol: float = 1e-9) -> Result:
    """min ``sum_i p_i x_i^2 / 2`` over ``a_eq @ x = b_eq``, ``col_lo <= x <= col_hi`` (Clarabel).

    The objective is diagonal: the QPs here lift rates and accelerations to variables tied to
    the angles by equality rows, so the objective is a plain weighted sum of squares (no
    constant to cancel against a linear term, a well-conditioned KKT system). Infinite bounds
    are dropped. The returned objective is the smaller of Clarabel's primal and dual objective
    values, so that a minimum used as a lower bound is not over-stated by the interior-point gap.
    """
    n = int(np.size(p_diag))
    col_lo = np.asarray(col_lo, dtype=float)
    col_hi = np.asarray(col_hi, dtype=float)
    up = np.flatnonzero(np.isfinite(col_hi))
    dn = np.flatnonzero(np.isfinite(col_lo))
    rows = np.arange(up.size + dn.size)
    bound_rows = sparse.csc_matrix(
        (np.concatenate((np.ones(up.size), -np.ones(dn.size))), (rows, np.concatenate((up, dn)))),
        shape=(rows.size, n),
    )
    a_all = sparse.vstack([sparse.csc_matrix(a_eq), bound_rows], format="csc")
    b = np.concatenate((np.asarray(b_eq, dtype=float), col_hi[up], -col_lo[dn]))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = tol
    settings.tol_gap_rel = tol
    settings.tol_feas = tol
    if hasattr(settings, "max_threads"):  # clarabel >= 0.10
        settings.max_threads = 1
    p_mat = sparse.diags(np.asarray(p_diag, dtype=float), format="csc")
    cones = [clarabel.ZeroConeT(int(np.size(b_eq))), clarabel.NonnegativeConeT(int(rows.size))]
    solver = clarabel.DefaultSolver(p_mat, np.zeros(n), a_all, b, cones, settings)
    sol = solver.solve()
    name = str(sol.status)
    if name not in QP_OK:
        return Result(name, None, float("nan"))
    return Result(name, np.asarray(sol.x, dtype=float), float(min(sol.obj_val, sol.obj_val_dual)))
