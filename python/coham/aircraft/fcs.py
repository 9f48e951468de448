"""An F-16-like Nz-command flight control law, written by us (the JSBSim F-16 has none: its
stick drives the elevator with alpha/q feedback and gives only ~5.8 G at 400 kt).

Stick force [lbf] -> commanded Nz through the **core's stick table** (the one COHAM's G-lead
uses, so cueing and aircraft can never disagree) -> +9/-3 G limits -> first-order command
prefilter -> PI on the Nz error plus pitch-rate damping, gain-scheduled on dynamic pressure
(1/qbar), with an angle-of-attack limiter -> elevator (FBW override). Roll: a roll-rate command
from the roll stick (3 lbf breakout, 20 deg/s at 25 lbf, 300 deg/s at 75 lbf; docs/physics.md §4),
closed with proportional feedback on roll rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coham.config import CueConfig

#: Roll stick law: force [lbf] -> roll-rate command [deg/s] (odd-symmetric).
ROLL_STICK_LBF = (0.0, 3.0, 25.0, 75.0)
ROLL_RATE_DEG_S = (0.0, 0.0, 20.0, 300.0)


@dataclass(frozen=True)
class FcsGains:
    """Gains of the Nz law at the reference dynamic pressure, and its limits. Tuned here on
    4 and 7 G pulls with 1.2 s onsets (overshoot 0.2 / 0.3 G); not the real F-16's values."""

    nz_max_g: float = 9.0
    nz_min_g: float = -3.0
    prefilter_tau_s: float = 0.12
    kp_per_g: float = 0.15  # elevator_norm per G of Nz error
    ki_per_g_s: float = 0.2  # elevator_norm per G*s
    kq_s: float = 0.4  # elevator_norm per rad/s of pitch rate (damping)
    qbar_ref_psf: float = 495.0  # 400 KTAS at 3000 ft
    alpha_limit_deg: float = 25.0
    k_alpha_per_deg: float = 0.05
    k_roll_per_deg_s: float = 0.02  # aileron_norm per deg/s of roll-rate error
    k_roll_ff_per_deg_s: float = 0.004


class NzLaw:
    """Discrete Nz-command law; :meth:`step` returns (elevator_norm, aileron_norm, nz_cmd_g)."""

    def __init__(self, config: CueConfig, dt_s: float, gains: FcsGains | None = None) -> None:
        self.g = gains or FcsGains()
        self.dt_s = dt_s
        self._sx = np.asarray(config.stick_law.stick_pitch_lbf)
        self._sy = np.asarray(config.stick_law.nz_incremental_g)
        self._a_pre = math.exp(-dt_s / self.g.prefilter_tau_s)
        self.reset()

    def reset(self, nz_g: float = 1.0) -> None:
        self.nz_cmd_f = nz_g
        self.integral = 0.0

    def nz_command_g(self, stick_pitch_lbf: float) -> float:
        """1 G + the stick table's incremental Nz, within the +9/-3 G limits."""
        nz = 1.0 + float(np.interp(stick_pitch_lbf, self._sx, self._sy))
        return min(max(nz, self.g.nz_min_g), self.g.nz_max_g)

    def nz_command_array_g(self, stick_pitch_lbf: np.ndarray) -> np.ndarray:
        """:meth:`nz_command_g` of every sample at once, the same doubles (``np.interp`` computes
        each sample alike; the clamp is the same ``max`` then ``min``)."""
        nz = 1.0 + np.interp(np.asarray(stick_pitch_lbf, dtype=float), self._sx, self._sy)
        return np.minimum(np.maximum(nz, self.g.nz_min_g), self.g.nz_max_g)

    def step(
        self, stick_pitch_lbf: float, stick_roll_lbf: float, s: dict[str, float]
    ) -> tuple[float, float, float]:
        g = self.g
        nz_cmd = self.nz_command_g(stick_pitch_lbf)
        self.nz_cmd_f = self._a_pre * self.nz_cmd_f + (1.0 - self._a_pre) * nz_cmd
        sched = g.qbar_ref_psf / max(s["qbar_psf"], 50.0)
        err = self.nz_cmd_f - s["nz_cg_g"]
        pitch_up = sched * (g.kp_per_g * err + g.ki_per_g_s * self.integral - g.kq_s * s["q_rad_s"])
        if s["alpha_deg"] > g.alpha_limit_deg:
            pitch_up -= g.k_alpha_per_deg * (s["alpha_deg"] - g.alpha_limit_deg)
        elevator = -pitch_up  # JSBSim: negative elevator_norm = nose up
        if -1.0 < elevator < 1.0 or (elevator >= 1.0) == (err > 0):  # anti-windup
            self.integral += err * self.dt_s
        elevator = min(max(elevator, -1.0), 1.0)
        p_cmd = math.copysign(
            float(np.interp(abs(stick_roll_lbf), ROLL_STICK_LBF, ROLL_RATE_DEG_S)), stick_roll_lbf
        )
        p = math.degrees(s["p_rad_s"])
        aileron = g.k_roll_ff_per_deg_s * p_cmd + g.k_roll_per_deg_s * (p_cmd - p)
        return elevator, min(max(aileron, -1.0), 1.0), nz_cmd


def roll_stick_for_rate_lbf(rate_deg_s: float) -> float:
    """Inverse roll stick law (for the pilot): roll-rate command [deg/s] -> force [lbf]."""
    f = float(np.interp(abs(rate_deg_s), ROLL_RATE_DEG_S[1:], ROLL_STICK_LBF[1:])) if rate_deg_s else 0.0
    return math.copysign(f, rate_deg_s)
