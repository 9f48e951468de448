"""Reading and checking pilot logs; writing results atomically (temporary file, then rename)."""

from __future__ import annotations

import csv
import os
import re
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from coham import provenance
from coham.errors import InputError, OutputError
from coham.logs import INPUT_COLUMNS as INPUT_COLUMNS
from coham.logs import UNIFORM_RTOL as UNIFORM_RTOL
from coham.logs import prepare_log
from coham.logs import resample as resample

SUFFIXES = (".csv", ".parquet")


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"{path}: unknown file type {suffix!r}; expected .csv or .parquet")
    return suffix


#: Bytes of a CSV file :func:`sniff_csv` looks at.
SNIFF_BYTES = 64 * 1024
_DECIMAL_COMMA = re.compile(r"^[-+]?\d*,\d+(?:[eE][-+]?\d+)?$")


def sniff_csv(path: str | Path) -> dict[str, str]:
    """The dialect of a CSV file from its first :data:`SNIFF_BYTES`: ``sep`` (comma, tab or
    semicolon: the one that splits every line into the same number of fields, more than one;
    the most fields wins), ``decimal`` (a comma where the separator is not one and a field reads
    like ``1,5``) and ``encoding`` (UTF-8, with or without BOM; else Latin-1)."""
    with open(path, "rb") as f:
        raw = f.read(SNIFF_BYTES)
    try:
        text, encoding = raw.decode("utf-8-sig"), "utf-8-sig"
    except UnicodeDecodeError as e:
        if len(raw) == SNIFF_BYTES and e.start >= len(raw) - 4:  # a character cut at the end
            text, encoding = raw[: e.start].decode("utf-8-sig"), "utf-8-sig"
        else:
            text, encoding = raw.decode("latin-1"), "latin-1"
    lines = [line for line in text.splitlines() if line.strip()]
    if len(raw) == SNIFF_BYTES and len(lines) > 1:
        lines = lines[:-1]  # the last line may be cut
    best: tuple[int, str] | None = None
    for sep in (",", "\t", ";"):  # later wins a tie
        counts = {len(row) for row in csv.reader(lines[:50], delimiter=sep, skipinitialspace=True)}
        if len(counts) == 1 and (n := counts.pop()) > 1 and (best is None or n >= best[0]):
            best = (n, sep)
    sep = best[1] if best else ","
    decimal = "."
    if sep != ",":
        fields = (f.strip() for row in csv.reader(lines[1:], delimiter=sep) for f in row)
        if any(_DECIMAL_COMMA.match(f) for f in fields):
            decimal = ","
    return {"sep": sep, "decimal": decimal, "encoding": encoding}


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV (dialect from :func:`sniff_csv`, kept in ``df.attrs["csv"]``) or Parquet file
    (by extension)."""
    path = Path(path)
    suffix = _suffix(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    try:
        if suffix == ".csv":
            d = sniff_csv(path)
            df = pd.read_csv(path, skipinitialspace=True, **d)
            df.attrs["csv"] = {"sep": d["sep"], "decimal": d["decimal"]}
            return df
        return pd.read_parquet(path)
    except (ValueError, OSError, pd.errors.ParserError) as e:
        raise InputError(f"{path}: could not be read as {suffix[1:]}: {e}") from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def replace_into(tmp: str | Path, path: Path) -> None:
    """Give ``tmp`` the mode a newly created file would have (mkstemp makes it 0600), then
    rename it over ``path``: atomic on one file system."""
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, path)


def write_table(df: pd.DataFrame, path: str | Path, meta: dict[str, Any] | None = None) -> Path:
    """Write CSV or Parquet (by extension) to a temporary file beside ``path``, then rename it
    over ``path``: a failure leaves any earlier file untouched and no partial file behind.

    ``meta`` (a :mod:`coham.provenance` record) goes into the Parquet file's key-value metadata
    under ``coham``, or beside a CSV file as ``PATH.json``. The sidecar is written to its own
    temporary file first and renamed right after the table, so a failure before the table's
    rename leaves the earlier table and sidecar as they were; without ``meta`` a sidecar left
    from an earlier run is removed, so it never describes another table.
    """
    path = Path(path)
    suffix = _suffix(path)
    fd, tmp = _temp_beside(path)
    os.close(fd)
    side_tmp = None
    try:
        if suffix == ".csv":
            df.to_csv(tmp, index=False, float_format="%.10g")
        else:
            table = pa.Table.from_pandas(df, preserve_index=False)
            if meta is not None:
                kv = dict(table.schema.metadata or {})
                kv[provenance.KEY.encode()] = provenance.dumps(meta).encode()
                table = table.replace_schema_metadata(kv)
            pq.write_table(table, tmp)
        if suffix == ".csv" and meta is not None:
            side_fd, side_tmp = _temp_beside(sidecar(path))
            with os.fdopen(side_fd, "w") as f:
                f.write(provenance.dumps(meta))
        replace_into(tmp, path)
        if side_tmp is not None:
            try:
                replace_into(side_tmp, sidecar(path))
            except BaseException:
                sidecar(path).unlink(missing_ok=True)  # no sidecar rather than a wrong one
                raise
        elif suffix == ".csv":
            sidecar(path).unlink(missing_ok=True)
    except OSError as e:
        _unlink(tmp, side_tmp)
        raise OutputError(f"{path}: could not write it: {e.strerror or e}") from None
    except BaseException:
        _unlink(tmp, side_tmp)
        raise
    return path


def _unlink(*paths: str | None) -> None:
    for p in paths:
        if p is not None:
            Path(p).unlink(missing_ok=True)


def _temp_beside(path: Path) -> tuple[int, str]:
    """A temporary file in ``path``'s folder (so the final rename is atomic); errors name
    ``path``: it is a folder, its folder cannot be made or written."""
    if path.is_dir():
        raise OutputError(f"{path}: is a folder; expected a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise OutputError(f"{path}: cannot write into {path.parent}: {e.strerror or e}") from None


def sidecar(path: str | Path) -> Path:
    """The provenance sidecar of a CSV file: ``PATH.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def read_meta(path: str | Path) -> dict[str, Any] | None:
    """The provenance record of a run file, or None when it has none."""
    path = Path(path)
    try:
        if _suffix(path) == ".parquet":
            kv = pq.read_schema(path).metadata or {}
            raw = kv.get(provenance.KEY.encode())
            return provenance.loads(raw) if raw else None
        side = sidecar(path)
        return provenance.loads(side.read_text()) if side.exists() else None
    except (OSError, ValueError, pa.ArrowException) as e:
        raise InputError(f"{path}: could not read its provenance: {e}") from None


def read_run(path: str | Path) -> tuple[pd.DataFrame, dict[str, Any] | None]:
    """A run file and its provenance record (None for files written without one)."""
    return read_table(path), read_meta(path)


def write_text(text: str, path: str | Path) -> Path:
    """Write text atomically (temporary file, then rename)."""
    path = Path(path)
    fd, tmp = _temp_beside(path)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        replace_into(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"{path}: could not write it: {e.strerror or e}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def as_frame(log: pd.DataFrame | Mapping[str, Any]) -> pd.DataFrame:
    """Accept a DataFrame or a dict of equal-length arrays."""
    if isinstance(log, pd.DataFrame):
        return log
    if isinstance(log, Mapping):
        try:
            return pd.DataFrame({k: np.asarray(v) for k, v in log.items()}, copy=False)
        except ValueError as e:
            raise InputError(f"log: columns must have equal lengths ({e})") from None
    raise InputError(f"log: expected a pandas DataFrame or a dict of arrays, got {type(log).__name__}")


def check_log(df: pd.DataFrame, source: str = "log") -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Validate a log; return ``t_s`` [s], ``nz_g`` [G], ``stick_pitch_lbf`` [lbf] as float arrays
    and ``dt_s``.

    Headers are matched as :mod:`coham.logs` describes (aliases, unit suffixes), time formats
    and units converted. Rows are counted from 1 over the data (the CSV header is not a row).
    Raises :class:`InputError` naming the column and row: missing or ambiguous columns, unknown
    units, non-numeric or non-finite values, fewer than two samples, time not strictly
    increasing or not uniform (judged on the median step), nz that cannot be G; warns
    (:class:`~coham.errors.InputWarning`) where nz could be m/s^2. :func:`coham.logs.prepare_log`
    takes the options (mapping, nz units, gaps, prefilter).
    """
    p = prepare_log(df, source)
    return p.t_s, p.nz_g, p.stick_pitch_lbf, p.dt_s


def numeric_column(df: pd.DataFrame, column: str, source: str, finite: bool = True) -> np.ndarray:
    """Column ``column`` of a run as floats; a cell that is not a number (or, with ``finite``,
    not finite) is refused naming the column and its row (counted from 1 over the data)."""
    raw = df[column]
    if pd.api.types.is_float_dtype(raw.dtype) or pd.api.types.is_integer_dtype(raw.dtype):
        values = raw.to_numpy(dtype=float)
    else:
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(np.isnan(values) & raw.notna().to_numpy())
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{source}: column {column} row {i + 1}: expected a number, got {raw.iloc[i]!r}")
    if finite:
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{source}: column {column} row {i + 1}: expected a finite number, got {values[i]}"
            )
    return values
