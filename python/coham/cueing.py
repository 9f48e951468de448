"""Offline and streaming cueing: a log of stick and Nz in, cabin and centrifuge commands out.

The per-sample loop runs in the Rust core (``coham._core``); this module checks the input,
converts units at the edge (rad -> deg) and names the columns.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from coham import _core
from coham.config import CueConfig, default_config, merge
from coham.errors import ConfigError
from coham.io import as_frame
from coham.logs import CheckedLog, prepare_log

#: Every output column in order (the core's column table; each filter produces a subset:
#: :func:`output_columns`). The core converts rad to deg in its loop.
OUTPUT_COLUMNS: tuple[str, ...] = tuple(_core.OUTPUT_COLUMNS)
#: Flag bit names, bit 0 first (``status_flags`` column).
FLAG_NAMES: tuple[str, ...] = tuple(_core.FLAG_NAMES)
#: ``status_flags`` bit of a time stamp that did not advance by the sample time
#: (:meth:`Cueing.step` with ``t_s``).
TIME_FAULT: int = _core.TIME_FAULT


def output_columns(filter: str) -> tuple[str, ...]:
    """The output columns ``filter`` produces, in file order (without inputs and ``status_flags``)."""
    try:
        return tuple(_core.output_columns(filter))
    except ValueError as e:
        raise ConfigError(str(e)) from None


def resolve_config(
    filter: str | None = None,
    platform: str = "desdemona",
    config: CueConfig | Mapping[str, Any] | None = None,
) -> CueConfig:
    """The configuration a call means: ``config`` (or the platform's defaults) running ``filter``."""
    if config is None:
        cfg = default_config(platform, filter or "coham")
    elif isinstance(config, CueConfig):
        cfg = config
    elif isinstance(config, Mapping):
        cfg = merge(default_config(platform, filter or "coham"), dict(config))
    else:
        raise ConfigError(f"config: expected a CueConfig or dict, got {type(config).__name__}")
    return cfg.with_filter(filter) if filter is not None else cfg


def _checked(
    log: Any,
    source: str,
    columns: Mapping[str, str] | None,
    nz_units: str | None,
    gaps: str,
    nz_prefilter_hz: float | None,
    resample_hz: float | None,
) -> CheckedLog:
    """The log checked as :func:`coham.logs.prepare_log` checks it (a file's path read as the
    command line reads it, and named in errors), for :func:`cue`, :func:`cue_chunks` and
    :func:`cue_batch` alike."""
    if isinstance(log, str | os.PathLike) and source == "log":
        source = str(log)
    return prepare_log(
        as_frame(log),
        source=source,
        columns=columns,
        nz_units=nz_units,
        gaps=gaps,
        nz_prefilter_hz=nz_prefilter_hz,
        resample_hz=resample_hz,
    )


def cue(
    log: pd.DataFrame | Mapping[str, Any] | str | os.PathLike,
    filter: str | None = None,
    platform: str = "desdemona",
    config: CueConfig | Mapping[str, Any] | None = None,
    resample_hz: float | None = None,
    columns: Mapping[str, str] | None = None,
    nz_units: str | None = None,
    gaps: str = "refuse",
    nz_prefilter_hz: float | None = None,
    source: str = "log",
) -> pd.DataFrame:
    """Cue a recorded log with Rocket Man or COHAM.

    Parameters
    ----------
    log : DataFrame, dict of arrays, or a file's path
        A log file (.csv or .parquet, read as ``coham cue`` reads it), or columns ``t_s`` [s]
        (uniform), ``nz_g`` [G, +1 in level flight] and
        ``stick_pitch_lbf`` [lbf, positive = aft/pull], or headers :mod:`coham.logs` recognises
        (aliases such as ``time``, ``nz``, ``stick``; unit suffixes such as ``time [ms]``,
        ``Nz [m/s^2]``, ``stick [N]``; date-time or duration time, read as seconds from the
        first sample).
    filter : str, optional
        The cueing filter, a name or alias of :data:`coham.filters.REGISTRY` (``"rocketman"``
        or ``"rm"``, ``"coham"``, ``"coham-smooth"``, ``"predictive"``); default: the filter of
        ``config``, else ``"coham"``.
    platform : str
        Platform preset (see :data:`coham.config.PLATFORMS`), used when ``config`` is not a
        :class:`~coham.config.CueConfig`.
    config : CueConfig or dict, optional
        Full configuration, or a nested dict of fields overriding the platform's defaults.
    resample_hz : float, optional
        Interpolate the log onto a uniform grid at this rate [Hz] first.
    columns : dict, optional
        Canonical column -> header, for headers not recognised on their own:
        ``{"nz_g": "Nz pilot"}``; a unit may follow the header: ``"Nz pilot [m/s^2]"``.
    nz_units : {"g", "m/s2"}, optional
        What a nz column without a unit suffix holds (``"m/s2"`` divides it by 9.80665). Without
        it, a median between 6 and 20 warns (:class:`~coham.errors.InputWarning`), or is
        refused where it cannot be G (99th percentile above 15).
    gaps : {"refuse", "bridge"}
        A step that is a whole multiple of the median step: refused, or bridged with samples
        whose nz and stick are NaN, which the core holds and flags (``status_flags`` bit 0
        ``input_fault``; after ``input_limits.fault_hold_s`` also bit 1, the ramp to the safe
        input).
    nz_prefilter_hz : float, optional
        Low-pass nz first (causal second-order Butterworth, started settled); off by default,
        so the paper's algorithm runs on the log as recorded. The raw nz goes to ``nz_raw_g``.
    source : str
        Name for error messages (the CLI passes the file's path).

    Returns
    -------
    DataFrame
        The input columns as cued (canonical names and units; ``nz_raw_g`` after them with a
        prefilter), then the filter's output columns with units in their names
        (:func:`output_columns`; docs/guide.md, "Output columns"), then ``status_flags``.
        ``attrs["input_options"]`` records how the log was read (columns, units, time format,
        nz units, gaps, prefilter; the CLI stores it in the run's provenance).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 5, 0.01)
    >>> out = cue({"t_s": t, "nz_g": np.ones_like(t), "stick_pitch_lbf": np.zeros_like(t)})
    >>> round(float(out["theta_cabin_deg"].iloc[-1]), 2), round(float(out["theta_true_deg"].iloc[-1]), 2)
    (49.42, 44.42)
    """
    p = _checked(log, source, columns, nz_units, gaps, nz_prefilter_hz, resample_hz)
    cfg = resolve_config(filter, platform, config)
    try:
        cols = _core.cue_columns(cfg.core_dict(), p.dt_s, p.nz_g, p.stick_pitch_lbf)
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(e.args[0] if e.args else str(e)) from None
    inputs = {"t_s": p.t_s, "nz_g": p.nz_g, "stick_pitch_lbf": p.stick_pitch_lbf}
    if p.nz_raw_g is not None:
        inputs["nz_raw_g"] = p.nz_raw_g
    # copy=False: the columns are fresh arrays from the core; pandas need not copy 100s of MB.
    out = pd.DataFrame({**inputs, **cols}, copy=False)
    out.attrs["input_options"] = p.options
    return out


def cue_chunks(
    log: pd.DataFrame | Mapping[str, Any],
    filter: str | None = None,
    platform: str = "desdemona",
    config: CueConfig | Mapping[str, Any] | None = None,
    resample_hz: float | None = None,
    columns: Mapping[str, str] | None = None,
    nz_units: str | None = None,
    gaps: str = "refuse",
    nz_prefilter_hz: float | None = None,
    source: str = "log",
    chunk_rows: int = 100_000,
) -> tuple[list[str], Iterator[list[np.ndarray]], int, float, dict[str, Any]]:
    """:func:`cue` a chunk at a time, for outputs too large to hold (10^7 samples of COHAM are
    2.4 GB as a frame): the same log checks and the same values, bit for bit, with the core's
    state carried from chunk to chunk.

    Parameters
    ----------
    log, filter, platform, config, resample_hz, columns, nz_units, gaps, nz_prefilter_hz, source
        As for :func:`cue`.
    chunk_rows : int
        Samples per chunk.

    Returns
    -------
    names : list of str
        The column names, in :func:`cue`'s order.
    chunks : iterator of lists of arrays
        Each chunk's columns, in that order (cued as they are taken).
    samples : int
        Rows in all.
    dt_s : float
        Sample time [s].
    input_options : dict
        As :func:`cue`'s ``attrs["input_options"]``.
    """
    if not (isinstance(chunk_rows, int) and chunk_rows >= 1):
        raise ConfigError(f"chunk_rows: expected a positive integer, got {chunk_rows!r}")
    p = _checked(log, source, columns, nz_units, gaps, nz_prefilter_hz, resample_hz)
    cfg = resolve_config(filter, platform, config)
    try:
        core = _core.Cueing(cfg.core_dict(), p.dt_s, float(p.nz_g[0]), float(p.stick_pitch_lbf[0]))
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(e.args[0] if e.args else str(e)) from None
    inputs = [("t_s", p.t_s), ("nz_g", p.nz_g), ("stick_pitch_lbf", p.stick_pitch_lbf)]
    if p.nz_raw_g is not None:
        inputs.append(("nz_raw_g", p.nz_raw_g))
    outputs = [*output_columns(cfg.filter), "status_flags"]
    n = len(p.t_s)

    def chunks() -> Iterator[list[np.ndarray]]:
        for i in range(0, n, chunk_rows):
            sl = slice(i, i + chunk_rows)
            cols = core.block(p.nz_g[sl], p.stick_pitch_lbf[sl])
            yield [a[sl] for _, a in inputs] + [cols[c] for c in outputs]

    return [name for name, _ in inputs] + outputs, chunks(), n, float(p.dt_s), p.options


#: The columns :func:`coham.metrics.summarize_runs` reads: the default of :func:`cue_batch`.
SUMMARY_COLUMNS: tuple[str, ...] = (
    "g_sim_g",
    "cabin_rate_deg_s",
    "coriolis_deg_s2",
    "mismatch_deg",
    "caz_deg",
    "status_flags",
)


@dataclass(frozen=True)
class Batch:
    """Many configurations cued over one log (:func:`cue_batch`)."""

    #: The log's time [s] (samples,).
    t_s: np.ndarray
    #: Each column asked for, one configuration per row: shape (configurations, samples).
    columns: dict[str, np.ndarray]
    #: ``arm_group[i]``: the first configuration whose arm (sample time, radius, G scaling,
    #: stick law, yaw drive, input screening) equals configuration ``i``'s; the arm's half of
    #: every sample was computed once per group.
    arm_group: np.ndarray
    #: The configurations, resolved (empty from :func:`cue_prepared`, which takes dicts).
    configs: tuple[CueConfig, ...]
    #: How the log was read (as ``cue``'s ``attrs["input_options"]``).
    input_options: dict[str, Any] = field(default_factory=dict)

    def frame(self, i: int) -> pd.DataFrame:
        """Configuration ``i``'s run: ``t_s`` and its columns, as :func:`cue` names them."""
        return pd.DataFrame({"t_s": self.t_s, **{c: v[i] for c, v in self.columns.items()}})


def cue_batch(
    log: pd.DataFrame | Mapping[str, Any],
    configs: Sequence[CueConfig | Mapping[str, Any]],
    columns: Sequence[str] = SUMMARY_COLUMNS,
    platform: str = "desdemona",
    resample_hz: float | None = None,
    log_columns: Mapping[str, str] | None = None,
    nz_units: str | None = None,
    gaps: str = "refuse",
    nz_prefilter_hz: float | None = None,
    source: str = "log",
) -> Batch:
    """Cue one log with many configurations in one call: what a parameter sweep runs.

    The core computes the arm's half of each sample (input screening, Calc Gact, the yaw drive,
    ``G_act``, ``theta_true``, ``G_lead``, ``G_sim``) once for all configurations that drive the
    arm alike, then each configuration's filter, tilt drive and measures over it, writing only
    ``columns`` (Holly's accelerations and the head-frame columns are skipped unless asked for).
    Each column equals :func:`cue`'s for that configuration, bit for bit (tested).

    Parameters
    ----------
    log
        As for :func:`cue`.
    configs : sequence of CueConfig or dict
        The configurations (a dict overrides ``platform``'s defaults, as in :func:`cue`); each
        runs the filter it names.
    columns : sequence of str
        Output columns (:data:`OUTPUT_COLUMNS` and ``status_flags``) to return; default the
        ones :func:`coham.metrics.summarize_runs` needs. Every configuration's filter must
        produce each of them.
    platform, resample_hz, nz_units, gaps, nz_prefilter_hz, source
        As for :func:`cue`.
    log_columns : dict, optional
        :func:`cue`'s ``columns``: canonical column -> the log's header.

    Examples
    --------
    >>> t = np.arange(0, 5, 0.01)
    >>> log = {"t_s": t, "nz_g": 1 + 2 * (t > 1), "stick_pitch_lbf": 8.0 * (t > 0.8)}
    >>> b = cue_batch(log, [{"filter": "rocketman"}, {"filter": "coham"}])
    >>> b.columns["cabin_rate_deg_s"].shape, b.arm_group.tolist()
    ((2, 500), [0, 0])
    """
    if isinstance(configs, (CueConfig, Mapping)) or not len(configs):
        raise ConfigError("configs: expected a non-empty sequence of configurations")
    if isinstance(columns, str):
        raise ConfigError(f"columns: expected a sequence of column names, got the string {columns!r}")
    p = _checked(log, source, log_columns, nz_units, gaps, nz_prefilter_hz, resample_hz)
    resolved = []
    for i, c in enumerate(configs):
        try:
            resolved.append(resolve_config(None, platform, c))
        except ConfigError as e:
            raise ConfigError(f"configs[{i}]: {e}") from None
    cfgs = tuple(resolved)
    return cue_prepared(p, [c.core_dict() for c in cfgs], columns, cfgs)


def cue_prepared(
    log: CheckedLog,
    config_dicts: Sequence[Mapping[str, Any]],
    columns: Sequence[str] = SUMMARY_COLUMNS,
    configs: tuple[CueConfig, ...] = (),
) -> Batch:
    """:func:`cue_batch` on a log already checked (:func:`coham.logs.prepare_log`) with full
    configuration dicts (:meth:`CueConfig.to_dict`, which the core validates field by field):
    the path of a sweep's task, which reads its log once and holds its runs' dicts already."""
    if not len(config_dicts):
        raise ConfigError("configs: expected at least one configuration")
    try:
        cols, groups = _core.cue_batch(
            [dict(c) for c in config_dicts], log.dt_s, log.nz_g, log.stick_pitch_lbf, list(columns)
        )
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(e.args[0] if e.args else str(e)) from None
    return Batch(log.t_s, {c: cols[c] for c in columns}, groups, configs, log.options)


class Cueing:
    """Streaming cueing for a real-time host: one :meth:`step` per sample, no allocation in Rust.

    Parameters
    ----------
    dt_s : float
        Sample time [s].
    filter, platform, config
        As for :func:`cue`.
    nz_g, stick_pitch_lbf : float
        Input to trim on (default level flight, stick free).

    Examples
    --------
    >>> c = Cueing(0.01)
    >>> out = c.step(nz_g=1.0, stick_pitch_lbf=0.0)
    >>> round(out["theta_cabin_deg"], 2), out["cabin_rate_deg_s"]
    (49.42, 0.0)
    """

    def __init__(
        self,
        dt_s: float,
        filter: str | None = None,
        platform: str = "desdemona",
        config: CueConfig | Mapping[str, Any] | None = None,
        nz_g: float = 1.0,
        stick_pitch_lbf: float = 0.0,
    ) -> None:
        self.config = resolve_config(filter, platform, config)
        try:
            self._core = _core.Cueing(
                self.config.core_dict(), float(dt_s), float(nz_g), float(stick_pitch_lbf)
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ConfigError(e.args[0] if e.args else str(e)) from None

    @property
    def dt_s(self) -> float:
        """Sample time [s]."""
        return self._core.dt_s

    def step(self, nz_g: float, stick_pitch_lbf: float, t_s: float | None = None) -> dict[str, float]:
        """One sample; returns the output columns of :func:`cue` as floats (and ``status_flags``).

        Bad samples (NaN, implausible) are held and flagged (``status_flags & 1``), never raised.

        Parameters
        ----------
        nz_g : float
            Normal load factor [G].
        stick_pitch_lbf : float
            Pitch stick force [lbf], + aft.
        t_s : float, optional
            The sample's time stamp [s]. Given, it must advance by :attr:`dt_s` (within 1 %)
            from the last stamped sample: one that does not (another rate, a jump, a stamp that
            does not advance) is a time fault, handled as a bad sample (held, then the ramp to
            the safe state) and flagged ``time_fault`` (:data:`TIME_FAULT`) until the stamps
            have advanced correctly for 1 s. Without it nothing is checked (a time fault is
            forgotten), and the next stamped sample only sets the reference.
        """
        if t_s is None:
            return self._core.step(float(nz_g), float(stick_pitch_lbf))
        return self._core.step(float(nz_g), float(stick_pitch_lbf), float(t_s))

    def reset(self, nz_g: float = 1.0, stick_pitch_lbf: float = 0.0) -> None:
        """Re-trim on a constant input."""
        self._core.reset(float(nz_g), float(stick_pitch_lbf))


def decode_flags(flags: int) -> list[str]:
    """Names of the bits set in a ``status_flags`` value (the core's bits, ``time_fault`` and
    the live server's bits 16-23, ``docs/protocol.md``)."""
    names = dict(_core.FLAGS)
    from coham.serve.wire import SERVER_FLAG_NAMES

    names.update({16 + k: n for k, n in enumerate(SERVER_FLAG_NAMES)})
    return [names.get(bit, f"bit_{bit}") for bit in range(32) if int(flags) >> bit & 1]
