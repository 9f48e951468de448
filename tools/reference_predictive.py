"""Independent Python reference of ``predictive`` (golden vectors and the solver cross-check),
written from its documentation (``docs/filters.md`` and the module docs of
``filters/predictive/``): the forecast as a plain-Python loop, the horizon problem built as a
sparse QP in the textbook form (epigraph variable for the peak, slack variables for the tube) and
solved by **Clarabel** (a different solver from the core's Riccati interior point), the plan
followed between replans, and the tube guard of :mod:`reference_smooth`.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import reference as ref
import reference_smooth as rs
import scipy.linalg
import scipy.sparse as sp

#: predictive's defaults (section [predictive]).
PREDICTIVE = {
    "horizon_s": 2.4,
    "knots": 24,
    "replan_s": 0.05,
    "aircraft_natural_freq_rad_s": 4.0,
    "aircraft_damping": 0.8,
    "stick_lead_s": 0.5,
    "stick_rate_tau_s": 0.2,
    "nz_rate_tau_s": 0.05,
    "rate_weight": 0.4,
    "peak_weight": 1.2,
    "acc_weight": 0.0002,
    "deviation_weight": 13.0,
    "terminal_weight": 24.0,
    "tube_margin_deg": 0.1,
    "acc_reserve_norm": 0.06,
}
TUBE_LINEAR, TUBE_QUADRATIC = 5e4, 1e4


def solve_problem(pb: dict) -> dict:
    """One horizon problem (the dict ``coham._core.predictive_trace`` gives) solved by Clarabel.

    Variables ``[a (M), e (M), v (M), s (M), p]``: rate steps, deviations, rates, tube slacks,
    the peak. Returns the plan (``a``, ``e``, ``v``) and the objective value.
    """
    m, h, w = pb["knots"], pb["h_s"], pb["weights"]
    om = np.asarray(pb["omega_rad_s"], dtype=float)
    c = np.asarray(pb["caz_deg"], dtype=float)
    u = np.asarray(pb["u_pref_deg"], dtype=float)
    dth = np.asarray(pb["dtheta_deg"], dtype=float)
    ia, ie, iv, isl, ip = 0, m, 2 * m, 3 * m, 4 * m
    n = 4 * m + 1
    rows, cols, vals, b = [], [], [], []
    for j in range(m):
        r = len(b)
        rows += [r, r]
        cols += [ie + j, ia + j]
        vals += [1.0, -h / 2]
        rhs = dth[j]
        if j > 0:
            rows += [r, r]
            cols += [ie + j - 1, iv + j - 1]
            vals += [-1.0, -h]
        else:
            rhs += pb["e0_deg"] + h * pb["v0_deg_s"]
        b.append(rhs)
        r = len(b)
        rows += [r, r]
        cols += [iv + j, ia + j]
        vals += [1.0, -1.0]
        rhs = 0.0
        if j > 0:
            rows.append(r)
            cols.append(iv + j - 1)
            vals.append(-1.0)
        else:
            rhs = pb["v0_deg_s"]
        b.append(rhs)
    a_eq = sp.csc_matrix((vals, (rows, cols)), shape=(len(b), n))
    eye = sp.eye(n, format="csr")
    amax = pb["acc_max_deg_s2"] * h
    vmax = pb["rate_max_deg_s"]
    d = sp.csr_matrix((om, (np.arange(m), iv + np.arange(m))), shape=(m, n))
    pc = sp.csr_matrix((np.ones(m), (np.arange(m), np.full(m, ip))), shape=(m, n))
    blocks = [
        eye[ia : ia + m],
        -eye[ia : ia + m],
        eye[iv : iv + m],
        -eye[iv : iv + m],
        eye[ie : ie + m] - eye[isl : isl + m],
        -eye[ie : ie + m] - eye[isl : isl + m],
        -eye[isl : isl + m],
        d - pc,
        -d - pc,
    ]
    g = np.concatenate(
        [np.full(m, amax)] * 2 + [np.full(m, vmax)] * 2 + [c, c, np.zeros(m), np.zeros(m), np.zeros(m)]
    )
    a_in = sp.vstack(blocks).tocsc()
    pdiag = np.zeros(n)
    q = np.zeros(n)
    pdiag[iv : iv + m] = 2 * h * w["rate"] * om**2
    pdiag[ia : ia + m] = 2 * w["acc"] / h
    pdiag[ie : ie + m] = 2 * h * w["deviation"]
    q[ie : ie + m] = -2 * h * w["deviation"] * u
    pdiag[ie + m - 1] += 2 * w["terminal"]
    q[ie + m - 1] += -2 * w["terminal"] * u[-1]
    pdiag[isl : isl + m] = 2 * h * w["tube_quadratic"]
    q[isl : isl + m] = h * w["tube_linear"]
    q[ip] = w["peak"]
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(
        sp.diags(pdiag).tocsc(),
        q,
        sp.vstack([a_eq, a_in]).tocsc(),
        np.concatenate([b, g]),
        [clarabel.ZeroConeT(a_eq.shape[0]), clarabel.NonnegativeConeT(a_in.shape[0])],
        st,
    ).solve()
    x = np.asarray(sol.x)
    return {"a": x[ia : ia + m], "e": x[ie : ie + m], "v": x[iv : iv + m], "status": str(sol.status)}


def objective(pb: dict, a, e, v) -> float:
    """The horizon objective at a plan (the tube slack at its optimum, ``max(|e| - c, 0)``)."""
    h, w = pb["h_s"], pb["weights"]
    om, c, u = (np.asarray(pb[k], dtype=float) for k in ("omega_rad_s", "caz_deg", "u_pref_deg"))
    a, e, v = (np.asarray(x, dtype=float) for x in (a, e, v))
    s = np.maximum(np.abs(e) - c, 0.0)
    return float(
        np.sum(h * w["rate"] * (om * v) ** 2)
        + np.sum(w["acc"] / h * a**2)
        + np.sum(h * w["deviation"] * (e - u) ** 2)
        + w["terminal"] * (e[-1] - u[-1]) ** 2
        + np.sum(h * (w["tube_linear"] * s + w["tube_quadratic"] * s * s))
        + w["peak"] * np.max(np.abs(om * v))
    )


def cue_predictive(nz_g, stick_pitch_lbf, dt_s, platform, caz_deg=5.0):
    """``predictive`` on ``platform`` (a dict like :data:`reference.DESDEMONA`); returns a dict
    of CLI-named columns."""
    p = PREDICTIVE
    sm = rs.SMOOTH
    r = np.radians
    plat = platform
    radius = plat["arm_radius_m"]
    yaw_rate, yaw_acc = r(plat["yaw_rate_max_deg_s"]), r(plat["yaw_acc_max_deg_s2"])
    a = rs.arm(nz_g, stick_pitch_lbf, dt_s, plat, sm["g_floor_g"])
    nz, stick, omega_cmd = a["nz"], a["stick"], a["omega_cmd"]
    omega, omega_dot, k_s2 = a["omega"], a["omega_dot"], a["k_s2"]
    g_act, theta_true, theta_rate, g_unf = a["g_act"], a["theta_true"], a["theta_rate"], a["g_unf"]
    # LP2 state x[k+1] (the G_max of the next sample), as the preferred deviation uses it.
    ad, bd, _, _ = ref.lp2_discrete(sm["lp2_damping"], sm["lp2_natural_freq_rad_s"], dt_s)
    lp2 = np.array([g_unf[0], 0.0])
    caz = r(caz_deg)
    c_nom_deg = caz_deg - sm["nominal_margin_deg"]
    v_max, a_max = r(plat["tilt_rate_max_deg_s"]), r(plat["tilt_acc_max_deg_s2"])
    lo_t, hi_t = r(plat["tilt_min_deg"]), r(plat["tilt_max_deg"])
    reserve = p["acc_reserve_norm"]
    m = int(p["knots"])
    h = p["horizon_s"] / m
    sub = min(max(math.floor(h / 0.025 + 0.5), 1), 8)  # round half away from zero, as libm
    hs = h / sub
    every = max(1, math.floor(p["replan_s"] / dt_s + 0.5))
    yaw_f = rs.Follower(hs, 0.0, yaw_rate, yaw_acc, r(plat["yaw_jerk_max_deg_s3"]), 0.0)
    nz_decay = math.exp(-dt_s / p["nz_rate_tau_s"])
    st_decay = math.exp(-dt_s / p["stick_rate_tau_s"])
    weights = {
        "rate": p["rate_weight"],
        "peak": p["peak_weight"],
        "acc": p["acc_weight"],
        "deviation": p["deviation_weight"],
        "terminal": p["terminal_weight"],
        "tube_linear": TUBE_LINEAR,
        "tube_quadratic": TUBE_QUADRATIC,
    }
    a_plan_max = plat["tilt_acc_max_deg_s2"] * (1.0 - reserve)
    # Initial state: at rest on coham-smooth's steady command.
    x0_cmd = theta_true[0] + r(c_nom_deg) * rs.lookup_norm(g_act[0], g_unf[0], sm)
    tilt = rs.Follower(dt_s, lo_t, hi_t, v_max, a_max, x0_cmd)
    plan = (x0_cmd, 0.0, np.zeros(m))
    age = 0
    nz_prev, nz_rate, st_prev, st_rate = nz[0], 0.0, stick[0], 0.0
    v_prev = 0.0
    wn, z = p["aircraft_natural_freq_rad_s"], p["aircraft_damping"]
    # The aircraft's lag stepped exactly over a sub-step: (Nz - Nz_cmd, Nz') <- Phi (.).
    phi = scipy.linalg.expm(np.array([[0.0, 1.0], [-wn * wn, -2.0 * z * wn]]) * hs)
    n = nz.size
    cmd = np.empty(n)
    a_brake = a_max * (1.0 - 0.5 * reserve)
    th_range = rs.theta_range(1.4, 3.0, plat["arm_radius_m"], yaw_rate)
    for k in range(n):
        lp2 = ad @ lp2 + bd[:, 0] * g_unf[k]  # coham-smooth's LP2 steps first
        nz_rate = nz_decay * nz_rate + (1 - nz_decay) * (nz[k] - nz_prev) / dt_s
        st_rate = st_decay * st_rate + (1 - st_decay) * (stick[k] - st_prev) / dt_s
        nz_prev, st_prev = nz[k], stick[k]
        x0, v0 = tilt.x, tilt.v
        a_p = (v0 - v_prev) / dt_s
        v_prev = v0
        if k % every == 0:
            # Forecast: stick trend held, second-order aircraft, Calc Gact, the arm's follower.
            nz_cmd = 1.0 + float(np.interp(stick[k] + st_rate * p["stick_lead_s"], *ref.STICK_LAW))
            lag = np.array([nz[k] - nz_cmd, nz_rate])
            ox, ov, oprev = omega[k], omega_dot[k], min(max(float(omega_cmd[k]), 0.0), yaw_rate)
            th, om_f, g_f = np.empty(m), np.empty(m), np.empty(m)
            for j in range(m):
                for _ in range(sub):
                    lag = phi @ lag
                    g = float(np.interp(nz_cmd + lag[0], *ref.G_SCALE))
                    ox, ov = yaw_f.step(float(ref.omega_for_g_rad_s(g, radius)), x=ox, v=ov, prev=oprev)
                    oprev = min(max(float(ref.omega_for_g_rad_s(g, radius)), 0.0), yaw_rate)
                xx = k_s2 * ox * ox
                th[j], om_f[j], g_f[j] = math.atan(xx), ox, math.sqrt(1 + xx * xx)
            prev_th = np.concatenate(([theta_true[k]], th[:-1]))
            # The plan starts at t_k: the cabin (known at t_{k-1}, its rate half a sample
            # earlier) carried there on its last acceleration.
            ax0, av0 = x0 + (v0 + a_p * dt_s) * dt_s, v0 + 1.5 * a_p * dt_s
            pb = {
                "knots": m,
                "h_s": h,
                "e0_deg": math.degrees(ax0 - theta_true[k]),
                "v0_deg_s": math.degrees(av0),
                "dtheta_deg": np.degrees(prev_th - th),
                "omega_rad_s": om_f,
                "caz_deg": np.full(m, caz_deg - p["tube_margin_deg"]),
                "u_pref_deg": np.array([c_nom_deg * rs.lookup_norm(g, lp2[0], sm) for g in g_f]),
                "acc_max_deg_s2": a_plan_max,
                "rate_max_deg_s": plat["tilt_rate_max_deg_s"],
                "weights": weights,
            }
            sol = solve_problem(pb)
            acc = np.clip(np.radians(sol["a"]) / h, -r(a_plan_max), r(a_plan_max))
            plan, age = (ax0, av0, acc), 0
        tau = age * dt_s
        age += 1
        px, pv, pa = plan
        t_acc, j = 0.0, 0
        while j < m - 1 and t_acc + h <= tau:
            px += pv * h + 0.5 * pa[j] * h * h
            pv += pa[j] * h
            t_acc += h
            j += 1
        rr = tau - t_acc
        target = px + pv * rr + 0.5 * pa[j] * rr * rr
        proposed = (target - x0) / dt_s
        # The tube guard, without anticipation (the plan has its own forecast): the true angle
        # keeps its present rate.
        w_now = theta_rate[k]
        c_guard = caz - r(sm["guard_margin_deg"])
        w = (w_now, w_now, w_now)
        v = rs.guard_rate(proposed, x0, v0, theta_true[k], c_guard, w, a_brake, a_max, v_max, dt_s, th_range)
        cmd[k] = target if v == proposed else x0 + v * dt_s
        tilt.step(cmd[k])
    theta_cabin, rate, acc_c = ref.follow(cmd, dt_s, lo_t, hi_t, v_max, a_max)
    return ref.tilt_columns(omega, theta_true, cmd, theta_cabin, rate, acc_c)
