"""Where every matplotlib figure of coham is drawn: a styled figure function and a figure on
an Agg canvas. A leaf of :mod:`coham.viz`, so that the run figures (:mod:`coham.viz.figures`)
and the rating charts (:mod:`coham.viz.ratings`) share it without importing each other."""

from __future__ import annotations

import functools
from collections.abc import Callable

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coham.viz import style


def styled(make: Callable[..., Figure]) -> Callable[..., Figure]:
    """Run a figure function under :data:`coham.viz.style.RC_PARAMS` (without touching the
    caller's global matplotlib settings)."""

    @functools.wraps(make)
    def wrapper(*args, **kwargs) -> Figure:
        with matplotlib.rc_context(style.RC_PARAMS):
            return make(*args, **kwargs)

    return wrapper


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure with constrained layout on an Agg canvas (no pyplot: nothing to close, nothing
    global; it still draws, saves and shows in a notebook)."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig
