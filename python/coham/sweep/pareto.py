"""The trade-off a sweep shows: every run on two measures where lower is better (by default the
peak cabin rate against the largest mismatch), and the Pareto front: the runs no other run
beats on both. The front is what an engineer picks a configuration from."""

from __future__ import annotations

import numpy as np
import pandas as pd

from coham.metrics import METRIC_LABELS


def pareto_front(df: pd.DataFrame, x: str, y: str) -> pd.DataFrame:
    """The rows of ``df`` that no other row beats on both ``x`` and ``y`` (lower is better),
    sorted by ``x``. Ties on both count once."""
    d = df.sort_values([x, y], kind="stable")
    best = np.inf
    keep = []
    for i, v in zip(d.index, d[y].to_numpy(), strict=True):
        if v < best:
            keep.append(i)
            best = v
    return d.loc[keep]


def pareto_figure(runs: pd.DataFrame, x: str = "max_abs_mismatch_deg", y: str = "peak_cabin_rate_deg_s"):
    """A matplotlib Figure: every run by filter (the project's colours), the front per filter
    joined and labelled with its swept fields."""
    from matplotlib.figure import Figure

    from coham.viz.style import color, label

    for k in (x, y):
        if k not in runs.columns:
            raise KeyError(f"no measure {k!r} in the results; expected one of {', '.join(METRIC_LABELS)}")
    swept = [c for c in runs.columns if "." in c]
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax = fig.add_subplot()
    for filt, d in runs.groupby("filter", sort=True):
        c = color(str(filt))
        ax.scatter(d[x], d[y], s=18, color=c, alpha=0.45, label=f"{label(str(filt))} ({len(d)} runs)")
        f = pareto_front(d, x, y)
        ax.plot(f[x], f[y], "-o", color=c, ms=5, lw=1.5)
        for _, r in f.head(6).iterrows():
            note = ", ".join(f"{k.split('.')[-1]}={r[k]:g}" for k in swept if pd.notna(r.get(k)))
            ax.annotate(note, (r[x], r[y]), fontsize=7, xytext=(4, 4), textcoords="offset points", color=c)
    ax.set(
        xlabel=METRIC_LABELS.get(x, x),
        ylabel=METRIC_LABELS.get(y, y),
        title="Sweep: the Pareto front per filter",
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig
