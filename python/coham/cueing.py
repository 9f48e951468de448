"""Offline and streaming cueing: a log of stick and Nz in, cabin and centrifuge commands out.

The per-sample loop runs in the Rust core (``coham._core``); this module checks the input,
converts units at the edge (rad -> deg) and names the columns.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pandas as pd

from coham import _core
from coham.config import CueConfig, default_config, merge
from coham.errors import ConfigError
from coham.io import as_frame, check_log, resample

#: Every output column in order (the core's column table; each filter produces a subset:
#: :func:`output_columns`). The core converts rad to deg in its loop.
OUTPUT_COLUMNS: tuple[str, ...] = tuple(_core.OUTPUT_COLUMNS)
#: Flag bit names, bit 0 first (``status_flags`` column).
FLAG_NAMES: tuple[str, ...] = tuple(_core.FLAG_NAMES)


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


def cue(
    log: pd.DataFrame | Mapping[str, Any],
    filter: str | None = None,
    platform: str = "desdemona",
    config: CueConfig | Mapping[str, Any] | None = None,
    resample_hz: float | None = None,
) -> pd.DataFrame:
    """Cue a recorded log with Rocket Man or COHAM.

    Parameters
    ----------
    log : DataFrame or dict of arrays
        Columns ``t_s`` [s] (uniform), ``nz_g`` [G, +1 in level flight] and
        ``stick_pitch_lbf`` [lbf, positive = aft/pull].
    filter : {"rocketman", "coham", "coham-smooth", "predictive"}, optional
        The cueing filter (``"rm"`` for Rocket Man); default: the filter of ``config``, else
        ``"coham"``.
    platform : str
        Platform preset (see :data:`coham.config.PLATFORMS`), used when ``config`` is not a
        :class:`~coham.config.CueConfig`.
    config : CueConfig or dict, optional
        Full configuration, or a nested dict of fields overriding the platform's defaults.
    resample_hz : float, optional
        Interpolate the log onto a uniform grid at this rate [Hz] first.

    Returns
    -------
    DataFrame
        The input columns, then the filter's output columns with units in their names
        (:func:`output_columns`; README, "Output columns"), then ``status_flags``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 5, 0.01)
    >>> out = cue({"t_s": t, "nz_g": np.ones_like(t), "stick_pitch_lbf": np.zeros_like(t)})
    >>> round(float(out["theta_cabin_deg"].iloc[-1]), 2), round(float(out["theta_true_deg"].iloc[-1]), 2)
    (49.42, 44.42)
    """
    df = as_frame(log)
    if resample_hz is not None:
        df = resample(df, resample_hz)
    t, nz, stick, dt_s = check_log(df)
    cfg = resolve_config(filter, platform, config)
    try:
        cols = _core.cue_columns(cfg.to_dict(), dt_s, nz, stick)
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(e.args[0] if e.args else str(e)) from None
    # copy=False: the columns are fresh arrays from the core; pandas need not copy 100s of MB.
    return pd.DataFrame({"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick, **cols}, copy=False)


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
            self._core = _core.Cueing(self.config.to_dict(), float(dt_s), float(nz_g), float(stick_pitch_lbf))
        except (KeyError, TypeError, ValueError) as e:
            raise ConfigError(e.args[0] if e.args else str(e)) from None

    @property
    def dt_s(self) -> float:
        """Sample time [s]."""
        return self._core.dt_s

    def step(self, nz_g: float, stick_pitch_lbf: float) -> dict[str, float]:
        """One sample; returns the output columns of :func:`cue` as floats (and ``status_flags``).

        Bad samples (NaN, implausible) are held and flagged (``status_flags & 1``), never raised.
        """
        return self._core.step(float(nz_g), float(stick_pitch_lbf))

    def reset(self, nz_g: float = 1.0, stick_pitch_lbf: float = 0.0) -> None:
        """Re-trim on a constant input."""
        self._core.reset(float(nz_g), float(stick_pitch_lbf))


def decode_flags(flags: int) -> list[str]:
    """Names of the bits set in a ``status_flags`` value."""
    return [name for bit, name in enumerate(FLAG_NAMES) if int(flags) >> bit & 1]
