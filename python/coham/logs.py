"""Real facility logs: which header is which column, in which unit, with which time format;
gaps; an optional Nz prefilter. :func:`prepare_log` turns any accepted log into the three
canonical arrays the core cues (``t_s`` [s], ``nz_g`` [G], ``stick_pitch_lbf`` [lbf]).

Headers (docs/guide.md, "Input logs"):

- matched case-insensitively, ignoring surrounding spaces and quotes, with an optional unit
  suffix in brackets or parentheses: ``time [ms]``, ``Nz (m/s^2)``, ``stick [N]``;
- aliases (:data:`ALIASES`): ``t``, ``time`` for ``t_s``; ``nz``, ``n_z``, ``load factor`` for
  ``nz_g``; ``stick``, ``fstick``, ``stick force`` for ``stick_pitch_lbf`` (spaces, ``_`` and
  ``-`` count alike);
- any other header through a mapping ``{"nz_g": "Nz pilot"}`` (CLI ``--map``, config
  ``[columns]``); a mapped header may carry the unit: ``"Nz pilot [m/s^2]"``.

Two headers matching one column are refused, naming both; so is a unit not in :data:`UNITS`.
Nothing is guessed silently: unit-less integer time, nz that cannot be G, steps outside the
core's range are refused with what to say instead.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from coham.columns import INPUT_COLUMNS, check_names
from coham.config import columns_of
from coham.errors import InputError, InputWarning, did_you_mean
from coham.memory import check_memory

#: Standard gravity [m/s^2].
G0_M_S2 = 9.80665
#: One pound-force [N].
LBF_N = 4.4482216152605
#: Relative deviation of a time step from the median step that still counts as uniform sampling
#: (the one uniform-time rule: :func:`step_tolerance_s`).
UNIFORM_RTOL = 1e-3
#: The core's sample-time range [s].
DT_RANGE_S = (1e-5, 1.0)

#: Header names (besides the canonical one) each column is recognised by, compared after
#: lower-casing and counting spaces, ``_`` and ``-`` alike.
ALIASES: dict[str, tuple[str, ...]] = {
    "t_s": ("t", "time"),
    "nz_g": ("nz", "n_z", "load factor"),
    "stick_pitch_lbf": ("stick", "fstick", "stick force"),
}
#: Accepted unit suffixes per column (case-insensitive) and the factor to the canonical unit.
#: Facility spellings are aliases: ``sec``, ``secs``, ``second(s)``, ``msec`` for time; ``lb``,
#: ``lbs`` for stick force (a stick force in pounds is pound-force); ``1`` and ``-`` for nz: a
#: load factor is the ratio of the specific force to g, so a dimensionless nz column reads in G
#: (n = 1 is level flight). ``1`` and ``-`` are refused for time and stick force, which are not
#: dimensionless (:data:`DIMENSIONLESS`).
UNITS: dict[str, dict[str, float]] = {
    "t_s": {
        "s": 1.0,
        "sec": 1.0,
        "secs": 1.0,
        "second": 1.0,
        "seconds": 1.0,
        "ms": 1e-3,
        "msec": 1e-3,
        "us": 1e-6,
        "µs": 1e-6,
        "μs": 1e-6,
        "ns": 1e-9,
        "min": 60.0,
    },
    "nz_g": {"g": 1.0, "1": 1.0, "-": 1.0, "m/s^2": 1 / G0_M_S2, "m/s2": 1 / G0_M_S2, "m/s²": 1 / G0_M_S2},
    "stick_pitch_lbf": {"lbf": 1.0, "lb": 1.0, "lbs": 1.0, "n": 1 / LBF_N, "dan": 10 / LBF_N},
}
#: Units that say "dimensionless" (accepted for nz only, as G).
DIMENSIONLESS: frozenset[str] = frozenset({"1", "-"})
_WHAT = {"t_s": "a time", "stick_pitch_lbf": "a force"}
#: The unit a canonical name carries.
_NAME_UNIT = {"t_s": "s", "nz_g": "g", "stick_pitch_lbf": "lbf"}
NZ_UNITS: tuple[str, ...] = ("g", "m/s2")
GAPS: tuple[str, ...] = ("refuse", "bridge")

_SUFFIX = re.compile(r"^(?P<name>.*?)\s*[\[(]\s*(?P<unit>[^\[\]()]*?)\s*[\])]$")


def _clean(header: Any) -> str:
    """A header without BOM, surrounding spaces and quotes."""
    return str(header).replace("\ufeff", "").strip().strip("\"'").strip()


def _key(name: str) -> str:
    return re.sub(r"[\s_\-]+", "_", name.strip().lower())


def split_header(header: Any) -> tuple[str, str | None]:
    """``"Nz [m/s^2]"`` -> ``("Nz", "m/s^2")``; ``"time"`` -> ``("time", None)``."""
    h = _clean(header)
    m = _SUFFIX.match(h)
    if m and m.group("name"):
        return m.group("name").strip().strip("\"'"), m.group("unit")
    return h, None


def _unit_key(unit: str) -> str:
    return unit.strip().replace(" ", "").lower()


def _factor(col: str, unit: str, label: str, source: str) -> float:
    f = UNITS[col].get(_unit_key(unit))
    if f is None and _unit_key(unit) in DIMENSIONLESS:
        raise InputError(
            f"{source}: column {label}: unit {unit!r} says dimensionless, but {col} is "
            f"{_WHAT[col]}; expected one of {', '.join(k for k in UNITS[col] if k != 'μs')}"
        )
    if f is None:
        raise InputError(
            f"{source}: column {label}: unknown unit {unit!r}; expected one of "
            f"{', '.join(k for k in UNITS[col] if k != 'μs')}"
        )
    return f


@dataclass(frozen=True)
class Match:
    """Where a canonical column comes from: the header and the unit it states (None: none)."""

    header: Any
    unit: str | None
    via: str  # "name", "alias" or "map"


def parse_map(pairs: Iterable[str], where: str = "--map") -> dict[str, str]:
    """``["nz_g=Nz pilot", ...]`` (CLI ``--map``) -> ``{"nz_g": "Nz pilot"}``."""
    out: dict[str, str] = {}
    for p in pairs:
        name, sep, header = p.partition("=")
        if not sep or not name.strip() or not _clean(header):
            raise InputError(f'{where}: expected CANONICAL="HEADER", e.g. nz_g="Nz pilot"; got {p!r}')
        out[name.strip()] = _clean(header)
    check_names(out, where)
    return out


def _label(m: Match, col: str) -> str:
    return col if str(m.header) == col else f"{col} ({str(m.header)!r})"


def match_columns(
    headers: Iterable[Any], columns: Mapping[str, str] | None = None, source: str = "log"
) -> dict[str, Match]:
    """Which header holds each canonical column (see the module docs)."""
    headers = list(headers)
    columns = dict(columns or {})
    check_names(columns, f"{source}: column mapping")
    got = ", ".join(repr(str(h)) for h in headers) or "none"
    out: dict[str, Match] = {}
    for col, want in columns.items():
        hits = [h for h in headers if _clean(h).casefold() == _clean(want).casefold()]
        if len(hits) > 1:  # headers differing only in case: the exact one, else ambiguous
            hits = [h for h in hits if _clean(h) == _clean(want)]
            if len(hits) != 1:
                raise InputError(
                    f"{source}: column mapping {col}={want!r}: more than one column matches it "
                    f"apart from case (columns: {got}); write the header exactly"
                )
        if hits:
            out[col] = Match(hits[0], split_header(hits[0])[1], "map")
            continue
        name, unit = split_header(want)
        hits = [h for h in headers if unit is not None and _clean(h).casefold() == name.casefold()]
        if hits:
            out[col] = Match(hits[0], unit, "map")
            continue
        # A mapping without the unit the header states (nz_g="Nz pilot" for "Nz pilot [m/s^2]"):
        # the one header of that name, read in its own unit.
        named = [h for h in headers if unit is None and split_header(h)[0].casefold() == name.casefold()]
        if len(named) == 1:
            out[col] = Match(named[0], split_header(named[0])[1], "map")
            continue
        if len(named) > 1:
            raise InputError(
                f"{source}: column mapping {col}={want!r}: {' and '.join(repr(str(h)) for h in named[:2])} "
                "both match it apart from the unit; write the header with its unit"
            )
        hint = did_you_mean(want, [_clean(h) for h in headers])
        raise InputError(f"{source}: column mapping {col}={want!r}: no such column{hint} (columns: {got})")
    taken: dict[Any, str] = {}
    for col, m in out.items():
        if m.header in taken:
            raise InputError(
                f"{source}: column mapping: {taken[m.header]} and {col} both name {str(m.header)!r}"
            )
        taken[m.header] = col
    for col in INPUT_COLUMNS:
        if col in out:
            continue
        names = {_key(a): "alias" for a in ALIASES[col]} | {col: "name"}
        hits = [h for h in headers if h not in taken and _key(split_header(h)[0]) in names]
        if len(hits) > 1:
            raise InputError(
                f"{source}: columns {' and '.join(repr(str(h)) for h in hits[:2])} both match {col}; "
                f'choose one with --map {col}="HEADER" (config: [columns] {col} = "HEADER"; '
                f"Python: columns={{{col!r}: HEADER}})"
            )
        if hits:
            name, unit = split_header(hits[0])
            out[col] = Match(hits[0], unit, names[_key(name)])
    missing = [c for c in INPUT_COLUMNS if c not in out]
    if missing:
        aliases = "; ".join(f"{c}: {', '.join(ALIASES[c])}" for c in INPUT_COLUMNS)
        raise InputError(
            f"{source}: missing column(s) {', '.join(missing)}; expected columns "
            f"{', '.join(INPUT_COLUMNS)} (got: {got}), or their aliases ({aliases}), with an "
            f'optional unit suffix such as "time [ms]"; name any other header with '
            f'--map {missing[0]}="HEADER" (config: [columns])'
        )
    return {c: out[c] for c in INPUT_COLUMNS}


def _numbers(s: pd.Series, label: str, source: str, what: str = "a number") -> np.ndarray:
    if pd.api.types.is_float_dtype(s.dtype):
        return s.to_numpy(dtype=float)  # fast path: already numbers
    if pd.api.types.is_bool_dtype(s.dtype):
        raise InputError(f"{source}: column {label}: expected numbers, got booleans")
    values = pd.to_numeric(s, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(np.isnan(values) & s.notna().to_numpy())
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{source}: column {label} row {i + 1}: expected {what}, got {s.iloc[i]!r}")
    return values


def _seconds_since_first(d: pd.Series, label: str, source: str) -> np.ndarray:
    bad = np.flatnonzero(d.isna().to_numpy())
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{source}: column {label} row {i + 1}: expected a time, got {d.iloc[i]!r}")
    return ((d - d.iloc[0]) / pd.Timedelta(1, "s")).to_numpy(dtype=float)


def _median_step(t: np.ndarray) -> float:
    steps = np.diff(t[np.isfinite(t)])
    return float(np.median(steps)) if steps.size else float("nan")


def _time(s: pd.Series, m: Match, source: str) -> tuple[np.ndarray, str, str]:
    """Time in seconds, the format it was read as and the unit applied."""
    label = _label(m, "t_s")
    if pd.api.types.is_datetime64_any_dtype(s.dtype):
        return _seconds_since_first(s, label, source), "datetime", "s"
    if pd.api.types.is_timedelta64_dtype(s.dtype):
        return _seconds_since_first(s, label, source), "timedelta", "s"
    if not (pd.api.types.is_numeric_dtype(s.dtype) or pd.api.types.is_bool_dtype(s.dtype)):
        numeric = pd.to_numeric(s, errors="coerce")
        given = s.notna().to_numpy()
        bad = numeric.isna().to_numpy() & given
        if bad.any():  # not all numbers: date-times or durations?
            tries = [("number", bad)]
            for fmt, parse in (
                ("iso-8601", lambda x: pd.to_datetime(x, format="ISO8601", errors="coerce")),
                ("duration", lambda x: pd.to_timedelta(x, errors="coerce")),
            ):
                try:
                    d = parse(s)
                except (ValueError, TypeError, OverflowError):
                    continue
                failed = d.isna().to_numpy() & given
                if not failed.any():
                    return _seconds_since_first(d, label, source), fmt, "s"
                tries.append((fmt, failed))
            # The first row no format reads, else the first row the best-fitting format misses.
            none = np.logical_and.reduce([f for _, f in tries])
            best = min(tries, key=lambda x: int(x[1].sum()))
            i = int(np.flatnonzero(none if none.any() else best[1])[0])
            what = "a number, an ISO-8601 date-time or a duration"
            if not none.any():
                what = {"number": "a number", "iso-8601": "an ISO-8601 date-time", "duration": "a duration"}
                what = f"{what[best[0]]} like most rows"
            raise InputError(f"{source}: column {label} row {i + 1}: expected {what}, got {s.iloc[i]!r}")
        s = numeric
    integer = pd.api.types.is_integer_dtype(s.dtype)
    values = _numbers(s, label, source)
    if m.unit is None and integer and _median_step(values) >= 1:
        raise InputError(
            f"{source}: column {label} holds integers stepping by {_median_step(values):g} with "
            f"no unit: milliseconds? Say the unit in the header (e.g. 'time [ms]') or the mapping "
            f'(--map t_s="{_clean(m.header)} [ms]"; Python: columns={{"t_s": "{_clean(m.header)} [ms]"}})'
        )
    unit = m.unit if m.unit is not None else "s"
    fmt = "integer" if integer else "number"
    return values * _factor("t_s", unit, label, source), fmt, unit


def _check_name_unit(col: str, m: Match, source: str) -> None:
    name, unit = split_header(m.header)
    f = None if unit is None or _key(name) != col else UNITS[col].get(_unit_key(unit))
    if f is not None and f != 1.0:
        raise InputError(
            f"{source}: column {str(m.header)!r} names two units ({_NAME_UNIT[col]} in its name, "
            f'{unit} in brackets); rename it or map it with --map {col}="HEADER"'
        )


def _nz_units(nz_units: str | None) -> str | None:
    if nz_units is None or nz_units == "auto":
        return None
    key = _unit_key(nz_units)
    if key == "g":
        return "g"
    if key in ("m/s2", "m/s^2", "m/s²"):
        return "m/s2"
    raise InputError(f"nz units: expected one of {', '.join(NZ_UNITS)}, got {nz_units!r}")


def _check_nz_plausible(nz: np.ndarray, label: str, source: str) -> None:
    """Unit not stated: a median of 6-20 may be m/s^2, or a sustained high-G log. Refused only
    when it cannot be G (99th percentile above 15 G); otherwise a warning."""
    finite = nz[np.isfinite(nz)]
    if not finite.size:
        return
    med = float(np.median(finite))
    if not 6.0 < med < 20.0:
        return
    p99 = float(np.percentile(finite, 99))
    hint = (
        "--nz-units m/s2 divides it by 9.80665 (Python: nz_units='m/s2'; or a unit in the header: "
        "'nz [m/s^2]')"
    )
    if p99 > 15.0:
        raise InputError(
            f"{source}: column {label} looks like m/s^2, not G (median {med:.3g}, 99th percentile "
            f"{p99:.3g}: no G log reads that; level flight reads 1.0 G): {hint}"
        )
    warnings.warn(
        f"{source}: column {label}: median {med:.3g} reads as a sustained {med:.3g} G; if it is "
        f"m/s^2, {hint}; --nz-units g silences this warning",
        InputWarning,
        stacklevel=3,
    )


@dataclass
class NormalizedLog:
    """A log in canonical units with its row order kept (no check of the sampling yet)."""

    arrays: dict[str, np.ndarray]
    labels: dict[str, str]
    options: dict[str, Any]


def normalize(
    df: pd.DataFrame,
    columns: Mapping[str, str] | None = None,
    nz_units: str | None = None,
    source: str = "log",
) -> NormalizedLog:
    """Match the headers, read the time format and convert every column to its canonical unit.

    ``nz_units`` (``"g"`` or ``"m/s2"``) says what a unit-less nz column holds; without it (and
    without a unit in the header) an nz median between 6 and 20 warns, or is refused where it
    cannot be G.
    """
    matches = match_columns(df.columns, columns, source)
    nz_as = _nz_units(nz_units)
    labels = {c: _label(m, c) for c, m in matches.items()}
    for c, m in matches.items():
        _check_name_unit(c, m, source)
    t, time_format, t_unit = _time(df[matches["t_s"].header].reset_index(drop=True), matches["t_s"], source)
    units = {"t_s": t_unit}
    out = {"t_s": t}
    for c in INPUT_COLUMNS[1:]:
        m = matches[c]
        values = _numbers(df[m.header].reset_index(drop=True), labels[c], source)
        unit = m.unit
        if c == "nz_g" and nz_as is not None:
            if unit is not None and _factor(c, unit, labels[c], source) != UNITS[c][nz_as]:
                raise InputError(
                    f"{source}: column {labels[c]} states {unit}, but nz units {nz_as} were given"
                )
            unit = unit or nz_as
        if c == "nz_g" and unit is None:
            _check_nz_plausible(values, labels[c], source)
        unit = unit if unit is not None else _NAME_UNIT[c]
        f = _factor(c, unit, labels[c], source)
        out[c] = values * f if f != 1.0 else values
        units[c] = unit
    # Integer time (e.g. ms) rounds each stamp to its unit: a 60 Hz log in ms steps by 16 and
    # 17 ms. Such steps are uniform within one unit (check_arrays).
    resolution_s = _factor("t_s", t_unit, labels["t_s"], source) if time_format == "integer" else 0.0
    options = {
        "columns": {c: str(m.header) for c, m in matches.items()},
        "mapping": dict(columns) if columns else None,
        "units": units,
        "time_format": time_format,
        "time_resolution_s": resolution_s,
        "nz_units": nz_as or "auto",
    }
    if df.attrs.get("csv"):
        options["csv"] = dict(df.attrs["csv"])
    return NormalizedLog(out, labels, options)


def _row_ref(t: np.ndarray, i: int) -> str:
    return f"row {i + 1} (t_s = {t[i]:g})" if i < t.size and np.isfinite(t[i]) else f"row {i + 1}"


@dataclass
class CheckedLog:
    """Three uniform float arrays ready for the core, and what was done to get them."""

    t_s: np.ndarray
    nz_g: np.ndarray
    stick_pitch_lbf: np.ndarray
    dt_s: float
    #: True where a sample was inserted by ``gaps="bridge"`` (nz and stick NaN there).
    bridged: np.ndarray
    #: nz before the prefilter (None without one).
    nz_raw_g: np.ndarray | None
    options: dict[str, Any]


def step_tolerance_s(median_step_s: float, resolution_s: float = 0.0) -> float:
    """The uniform-time rule's tolerance [s]: a time step counts as uniform when it differs from
    the median step by at most ``UNIFORM_RTOL`` (1e-3, i.e. 0.1 %) of the median step, or, for
    time stamps of a coarse resolution (``resolution_s``: integer milliseconds make a 60 Hz log
    step by 16 and 17 ms), by at most one unit of it, whichever is larger. A step exactly at
    the tolerance is uniform. Every reader of a log or a run judges its time by this rule
    (:func:`uniform_dt_s`, :func:`check_arrays`)."""
    # The resolution's own rounding (a stamp is off by up to half a unit, a step by one).
    return max(UNIFORM_RTOL * median_step_s, resolution_s * (1 + 1e-9))


def off_steps(steps: np.ndarray, median_step_s: float, tolerance_s: float) -> np.ndarray:
    """Where a step breaks the uniform-time rule (further than ``tolerance_s`` from the median
    step, or not a number)."""
    return ~(np.abs(steps - median_step_s) <= tolerance_s)


def _refuse_non_uniform(
    t: np.ndarray, i: int, median_step_s: float, source: str, label: str, hint: str = ""
) -> InputError:
    """The error of a non-uniform step into row ``i`` (0-based), naming the row."""
    return InputError(
        f"{source}: column {label} {_row_ref(t, i)}: samples must be uniform, but the step to "
        f"this row is {t[i] - t[i - 1]:.6g} s against a median step of {median_step_s:.6g} s{hint}; "
        f"resample the log (CLI: --resample HZ; Python: resample_hz=HZ)"
    )


def uniform_dt_s(t_s: np.ndarray, source: str = "log", label: str = "t_s") -> float:
    """The sample time of a uniformly sampled ``t_s`` (the mean step); refused, naming the
    first row whose step breaks the uniform-time rule (:func:`step_tolerance_s`). The one rule
    for a run's time, wherever a run is read (the bound, perception, summaries)."""
    t = np.asarray(t_s, dtype=float)
    if t.size < 2:
        raise InputError(f"{source}: column {label}: expected at least 2 samples, got {t.size}")
    steps = np.diff(t)
    med = float(np.median(steps))
    if not (med > 0 and np.isfinite(med)):
        raise InputError(f"{source}: column {label}: time must increase strictly")
    off = np.flatnonzero(off_steps(steps, med, step_tolerance_s(med)))
    if off.size:
        raise _refuse_non_uniform(t, int(off[0]) + 1, med, source, label)
    return float((t[-1] - t[0]) / (t.size - 1))


def check_arrays(
    t: np.ndarray,
    nz: np.ndarray,
    stick: np.ndarray,
    source: str = "log",
    labels: Mapping[str, str] | None = None,
    gaps: str = "refuse",
    time_resolution_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """Validate the canonical arrays; return them (bridged), ``dt_s`` and the bridged mask.

    Uniform sampling is judged by the uniform-time rule (:func:`step_tolerance_s`) on the median
    step, with the time stamps' resolution ``time_resolution_s``; ``dt_s`` is the mean step. The
    error names the first row whose step differs. With ``gaps="bridge"`` a step that is a whole
    multiple of the median is filled with samples whose nz and stick are NaN, so the core holds
    the last valid input and flags them.
    """
    if gaps not in GAPS:
        raise InputError(f"gaps: expected one of {', '.join(GAPS)}, got {gaps!r}")
    labels = dict(labels or {})
    if t.size < 2:
        raise InputError(f"{source}: expected at least 2 samples, got {t.size}")
    cols = {"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick}
    for c, values in cols.items():
        if np.isfinite(values).all():
            continue
        bad = np.flatnonzero(~np.isfinite(values))
        i = int(bad[0])
        raise InputError(
            f"{source}: column {labels.get(c, c)} {_row_ref(t, i)}: expected a finite number, got "
            f"{values[i]} ({bad.size} such value(s) in the column)"
        )
    lt = labels.get("t_s", "t_s")
    steps = np.diff(t)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(
            f"{source}: column {lt} {_row_ref(t, i)}: time must increase strictly, "
            f"but it goes from {t[i - 1]:g} to {t[i]:g} s"
        )
    med = float(np.median(steps))
    lo, hi = DT_RANGE_S
    if not lo <= med <= hi:
        raise InputError(
            f"{source}: column {lt}: the median step is {med:.6g} s, outside the cueing's range "
            f"[{lo:g}, {hi:g}] s: is the time unit right? State it in the header (e.g. 'time [ms]') "
            f'or the mapping (--map t_s="HEADER [ms]"), or resample (--resample HZ)'
        )
    tol = step_tolerance_s(med, time_resolution_s)
    off = off_steps(steps, med, tol)  # the values are finite (checked above)
    any_off = bool(off.any())
    k = np.rint(steps / med) if any_off else np.ones_like(steps)
    whole = (k >= 2) & (np.abs(steps - k * med) <= tol)
    bad = off & ~whole if gaps == "bridge" else off
    if any_off and bad.any():
        i = int(np.flatnonzero(bad)[0]) + 1
        gap = (
            f" ({int(k[i - 1]) - 1} missing sample(s): --gaps bridge fills them, Python: gaps='bridge')"
            if whole[i - 1]
            else ""
        )
        raise _refuse_non_uniform(t, i, med, source, lt, gap)
    bridged = np.zeros(t.size, dtype=bool)
    if gaps == "bridge" and any_off:
        counts = np.where(off, k, 1).astype(np.int64)  # samples each step becomes
        n = int(counts.sum()) + 1
        pos = np.concatenate(([0], np.cumsum(counts)))  # where each original sample lands
        new_t = np.empty(n)
        new_t[pos] = t
        for j in np.flatnonzero(off):
            kk = int(counts[j])
            new_t[pos[j] + 1 : pos[j + 1]] = t[j] + np.arange(1, kk) * (steps[j] / kk)
        keep = np.zeros(n, dtype=bool)
        keep[pos] = True
        bridged = ~keep
        new_nz = np.full(n, np.nan)
        new_stick = np.full(n, np.nan)
        new_nz[pos], new_stick[pos] = nz, stick
        t, nz, stick = new_t, new_nz, new_stick
    dt_s = (t[-1] - t[0]) / (t.size - 1)
    new_steps = np.diff(t)
    if off_steps(new_steps, float(np.median(new_steps)), step_tolerance_s(med)).any():
        # Uniform only within the stamps' resolution (integer ms at 60 Hz): the cueing runs on
        # the uniform grid, and so does every file it writes.
        t = t[0] + np.arange(t.size) * dt_s
    return t, nz, stick, float(dt_s), bridged


def prefilter_nz(nz: np.ndarray, dt_s: float, hz: float, source: str = "log") -> np.ndarray:
    """Causal second-order Butterworth low-pass of nz at ``hz`` [Hz], started settled on the
    first sample (no start-up transient). NaN samples (bridged gaps) stay NaN; the filter runs
    through them on the last valid value."""
    from scipy import signal

    fs = 1.0 / dt_s
    if not (np.isfinite(hz) and 0 < hz < fs / 2):
        raise InputError(
            f"{source}: nz prefilter: expected a cut-off in Hz above 0 and below half the sample "
            f"rate ({fs / 2:g} Hz), got {hz}"
        )
    b, a = signal.butter(2, hz, fs=fs)
    held = pd.Series(nz).ffill().to_numpy(dtype=float)
    y, _ = signal.lfilter(b, a, held, zi=signal.lfilter_zi(b, a) * held[0])
    y[np.isnan(nz)] = np.nan
    return y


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


def prepare_log(
    df: pd.DataFrame,
    source: str = "log",
    columns: Mapping[str, str] | None = None,
    nz_units: str | None = None,
    gaps: str = "refuse",
    nz_prefilter_hz: float | None = None,
    resample_hz: float | None = None,
) -> CheckedLog:
    """Everything between a table as read and the core: :func:`normalize`, then
    ``resample_hz`` (optional), :func:`check_arrays` with ``gaps``, then the optional
    :func:`prefilter_nz`. ``options`` records what was done (the run's provenance keeps it as
    ``input_options``)."""
    if gaps not in GAPS:
        raise InputError(f"gaps: expected one of {', '.join(GAPS)}, got {gaps!r}")
    n = normalize(df, columns, nz_units, source)
    arrays, labels = n.arrays, n.labels
    if resample_hz is not None:
        grid = resample(pd.DataFrame(arrays), resample_hz, source)
        arrays = {c: grid[c].to_numpy(dtype=float) for c in INPUT_COLUMNS}
        labels = {}  # rows and values are the grid's now
    t, nz, stick, dt_s, bridged = check_arrays(
        arrays["t_s"],
        arrays["nz_g"],
        arrays["stick_pitch_lbf"],
        source,
        labels,
        gaps,
        0.0 if resample_hz is not None else float(n.options.get("time_resolution_s", 0.0)),
    )
    raw = None
    if nz_prefilter_hz is not None:
        raw = nz
        nz = prefilter_nz(nz, dt_s, float(nz_prefilter_hz), source)
    options = {
        **n.options,
        "resample_hz": resample_hz,
        "gaps": gaps,
        "bridged_samples": int(bridged.sum()),
        "nz_prefilter_hz": None if nz_prefilter_hz is None else float(nz_prefilter_hz),
    }
    if nz_prefilter_hz is not None:
        options["nz_prefilter"] = "Butterworth low-pass, order 2, causal, started settled on the first sample"
    return CheckedLog(t, nz, stick, dt_s, bridged, raw, options)


def column_mapping(pairs: Iterable[str] | None, config: Any = None) -> dict[str, str] | None:
    """The mapping a command runs with: a TOML file's ``[columns]`` with the CLI's ``--map``
    pairs over it (None when neither names a column)."""
    cols = columns_of(config) if config is not None else {}
    cols.update(parse_map(pairs or []))
    return cols or None
