"""Reading runs for the figures and the report: one ``coham simulate`` run, or several runs of
one log (``coham cue`` outputs, simulate runs, bounds) combined by :func:`coham.runs.combine`;
or any set of runs as a list (:func:`as_runs`), grouped by the log they cue (:func:`group_logs`),
and the G onset a figure zooms on (:func:`choose_onset`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from coham.errors import InputError
from coham.filters import BY_NAME, PAPER
from coham.metrics import find_onsets
from coham.runs import Run, combine, label_uniquely, read_runs, split
from coham.runs import view as view
from coham.viz import style

#: The column prefixes of the filters the paper's figures and the report compare: the paper's
#: two (Rocket Man and COHAM, from the registry: ``rm``, ``coham``).
FILTERS = tuple(BY_NAME[f].prefix for f in PAPER)
#: Kept for older callers; :mod:`coham.viz.style` is the one mapping.
LABEL = {BY_NAME[f].prefix: style.label(f) for f in PAPER}
COLOR = {
    **{BY_NAME[f].prefix: style.color(f) for f in PAPER},
    "true": style.SIGNAL_COLOR["theta_true"],
    "lead": style.SIGNAL_COLOR["lead"],
    "lag": style.SIGNAL_COLOR["lag"],
}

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


# -- runs as a list, grouped by log ---------------------------------------------------------

AnyRuns = RunLike | Run | Sequence[RunLike | Run]


def as_runs(items: AnyRuns) -> list[Run]:
    """Every filter run in ``items`` (files, DataFrames, :class:`~coham.runs.Run` records, or a
    list of them, of one log or of several), labelled uniquely. Unlike :func:`load_runs` it
    neither requires Rocket Man and COHAM nor one run per filter: a report of a sweep's best
    runs has several COHAM runs, a G-peaks figure several flights."""
    listed = list(items) if isinstance(items, list | tuple) else [items]
    runs: list[Run] = []
    for i in listed:
        if isinstance(i, Run):
            runs.append(i)
        elif isinstance(i, pd.DataFrame):
            runs += split(i, None, None)
        else:
            runs += read_runs([i], same_log=False)
    if not runs:
        raise InputError("expected at least one run")
    return label_uniquely(runs)


def _same_log(a: Run, b: Run) -> bool:
    """Whether two runs cue the same log: same time stamps and, where both carry it, the same
    nz_g (a cue output of a simulate run's log equals the simulate run's own)."""
    if len(a.data) != len(b.data):
        return False
    ta, tb = a.data["t_s"].to_numpy(float), b.data["t_s"].to_numpy(float)
    if not np.allclose(ta, tb, rtol=0, atol=1e-9):
        return False
    if "nz_g" in a.data and "nz_g" in b.data:
        return bool(np.allclose(a.data["nz_g"].to_numpy(float), b.data["nz_g"].to_numpy(float), atol=1e-6))
    return True


def group_logs(runs: list[Run]) -> list[list[Run]]:
    """Runs grouped by the log they cue, in order of first appearance: the unit the traces of
    a figure share (one θ_true, one aircraft G trace per group)."""
    groups: list[list[Run]] = []
    for r in runs:
        home = next((g for g in groups if _same_log(g[0], r)), None)
        if home is None:
            groups.append([r])
        else:
            home.append(r)
    return groups


def nz_aircraft_g(run: Run) -> np.ndarray:
    """The aircraft's G trace of a run's flight: a simulate run's ``nz_cg_g``, else the log's
    ``nz_g``, else the simulator G (a bound read alone carries no log)."""
    if run.flight is not None and "nz_cg_g" in run.flight:
        return run.flight["nz_cg_g"].to_numpy(float)
    col = "nz_g" if "nz_g" in run.data else "g_sim_g"
    return run.data[col].to_numpy(float)


def caz_deg(run: Run) -> np.ndarray:
    """The CAZ half-width at each sample [deg]: the run's ``caz_deg`` column (every cue output
    has it), else the table its provenance records (a bound), else the paper's 5 deg."""
    if "caz_deg" in run.data:
        return run.data["caz_deg"].to_numpy(float)
    m = run.meta or {}
    table = (m.get("bound") or {}).get("caz") or (m.get("config") or {}).get("caz")
    g = run.data["g_sim_g"].to_numpy(float)
    if table and table.get("g_sim_g") and table.get("half_width_deg"):
        return np.interp(g, table["g_sim_g"], table["half_width_deg"])
    return np.full(g.size, 5.0)


def flight_label(group: list[Run]) -> str:
    """A short name of a log for legends: scenario, seed and platform where the provenance
    says, else the file's stem."""
    for r in group:
        m = r.meta or {}
        if m.get("scenario"):
            seed = f" seed {m['seed']}" if m.get("seed") is not None else ""
            plat = (m.get("platform") or {}).get("name")
            return f"{m['scenario']}{seed}" + (f" ({plat})" if plat else "")
    r = group[0]
    return Path(r.path).stem if r.path and r.path != "run" else r.label


def flight_labels(groups: list[list[Run]]) -> list[str]:
    """:func:`flight_label` of each group, made unique."""
    out: list[str] = []
    for g in groups:
        lab = flight_label(g)
        out.append(lab if lab not in out else f"{lab} #{len(out) + 1}")
    return out


@dataclass(frozen=True)
class Onset:
    """The G onset a figure zooms on: sample indices ``lo`` (first), ``hi`` (exclusive),
    ``peak`` (highest simulator G), its times [s] and which onset it is (1-based; 0 for a
    window given by time)."""

    lo: int
    hi: int
    peak: int
    t0_s: float
    t1_s: float
    number: int
    count: int


def choose_onset(
    run: Run, onset: int | None = None, t0_s: float | None = None, t1_s: float | None = None
) -> Onset | None:
    """The onset to draw: ``onset`` (1-based, of :func:`coham.metrics.find_onsets` on the
    run's simulator G), or the window ``t0_s`` to ``t1_s``, or by default the onset with the
    highest peak: the first is often a trivial 1.4 -> 1.5 G one that shows nothing. None when
    the run has no onset."""
    t = run.data["t_s"].to_numpy(float)
    g = run.data["g_sim_g"].to_numpy(float)
    found = find_onsets(t, g)
    if t0_s is not None or t1_s is not None:
        lo_t = t[0] if t0_s is None else t0_s
        hi_t = t[-1] if t1_s is None else t1_s
        if not hi_t > lo_t:
            raise InputError(f"--t0/--t1: expected t0 < t1, got {lo_t} and {hi_t} s")
        lo, hi = int(np.searchsorted(t, lo_t)), int(np.searchsorted(t, hi_t, side="right"))
        if hi - lo < 3:
            raise InputError(f"--t0/--t1: the run ({t[0]:.1f} to {t[-1]:.1f} s) has no samples there")
        return Onset(lo, hi, lo + int(np.argmax(g[lo:hi])), float(t[lo]), float(t[hi - 1]), 0, len(found))
    if not found:
        return None
    if onset is None:
        i = int(np.argmax([g[pk] for _, _, pk in found]))
    elif 1 <= onset <= len(found):
        i = onset - 1
    else:
        raise InputError(f"--onset: expected 1 to {len(found)} (the run's G onsets), got {onset}")
    lo, hi, pk = found[i]
    return Onset(lo, hi, pk, float(t[lo]), float(t[hi - 1]), i + 1, len(found))
