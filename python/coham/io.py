"""Reading and checking pilot logs; writing results atomically (temporary file, then rename)."""

from __future__ import annotations

import os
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

INPUT_COLUMNS: tuple[str, ...] = ("t_s", "nz_g", "stick_pitch_lbf")
#: Relative deviation of a time step from the mean step that still counts as uniform sampling.
UNIFORM_RTOL = 1e-3
SUFFIXES = (".csv", ".parquet")


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"{path}: unknown file type {suffix!r}; expected .csv or .parquet")
    return suffix


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV or Parquet file (by extension)."""
    path = Path(path)
    suffix = _suffix(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    try:
        if suffix == ".csv":
            return pd.read_csv(path)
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


def _row_ref(t: np.ndarray, i: int) -> str:
    return f"row {i + 1} (t_s = {t[i]:g})" if i < t.size and np.isfinite(t[i]) else f"row {i + 1}"


def check_log(df: pd.DataFrame, source: str = "log") -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Validate a log; return ``t_s``, ``nz_g``, ``stick_pitch_lbf`` as float arrays and ``dt_s``.

    Rows are counted from 1 over the data (the CSV header is not a row). Raises
    :class:`InputError` naming the column and row: missing columns, non-numeric or non-finite
    values, fewer than two samples, time not strictly increasing or not uniform, and ``nz_g``
    values that look like m/s^2.
    """
    missing = [c for c in INPUT_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(
            f"{source}: missing column(s) {', '.join(missing)}; expected columns "
            f"{', '.join(INPUT_COLUMNS)} (got: {', '.join(map(str, df.columns)) or 'none'})"
        )
    if len(df) < 2:
        raise InputError(f"{source}: expected at least 2 samples, got {len(df)}")
    cols = {}
    for c in INPUT_COLUMNS:
        if pd.api.types.is_float_dtype(df[c].dtype):
            values = df[c].to_numpy(dtype=float)  # fast path: already numbers
        else:
            values = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
            bad_type = np.flatnonzero(np.isnan(values) & df[c].notna().to_numpy())
            if bad_type.size:
                i = int(bad_type[0])
                got = df[c].iloc[i]
                raise InputError(f"{source}: column {c} row {i + 1}: expected a number, got {got!r}")
        cols[c] = values
    t = cols["t_s"]
    for c in INPUT_COLUMNS:
        if np.isfinite(cols[c]).all():
            continue
        bad = np.flatnonzero(~np.isfinite(cols[c]))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                f"{source}: column {c} {_row_ref(t, i)}: expected a finite number, got {cols[c][i]} "
                f"({bad.size} such value(s) in the column)"
            )
    steps = np.diff(t)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(
            f"{source}: column t_s {_row_ref(t, i)}: time must increase strictly, "
            f"but it goes from {t[i - 1]:g} to {t[i]:g} s"
        )
    dt_s = (t[-1] - t[0]) / (t.size - 1)
    off = np.flatnonzero(np.abs(steps - dt_s) > UNIFORM_RTOL * dt_s)
    if off.size:
        i = int(off[0]) + 1
        raise InputError(
            f"{source}: column t_s {_row_ref(t, i)}: samples must be uniform, but this step is "
            f"{steps[i - 1]:.6g} s against a mean of {dt_s:.6g} s; resample the log "
            f"(CLI: --resample HZ; Python: resample_hz=HZ)"
        )
    nz = cols["nz_g"]
    median_nz = float(np.median(nz))
    if 6.0 < median_nz < 20.0:
        raise InputError(
            f"{source}: column nz_g looks like m/s^2, not G (median {median_nz:.3g}; level flight "
            f"reads 1.0 G): divide it by 9.80665"
        )
    return t, nz, cols["stick_pitch_lbf"], float(dt_s)


def resample(df: pd.DataFrame, hz: float, source: str = "log") -> pd.DataFrame:
    """Linearly interpolate the input columns onto a uniform grid at ``hz`` [Hz]."""
    if not (np.isfinite(hz) and hz > 0):
        raise InputError(f"resample: expected a rate in Hz greater than 0, got {hz}")
    missing = [c for c in INPUT_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(f"{source}: missing column(s) {', '.join(missing)}")
    t = pd.to_numeric(df["t_s"], errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise InputError(f"{source}: column t_s row {int(bad[0]) + 1}: expected a finite number")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(f"{source}: column t_s {_row_ref(t, i)}: time must increase strictly to resample")
    n = np.floor((t[-1] - t[0]) * hz + 1e-9) + 1
    check_memory(n, f"{source}: resampling to {hz:g} Hz")
    grid = t[0] + np.arange(int(n)) / hz
    out = {"t_s": grid}
    for c in INPUT_COLUMNS[1:]:
        out[c] = np.interp(grid, t, pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float))
    return pd.DataFrame(out)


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


def available_memory_bytes() -> int | None:
    """Memory the system can give this process now (Linux ``MemAvailable``), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


#: Bytes one sample costs through a cueing run: the input, every output column (float64) and
#: the copies pandas and the writers make on the way. Measured: ~200 B (2 M samples to Parquet,
#: 0.5 M to CSV, peak resident memory); twice that, for margin.
BYTES_PER_SAMPLE = 512


def check_memory(samples: float, what: str, bytes_per_sample: int = BYTES_PER_SAMPLE) -> None:
    """Refuse, before allocating, a job of ``samples`` samples that would need more than half
    the memory available now (the number is in the message), instead of being killed by the
    operating system part-way."""
    need = float(samples) * bytes_per_sample
    avail = available_memory_bytes()
    if avail is not None and need > avail / 2:
        raise InputError(
            f"{what}: {samples:,.0f} samples would need about {need / 2**30:,.1f} GiB, more than "
            f"half of the {avail / 2**30:,.1f} GiB available; use a shorter run or a lower rate"
        )
