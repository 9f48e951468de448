"""Visualisation. See it: the paper's figures from our own runs (matplotlib) and a self-contained interactive
HTML report (plotly)."""

from coham.viz.figures import figures
from coham.viz.html import report

__all__ = ["figures", "report"]
