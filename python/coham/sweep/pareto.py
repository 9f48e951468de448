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


#: Most front points labelled per filter (the rest are on the front line, unlabelled).
MAX_LABELS = 6
#: Where a label may go around its point, in points (tried in order, nearest first).
_OFFSETS = [
    (dx * r, dy * r)
    for r in (1.0, 2.2, 3.6, 5.2)
    for dx, dy in ((6, 5), (6, -11), (-6, 5), (-6, -11), (0, 12), (0, -18), (14, 0), (-14, 0))
]


def _applies(filt: str, field: str) -> bool:
    """Does ``filt`` read the config field ``field`` (the registry's sections)?"""
    from coham.filters import reads

    try:
        return reads(filt, field)
    except Exception:  # a filter the registry does not know (a bound): every field applies
        return True


def front_label(row: pd.Series, fields: list[str]) -> str:
    """``half_width_deg=4, horizon_s=2``: the fields of ``fields`` that ``row`` has a value for."""
    return ", ".join(f"{k.split('.')[-1]}={row[k]:g}" for k in fields if pd.notna(row.get(k)))


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _place(ax, renderer, text: str, xy, color: str, taken: list) -> bool:
    """Annotate ``xy`` with ``text`` at the first offset where the label lies inside the axes
    and clear of every box in ``taken`` (labels and front points); False when none does."""
    inside = ax.get_window_extent(renderer)
    for dx, dy in _OFFSETS:
        ann = ax.annotate(
            text,
            xy,
            xytext=(dx, dy),
            textcoords="offset points",
            fontsize=7,
            color=color,
            ha="left" if dx >= 0 else "right",
            va="bottom" if dy >= 0 else "top",
            annotation_clip=True,
            bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.75),
            arrowprops=None
            if abs(dx) + abs(dy) < 20
            else dict(arrowstyle="-", color=color, lw=0.5, alpha=0.6),
        )
        box = ann.get_window_extent(renderer).expanded(1.04, 1.1)
        fits = (
            box.x0 >= inside.x0 and box.x1 <= inside.x1 and box.y0 >= inside.y0 and box.y1 <= inside.y1
        ) and not any(_overlaps(box, t) for t in taken)
        if fits:
            taken.append(box)
            return True
        ann.remove()
    return False


def pareto_figure(runs: pd.DataFrame, x: str = "max_abs_mismatch_deg", y: str = "peak_cabin_rate_deg_s"):
    """A matplotlib Figure: every run by filter (the project's colours), the front per filter
    joined, and its points labelled with the swept fields that filter reads (a field crossed
    only with the filters that read it is named only on theirs). Labels are placed clear of
    each other and inside the axes; one that finds no room gets a number, and the numbers are
    spelled out under the axes."""
    from matplotlib.lines import Line2D
    from matplotlib.transforms import Bbox

    from coham.viz.canvas import new_figure, styled
    from coham.viz.style import color, label

    for k in (x, y):
        if k not in runs.columns:
            raise KeyError(f"no measure {k!r} in the results; expected one of {', '.join(METRIC_LABELS)}")

    @styled
    def draw():
        swept = [c for c in runs.columns if "." in c]
        fig = new_figure(8, 5.8)
        ax = fig.add_subplot()
        fronts = []
        for filt, d in runs.groupby("filter", sort=True):
            c = color(str(filt))
            ax.scatter(d[x], d[y], s=18, color=c, alpha=0.45, label=f"{label(str(filt))} ({len(d)} runs)")
            f = pareto_front(d, x, y)
            ax.plot(f[x], f[y], "-o", color=c, ms=5, lw=1.5)
            # Only the fields this filter reads and that vary among its runs name a point.
            fields = [k for k in swept if _applies(str(filt), k) and d[k].nunique(dropna=True) > 1]
            fronts.append((c, f.head(MAX_LABELS), fields))
        ax.set(
            xlabel=METRIC_LABELS.get(x, x),
            ylabel=METRIC_LABELS.get(y, y),
            title="Sweep: the Pareto front per filter",
        )
        ax.margins(0.08)
        ax.autoscale_view()
        ax.set_xlim(ax.get_xlim())
        ax.set_ylim(ax.get_ylim())
        fig.legend(loc="outside upper center", ncol=4)
        xy = [f[[x, y]].to_numpy(float) for _, f, _ in fronts]
        points_data = np.concatenate(xy) if xy else np.zeros((0, 2))
        key = None
        # Place the labels on the final layout: the key of the labels without room changes the
        # axes' size, so the placement is redone (a few times at most) once the key is there.
        for _ in range(4):
            for t in list(ax.texts):
                t.remove()
            fig.canvas.draw()
            renderer = fig.canvas.get_renderer()
            taken = [Bbox.from_bounds(px - 4, py - 4, 8, 8) for px, py in ax.transData.transform(points_data)]
            keyed: list[tuple[str, str, str]] = []
            for c, f, fields in fronts:
                for _, r in f.iterrows():
                    note = front_label(r, fields)
                    if not note or _place(ax, renderer, note, (r[x], r[y]), c, taken):
                        continue
                    n = f"[{len(keyed) + 1}]"
                    if _place(ax, renderer, n, (r[x], r[y]), c, taken):
                        keyed.append((n, note, c))
            wanted = [f"{n} {note}" for n, note, _ in keyed]
            have = [t.get_text() for t in key.get_texts()] if key is not None else []
            if wanted == have:
                break
            if key is not None:
                key.remove()
                key = None
            if keyed:
                handles = [Line2D([], [], ls="", marker="o", color=c, ms=4) for _, _, c in keyed]
                key = fig.legend(
                    handles,
                    wanted,
                    loc="outside lower center",
                    ncol=2 if len(keyed) > 3 else 1,
                    fontsize=7,
                    title="front points without room for their label",
                    title_fontsize=7,
                )
        fig.canvas.draw()
        fig.set_layout_engine("none")  # the labels were placed on this layout: keep it
        return fig

    return draw()
