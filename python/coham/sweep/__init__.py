"""Parameter sweeps over filters, configurations, flights and seeds, on Dask (a local cluster
by default, any Dask cluster by address): :func:`load` a specification, :func:`sweep` it,
:func:`read_results` of it. See :mod:`coham.sweep.spec` and :mod:`coham.sweep.engine`."""

from coham.sweep.engine import read_results, sweep
from coham.sweep.spec import Run, Spec, expand, load, points

__all__ = ["Run", "Spec", "expand", "load", "points", "read_results", "sweep"]
