"""The acausal optimal cabin tilt path: the limit no online cueing filter can beat.

For a cued run's own true alignment angle ``theta_true`` (the arm's motion does not depend on the
cabin), :func:`solve_bound` finds the cabin path, sampled at the log's rate, that minimises a
Coriolis-related objective while staying inside the CAZ tube and the tilt drive's limits, with
full knowledge of the future. Any filter's path that stays inside the same tube and limits is a
feasible point of the same problem, so no filter can score below the bound. See
``docs/bound.md``.
"""

from coham.bound.problem import (
    REQUIRED_COLUMNS,
    TiltLimits,
    caz_spec,
    path_frame,
    run_from_simulation,
    tilt_limits,
)
from coham.bound.rate_form import peak_rate_bound_rate_form
from coham.bound.solve import MEASURE_KEYS, OBJECTIVES, measure, quiet_segments, solve_bound

__all__ = [
    "MEASURE_KEYS",
    "OBJECTIVES",
    "REQUIRED_COLUMNS",
    "TiltLimits",
    "caz_spec",
    "measure",
    "path_frame",
    "peak_rate_bound_rate_form",
    "quiet_segments",
    "run_from_simulation",
    "solve_bound",
    "tilt_limits",
]
