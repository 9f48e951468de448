"""Which run files may be attached to a round: a cueing run (``coham cue`` or ``coham
simulate`` output) of the round's own condition.

The objective measures read the attached file as the run of that condition, so a Rocket Man
run attached to a COHAM round, or a raw pilot log, would silently spoil them. The file's
provenance (:func:`coham.io.read_meta`) names its filter; a file without provenance is
accepted only if it has the cueing columns, and then its filter cannot be checked.
"""

from __future__ import annotations

from pathlib import Path

from coham.errors import InputError
from coham.experiment.errors import ExperimentError
from coham.filters import CONDITION_FILTER

#: The filter that cues each condition (``coham cue --filter``): the registry's conditions.
FILTER_OF: dict[str, str] = CONDITION_FILTER
#: Columns the objective measures read: the aircraft's G and the cabin's angle and rate (in a
#: ``coham simulate`` run prefixed by the condition, ``rm_theta_cabin_deg``).
G_COLUMNS = ("nz_cg_g", "nz_g")
CABIN_COLUMNS = ("theta_cabin_deg", "cabin_rate_deg_s")


def _columns(path: Path) -> list[str]:
    """The column names of a CSV or Parquet file, without reading its rows."""
    from coham.io import _suffix

    suffix = _suffix(path)
    try:
        if suffix == ".parquet":
            import pyarrow.parquet as pq

            return list(pq.read_schema(path).names)
        import pandas as pd

        return [str(c) for c in pd.read_csv(path, nrows=0).columns]
    except (ValueError, OSError) as e:  # pandas' and pyarrow's read errors derive from these
        raise InputError(f"{path}: could not be read as {suffix[1:]}: {e}") from None


def _filter_mismatch(path: Path, meta: dict, condition: str) -> str | None:
    """Why the provenance does not fit the condition, or None when it does."""
    want = FILTER_OF[condition]
    made_by = meta.get("filter")
    if made_by == "simulate":
        filters = [str(f) for f in (meta.get("filters") or FILTER_OF.values())]
        if want not in filters:
            return f"a simulation cued with {', '.join(filters)}, not with {want}"
        return None
    if made_by != want:
        return f"a run of filter {made_by!r}, not {want!r}"
    return None


def check_run(path: Path, condition: str) -> str:
    """Refuse ``path`` unless it is a cueing run of ``condition`` (the filter the registry's
    condition names: ``rm``: rocketman, ``coham``: coham). Returns a note for the user ("" when
    fully checked)."""
    from coham.io import read_meta

    if condition not in FILTER_OF:
        raise ExperimentError(
            f"a {condition} round takes no cueing run; only {' and '.join(FILTER_OF)} rounds do", "round"
        )
    if not path.is_file():
        raise ExperimentError(f"{path}: no such file")
    meta = read_meta(path)
    if meta is not None:
        why = _filter_mismatch(path, meta, condition)
        if why:
            raise ExperimentError(
                f"{path}: {why}, but the round's condition is {condition} (filter {FILTER_OF[condition]}); "
                "attach the run of that filter"
            )
    cols = set(_columns(path))
    cabin = [c for c in CABIN_COLUMNS if c not in cols and f"{condition}_{c}" not in cols]
    g = [] if cols & set(G_COLUMNS) else [" or ".join(G_COLUMNS)]
    if cabin or g:
        what = "has no coham provenance and " if meta is None else ""
        raise ExperimentError(
            f"{path}: not a cueing run: it {what}lacks the column(s) {', '.join(g + cabin)} "
            f"(it has {', '.join(sorted(cols)[:8])}{', ...' if len(cols) > 8 else ''}); "
            "attach the output of `coham cue` or `coham simulate`"
        )
    if meta is None:
        return f"{path} has no provenance: its filter could not be checked against {condition}"
    return ""
