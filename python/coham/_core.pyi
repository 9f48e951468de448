"""Typed stubs of the Rust extension ``coham._core`` (crates/coham-py), kept true by
``mypy.stubtest`` in ``make lint``: every name the module exports is here, with its signature."""

from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "default_config",
    "filters",
    "filter_name",
    "validate_config",
    "config_schema",
    "config_ranges",
    "conditioning_info",
    "output_columns",
    "column_table",
    "cue_columns",
    "cue_batch",
    "predictive_trace",
    "solve_horizon",
    "omega_for_g_rad_s",
    "theta_true_from_g_rad",
    "observer_block",
    "linear_canal",
    "sosfilt",
    "filtfilt_first_order",
    "cabin_motion",
    "CANAL_TAU_LONG_S",
    "CANAL_TAU_SHORT_S",
    "CANAL_TAU_ADAPT_S",
    "CANAL_THRESHOLD_DEG_S",
    "svc_block",
    "format_csv",
    "Cueing",
    "OUTPUT_COLUMNS",
    "FLAG_NAMES",
    "FLAGS",
    "TIME_FAULT",
    "TIME_FAULT_NAME",
    "PLATFORMS",
    "FILTERS",
    "FILTERS_ACCEPTED",
    "G0_M_S2",
    "DT_MIN_S",
    "DT_MAX_S",
]

FLAG_NAMES: list[str]
FLAGS: list[tuple[int, str]]
TIME_FAULT: int
TIME_FAULT_NAME: str
PLATFORMS: list[str]
FILTERS: list[str]
#: The names and aliases the core accepts, for messages: ``rocketman (or rm), coham, ...``.
FILTERS_ACCEPTED: str
G0_M_S2: float
DT_MIN_S: float
DT_MAX_S: float

def default_config(platform: str = "desdemona", filter: str = "coham") -> dict[str, Any]:
    """Default nested config dict of a platform preset and filter."""

def filters() -> list[dict[str, Any]]:
    """The filter registry, in id order: ``id``, ``name``, ``aliases``, ``label``, ``prefix``,
    ``sections``, ``conditions`` (lists of str), ``paper``, ``guaranteed`` (bool), ``doc``
    (:mod:`coham.filters` wraps it)."""

def filter_name(filter: str) -> str:
    """The registry's name of a filter name or alias (``"rm"`` -> ``"rocketman"``); ValueError
    listing the accepted names and aliases otherwise."""

def validate_config(config: dict[str, Any], dt_s: float) -> dict[str, Any]:
    """Validate (raises ValueError/TypeError/KeyError naming the field); returns it completed."""

def config_schema() -> list[dict[str, Any]]:
    """One dict per config field in TOML order: ``kind`` (number, table, choice), ``section``,
    ``name``, ``doc``; numbers ``unit``, ``range`` (text) and ``bounds``; tables ``x_name``,
    ``y_name``, ``range``, ``x_bounds``, ``y_bounds``; choices ``options``."""

def config_ranges() -> list[dict[str, Any]]:
    """Every declared range (``ranges::RANGES``, ``dt_s`` included): ``field``, ``unit``, ``min``,
    ``min_inclusive``, ``max``, ``max_inclusive``, ``inf_means``, ``whole``, ``and``, ``text``."""

OUTPUT_COLUMNS: list[str]
CANAL_TAU_LONG_S: list[float]
CANAL_TAU_SHORT_S: float
CANAL_TAU_ADAPT_S: float
CANAL_THRESHOLD_DEG_S: list[float]

def conditioning_info(config: dict[str, Any], dt_s: float) -> dict[str, Any]:
    """``active``, ``nz_cutoff_hz``, ``stick_cutoff_hz`` [Hz] (as applied) and ``nz_lag_s``,
    ``stick_lag_s`` [s] of the input conditioning for ``config`` at ``dt_s``."""

def output_columns(filter: str) -> list[str]:
    """Output columns of ``filter`` in file order (no input columns, no ``status_flags``)."""

def column_table() -> list[dict[str, Any]]:
    """The core's column table: ``name``, ``unit``, ``doc``, ``filters``."""

def cue_columns(
    config: dict[str, Any],
    dt_s: float,
    nz_g: npt.NDArray[np.float64],
    stick_pitch_lbf: npt.NDArray[np.float64],
    trim: tuple[float, float] | None = None,
) -> dict[str, npt.NDArray[Any]]:
    """Run the cueing over arrays, trimmed on the first sample (or on ``trim``: nz [G], stick
    [lbf]); columns in deg/G and ``status_flags``."""

def cue_batch(
    configs: list[dict[str, Any]],
    dt_s: float,
    nz_g: npt.NDArray[np.float64],
    stick_pitch_lbf: npt.NDArray[np.float64],
    columns: list[str],
) -> tuple[dict[str, npt.NDArray[Any]], npt.NDArray[np.uintp]]:
    """Many configurations over arrays (each trimmed on the first sample): the ``columns`` asked
    for, shape (configurations, samples), and each configuration's arm group."""

@final
class Cueing:
    """Streaming cueing (one sample per call)."""

    def __new__(
        cls, config: dict[str, Any], dt_s: float, nz_g: float = 1.0, stick_pitch_lbf: float = 0.0
    ) -> Cueing: ...
    def step(self, nz_g: float, stick_pitch_lbf: float, t_s: float | None = None) -> dict[str, float]:
        """One sample: the columns of ``cue_columns`` as floats, and ``status_flags``; with
        ``t_s`` the stamp is checked against ``dt_s`` (a time fault: bit 14)."""
    def block(
        self, nz_g: npt.NDArray[np.float64], stick_pitch_lbf: npt.NDArray[np.float64]
    ) -> dict[str, npt.NDArray[Any]]:
        """Samples in one call, from the state the last call left: the columns of ``cue_columns``
        (arrays) and ``status_flags``; block by block gives ``cue_columns``' values bit for bit."""
    def reset(self, nz_g: float = 1.0, stick_pitch_lbf: float = 0.0) -> None: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def filter(self) -> str: ...

def format_csv(columns: list[npt.NDArray[Any]], threads: int = 2) -> bytes:
    """CSV rows of numeric columns of equal lengths: floats as ``%.10g`` (NaN empty), integers as
    integers, comma-separated, one row per line, on up to ``threads`` threads."""

def omega_for_g_rad_s(g_level_g: float, radius_m: float) -> float:
    """Steady yaw rate [rad/s] for a G-level at a radius [m]."""

def theta_true_from_g_rad(g_level_g: float) -> float:
    """Alignment angle arccos(1/G) [rad]."""

def predictive_trace(
    config: dict[str, Any],
    dt_s: float,
    nz_g: npt.NDArray[np.float64],
    stick_pitch_lbf: npt.NDArray[np.float64],
    every: int = 1,
) -> list[dict[str, Any]]:
    """Cue a log with ``predictive``; every ``every``-th horizon problem it solved, with the core
    solver's plan and outcome."""

def solve_horizon(
    problem: dict[str, Any], max_iterations: int = 40, tolerance: float = 1e-9
) -> dict[str, Any]:
    """Solve one horizon problem (a dict as ``predictive_trace`` gives) with the core's solver."""

def sosfilt(
    sos: list[list[float]] | npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    zi: list[list[float]],
) -> tuple[npt.NDArray[np.float64], list[list[float]]]:
    """``scipy.signal.sosfilt(sos, x, zi=zi)`` (transposed direct form II); returns ``(y, zf)``."""

def filtfilt_first_order(x: npt.NDArray[np.float64], rows: int, a: float) -> npt.NDArray[np.float64]:
    """``scipy.signal.filtfilt([1 - a], [1, -a], x, padtype="constant")`` along each of ``rows``
    rows of the flattened ``x``."""

def linear_canal(
    omega_rad_s: npt.NDArray[np.float64],
    dt_s: float,
    tau_long_s: float,
    tau_short_s: float = ...,
    tau_adapt_s: float = ...,
    adapted: bool = True,
) -> npt.NDArray[np.float64]:
    """The linear canal of Telban & Cardullo over an array of angular velocity [rad/s] about one
    head axis; ``adapted``: settled on the first sample."""

def cabin_motion(
    theta_rad: npt.NDArray[np.float64],
    theta_dot_rad_s: npt.NDArray[np.float64],
    theta_ddot_rad_s2: npt.NDArray[np.float64],
    omega_rad_s: npt.NDArray[np.float64],
    omega_dot_rad_s2: npt.NDArray[np.float64],
    radius_m: float,
    head_offset_m: float = 0.0,
    tilt_axis: str = "pitch",
) -> dict[str, npt.NDArray[np.float64]]:
    """Holly's accelerations, the cross-coupled product, the head's motion, the cross-coupled
    terms alone in head axes and the true vertical in head axes, by the core's functions."""

def observer_block(
    dt_s: float,
    wx: npt.NDArray[np.float64],
    wy: npt.NDArray[np.float64],
    wz: npt.NDArray[np.float64],
    fx: npt.NDArray[np.float64],
    fy: npt.NDArray[np.float64],
    fz: npt.NDArray[np.float64],
    params: dict[str, float] | None = None,
) -> dict[str, npt.NDArray[np.float64]]:
    """The observer model of spatial orientation over whole arrays (head axes: angular velocity
    [rad/s], specific force [m/s^2]), settled on the first sample."""

def svc_block(
    dt_s: float,
    wx: npt.NDArray[np.float64],
    wy: npt.NDArray[np.float64],
    wz: npt.NDArray[np.float64],
    fx: npt.NDArray[np.float64],
    fy: npt.NDArray[np.float64],
    fz: npt.NDArray[np.float64],
    params: dict[str, float] | None = None,
    up0: tuple[float, float, float] | None = None,
) -> dict[str, npt.NDArray[np.float64]]:
    """The 6-DoF SVC (IN1) sickness model over whole arrays, settled on the first sample (``up0``:
    the true "up" in head axes there; the direction of ``f`` if not given)."""
