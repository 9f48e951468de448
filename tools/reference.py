"""Independent numpy/scipy reference of the paper's cueing, on an ideal (unlimited) platform.

Written from the paper and docs/physics.md, not from the Rust code: vectorised numpy, ``np.interp``
for the tables and lookup, ``scipy.signal.cont2discrete`` + ``dlsim`` for LP2. Used to build the
golden vectors (``gen_golden.py``) and as the numpy/scipy pipeline in the throughput benchmark.

Discrete conventions shared with the core (documented in the README): rates and accelerations
are backward differences over ``dt_s``; the run starts trimmed (at rest) on its first sample.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

G0_M_S2 = 9.80665
G_SCALE = (np.array([1.0, 9.0]), np.array([1.4, 3.0]))
STICK_LAW = (np.array([-17.0, -1.0, 2.0, 32.0]), np.array([-4.0, 0.0, 0.0, 8.0]))
COHAM = {"caz_deg": 5.0, "g_floor_g": 1.8, "g_low_g": 1.4, "lp2_damping": 1.0, "lp2_natural_freq_rad_s": 1.0}


def omega_for_g_rad_s(g_level_g, radius_m):
    """Yaw rate [rad/s] for a G-level at radius [m] with a_t = 0 (a_R = g sqrt(G^2 - 1))."""
    g = np.asarray(g_level_g, dtype=float)
    return np.sqrt(G0_M_S2 * np.sqrt(np.maximum(g * g - 1.0, 0.0)) / radius_m)


def lp2_discrete(damping, natural_freq_rad_s, dt_s):
    """ZOH discretisation of wn^2/(s^2 + 2 zeta wn s + wn^2), state [y, dy/dt]."""
    wn, z = natural_freq_rad_s, damping
    a = np.array([[0.0, 1.0], [-wn * wn, -2.0 * z * wn]])
    b = np.array([[0.0], [wn * wn]])
    c = np.array([[1.0, 0.0]])
    d = np.array([[0.0]])
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt_s, method="zoh")
    return ad, bd, cd, dd


def lp2_filter(u, damping, natural_freq_rad_s, dt_s, y0=None):
    """LP2 of ``u`` starting in steady state at ``y0`` (default ``u[0]``)."""
    ad, bd, cd, dd = lp2_discrete(damping, natural_freq_rad_s, dt_s)
    y0 = u[0] if y0 is None else y0
    _, y, _ = signal.dlsim((ad, bd, cd, dd, dt_s), u, x0=np.array([y0, 0.0]))
    return y[:, 0]


def lp2_filter_fast(u, damping, natural_freq_rad_s, dt_s, y0=None):
    """The same LP2 through ``scipy.signal.lfilter`` (a C loop) on the ZOH transfer function:
    the fastest plain scipy route, used by the throughput benchmark."""
    wn, z = natural_freq_rad_s, damping
    num, den, _ = signal.cont2discrete(([wn * wn], [1.0, 2.0 * z * wn, wn * wn]), dt_s, method="zoh")
    b = np.squeeze(num)
    y0 = u[0] if y0 is None else y0
    return signal.lfilter(b, den, u, zi=signal.lfilter_zi(b, den) * y0)[0]


#: The core's default input conditioning ([conditioning]: mode auto, 5 Hz on both channels).
CONDITIONING_HZ = (5.0, 5.0)


def condition(nz_g, stick_lbf, dt_s, cutoffs_hz=CONDITIONING_HZ):
    """The input conditioning written from its definition with scipy: each channel through
    ``scipy.signal.butter(4, fc, fs=1/dt_s)`` (bilinear, pre-warped), started settled on the
    first sample (``sosfilt_zi``)."""
    out = []
    for x, fc in zip((nz_g, stick_lbf), cutoffs_hz, strict=True):
        x = np.asarray(x, dtype=float)
        sos = signal.butter(4, min(fc, 0.4 / dt_s), fs=1.0 / dt_s, output="sos")
        out.append(signal.sosfilt(sos, x, zi=signal.sosfilt_zi(sos) * x[0])[0])
    return out[0], out[1]


def dynamic_lookup_deg(g_act_g, g_low_g, g_max_g, caz_deg):
    """U_COHAM [deg] = interp(G_act; [g_low, G_max] -> [+caz, -caz]), clamped."""
    g_act_g = np.asarray(g_act_g, dtype=float)
    g_max_g = np.broadcast_to(np.asarray(g_max_g, dtype=float), g_act_g.shape)
    out = np.empty_like(g_act_g)
    collapsed = g_max_g - g_low_g <= 1e-9
    out[collapsed] = np.where(g_act_g[collapsed] <= g_low_g, caz_deg, -caz_deg)
    ok = ~collapsed
    for i in np.flatnonzero(ok):  # np.interp needs a scalar x-vector per sample
        out[i] = np.interp(g_act_g[i], [g_low_g, g_max_g[i]], [caz_deg, -caz_deg])
    return out


def holly_rad_s2(theta, theta_dot, theta_ddot, omega, omega_dot):
    """Holly's head angular accelerations (paper Eq. holly) [rad/s^2]."""
    s, c = np.sin(theta), np.cos(theta)
    return (
        theta_ddot,
        omega * theta_dot * c + omega_dot * s,
        -omega * theta_dot * s + omega_dot * c,
    )


def backward_diff(x, dt_s, first=0.0):
    """(x[k] - x[k-1]) / dt with ``first`` at k = 0 (the run starts at rest)."""
    d = np.empty_like(x)
    d[0] = first
    d[1:] = np.diff(x) / dt_s
    return d


DESDEMONA = {
    "arm_radius_m": 4.0,
    "yaw_rate_max_deg_s": 155.0,
    "yaw_acc_max_deg_s2": 45.0,
    "yaw_jerk_max_deg_s3": math.inf,
    "tilt_min_deg": -180.0,
    "tilt_max_deg": 180.0,
    "tilt_rate_max_deg_s": 90.0,
    "tilt_acc_max_deg_s2": 90.0,
}


def follow(cmd, dt_s, lo, hi, rate_max, acc_max):
    """Rate- and acceleration-limited follower, a plain-Python transcription of the law in the
    README ("Platform limits"): desired velocity = command rate + the discrete braking velocity
    ``w = -a dt + sqrt((a dt)^2 + 2 a |e_rel|)``, clipped to the rate limit and to ``v +- a dt``.
    Starts at rest on the first (clipped) command. Returns position, rate, acceleration."""
    n = len(cmd)
    xs, vs, acs = np.empty(n), np.empty(n), np.empty(n)
    x = min(max(float(cmd[0]), lo), hi)
    v, prev = 0.0, x
    for k in range(n):
        c = min(max(float(cmd[k]), lo), hi)
        v_ff_raw = (c - prev) / dt_s
        v_ff = min(max(v_ff_raw, -rate_max), rate_max)
        e_rel = (prev - x) if v_ff == v_ff_raw else (c - x) - v_ff * dt_s
        w = abs(e_rel) / dt_s
        if math.isfinite(acc_max):
            ad = acc_max * dt_s
            w = min(w, -ad + math.sqrt(ad * ad + 2.0 * acc_max * abs(e_rel)))
        v_des = v_ff + w if e_rel >= 0 else v_ff - w
        v_new = min(max(v_des, -rate_max), rate_max)
        v_new = min(max(v_new, v - acc_max * dt_s), v + acc_max * dt_s)
        x_new = min(max(x + v_new * dt_s, lo), hi)
        v_new = (x_new - x) / dt_s
        xs[k], vs[k], acs[k] = x_new, v_new, (v_new - v) / dt_s
        x, v, prev = x_new, v_new, c
    return xs, vs, acs


def tilt_columns(omega, theta_true, theta_cmd, theta_cabin, rate, acc):
    """The output columns a tilt command and its followed cabin give (rad in, deg out)."""
    deg = np.degrees
    return {
        "omega_centrifuge_rad_s": omega,
        "theta_true_deg": deg(theta_true),
        "theta_cmd_deg": deg(theta_cmd),
        "theta_cabin_deg": deg(theta_cabin),
        "mismatch_deg": deg(theta_cabin - theta_true),
        "cabin_rate_deg_s": deg(rate),
        "cabin_acc_deg_s2": deg(acc),
        "coriolis_deg_s2": deg(omega * rate),
    }


def cue_reference(
    nz_g, stick_pitch_lbf, dt_s, filter_name, radius_m=4.0, coham=None, fast=True, platform=None
):
    """Rocket Man or COHAM on an ideal platform; returns a dict of CLI-named columns (deg, G).

    ``fast=False`` (golden vectors) uses ``dlsim`` and a per-sample ``np.interp`` lookup, the
    most literal route; ``fast=True`` (benchmark) uses ``lfilter`` and a vectorised lookup.
    ``platform`` (a dict like :data:`DESDEMONA`) adds the yaw and tilt followers, which are
    sequential: numpy cannot vectorise them, so they run as Python loops (:func:`follow`).
    """
    p = dict(COHAM, **(coham or {}))
    nz_g = np.asarray(nz_g, dtype=float)
    stick = np.asarray(stick_pitch_lbf, dtype=float)
    g_demand = np.interp(nz_g, *G_SCALE)
    if platform is not None:
        radius_m = platform["arm_radius_m"]
    omega = omega_for_g_rad_s(g_demand, radius_m)
    if platform is None:
        omega_dot = backward_diff(omega, dt_s)
    else:
        r = np.radians
        omega, omega_dot, _ = follow(
            omega,
            dt_s,
            0.0,
            r(platform["yaw_rate_max_deg_s"]),
            r(platform["yaw_acc_max_deg_s2"]),
            r(platform["yaw_jerk_max_deg_s3"]),
        )
    a_r = omega**2 * radius_m
    a_t = omega_dot * radius_m
    g_act = np.sqrt(a_r**2 + G0_M_S2**2) / G0_M_S2
    theta_true = np.arctan2(a_r, G0_M_S2)
    g_lead = np.interp(1.0 + np.interp(stick, *STICK_LAW), *G_SCALE)
    out = {}
    if filter_name == "coham":
        g_max_unf = np.maximum(np.maximum(g_act, g_lead), p["g_floor_g"])
        lp2 = lp2_filter_fast if fast else lp2_filter
        g_max = lp2(g_max_unf, p["lp2_damping"], p["lp2_natural_freq_rad_s"], dt_s)
        if fast:
            width = g_max - p["g_low_g"]
            frac = np.clip((g_act - p["g_low_g"]) / np.where(width > 1e-9, width, 1.0), 0.0, 1.0)
            u_deg = np.where(
                width > 1e-9,
                p["caz_deg"] - 2.0 * p["caz_deg"] * frac,
                np.where(g_act <= p["g_low_g"], p["caz_deg"], -p["caz_deg"]),
            )
        else:
            u_deg = dynamic_lookup_deg(g_act, p["g_low_g"], g_max, p["caz_deg"])
        theta_cabin = theta_true + np.radians(u_deg)
        out.update(g_lead_g=g_lead, g_max_unf_g=g_max_unf, g_max_filt_g=g_max, u_cmd_deg=u_deg)
    elif filter_name == "rocketman":
        theta_cabin = theta_true.copy()
    else:
        raise ValueError(f"filter: expected 'coham' or 'rocketman', got {filter_name!r}")
    if platform is None:
        rate = backward_diff(theta_cabin, dt_s)
        acc = backward_diff(rate, dt_s)
    else:
        r = np.radians
        theta_cabin, rate, acc = follow(
            theta_cabin,
            dt_s,
            r(platform["tilt_min_deg"]),
            r(platform["tilt_max_deg"]),
            r(platform["tilt_rate_max_deg_s"]),
            r(platform["tilt_acc_max_deg_s2"]),
        )
    ax, ay, az = holly_rad_s2(theta_cabin, rate, acc, omega, omega_dot)
    deg = np.degrees
    base = {
        "g_sim_g": np.sqrt(a_t**2 + a_r**2 + G0_M_S2**2) / G0_M_S2,
        "omega_centrifuge_rad_s": omega,
        "theta_true_deg": deg(theta_true),
        "theta_cabin_deg": deg(theta_cabin),
        "mismatch_deg": deg(theta_cabin - theta_true),
        "cabin_rate_deg_s": deg(rate),
        "cabin_acc_deg_s2": deg(acc),
        "alpha_x_deg_s2": deg(ax),
        "alpha_y_deg_s2": deg(ay),
        "alpha_z_deg_s2": deg(az),
        "coriolis_deg_s2": deg(omega * rate),
    }
    base.update(out)
    return base
