"""Reading runs for the figures and the report: one ``coham simulate`` run, or several runs of
one log (``coham cue`` outputs, simulate runs, bounds) combined by :func:`coham.runs.combine`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from coham.errors import InputError
from coham.runs import Run, combine, read_runs, split
from coham.runs import view as view

FILTERS = ("rm", "coham")
LABEL = {"rm": "Rocket Man", "coham": "COHAM"}
COLOR = {"rm": "#1f77b4", "coham": "#d62728", "true": "#444444", "lead": "#c51b8a", "lag": "#e6ab02"}

RunLike = str | Path | pd.DataFrame


def load_runs(run: RunLike | Sequence[RunLike]) -> tuple[pd.DataFrame, list[Run]]:
    """The combined frame the figures draw (the flight, then ``rm_*``, ``coham_*``... columns)
    and the runs it holds, from a file, a DataFrame or a list of them (runs of one log)."""
    items = list(run) if isinstance(run, list | tuple) else [run]
    runs: list[Run] = []
    paths = [i for i in items if not isinstance(i, pd.DataFrame)]
    for i in items:
        if isinstance(i, pd.DataFrame):
            runs += split(i, None, None)
    runs += read_runs(paths, same_log=False) if paths else []
    df = combine(runs)
    missing = [f"{p}_theta_cabin_deg" for p in FILTERS if f"{p}_theta_cabin_deg" not in df.columns]
    if missing:
        have = ", ".join(r.label for r in runs)
        raise InputError(
            f"the figures and the report compare Rocket Man and COHAM: give a run of each "
            f"(a `coham simulate` run, or `coham cue --filter rm` and `--filter coham` outputs of the "
            f"log); got {have}"
        )
    return df, runs


def load_run(run: RunLike | Sequence[RunLike]) -> pd.DataFrame:
    """The combined frame of :func:`load_runs`."""
    return load_runs(run)[0]
