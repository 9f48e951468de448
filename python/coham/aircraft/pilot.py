"""A pilot model that flies a target G profile in level turns at constant speed.

Pitch: feed-forward (the stick force that commands the target G, inverting the stick table)
plus PI on the Nz error, through a first-order neuromuscular lag. Roll: to the level-turn bank
for the current G, ``acos(cos(theta)/Nz)``, corrected for altitude error, alternating the turn
direction each pull. Speed: an autothrottle. Optional seeded human variability: onset-rate and
peak scatter, timing jitter and stick tremor, so repeated rounds differ like real ones.

Push-overs: a target below 1 G cannot be flown as a level turn, so the pilot rolls wings level
and flies the target there, letting the altitude go; the altitude hold then brings the aircraft
back to the reference altitude, its extra vertical load rising at a limited rate. Targets of
1 G and above (all the pull scenarios) are flown exactly as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coham.aircraft.fcs import roll_stick_for_rate_lbf
from coham.config import CueConfig
from coham.errors import ConfigError


@dataclass(frozen=True)
class PilotGains:
    # The law tracks the command; the pilot mostly feeds forward and trims slowly (a stronger
    # PI here puts two integrators in series and the Nz response rings).
    kp_lbf_per_g: float = 0.5
    ki_lbf_per_g_s: float = 0.5
    neuromuscular_tau_s: float = 0.08
    k_bank_deg_s_per_deg: float = 2.5  # roll-rate command per degree of bank error
    k_alt_per_ft: float = 0.0015  # extra vertical load factor [G] per ft of altitude error
    k_alt_rate_per_ft_s: float = 0.01  # ... per ft/s of climb rate
    k_thr_per_kt: float = 0.03
    ki_thr_per_kt_s: float = 0.01
    tremor_lbf: float = 0.0  # RMS stick tremor when variability is on
    push_bank_full_deg: float = 10.0  # a push-over is flown in full within this bank ...
    push_bank_none_deg: float = 40.0  # ... and not at all beyond this one (roll out first)
    recovery_rate_g_s: float = 2.0  # after a push-over: rise of the altitude-hold vertical load


def inverse_stick_law(
    stick_lbf: np.ndarray, nz_inc_g: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray], float]:
    """Inverse of a stick law ``nz_inc_g(stick_lbf)`` (piecewise linear, non-decreasing, with or
    without a breakout): ``(aft, fwd, zero)``, where ``np.interp(inc, *aft)`` is the least aft
    force that gives ``inc > 0``, ``np.interp(inc, *fwd)`` the least forward force for
    ``inc < 0``, and ``zero`` the force for no increment (0 inside a breakout).

    Flat parts (a breakout, a saturation) are entered at their near end, so the pilot never
    pushes further than the table needs."""
    if stick_lbf.size < 2 or np.any(np.diff(nz_inc_g) < 0):
        raise ConfigError(
            "stick_law: the pilot model needs nz_incremental_g non-decreasing in stick_pitch_lbf "
            f"(got {nz_inc_g.tolist()} at {stick_lbf.tolist()})"
        )
    k = int(np.flatnonzero(nz_inc_g <= 0)[-1]) if np.any(nz_inc_g <= 0) else 0
    j = int(np.flatnonzero(nz_inc_g >= 0)[0]) if np.any(nz_inc_g >= 0) else stick_lbf.size - 1
    ay, ax = nz_inc_g[k:], stick_lbf[k:]
    keep = np.concatenate(([True], np.diff(ay) > 0))  # first point of each level: least force
    fy, fx = nz_inc_g[: j + 1], stick_lbf[: j + 1]
    keep_f = np.concatenate((np.diff(fy) > 0, [True]))  # last point of each level
    at_zero = float(np.interp(0.0, stick_lbf, nz_inc_g))
    if at_zero == 0.0:
        zero = 0.0
    elif at_zero < 0:  # the table's zero lies aft of neutral
        zero = float(np.interp(0.0, ay[keep], ax[keep]))
    else:
        zero = float(np.interp(0.0, fy[keep_f], fx[keep_f]))
    return (ay[keep], ax[keep]), (fy[keep_f], fx[keep_f]), zero


class Pilot:
    """Turns a target G (aircraft Nz) into pitch and roll stick forces and a throttle."""

    def __init__(
        self,
        config: CueConfig,
        dt_s: float,
        airspeed_kt: float,
        altitude_ft: float,
        trim_throttle: float,
        gains: PilotGains | None = None,
        seed: int | None = None,
    ) -> None:
        self.g = gains or PilotGains()
        self.dt_s = dt_s
        self._inv_aft, self._inv_fwd, self._zero_lbf = inverse_stick_law(
            np.asarray(config.stick_law.stick_pitch_lbf, dtype=float),
            np.asarray(config.stick_law.nz_incremental_g, dtype=float),
        )
        self.v_ref = airspeed_kt
        self.h_ref = altitude_ft
        self.trim_throttle = trim_throttle
        self.rng = np.random.default_rng(seed) if seed is not None else None
        self._a_nm = math.exp(-dt_s / self.g.neuromuscular_tau_s)
        self.stick = 0.0
        self.i_nz = 0.0
        self.i_v = 0.0
        self._tremor = 0.0
        # The vertical load [G] allowed to the altitude hold while it recovers from a push-over
        # (None: not recovering).
        self._vert_recovering: float | None = None

    def feedforward_lbf(self, nz_g: float) -> float:
        """The least stick force that commands ``nz_g`` in the stick table (full stick beyond
        the table's ends)."""
        inc = nz_g - 1.0
        if inc > 0:
            return float(np.interp(inc, *self._inv_aft))
        if inc < 0:
            return float(np.interp(inc, *self._inv_fwd))
        return self._zero_lbf

    def vertical_load_g(self, s: dict[str, float]) -> float:
        """The vertical load factor that holds the reference altitude: ``cos(pitch)`` corrected
        for the altitude error and the climb rate."""
        g = self.g
        theta = math.radians(s["pitch_deg"])
        return (
            math.cos(theta)
            + g.k_alt_per_ft * (self.h_ref - s["altitude_ft"])
            - g.k_alt_rate_per_ft_s * s["climb_rate_ft_s"]
        )

    def step(self, nz_target_g: float, turn_sign: float, s: dict[str, float]) -> tuple[float, float, float]:
        """Returns (stick_pitch_lbf, stick_roll_lbf, throttle_norm)."""
        g = self.g
        # Vertical load needed to hold altitude, then the Nz to fly: level turn or wings level.
        vert = self.vertical_load_g(s)
        if nz_target_g < 1.0:
            # Push-over: below what level flight needs, fly the target wings level and let the
            # altitude go (a level turn cannot be flown under 1 G). Roll out first: the push
            # comes in as the bank goes from `push_bank_none_deg` to `push_bank_full_deg`.
            full, none = g.push_bank_full_deg, g.push_bank_none_deg
            w = min(max((none - abs(s["bank_deg"])) / (none - full), 0.0), 1.0)
            nz_goal, bank = 1.0 - w * (1.0 - nz_target_g), 0.0
            self._vert_recovering = nz_goal
        else:
            if self._vert_recovering is not None:
                # After a push-over the altitude hold asks for a step of vertical load (the
                # aircraft is sinking): bring it in at a rate instead, from where the push ended.
                # Only the altitude demand is limited; a pull's target G is flown as it comes.
                cap = self._vert_recovering + g.recovery_rate_g_s * self.dt_s
                self._vert_recovering = cap if vert > cap else None
                vert = min(vert, cap)
            nz_goal = max(nz_target_g, vert)
            bank = math.degrees(math.acos(min(max(vert / nz_goal, -1.0), 1.0))) * turn_sign
        err = nz_goal - s["nz_cg_g"]
        self.i_nz += err * self.dt_s
        demand = self.feedforward_lbf(nz_goal) + g.kp_lbf_per_g * err + g.ki_lbf_per_g_s * self.i_nz
        if self.rng is not None and g.tremor_lbf > 0:
            self._tremor = (
                0.95 * self._tremor + g.tremor_lbf * math.sqrt(1 - 0.95**2) * self.rng.standard_normal()
            )
            demand += self._tremor
        self.stick = self._a_nm * self.stick + (1.0 - self._a_nm) * demand
        roll_rate = g.k_bank_deg_s_per_deg * (bank - s["bank_deg"])
        roll_rate = min(max(roll_rate, -180.0), 180.0)
        dv = self.v_ref - s["airspeed_true_kt"]
        self.i_v = min(max(self.i_v + dv * self.dt_s, -100.0), 100.0)
        throttle = self.trim_throttle + g.k_thr_per_kt * dv + g.ki_thr_per_kt_s * self.i_v
        return self.stick, roll_stick_for_rate_lbf(roll_rate), min(max(throttle, 0.0), 1.0)
