"""Independent Python reference of ``coham-smooth`` (golden vectors), written from its
documentation (``docs/filters.md``, the module docs of ``filters/coham_smooth.rs`` and
``filters/guard.rs``), not from the Rust code: scipy for LP2, plain-Python loops for the
followers, the C1 lookup and the braking envelope.

Per sample, in the core's order: the arm's follower (yaw), then the filter (it sees the arm
after its step and the cabin before its own), then the tilt follower.
"""

from __future__ import annotations

import math

import numpy as np
import reference as ref

#: coham-smooth's defaults (section [coham_smooth]).
SMOOTH = {
    "g_floor_g": 1.8,
    "g_low_g": 1.4,
    "lp2_damping": 1.0,
    "lp2_natural_freq_rad_s": 4.0,
    "soft_clamp_width_norm": 0.5,
    "deviation_filter_freq_rad_s": 60.0,
    "nominal_margin_deg": 0.3,
    "guard_margin_deg": 0.05,
    "acc_reserve_norm": 0.2,
    "lead_threshold_g": 0.1,
}


class Follower:
    """The rate- and acceleration-limited follower law of the README, one sample at a time."""

    def __init__(self, dt_s, lo, hi, rate_max, acc_max, x0):
        self.dt, self.lo, self.hi, self.rate, self.acc = dt_s, lo, hi, rate_max, acc_max
        self.x = min(max(x0, lo), hi)
        self.v = 0.0
        self.prev = self.x

    def step(self, cmd, x=None, v=None, prev=None):
        """Follow ``cmd``; with ``x``, ``v``, ``prev`` given, from that state without keeping it
        (a probe). Returns (x, v)."""
        keep = x is None
        x = self.x if x is None else x
        v = self.v if v is None else v
        prev = self.prev if prev is None else prev
        dt = self.dt
        c = min(max(cmd, self.lo), self.hi)
        v_ff_raw = (c - prev) / dt
        v_ff = min(max(v_ff_raw, -self.rate), self.rate)
        e_rel = (prev - x) if v_ff == v_ff_raw else (c - x) - v_ff * dt
        w = abs(e_rel) / dt
        if math.isfinite(self.acc):
            ad = self.acc * dt
            w = min(w, -ad + math.sqrt(ad * ad + 2.0 * self.acc * abs(e_rel)))
        v_des = v_ff + w if e_rel >= 0 else v_ff - w
        v_new = min(max(v_des, -self.rate), self.rate)
        v_new = min(max(v_new, v - self.acc * dt), v + self.acc * dt)
        x_new = min(max(x + v_new * dt, self.lo), self.hi)
        v_new = (x_new - x) / dt
        if keep:
            self.x, self.v, self.prev = x_new, v_new, c
        return x_new, v_new


def saturate(x, w, w_low=0.0):
    """C1 saturation: slope 1 through 0; towards G_max (x < 0) a cubic Hermite landing over the
    last ``w`` reaching -1 at x = -1 with zero slope; towards the baseline the same over ``w_low``
    (0: a plain clamp at +1, which G_act >= g_low never crosses)."""
    a, width = (-x, w) if x < 0 else (x, w_low)
    if a <= 1.0 - width:
        y = min(a, 1.0)
    elif a < 1.0:
        t = (a - (1.0 - width)) / width
        y = 1.0 - width + width * (t + t * t - t**3)
    else:
        y = 1.0
    return -y if x < 0 else y


def lookup_norm(g_act, g_max, p):
    width = g_max - p["g_low_g"]
    if not width > 1e-9:
        return 1.0 if g_act <= p["g_low_g"] else -1.0
    w_low = p["soft_clamp_width_norm"] if p.get("g_scale_min_g", 1.4) < p["g_low_g"] else 0.0
    return saturate(1.0 - 2.0 * (g_act - p["g_low_g"]) / width, p["soft_clamp_width_norm"], w_low)


def theta_range(g_lo, g_hi, radius_m, yaw_rate_max_rad_s):
    """The true angle's reachable range [rad]: atan(sqrt(G^2 - 1)) at the scaling's lowest and
    highest simulator G, capped by the arm's yaw-rate limit."""
    th = lambda g: math.atan(math.sqrt(max(g * g - 1.0, 0.0)))  # noqa: E731
    cap = (
        math.atan(radius_m * yaw_rate_max_rad_s**2 / 9.80665)
        if math.isfinite(yaw_rate_max_rad_s)
        else math.pi / 2
    )
    return min(th(g_lo), cap), min(th(g_hi), cap)


def envelope(x0, th, c, w_lo, w_hi, a_brake, dt, th_range=(-math.inf, math.inf)):
    """Range of the next cabin rate keeping the cabin able to stop inside [th - c, th + c] for
    true-angle rates in [w_lo, w_hi], stopping distance s^2 / (2 a) + s dt; a true angle that
    would pass the end of its range ``th_range`` stops there, and an edge that stops before the
    cabin has matched its rate only needs to be reached no sooner than it stops."""

    def closing(room):
        return a_brake * (-2.0 * dt + math.sqrt(4.0 * dt * dt + 2.0 * room / a_brake))

    def closing_until(room, w_abs, t_stop):
        s1 = closing(room)
        if not t_stop * a_brake < s1:
            return s1
        s2 = (room + 0.5 * a_brake * t_stop**2) / (t_stop + 2.0 * dt)
        return max(s2, s1) if a_brake * t_stop <= s2 <= w_abs + a_brake * t_stop else s1

    t_floor = max((th - th_range[0]) / -w_lo, 0.0) if w_lo < 0 else math.inf
    t_ceiling = max((th_range[1] - th) / w_hi, 0.0) if w_hi > 0 else math.inf
    room_hi = c - (x0 + w_lo * dt - th)
    hi = w_lo + closing_until(room_hi, -w_lo, t_floor) if room_hi >= 0 else w_lo + room_hi / dt
    room_lo = c + (x0 + w_hi * dt - th)
    lo = w_hi - closing_until(room_lo, w_hi, t_ceiling) if room_lo >= 0 else w_hi - room_lo / dt
    return lo, hi


def guard_rate(proposed, x0, v0, theta_true, c_guard, w, a_brake, a_max, v_max, dt_s, th_range):
    """The tube guard: ``proposed`` (the next cabin rate) narrowed to the braking envelope for
    true-angle rates ``w = (w_lo, w_hi, w_now)`` within the true angle's range ``th_range``; if
    that is empty, for the present rate alone; if that is empty too, its middle. Then the
    drive's own rate and acceleration limits."""
    w_lo, w_hi, w_now = w
    lo, hi = envelope(x0, theta_true, c_guard, w_lo, w_hi, a_brake, dt_s, th_range)
    if lo > hi:
        lo, hi = envelope(x0, theta_true, c_guard, w_now, w_now, a_brake, dt_s, th_range)
        if lo > hi:
            lo = hi = 0.5 * (lo + hi)
    acc_dt = a_max * dt_s * (1.0 - 1e-9)
    v = min(max(proposed, lo), hi)
    return min(max(v, max(v0 - acc_dt, -v_max)), min(v0 + acc_dt, v_max))


def arm(nz_g, stick_pitch_lbf, dt_s, plat, g_floor_g):
    """What every filter shares: Calc Gact, the arm's yaw follower, the true angle and its rate,
    G_lead and COHAM's ``G_maxunf`` (floor ``g_floor_g``); a dict of arrays (SI, rad)."""
    r = np.radians
    radius = plat["arm_radius_m"]
    nz = np.asarray(nz_g, dtype=float)
    stick = np.asarray(stick_pitch_lbf, dtype=float)
    g_demand = np.interp(nz, *ref.G_SCALE)
    omega_cmd = ref.omega_for_g_rad_s(g_demand, radius)
    omega, omega_dot, _ = ref.follow(
        omega_cmd,
        dt_s,
        0.0,
        r(plat["yaw_rate_max_deg_s"]),
        r(plat["yaw_acc_max_deg_s2"]),
        r(plat["yaw_jerk_max_deg_s3"]),
    )
    k_s2 = radius / ref.G0_M_S2
    xr = k_s2 * omega**2
    g_act = np.sqrt(1.0 + xr**2)
    g_lead = np.interp(1.0 + np.interp(stick, *ref.STICK_LAW), *ref.G_SCALE)
    return {
        "nz": nz,
        "stick": stick,
        "omega_cmd": omega_cmd,
        "omega": omega,
        "omega_dot": omega_dot,
        "k_s2": k_s2,
        "xr": xr,
        "g_act": g_act,
        "theta_true": np.arctan(xr),
        "theta_rate": 2.0 * k_s2 * omega * omega_dot / (1.0 + xr**2),
        "g_lead": g_lead,
        "g_unf": np.maximum(np.maximum(g_act, g_lead), g_floor_g),
    }


def cue_smooth(nz_g, stick_pitch_lbf, dt_s, platform, caz_deg=5.0, smooth=None):
    """coham-smooth on ``platform`` (a dict like :data:`reference.DESDEMONA`, or None for the
    ideal platform); returns a dict of CLI-named columns."""
    p = dict(SMOOTH, **(smooth or {}))
    plat = platform or {
        "arm_radius_m": 4.0,
        "yaw_rate_max_deg_s": math.inf,
        "yaw_acc_max_deg_s2": math.inf,
        "yaw_jerk_max_deg_s3": math.inf,
        "tilt_min_deg": -180.0,
        "tilt_max_deg": 180.0,
        "tilt_rate_max_deg_s": math.inf,
        "tilt_acc_max_deg_s2": math.inf,
    }
    r = np.radians
    a = arm(nz_g, stick_pitch_lbf, dt_s, plat, p["g_floor_g"])
    nz, omega, k_s2, xr = a["nz"], a["omega"], a["k_s2"], a["xr"]
    g_act, theta_true, theta_rate = a["g_act"], a["theta_true"], a["theta_rate"]
    g_lead, g_unf = a["g_lead"], a["g_unf"]
    g_max = ref.lp2_filter(g_unf, p["lp2_damping"], p["lp2_natural_freq_rad_s"], dt_s)
    caz = r(caz_deg)
    c_nom = caz - r(p["nominal_margin_deg"])
    c_guard = caz - r(p["guard_margin_deg"])
    v_max, a_max = r(plat["tilt_rate_max_deg_s"]), r(plat["tilt_acc_max_deg_s2"])
    lo_t, hi_t = r(plat["tilt_min_deg"]), r(plat["tilt_max_deg"])
    reserve = p["acc_reserve_norm"]
    yaw_acc = r(plat["yaw_acc_max_deg_s2"])
    # The default G scaling: simulator G 1.4 to 3.0.
    th_range = theta_range(1.4, 3.0, plat["arm_radius_m"], r(plat["yaw_rate_max_deg_s"]))

    n = nz.size
    u_raw = c_nom * np.array([lookup_norm(g_act[k], g_max[k], p) for k in range(n)])
    # The deviation's critically damped low-pass (dlsim: y[k] is the state before the update).
    nominal = theta_true + ref.lp2_filter(u_raw, 1.0, p["deviation_filter_freq_rad_s"], dt_s)
    cmd = np.empty(n)
    if not math.isfinite(a_max):
        # No acceleration limit: the command is the nominal one, kept inside the tube.
        cmd[:] = np.clip(nominal, theta_true - c_guard, theta_true + c_guard)
    else:
        approach = Follower(dt_s, lo_t, hi_t, v_max, a_max * (1.0 - reserve), nominal[0])
        tilt = Follower(dt_s, lo_t, hi_t, v_max, a_max, nominal[0])
        a_brake = a_max * (1.0 - 0.5 * reserve)
        nominal_prev = nominal[0]
        for k in range(n):
            x0, v0 = tilt.x, tilt.v
            xp, vp = approach.step(nominal[k], x=x0, v=v0, prev=nominal_prev)
            nominal_prev = nominal[k]
            w_now = theta_rate[k]
            jump = 2.0 * k_s2 * omega[k] / (1.0 + xr[k] ** 2) * yaw_acc
            w_lo, w_hi = min(w_now, 0.0), max(w_now, 0.0)
            if math.isfinite(jump):
                lead = g_lead[k] - g_act[k]
                if lead > p["lead_threshold_g"]:
                    w_hi = max(w_hi, jump)
                elif lead < -p["lead_threshold_g"]:
                    w_lo = min(w_lo, -jump)
            v = guard_rate(
                vp, x0, v0, theta_true[k], c_guard, (w_lo, w_hi, w_now), a_brake, a_max, v_max, dt_s, th_range
            )
            cmd[k] = xp if v == vp else x0 + v * dt_s
            tilt.step(cmd[k])
    if math.isfinite(a_max):
        theta_cabin, rate, acc = ref.follow(cmd, dt_s, lo_t, hi_t, v_max, a_max)
    else:
        theta_cabin = cmd
        rate = ref.backward_diff(cmd, dt_s)
        acc = ref.backward_diff(rate, dt_s)
    return {
        "g_act_g": g_act,
        **ref.tilt_columns(omega, theta_true, cmd, theta_cabin, rate, acc),
        "g_max_unf_g": g_unf,
        "g_max_filt_g": g_max,
        "u_cmd_deg": np.degrees(cmd - theta_true),
    }
