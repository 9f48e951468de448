"""Rating charts of an experiment campaign (``coham experiment``): MISC over the rounds per
subject and filter, AWS, PBWS and ALAC, drawn from the same tables ``coham experiment tables``
prints (:func:`coham.experiment.tables.compute_tables`), so a chart never disagrees with its
table. Conditions are drawn in their filter's colour (C1 = Rocket Man, C2 = COHAM).

``experiment`` is a :class:`~coham.experiment.storage.Store`, a database path, or ``"paper"``
for the shipped paper dataset.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from coham.experiment import scales
from coham.experiment.storage import Store
from coham.experiment.tables import TableData, compute_tables
from coham.viz import style
from coham.viz.canvas import new_figure, styled

Experiment = Store | str | Path
C = scales.PAPER_LABEL


@contextlib.contextmanager
def opened(experiment: Experiment) -> Iterator[Store]:
    """The store of ``experiment``, closed afterwards when this opened it."""
    if isinstance(experiment, Store):
        yield experiment
        return
    if str(experiment) == "paper":
        from coham.experiment.cli import paper_dataset
        from coham.experiment.csvio import import_files

        store = Store.open(":memory:", create=True)
        import_files(store, [paper_dataset()])
    else:
        store = Store.open(Path(experiment))
    with store:
        yield store


def tables(experiment: Experiment) -> tuple[dict[str, TableData], dict[str, Any]]:
    """The campaign's tables by name, and their totals."""
    with opened(experiment) as s:
        tabs, totals = compute_tables(s)
    return {t.name: t for t in tabs}, totals


def misc_rounds(experiment: Experiment) -> list[dict[str, Any]]:
    """One row per centrifuge round: subject, day, number, condition, MISC at A and B."""
    with opened(experiment) as s:
        return s.query(
            "SELECT j.code subject, s.day, r.number, r.condition, "
            "MAX(CASE WHEN m.point = 'A' THEN m.score END) a, "
            "MAX(CASE WHEN m.point = 'B' THEN m.score END) b "
            "FROM round r JOIN session s ON s.id = r.session_id JOIN subject j ON j.id = s.subject_id "
            "LEFT JOIN misc m ON m.round_id = r.id WHERE s.simulator = 'centrifuge' "
            "GROUP BY r.id ORDER BY j.code, s.day, r.number"
        )


def _cond_color(cond: str) -> str:
    return style.color(style.CONDITION_FILTER.get(cond, cond))


def _cond_label(cond: str) -> str:
    return f"{C.get(cond, cond)}: {style.label(style.CONDITION_FILTER.get(cond, cond))}"


def _num(cell: str) -> float:
    try:
        return float(cell)
    except ValueError:
        return np.nan


@styled
def fig_misc(experiment: Experiment) -> Figure:
    """MISC at each round's entry (A, circle) and exit (B, triangle), per subject, over the
    rounds of all their days, coloured by filter; the dotted line is the abort level."""
    rows = misc_rounds(experiment)
    subjects = sorted({r["subject"] for r in rows})
    n = max(1, len(subjects))
    cols = min(3, n)
    fig = new_figure(3.0 * cols, 2.3 * ((n + cols - 1) // cols) + 0.5)
    axes = np.atleast_1d(fig.subplots((n + cols - 1) // cols, cols, sharey=True, squeeze=False)).ravel()
    for ax, subj in zip(axes, subjects, strict=False):
        mine = [r for r in rows if r["subject"] == subj]
        days = list(dict.fromkeys(r["day"] for r in mine))
        for k, r in enumerate(mine, start=1):
            c = _cond_color(r["condition"])
            ax.plot([k - 0.15, k + 0.15], [r["a"], r["b"]], color=c, lw=1.0)
            ax.plot([k - 0.15], [r["a"]], "o", color=c, ms=3.5)
            ax.plot([k + 0.15], [r["b"]], "^", color=c, ms=4)
        starts = [next(k for k, r in enumerate(mine, start=1) if r["day"] == d) for d in days]
        for k, d in zip(starts, days, strict=True):
            ax.axvline(k - 0.5, color="0.8", lw=0.8)
            ax.text(k - 0.4, 9.6, d, fontsize=7, color="0.4", va="top")
        ax.axhline(scales.MISC_ABORT, color="0.5", ls=":", lw=0.9)
        ax.set(title=subj, ylim=(-0.3, 10), xlabel="Round [-]", ylabel="MISC [0-10]")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # rounds are whole numbers
    for ax in axes[len(subjects) :]:
        ax.set_visible(False)
    _condition_legend(fig, extra=(("o", "entry (A)"), ("^", "exit (B)")))
    return fig


def _condition_legend(fig: Figure, extra=()) -> None:
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=_cond_color(c), lw=6, label=_cond_label(c)) for c in scales.CONDITIONS]
    handles += [Line2D([], [], color="0.3", marker=m, ls="", label=lab) for m, lab in extra]
    fig.legend(handles=handles, loc="outside upper center", ncol=len(handles))


def _bars(ax, groups: list[str], values: dict[str, list[float]]) -> None:
    """Grouped bars: one group per entry of ``groups``, one bar per condition."""
    x = np.arange(len(groups))
    width = 0.8 / max(1, len(values))
    for i, (cond, vals) in enumerate(values.items()):
        ax.bar(
            x + (i - (len(values) - 1) / 2) * width,
            vals,
            width,
            color=_cond_color(cond),
            label=_cond_label(cond),
        )
    ax.set_xticks(x, groups)


def _rated_sums(t: TableData) -> dict[tuple[str, str], dict[str, float]]:
    """(metric, comparison) -> condition -> sum over subjects, from an AWS or ALAC table."""
    out: dict[tuple[str, str], dict[str, float]] = {}
    metric = ""
    for row in t.rows:
        metric = row[0] or metric
        cells = [_num(c) for c in row[2:6]]
        for j, (comp, cond) in enumerate((("R1", "rm"), ("R1", "coham"), ("R2", "rm"), ("R2", "coham"))):
            slot = out.setdefault((metric or "alac", comp), {"rm": 0.0, "coham": 0.0})
            slot[cond] += 0.0 if np.isnan(cells[j]) else cells[j]
    return out


@styled
def fig_aws(experiment: Experiment) -> Figure:
    """Accumulated Well-being Scores: the sum over subjects per metric and comparison, one bar
    per filter (lower is better)."""
    sums = _rated_sums(tables(experiment)[0]["aws"])
    keys = list(sums)
    fig = new_figure(6.5, 3.4)
    ax = fig.subplots()
    _bars(
        ax, [f"{m}\n{comp}" for m, comp in keys], {c: [sums[k][c] for k in keys] for c in scales.CONDITIONS}
    )
    ax.set(ylabel="AWS, sum over subjects [points]", title="Accumulated Well-being Scores (lower is better)")
    ax.legend(loc="upper left")
    return fig


@styled
def fig_pbws(experiment: Experiment) -> Figure:
    """Preference-Based Well-being Scores: how many subjects preferred each filter, per category
    and comparison."""
    t = tables(experiment)[0]["pbws"]
    fig = new_figure(7.0, 3.4)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, (comp, off) in zip(axes, (("R1", 1), ("R2", 4)), strict=True):
        cats = [r[0] for r in t.rows]
        vals = {c: [_num(r[off + j]) for r in t.rows] for j, c in enumerate(scales.CONDITIONS)}
        _bars(ax, cats, vals)
        ax.plot(np.arange(len(cats)), [_num(r[off + 2]) for r in t.rows], "x", color="0.3", label="neither")
        ax.set(title=f"PBWS, comparison {comp}", ylabel="Subjects preferring [count]", xlabel="Category [-]")
        ax.tick_params(axis="x", labelrotation=20)
    axes[0].legend(loc="upper right")
    return fig


@styled
def fig_alac(experiment: Experiment) -> Figure:
    """Accumulated G-ALignment Coherency per subject and comparison, one bar per filter (0:
    absolutely coherent, 5: not coherent)."""
    t = tables(experiment)[0]["alac"]
    fig = new_figure(7.0, 3.4)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, (comp, off) in zip(axes, (("R1", 2), ("R2", 4)), strict=True):
        subjects = [r[1] for r in t.rows]
        vals = {c: [_num(r[off + j]) for r in t.rows] for j, c in enumerate(scales.CONDITIONS)}
        _bars(ax, subjects, vals)
        ax.set(title=f"ALAC, comparison {comp}", ylabel="ALAC [0-5]", xlabel="Subject [-]", ylim=(0, 5.3))
    axes[0].legend(loc="upper left")
    return fig


#: Name -> rating chart of an experiment database.
RATING_FIGURES: dict[str, Callable[[Experiment], Figure]] = {
    "ratings_misc": fig_misc,
    "ratings_aws": fig_aws,
    "ratings_pbws": fig_pbws,
    "ratings_alac": fig_alac,
}
