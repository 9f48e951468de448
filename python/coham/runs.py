"""One run format for every command. A run file is one of:

- a ``coham cue`` output: the log's columns (``t_s``, ``nz_g``, ``stick_pitch_lbf``) and one
  filter's cueing columns (:func:`coham.output_columns`), provenance ``filter`` = that filter;
- a ``coham bound`` path: the same cueing columns for the acausal optimum, ``filter`` =
  ``bound-<objective>``;
- a ``coham simulate`` run: the aircraft's columns and several filters' cueing columns, each
  under its prefix (:data:`PREFIXES`: ``rm_theta_cabin_deg``, ``coham_theta_cabin_deg``...),
  provenance ``filter`` = ``simulate`` and ``filters`` = the list.

:func:`read_runs` reads any mix of them into :class:`Run` records, one per filter (a simulate
file gives one per prefix), each with the same unprefixed column names; :func:`combine` puts
runs of one log side by side again as a simulate-shaped frame (the flight's columns plus
prefixed cueing columns), which is what the figures and the report draw. Runs of different logs
are refused (their input's sha256, length or time stamps differ).
"""

from __future__ import annotations

import csv
import functools
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coham import provenance
from coham.errors import InputError
from coham.filters import PREFIXES  # each filter's column prefix in a simulate run: the registry's
from coham.io import read_run

#: A column every cueing run has (used to recognise a filter's columns).
MARKER = "theta_cabin_deg"
#: The log's columns in a cue output.
LOG_COLUMNS = ("t_s", "nz_g", "stick_pitch_lbf")


@dataclass(frozen=True)
class Run:
    """One filter's cueing of one log.

    Attributes
    ----------
    label : str
        Unique among the runs read together: the filter, with the file's stem when two runs
        share a filter.
    filter : str
        A filter's name (:data:`coham.filters.NAMES`) or ``bound-<objective>`` (or the file's
        stem for a file without provenance).
    data : DataFrame
        ``t_s``, the log's ``nz_g`` and ``stick_pitch_lbf`` where known, and the cueing columns
        without prefix.
    meta : dict or None
        The file's provenance record.
    path : str or None
        The file it came from.
    flight : DataFrame or None
        For a simulate run, the aircraft's columns (shared by its filters).
    """

    label: str
    filter: str
    data: pd.DataFrame
    meta: dict[str, Any] | None
    path: str | None
    flight: pd.DataFrame | None = None


def prefix_of(filter: str) -> str:
    """The column prefix of a filter's run in a combined frame (``bound-peak-rate`` ->
    ``bound_peak_rate``)."""
    return PREFIXES.get(filter, filter.replace("-", "_"))


def _prefixed_filters(df: pd.DataFrame) -> list[str]:
    return [f for f, p in PREFIXES.items() if f"{p}_{MARKER}" in df.columns]


def view(df: pd.DataFrame, prefix: str) -> pd.DataFrame:
    """One prefix's columns without the prefix, with ``t_s``."""
    p = f"{prefix}_"
    return df[["t_s"]].assign(**{c[len(p) :]: df[c] for c in df.columns if c.startswith(p)})


def split(df: pd.DataFrame, meta: dict[str, Any] | None, path: str | Path | None = None) -> list[Run]:
    """The filter runs in one file's table (see the module docs)."""
    where = str(path) if path is not None else "run"
    if "t_s" not in df.columns:
        raise InputError(f"{where}: missing column t_s; expected a run of `coham cue`, `bound` or `simulate`")
    filters = _prefixed_filters(df)
    if filters:
        cueing_cols = {f"{PREFIXES[f]}_" for f in filters}
        flight_cols = [c for c in df.columns if not any(c.startswith(p) for p in cueing_cols)]
        flight = df[flight_cols]
        log = pd.DataFrame({"t_s": df["t_s"]})
        if "nz_pilot_g" in df:  # the cueing's input in a simulation: Nz at the pilot's head
            log["nz_g"] = df["nz_pilot_g"]
        if "stick_pitch_lbf" in df:
            log["stick_pitch_lbf"] = df["stick_pitch_lbf"]
        return [
            Run(
                f, f, pd.concat([log, view(df, PREFIXES[f]).drop(columns="t_s")], axis=1), meta, where, flight
            )
            for f in filters
        ]
    if MARKER not in df.columns:
        raise InputError(
            f"{where}: not a cueing run (no column {MARKER}); expected the output of `coham cue`, "
            "`coham bound` or `coham simulate` (a raw log must be cued first)"
        )
    name = provenance.label(meta, path)
    return [Run(name, name, df, meta, where)]


def _same_log(runs: list[Run]) -> None:
    lengths = {len(r.data) for r in runs}
    if len(lengths) != 1:
        shown = ", ".join(f"{r.label} {len(r.data)}" for r in runs)
        raise InputError(f"runs of different logs: they have different lengths ({shown} samples)")
    t0 = runs[0].data["t_s"].to_numpy(dtype=float)
    for r in runs[1:]:
        if not np.allclose(r.data["t_s"].to_numpy(dtype=float), t0, rtol=0, atol=1e-9):
            raise InputError(
                f"runs of different logs: {r.label} ({r.path}) has other time stamps than {runs[0].label}"
            )
    digests = {
        (r.meta.get("input") or {}).get("sha256")
        for r in runs
        if r.meta and (r.meta.get("input") or {}).get("sha256")
    }
    if len(digests) > 1:
        raise InputError(
            "runs of different logs: they were made from different input files (their sha256 differ)"
        )


def label_uniquely(runs: list[Run]) -> list[Run]:
    """Runs with unique labels: a repeated filter gets its file's stem added."""
    counts: dict[str, int] = {}
    for r in runs:
        counts[r.label] = counts.get(r.label, 0) + 1
    out, seen = [], set()
    for r in runs:
        lab = r.label
        if counts[lab] > 1 and r.path is not None:
            lab = f"{lab} ({Path(r.path).stem})"
        while lab in seen:
            lab += "'"
        seen.add(lab)
        out.append(Run(lab, r.filter, r.data, r.meta, r.path, r.flight))
    return out


def _header(path: Path) -> list[str] | None:
    """The header line of a CSV run file as written (pandas renames a repeated name
    ``x.1``), or None for another format."""
    if path.suffix.lower() != ".csv" or not path.is_file():
        return None
    from coham.io import sniff_csv

    d = sniff_csv(path)
    with open(path, encoding=d["encoding"], newline="") as f:
        return [c.strip() for c in next(csv.reader(f, delimiter=d["sep"]), [])]


def check_unique(path: Path, df: pd.DataFrame | None = None) -> None:
    """A run file names each column once: a repeated header is refused naming it and both
    positions (a run written by `coham cue` has none; an edited one might). A CSV file's
    header is read as written (before any reader renames or trips over the repeat); another
    format's are ``df``'s columns."""
    header = _header(path)
    if header is None and df is None:
        return
    names = header if header is not None else [str(c) for c in df.columns]
    seen: dict[str, int] = {}
    for i, c in enumerate(names):
        if c in seen:
            raise InputError(
                f"{path}: header: column {c!r} appears twice (columns {seen[c] + 1} and {i + 1}); "
                "expected each column once, as `coham cue` writes a run"
            )
        seen[c] = i


@functools.cache
def _cueing_columns() -> frozenset[str]:
    """Every column a cueing run's filters write, ``t_s`` and ``status_flags``. Not the log's
    ``nz_g`` and ``stick_pitch_lbf``: they are the input as read, where a bad sample (NaN) is
    kept, flagged and held by the core (``nz_cued_g`` is what the core cued)."""
    from coham.cueing import output_columns
    from coham.filters import NAMES

    return frozenset(c for f in NAMES for c in output_columns(f)) | {"t_s", "status_flags"}


def check_finite(run: Run) -> None:
    """Every cueing column of a run (:func:`_cueing_columns`) holds finite numbers: a NaN (or
    an empty cell, or an infinity) is refused naming the file, the column and the row (counted from 1 over the
    data), as the log's own columns are. `coham cue` never writes one."""
    known = _cueing_columns()
    where = run.path or run.label
    for c in run.data.columns:
        if c not in known:
            continue
        raw = run.data[c]
        if not (pd.api.types.is_float_dtype(raw.dtype) or pd.api.types.is_integer_dtype(raw.dtype)):
            values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
            bad = np.flatnonzero(np.isnan(values) & raw.notna().to_numpy())
            if bad.size:
                i = int(bad[0])
                raise InputError(f"{where}: column {c} row {i + 1}: expected a number, got {raw.iloc[i]!r}")
        else:
            values = raw.to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            got = "NaN or an empty cell" if np.isnan(values[i]) else f"{values[i]}"
            raise InputError(f"{where}: column {c} row {i + 1}: expected a finite number, got {got}")


def read_runs(
    paths: Iterable[str | Path], same_log: bool = True, columns: Callable[[str], bool] | None = None
) -> list[Run]:
    """Every filter run in ``paths`` (cue outputs, bounds, simulate runs, in any mix), labelled
    uniquely; with ``same_log`` they must be runs of one log. ``columns``: read only the
    columns it keeps (:func:`coham.io.read_table`). A repeated header, and a NaN or empty cell
    in a cueing column, are refused naming the file, the column and the row."""
    runs: list[Run] = []
    for p in paths:
        check_unique(Path(p))
        df, meta = read_run(p, columns)
        check_unique(Path(p), df)
        for r in split(df, meta, p):
            check_finite(r)
            runs.append(r)
    if not runs:
        raise InputError("expected at least one run file")
    runs = label_uniquely(runs)
    if same_log and len(runs) > 1:
        _same_log(runs)
    return runs


def combine(runs: list[Run]) -> pd.DataFrame:
    """Runs of one log side by side: the flight's columns (a simulate run's, else the log's, with
    the log's ``nz_g`` standing for the aircraft's ``nz_cg_g`` and ``nz_pilot_g``), then each
    run's cueing columns under :func:`prefix_of` its filter."""
    _same_log(runs)
    flight = next((r.flight for r in runs if r.flight is not None), None)
    if flight is None:
        log = next((r.data for r in runs if "nz_g" in r.data.columns), None)
        if log is None:
            raise InputError("no run carries the log (nz_g): combine a `coham cue` output or a simulate run")
        flight = pd.DataFrame(
            {"t_s": log["t_s"], "nz_cg_g": log["nz_g"], "nz_pilot_g": log["nz_g"]}
            | ({"stick_pitch_lbf": log["stick_pitch_lbf"]} if "stick_pitch_lbf" in log else {})
        )
    parts, used = [flight.reset_index(drop=True)], set()
    for r in runs:
        prefix = prefix_of(r.filter)
        if prefix in used:
            raise InputError(f"two runs of filter {r.filter} ({r.label}): combine one run per filter")
        used.add(prefix)
        cols = [c for c in r.data.columns if c not in LOG_COLUMNS]
        parts.append(r.data[cols].add_prefix(f"{prefix}_").reset_index(drop=True))
    return pd.concat(parts, axis=1)
