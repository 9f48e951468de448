"""The tilt-detection protocol: a randomised, counterbalanced trial list and, per trial, the
platform's motion as a command file in the run format.

Blocks and order. A **block** is one condition at one G-level (``static`` at 1 G, ``yaw`` at
1 G with the cabin yawing at the centre, ``centrifuge`` above 1 G). Subject *i* flies the
blocks rotated by *i* (the Latin-square rotation of :mod:`coham.experiment.schedule`), one
session per block (``B1``, ``B2``, ...). A block holds every combination of axis, direction
and tilt rate ``repeats`` times, plus catch trials (no tilt) making ``catch_frac`` of the
block, in a seeded random order; each catch trial is labelled with an axis in turn.

Motion of a trial (within the platform's limits: the tilt at the listed rate, which may be
up to the drive's limit, everything else at most :data:`LIMIT_FRACTION` of each limit):
spin-up from rest with a cosine ramp of the arm rate (within the yaw acceleration and jerk
limits, lengthened until the aligned angle ``theta_true`` it drags along is within the tilt
drive's rate and acceleration limits), a settling time at the G-level, the tilt (the offset
from ``theta_true`` accelerates gently, :data:`ONSET_ACC_DEG_S2` or enough to reach the
trial's rate within :data:`ONSET_ANGLE_DEG`, runs to the maximum tilt and stops), a hold (the
response window's end), the return to alignment, a settling time, and the spin-down (the
spin-up reversed). The response time is counted from the tilt onset (column
``tilt_time_s``). A pitch trial adds the offset to the cabin angle (the tilt drive, whose axis
carries the G-alignment); a roll trial tilts the cabin's roll axis (``roll_cabin_deg``),
assumed to have the tilt drive's limits. A catch trial runs the same
phases with no offset, as long as a trial of the block's first rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from coham import _core, provenance
from coham.config import default_config
from coham.experiment.errors import ExperimentError
from coham.experiment.scales import TILT_AXES
from coham.io import write_table, write_text

#: Share of each drive limit the commanded motion may use (the rest is margin).
LIMIT_FRACTION = 0.8
#: Acceleration of the tilt offset at onset and stop [deg/s^2]: gentle, so the onset itself is
#: not a cue (0.4 deg/s is reached in 0.4 s and 0.08 deg).
ONSET_ACC_DEG_S2 = 1.0
#: The tilt angle by which a fast rate is reached [deg] (the onset acceleration rises above
#: ONSET_ACC_DEG_S2 for it): rate x time then overstates the angle by at most this much.
ONSET_ANGLE_DEG = 0.08
#: Shortest spin-up [s] (also on a platform without limits).
MIN_SPIN_UP_S = 5.0


@dataclass(frozen=True)
class Trial:
    """One row of the trial list (responses empty until the trial is run)."""

    subject: str
    session: str
    trial: int
    condition: str
    axis: str
    g_level_g: float
    direction: int
    tilt_rate_deg_s: float
    max_tilt_deg: float

    @property
    def catch(self) -> bool:
        return self.tilt_rate_deg_s == 0 or self.max_tilt_deg == 0

    def command_name(self, suffix: str = ".parquet") -> str:
        """The command file's name: ``S1_B2_007.parquet``."""
        return f"{self.subject}_{self.session}_{self.trial:03d}{suffix}"

    def as_row(self) -> dict[str, object]:
        """The import format's columns, responses empty."""
        return {
            "subject": self.subject,
            "session": self.session,
            "trial": self.trial,
            "condition": self.condition,
            "axis": self.axis,
            "g_level_g": repr(float(self.g_level_g)),
            "direction": f"{self.direction:+d}",
            "tilt_rate_deg_s": repr(float(self.tilt_rate_deg_s)),
            "max_tilt_deg": repr(float(self.max_tilt_deg)),
            "response_time_s": "",
            "detected": "",
            "reported_direction": "",
        }


def blocks(g_levels_g: list[float], yaw_rate_deg_s: float = 0.0) -> list[tuple[str, float]]:
    """The blocks (condition, G-level): ``static`` at 1 G, ``centrifuge`` above, and ``yaw``
    at 1 G when a yaw rate is given (the three conditions of the earlier study)."""
    out: list[tuple[str, float]] = []
    for g in g_levels_g:
        if not 1.0 <= g <= 15.0:
            raise ExperimentError(f"--g-levels: expected G-levels 1-15 [G], got {g:g}")
        out.append(("static" if g == 1.0 else "centrifuge", float(g)))
    if yaw_rate_deg_s > 0:
        out.append(("yaw", 1.0))
    if len(set(out)) != len(out):
        raise ExperimentError(f"--g-levels: each G-level once, got {g_levels_g}")
    return out


def make_trials(
    subjects: int | list[str] = 6,
    g_levels_g: list[float] | None = None,
    axes: list[str] | None = None,
    rates_deg_s: list[float] | None = None,
    max_tilt_deg: float = 20.0,
    repeats: int = 3,
    catch_frac: float = 0.1,
    seed: int = 0,
    yaw_rate_deg_s: float = 0.0,
) -> list[Trial]:
    """The randomised, counterbalanced trial list (see the module docs)."""
    names = [f"S{i + 1}" for i in range(subjects)] if isinstance(subjects, int) else list(subjects)
    g_levels_g = [1.0, 1.4] if g_levels_g is None else g_levels_g
    axes = list(TILT_AXES) if axes is None else axes
    rates_deg_s = [0.4] if rates_deg_s is None else rates_deg_s
    if not names or len(set(names)) != len(names):
        raise ExperimentError(f"--subjects: expected at least one subject, names unique; got {names}")
    for a in axes:
        if a not in TILT_AXES:
            raise ExperimentError(f"--axes: expected pitch and/or roll, got {a!r}")
    if not rates_deg_s or any(not 0 < r <= 90 for r in rates_deg_s):
        raise ExperimentError(f"--rates: expected tilt rates in (0, 90] [deg/s], got {rates_deg_s}")
    if not 0 < max_tilt_deg <= 90:
        raise ExperimentError(f"--max-tilt-deg: expected (0, 90] [deg], got {max_tilt_deg:g}")
    if not 1 <= repeats <= 100:
        raise ExperimentError(f"--repeats: expected 1-100, got {repeats}")
    if not 0 <= catch_frac < 0.5:
        raise ExperimentError(f"--catch-frac: expected 0 to below 0.5, got {catch_frac:g}")
    plan = blocks(g_levels_g, yaw_rate_deg_s)
    out: list[Trial] = []
    for i, subject in enumerate(names):
        order = [plan[(i + j) % len(plan)] for j in range(len(plan))]
        for b, (cond, g) in enumerate(order):
            rng = np.random.default_rng([seed, i, b])
            cells = [(a, d, r) for a in axes for d in (1, -1) for r in rates_deg_s] * repeats
            n_catch = round(catch_frac * len(cells) / (1.0 - catch_frac))
            cells += [(axes[k % len(axes)], 1, 0.0) for k in range(n_catch)]
            session = f"B{b + 1}"
            for n, k in enumerate(rng.permutation(len(cells))):
                a, d, r = cells[k]
                top = max_tilt_deg if r else 0.0
                out.append(Trial(subject, session, n + 1, cond, a, g, d, float(r), float(top)))
    return out


# -- motion -------------------------------------------------------------------------------


def _limit(value: float) -> float:
    return LIMIT_FRACTION * value


def _theta_true_rad(omega_rad_s: np.ndarray, radius_m: float) -> np.ndarray:
    return np.arctan(omega_rad_s**2 * radius_m / _core.G0_M_S2)


def spin_up_time_s(omega_rad_s: float, radius_m: float, platform) -> float:
    """Duration of the cosine spin-up to ``omega_rad_s``: within the yaw acceleration and jerk
    limits, then lengthened (x1.25 steps) until the aligned angle it drags along is within the
    tilt drive's rate and acceleration limits (checked on a 1 ms grid)."""
    if omega_rad_s == 0:
        return 0.0
    acc = math.radians(_limit(platform.yaw_acc_max_deg_s2))
    jerk = math.radians(_limit(platform.yaw_jerk_max_deg_s3))
    t = max(MIN_SPIN_UP_S, omega_rad_s * math.pi / (2 * acc), math.pi * math.sqrt(omega_rad_s / (2 * jerk)))
    for _ in range(60):
        grid = np.arange(0.0, t + 1e-3, 1e-3)
        theta = np.degrees(_theta_true_rad(omega_rad_s * (1 - np.cos(np.pi * grid / t)) / 2, radius_m))
        rate = np.gradient(theta, grid)
        if np.abs(rate).max() <= _limit(platform.tilt_rate_max_deg_s) and np.abs(
            np.gradient(rate, grid)
        ).max() <= _limit(platform.tilt_acc_max_deg_s2):
            return t
        t *= 1.25
    raise ExperimentError("spin-up: no ramp found within the tilt drive's limits")


def _ramp(t: np.ndarray, rate: float, acc: float, top: float) -> tuple[np.ndarray, np.ndarray]:
    """A trapezoidal move from 0 to ``top`` [deg] at most ``rate`` [deg/s] with ``acc``
    [deg/s^2]: (angle, rate) over ``t`` from the move's start (clamped outside it)."""
    t_acc = rate / acc
    if acc * t_acc**2 >= top:  # triangular: never reaches the rate
        t_acc = math.sqrt(top / acc)
        rate = acc * t_acc
    t_run = (top - acc * t_acc**2) / rate
    t_end = 2 * t_acc + t_run
    tc = np.clip(t, 0.0, t_end)
    a1 = 0.5 * acc * np.minimum(tc, t_acc) ** 2
    mid = np.clip(tc - t_acc, 0.0, t_run) * rate
    t3 = np.clip(tc - t_acc - t_run, 0.0, t_acc)
    a3 = rate * t3 - 0.5 * acc * t3**2
    r = np.where(tc < t_acc, acc * tc, np.where(tc < t_acc + t_run, rate, rate - acc * t3))
    r = np.where((t <= 0) | (t >= t_end), 0.0, r)
    return a1 + mid + a3, r


def ramp_time_s(rate: float, acc: float, top: float) -> float:
    """Duration of :func:`_ramp`."""
    t_acc = rate / acc
    if acc * t_acc**2 >= top:
        return 2 * math.sqrt(top / acc)
    return 2 * t_acc + (top - acc * t_acc**2) / rate


def onset_acc_deg_s2(rate_deg_s: float, platform) -> float:
    """Acceleration of the tilt offset at onset and stop: gentle (ONSET_ACC_DEG_S2), but
    enough to reach the trial's rate within ONSET_ANGLE_DEG, and within the drive's limit."""
    want = max(ONSET_ACC_DEG_S2, rate_deg_s**2 / (2 * ONSET_ANGLE_DEG))
    return min(want, _limit(platform.tilt_acc_max_deg_s2))


def check_trial(trial: Trial, platform, platform_name: str) -> float:
    """Refuse a trial the platform cannot fly, naming the limit; returns the arm rate [rad/s]
    (0 at 1 G; the ``yaw`` condition's rate is given separately)."""
    p = platform
    if trial.tilt_rate_deg_s > p.tilt_rate_max_deg_s:
        raise ExperimentError(
            f"--rates: a tilt rate of {trial.tilt_rate_deg_s:g} deg/s exceeds platform."
            f"tilt_rate_max_deg_s = {p.tilt_rate_max_deg_s:g} of {platform_name}"
        )
    omega = _core.omega_for_g_rad_s(trial.g_level_g, p.arm_radius_m) if trial.g_level_g > 1 else 0.0
    if math.degrees(omega) > _limit(p.yaw_rate_max_deg_s):
        raise ExperimentError(
            f"--g-levels: {trial.g_level_g:g} G needs an arm rate of {math.degrees(omega):.1f} deg/s, above "
            f"{LIMIT_FRACTION:g} x platform.yaw_rate_max_deg_s = {p.yaw_rate_max_deg_s:g} of {platform_name}"
        )
    theta = math.degrees(_core.theta_true_from_g_rad(trial.g_level_g))
    if (
        trial.axis == "pitch"
        and not p.tilt_min_deg <= theta - trial.max_tilt_deg <= theta + trial.max_tilt_deg <= (p.tilt_max_deg)
    ):
        raise ExperimentError(
            f"--max-tilt-deg: {trial.max_tilt_deg:g} deg about the aligned {theta:.1f} deg leaves "
            f"platform.tilt_min_deg/tilt_max_deg = {p.tilt_min_deg:g}/{p.tilt_max_deg:g} of {platform_name}"
        )
    return omega


def command_frame(
    trial: Trial,
    platform,
    platform_name: str = "desdemona",
    rate_hz: float = 20.0,
    settle_s: float = 30.0,
    hold_s: float = 5.0,
    return_rate_deg_s: float = 1.0,
    sham_tilt_s: float = 50.0,
    yaw_rate_deg_s: float = 0.0,
) -> pd.DataFrame:
    """The platform's motion for one trial (see the module docs), sampled at ``rate_hz``."""
    omega = check_trial(trial, platform, platform_name)
    radius = platform.arm_radius_m
    if trial.condition == "yaw":
        omega, radius = math.radians(yaw_rate_deg_s), 0.0  # the cabin yaws at the centre: 1 G
        if yaw_rate_deg_s > _limit(platform.yaw_rate_max_deg_s):
            raise ExperimentError(
                f"--yaw-rate-deg-s: {yaw_rate_deg_s:g} deg/s is above {LIMIT_FRACTION:g} x "
                f"platform.yaw_rate_max_deg_s = {platform.yaw_rate_max_deg_s:g} of {platform_name}"
            )
    t_spin = spin_up_time_s(omega, radius, platform)
    rate = trial.tilt_rate_deg_s or 1.0  # as listed (check_trial: within the drive's limit)
    acc = onset_acc_deg_s2(rate, platform)
    ret = min(return_rate_deg_s, _limit(platform.tilt_rate_max_deg_s))
    top = trial.max_tilt_deg
    t_tilt = ramp_time_s(rate, acc, top) if top else sham_tilt_s
    t_back = ramp_time_s(ret, acc, top) if top else 0.0
    t0 = t_spin + settle_s  # tilt onset
    t_ret = t0 + t_tilt + hold_s
    # The end on a whole sample, so the last sample is at rest exactly.
    t_end = math.ceil((t_ret + t_back + 5.0 + t_spin) * rate_hz - 1e-9) / rate_hz
    t_down = t_end - t_spin
    t = np.arange(round(t_end * rate_hz) + 1) / rate_hz

    def spin(u: np.ndarray) -> np.ndarray:
        if t_spin == 0:
            return np.full_like(u, omega)
        return omega * (1 - np.cos(np.pi * np.clip(u, 0.0, t_spin) / t_spin)) / 2

    w = np.where(t < t_down, spin(t), spin(t_end - t))
    if top:
        up, up_rate = _ramp(t - t0, rate, acc, top)
        down, down_rate = _ramp(t - t_ret, ret, acc, top)
        offset, offset_rate = up - down, up_rate - down_rate
    else:
        offset = offset_rate = np.zeros_like(t)
    theta_true = np.degrees(_theta_true_rad(w, radius))
    g = np.sqrt(1.0 + (w**2 * radius / _core.G0_M_S2) ** 2)
    true_rate = np.gradient(theta_true, t)
    signed, signed_rate = trial.direction * offset, trial.direction * offset_rate
    pitch = trial.axis == "pitch"
    return pd.DataFrame(
        {
            "t_s": t,
            "g_sim_g": g,
            "omega_centrifuge_rad_s": w,
            "theta_true_deg": theta_true,
            "theta_cabin_deg": theta_true + (signed if pitch else 0.0),
            "cabin_rate_deg_s": true_rate + (signed_rate if pitch else 0.0),
            "roll_cabin_deg": np.zeros_like(t) if pitch else signed,
            "roll_rate_deg_s": np.zeros_like(t) if pitch else signed_rate,
            "tilt_offset_deg": signed,
            "tilt_time_s": np.where(t >= t0, t - t0, np.nan),
            "axis": trial.axis,
        }
    )


def write_protocol(
    trials: list[Trial],
    folder: str | Path,
    platform_name: str = "desdemona",
    rate_hz: float = 20.0,
    settle_s: float = 30.0,
    hold_s: float = 5.0,
    return_rate_deg_s: float = 1.0,
    yaw_rate_deg_s: float = 0.0,
    suffix: str = ".parquet",
    progress=None,
) -> list[Path]:
    """Write ``folder/tilt_trials.csv`` (the import format, responses empty) and
    ``folder/commands/<subject>_<session>_<trial>.parquet`` per trial, each atomically with
    its provenance (platform, trial, timing). Every trial is checked before anything is
    written, so a refused protocol leaves no partial set of files."""
    from coham.experiment.csvio import to_csv

    cfg = default_config(platform_name)
    for tr in trials:
        check_trial(tr, cfg.platform, platform_name)
    folder = Path(folder)
    paths = []
    sham: dict[tuple[str, str], float] = {}
    for tr in trials:
        if not tr.catch:
            sham.setdefault((tr.subject, tr.session), tr.max_tilt_deg / tr.tilt_rate_deg_s)
    timing = {
        "rate_hz": rate_hz,
        "settle_s": settle_s,
        "hold_s": hold_s,
        "return_rate_deg_s": return_rate_deg_s,
    }
    for tr in trials:
        df = command_frame(
            tr,
            cfg.platform,
            platform_name,
            sham_tilt_s=sham.get((tr.subject, tr.session), 50.0),
            yaw_rate_deg_s=yaw_rate_deg_s,
            **timing,
        )
        meta = provenance.make(
            "tilt-protocol",
            platform_name,
            {"platform": cfg.to_dict()["platform"]},
            None,
            rate_hz,
            trial={k: v for k, v in tr.as_row().items() if v != ""},
            timing={**timing, "yaw_rate_deg_s": yaw_rate_deg_s, "limit_fraction": LIMIT_FRACTION},
        )
        paths.append(write_table(df, folder / "commands" / tr.command_name(suffix), meta))
        if progress is not None:
            progress()
    rows = [tr.as_row() for tr in trials]
    paths.insert(0, write_text(to_csv("tilt_trials", rows), folder / "tilt_trials.csv"))
    return paths
