"""Reading and checking pilot logs; writing results atomically (temporary file, then rename)."""

from __future__ import annotations

import csv
import io
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from coham import provenance
from coham.columns import INPUT_COLUMNS as INPUT_COLUMNS
from coham.errors import InputError, OutputError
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


def read_table(path: str | Path, columns: Callable[[str], bool] | None = None) -> pd.DataFrame:
    """Read a CSV (dialect from :func:`sniff_csv`, kept in ``df.attrs["csv"]``) or Parquet file
    (by extension). ``columns``: read only the columns it keeps (a 10^7-row run's summary
    needs 7 of its 30: a fifth of the memory, and the comma CSV a run file is is then parsed
    by pyarrow's multi-threaded reader)."""
    path = Path(path)
    suffix = _suffix(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    try:
        if suffix == ".csv":
            d = sniff_csv(path)
            if columns is None:
                df = pd.read_csv(path, skipinitialspace=True, **d)
            else:
                with open(path, encoding=d["encoding"], newline="") as f:
                    header = next(csv.reader(f, delimiter=d["sep"]), [])
                keep = [c for c in header if columns(c.strip())]
                plain = d["sep"] == "," and d["decimal"] == "." and all(c == c.strip() for c in header)
                df = None
                if plain and d["encoding"].lower().replace("-", "") in ("utf8", "utf8sig", "ascii"):
                    try:
                        df = _read_numeric_columns(path, keep)
                    except pa.ArrowInvalid:
                        df = None  # a cell that is no number: pandas reads it, the check names it
                if df is None:
                    df = pd.read_csv(path, skipinitialspace=True, usecols=lambda c: columns(c.strip()), **d)
            df.attrs["csv"] = {"sep": d["sep"], "decimal": d["decimal"]}
            return df
        if columns is not None:
            names = pq.read_schema(path).names
            return pd.read_parquet(path, columns=[c for c in names if columns(c)])
        return pd.read_parquet(path)
    except (ValueError, OSError, pd.errors.ParserError, pa.ArrowException) as e:
        raise InputError(f"{path}: could not be read as {suffix[1:]}: {e}") from None


def _count_lines(path: Path) -> int:
    """Newline-ended lines in a file (a last line without a newline counts too)."""
    n, last = 0, b"\n"
    with open(path, "rb") as f:
        while block := f.read(16 << 20):
            n += block.count(b"\n")
            last = block[-1:]
    return n + (last != b"\n")


def _read_numeric_columns(path: Path, keep: list[str]) -> pd.DataFrame:
    """The ``keep`` columns of a plain comma CSV of numbers (a run file), as float64: the rows
    counted first, the columns allocated once, then filled from pyarrow's streaming reader 16
    MB at a time. The memory is the kept columns' and one block's, never the file's (a 10^7-row
    run's summary: 8 of 30 columns, 0.64 GB). Empty fields read as NaN."""
    import pyarrow.csv as pcsv

    rows = max(_count_lines(path) - 1, 0)
    cols = {c: np.empty(rows) for c in keep}
    reader = pcsv.open_csv(
        path,
        read_options=pcsv.ReadOptions(block_size=4 << 20),
        convert_options=pcsv.ConvertOptions(
            include_columns=keep, column_types={c: pa.float64() for c in keep}
        ),
    )
    at = 0
    for batch in reader:
        m = batch.num_rows
        if at + m > rows:
            raise InputError(f"{path}: more rows than lines (a quoted line break?); expected a run file")
        for c in keep:
            cols[c][at : at + m] = batch.column(c).to_numpy(zero_copy_only=False)
        at += m
    return pd.DataFrame({c: a[:at] for c, a in cols.items()}, copy=False)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def replace_into(tmp: str | Path, path: Path) -> None:
    """Give ``tmp`` the mode a newly created file would have (mkstemp makes it 0600), then
    rename it over ``path``: atomic on one file system."""
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, path)


#: Rows formatted per call of the native CSV writer (about 30 MB of text for a cue output).
CSV_CHUNK_ROWS = 100_000


def _native_columns(df: pd.DataFrame) -> list[np.ndarray] | None:
    """The frame's columns as the native writer takes them (float64, uint32, int64), or None
    when one is of another kind (text, booleans, ...: pandas writes those)."""
    if not df.columns.is_unique or df.columns.nlevels != 1:
        return None
    out = []
    for c in df.columns:
        a = df[c].to_numpy()
        if a.dtype.kind == "f":
            out.append(a.astype(np.float64, copy=False))
        elif a.dtype == np.uint32:
            out.append(a)
        elif a.dtype.kind in "iu" and a.dtype != np.uint64:
            out.append(a.astype(np.int64, copy=False))
        else:
            return None
    return out


def csv_header(names: Iterable[str]) -> str:
    """A CSV header line as pandas writes it (a name quoted only where it has to be)."""
    f = io.StringIO()
    csv.writer(f, lineterminator="\n").writerow(list(names))
    return f.getvalue()


def write_csv_chunks(
    path: str | Path,
    names: list[str],
    chunks: Iterable[list[np.ndarray]],
    meta: dict[str, Any] | None = None,
) -> Path:
    """Write a CSV of numeric columns chunk by chunk (each chunk: one array per name, equal
    lengths), as :func:`write_table` would write the whole frame (floats as ``%.10g``, NaN
    empty; atomically, with the provenance sidecar): the rows are never all in memory."""
    from coham import _core

    def write(f) -> None:
        f.write(csv_header(names).encode())
        for arrays in chunks:
            if len(arrays) != len(names):
                raise ValueError(f"a chunk of {len(arrays)} columns for {len(names)} names")
            f.write(_core.format_csv(list(arrays)))

    return _write_atomic(Path(path), write, meta)


def _write_atomic(path: Path, write: Callable[[Any], None], meta: dict[str, Any] | None) -> Path:
    """``write(binary file)`` into a temporary file beside ``path``, renamed over it; the CSV
    sidecar as :func:`write_table` does it."""
    fd, tmp = _temp_beside(path)
    side_tmp = None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        if meta is not None:
            side_fd, side_tmp = _temp_beside(sidecar(path))
            with os.fdopen(side_fd, "w") as f:
                f.write(provenance.dumps(meta))
        replace_into(tmp, path)
        if side_tmp is not None:
            try:
                replace_into(side_tmp, sidecar(path))
            except BaseException:
                sidecar(path).unlink(missing_ok=True)
                raise
        else:
            sidecar(path).unlink(missing_ok=True)
    except OSError as e:
        _unlink(tmp, side_tmp)
        raise OutputError(f"{path}: could not write it: {e.strerror or e}") from None
    except BaseException:
        _unlink(tmp, side_tmp)
        raise
    return path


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
    if suffix == ".csv" and (cols := _native_columns(df)) is not None:
        n = len(df)
        chunks = ([a[i : i + CSV_CHUNK_ROWS] for a in cols] for i in range(0, max(n, 1), CSV_CHUNK_ROWS))
        return write_csv_chunks(path, [str(c) for c in df.columns], chunks if n else iter(()), meta)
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


def read_run(
    path: str | Path, columns: Callable[[str], bool] | None = None
) -> tuple[pd.DataFrame, dict[str, Any] | None]:
    """A run file (only the ``columns`` kept, see :func:`read_table`) and its provenance record
    (None for files written without one)."""
    return read_table(path, columns), read_meta(path)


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


def as_frame(log: pd.DataFrame | Mapping[str, Any] | str | os.PathLike) -> pd.DataFrame:
    """Accept a DataFrame, a dict of equal-length arrays, or the path of a log file (.csv or
    .parquet, read as the command line reads it: :func:`read_table`)."""
    if isinstance(log, pd.DataFrame):
        return log
    if isinstance(log, str | os.PathLike):
        return read_table(log)
    if isinstance(log, Mapping):
        try:
            return pd.DataFrame({k: np.asarray(v) for k, v in log.items()}, copy=False)
        except ValueError as e:
            raise InputError(f"log: columns must have equal lengths ({e})") from None
    raise InputError(
        f"log: expected a pandas DataFrame, a dict of arrays or a file's path, got {type(log).__name__}"
    )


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
