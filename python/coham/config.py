"""Cueing configuration: frozen dataclasses with the same field names as the Rust core and the
TOML files. Defaults come from the core (one source of truth): use :func:`default_config`.

TOML layout (every section and key optional; unknown keys are refused)::

    preset = "desdemona"        # base platform preset ("desdemona" or "ideal")
    filter = "coham"            # "coham" or "rocketman"

    [platform]                  # PlatformConfig fields, e.g.
    tilt_rate_max_deg_s = 60.0

    [coham]                     # CohamConfig fields
    caz_deg = 4.0

    [g_scale]                   # Calc Gact table: aircraft Nz [G] -> simulator G [G]
    nz_g = [1.0, 9.0]
    g_sim_g = [1.4, 3.0]

    [stick_law]                 # pitch stick [lbf] -> incremental Nz [G]
    stick_pitch_lbf = [-17.0, -1.0, 2.0, 32.0]
    nz_incremental_g = [-4.0, 0.0, 0.0, 8.0]

    [input_limits]
    fault_hold_s = 0.5
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coham import _core
from coham.errors import ConfigError

PLATFORMS: tuple[str, ...] = tuple(_core.PLATFORMS)
FILTERS: tuple[str, ...] = ("coham", "rocketman")


@dataclass(frozen=True)
class PlatformConfig:
    """Centrifuge geometry and drive limits; ``inf`` means no limit.

    Parameters
    ----------
    arm_radius_m : float
        Distance from the central axis to the pilot's head [m].
    yaw_rate_max_deg_s, yaw_acc_max_deg_s2, yaw_jerk_max_deg_s3 : float
        Central yaw rate [deg/s], acceleration [deg/s^2] and jerk [deg/s^3] limits.
    tilt_min_deg, tilt_max_deg : float
        Cabin tilt range [deg].
    tilt_rate_max_deg_s, tilt_acc_max_deg_s2 : float
        Cabin tilt rate [deg/s] and acceleration [deg/s^2] limits.
    tilt_axis : str
        ``"pitch"`` (Rocket Man) or ``"roll"`` (conventional).
    """

    arm_radius_m: float
    yaw_rate_max_deg_s: float
    yaw_acc_max_deg_s2: float
    yaw_jerk_max_deg_s3: float
    tilt_min_deg: float
    tilt_max_deg: float
    tilt_rate_max_deg_s: float
    tilt_acc_max_deg_s2: float
    tilt_axis: str


@dataclass(frozen=True)
class GScaleTable:
    """Calc Gact: aircraft ``nz_g`` [G] -> ``g_sim_g`` [G], clamped piecewise-linear."""

    nz_g: tuple[float, ...]
    g_sim_g: tuple[float, ...]


@dataclass(frozen=True)
class StickLawTable:
    """Calc G-lead: pitch stick ``stick_pitch_lbf`` [lbf, + aft] -> ``nz_incremental_g`` [G]."""

    stick_pitch_lbf: tuple[float, ...]
    nz_incremental_g: tuple[float, ...]


@dataclass(frozen=True)
class CohamConfig:
    """COHAM parameters (paper defaults: CAZ 5 deg, floor 1.8 G, low end 1.4 G, LP2 1 / 1 rad/s)."""

    caz_deg: float
    g_floor_g: float
    g_low_g: float
    lp2_damping: float
    lp2_natural_freq_rad_s: float


@dataclass(frozen=True)
class InputLimits:
    """Plausible input ranges and the fault bridging time [s] before ramping to the safe state."""

    nz_min_g: float
    nz_max_g: float
    stick_pitch_abs_max_lbf: float
    fault_hold_s: float


@dataclass(frozen=True)
class CueConfig:
    """Everything the cueing needs. Build with :func:`default_config` or :func:`load_config`."""

    filter: str
    platform: PlatformConfig
    g_scale: GScaleTable
    stick_law: StickLawTable
    coham: CohamConfig
    input_limits: InputLimits

    def to_dict(self) -> dict[str, Any]:
        """Nested dict with the core's field names (what ``coham._core`` accepts)."""
        d = dataclasses.asdict(self)
        for section in ("g_scale", "stick_law"):
            d[section] = {k: list(v) for k, v in d[section].items()}
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CueConfig:
        """From a complete nested dict (as :meth:`to_dict` or ``_core.default_config`` give)."""
        return cls(
            filter=d["filter"],
            platform=PlatformConfig(**d["platform"]),
            g_scale=GScaleTable(**{k: tuple(v) for k, v in d["g_scale"].items()}),
            stick_law=StickLawTable(**{k: tuple(v) for k, v in d["stick_law"].items()}),
            coham=CohamConfig(**d["coham"]),
            input_limits=InputLimits(**d["input_limits"]),
        )

    def with_filter(self, filter: str) -> CueConfig:
        """The same configuration running another filter."""
        _check_choice("filter", filter, FILTERS)
        return dataclasses.replace(self, filter=filter)


def _check_choice(field: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ConfigError(f"{field}: expected one of {', '.join(choices)}; got {value!r}")


def default_config(platform: str = "desdemona", filter: str = "coham") -> CueConfig:
    """The core's defaults for a platform preset and filter.

    Examples
    --------
    >>> cfg = default_config("desdemona")
    >>> cfg.coham.caz_deg, cfg.platform.arm_radius_m
    (5.0, 4.0)
    """
    _check_choice("platform", platform, PLATFORMS)
    _check_choice("filter", filter, FILTERS)
    return CueConfig.from_dict(_core.default_config(platform, filter))


def validate(config: CueConfig | dict[str, Any], dt_s: float = 0.01) -> CueConfig:
    """Check a configuration with the core's own validation; raise :class:`ConfigError`."""
    d = config.to_dict() if isinstance(config, CueConfig) else config
    try:
        return CueConfig.from_dict(_core.validate_config(d, float(dt_s)))
    except (KeyError, TypeError, ValueError) as e:
        msg = e.args[0] if e.args else str(e)
        raise ConfigError(msg) from None


def load_config(path: str | Path, platform: str | None = None, filter: str | None = None) -> CueConfig:
    """Read a TOML configuration over the defaults of its ``preset`` (or ``platform``).

    ``platform`` and ``filter`` given here override ``preset`` and ``filter`` in the file.
    Errors name the file and the field.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such config file") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None
    preset = platform or doc.pop("preset", "desdemona")
    doc.pop("preset", None)
    flt = filter or doc.pop("filter", "coham")
    doc.pop("filter", None)
    try:
        base = default_config(preset, flt).to_dict()
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    for section, values in doc.items():
        if not isinstance(values, dict):
            raise ConfigError(f"{path}: `{section}` must be a [table] of fields, got {values!r}")
        if section not in base:
            known = ", ".join(k for k in base if k != "filter")
            raise ConfigError(f"{path}: unknown section [{section}] (expected one of: {known})")
        base[section] = {**base[section], **values}
    try:
        return validate(base)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
