"""Typed stubs of the Rust extension ``coham._core`` (crates/coham-py)."""

from typing import Any

import numpy as np
import numpy.typing as npt

FLAG_NAMES: list[str]
TIME_FAULT: int
TIME_FAULT_NAME: str
PLATFORMS: list[str]
G0_M_S2: float

def default_config(platform: str = "desdemona", filter: str = "coham") -> dict[str, Any]:
    """Default nested config dict of a platform preset and filter."""

def validate_config(config: dict[str, Any], dt_s: float) -> dict[str, Any]:
    """Validate (raises ValueError/TypeError/KeyError naming the field); returns it completed."""

OUTPUT_COLUMNS: list[str]

def conditioning_info(config: dict[str, Any], dt_s: float) -> dict[str, Any]:
    """``active``, ``nz_cutoff_hz``, ``stick_cutoff_hz`` [Hz] (as applied) and ``nz_lag_s``,
    ``stick_lag_s`` [s] of the input conditioning for ``config`` at ``dt_s``."""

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

class Cueing:
    """Streaming cueing (one sample per call)."""

    def __init__(
        self, config: dict[str, Any], dt_s: float, nz_g: float = 1.0, stick_pitch_lbf: float = 0.0
    ) -> None: ...
    def step(self, nz_g: float, stick_pitch_lbf: float, t_s: float | None = None) -> dict[str, float]:
        """One sample: the columns of ``cue_columns`` as floats, and ``status_flags``; with
        ``t_s`` the stamp is checked against ``dt_s`` (a time fault: bit 14)."""
    def reset(self, nz_g: float = 1.0, stick_pitch_lbf: float = 0.0) -> None: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def filter(self) -> str: ...

def omega_for_g_rad_s(g_level_g: float, radius_m: float) -> float:
    """Steady yaw rate [rad/s] for a G-level at a radius [m]."""

def theta_true_from_g_rad(g_level_g: float) -> float:
    """Alignment angle arccos(1/G) [rad]."""
