"""Build the golden vectors in ``testdata/golden/`` from the independent numpy/scipy reference.

Run: ``.venv/bin/python tools/gen_golden.py`` (``make golden``). Every CSV has unit-suffixed
headers; each case has a TOML beside it with its configuration. The Rust tests, the Python
tests and the C example read these same files.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference as ref  # noqa: E402
import reference_predictive  # noqa: E402
import reference_smooth  # noqa: E402
import synthetic  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "testdata" / "golden"


def write_csv(name: str, columns: dict[str, np.ndarray]) -> None:
    """Write columns with full double precision, atomically (temp file, then rename)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    path = OUT / name
    tmp = path.with_suffix(".csv.tmp")
    np.savetxt(tmp, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    tmp.replace(path)
    print(f"wrote {path.relative_to(OUT.parent.parent)} ({data.shape[0]} rows)")


def write_toml(name: str, text: str) -> None:
    path = OUT / name
    tmp = path.with_suffix(".toml.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def kinematics() -> None:
    g = np.repeat([1.0, 1.2, 1.4, 1.8, 2.0, 2.5, 3.0, 4.0, 6.0], 3)
    r = np.tile([4.0, 7.6, 8.0], 9)
    omega = ref.omega_for_g_rad_s(g, r)
    a_r = omega**2 * r
    write_csv(
        "omega_for_g.csv",
        {
            "g_level_g": g,
            "radius_m": r,
            "omega_rad_s": omega,
            "theta_true_deg": np.degrees(np.arctan2(a_r, ref.G0_M_S2)),
        },
    )
    om, omd = np.meshgrid([0.0, 1.0, 1.55, 2.06, 2.63], [-0.8, 0.0, 0.3, 0.8])
    om, omd = om.ravel(), omd.ravel()
    r = np.full_like(om, 4.0)
    a_r, a_t = om**2 * r, omd * r
    gia = np.sqrt(a_t**2 + a_r**2 + ref.G0_M_S2**2)
    write_csv(
        "kinematics_grid.csv",
        {
            "omega_rad_s": om,
            "omega_dot_rad_s2": omd,
            "radius_m": r,
            "g_level_g": gia / ref.G0_M_S2,
            "theta_true_deg": np.degrees(np.arctan(a_r / ref.G0_M_S2)),
            "a_t_misalignment_deg": np.degrees(np.arctan(a_t / np.sqrt(a_r**2 + ref.G0_M_S2**2))),
            "gia_tilt_deg": np.degrees(np.arccos(ref.G0_M_S2 / gia)),
        },
    )


def lp2() -> None:
    dt = 0.01
    t = np.arange(1500) * dt
    u = np.where(t >= 0.5, 1.0, 0.0) + np.where(t >= 8.0, 1.5, 0.0)
    cols = {"t_s": t, "u": u}
    lines = [f"dt_s = {dt}", "natural_freq_rad_s = 1.0", "u_before = 0.0", ""]
    for z, tag in [(0.5, "0p5"), (1.0, "1"), (2.0, "2")]:
        cols[f"y_zeta_{tag}"] = ref.lp2_filter(u, z, 1.0, dt, y0=0.0)
        ad, bd, _, _ = ref.lp2_discrete(z, 1.0, dt)
        lines += [
            f"[zeta_{tag}]",
            f"damping = {z}",
            f"ad = [{float(ad[0, 0])!r}, {float(ad[0, 1])!r}, {float(ad[1, 0])!r}, {float(ad[1, 1])!r}]",
            f"bd = [{float(bd[0, 0])!r}, {float(bd[1, 0])!r}]",
            "",
        ]
    write_csv("lp2_step.csv", cols)
    write_toml(
        "lp2_step.toml", "# LP2 step responses: scipy cont2discrete(zoh) + dlsim.\n" + "\n".join(lines)
    )


def lookup_and_stick() -> None:
    ga, gm = np.meshgrid(np.linspace(1.0, 3.2, 23), [1.0, 1.4, 1.8, 2.2, 3.0])
    ga, gm = ga.ravel(), gm.ravel()
    write_csv(
        "lookup.csv",
        {
            "g_act_g": ga,
            "g_max_g": gm,
            "u_coham_deg": ref.dynamic_lookup_deg(ga, 1.4, gm, 5.0),
        },
    )
    s = np.linspace(-25.0, 40.0, 66)
    inc = np.interp(s, *ref.STICK_LAW)
    write_csv(
        "stick_law.csv",
        {
            "stick_pitch_lbf": s,
            "nz_incremental_g": inc,
            "g_lead_g": np.interp(1.0 + inc, *ref.G_SCALE),
        },
    )


def holly() -> None:
    rng = np.random.default_rng(20261213)
    n = 40
    th = rng.uniform(-10, 80, n)
    thd = rng.uniform(-40, 40, n)
    thdd = rng.uniform(-90, 90, n)
    om = rng.uniform(0, 2.7, n)
    omd = rng.uniform(-0.8, 0.8, n)
    ax, ay, az = ref.holly_rad_s2(np.radians(th), np.radians(thd), np.radians(thdd), om, omd)
    write_csv(
        "holly.csv",
        {
            "theta_deg": th,
            "theta_dot_deg_s": thd,
            "theta_ddot_deg_s2": thdd,
            "omega_rad_s": om,
            "omega_dot_rad_s2": omd,
            "alpha_x_deg_s2": np.degrees(ax),
            "alpha_y_deg_s2": np.degrees(ay),
            "alpha_z_deg_s2": np.degrees(az),
        },
    )


def cue_pulls() -> None:
    dt = 0.02
    t, nz, stick = synthetic.pull_sequence([3.0, 7.0, 5.0], dt)
    for name in ("rocketman", "coham"):
        cols = {"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick}
        cols.update(ref.cue_reference(nz, stick, dt, name, fast=False))
        write_csv(f"cue_pulls_{name}.csv", cols)
        cols = {"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick}
        cols.update(ref.cue_reference(nz, stick, dt, name, fast=False, platform=ref.DESDEMONA))
        write_csv(f"cue_pulls_desdemona_{name}.csv", cols)
    write_toml(
        "cue_pulls.toml",
        f"""# Rocket Man and COHAM on a synthetic 3/7/5 G pull sequence, ideal platform.
# Reference: tools/reference.py (numpy/scipy). Inputs: tools/synthetic.py, no noise.
dt_s = {dt}
platform = "ideal"
# Core vs reference agree within these (double rounding through different formula orders;
# rates divide angle differences by dt, accelerations by dt twice).
tolerance_deg = 1e-9
tolerance_deg_s = 1e-7
tolerance_deg_s2 = 1e-4

[caz]
g_sim_g = [1.0, 3.0]
half_width_deg = [5.0, 5.0]

[coham]
g_floor_g = 1.8
g_low_g = 1.4
lp2_damping = 1.0
lp2_natural_freq_rad_s = 1.0
""",
    )


def cue_pulls_new_filters() -> None:
    """coham-smooth (ideal and Desdemona) and predictive (Desdemona) on the same pulls, from
    their independent references (tools/reference_smooth.py, tools/reference_predictive.py)."""
    dt = 0.02
    # The very inputs of the paper's cases (the same pulls; read back so that every case shares
    # them to the last bit whatever numpy regenerates them to).
    shared = np.loadtxt(OUT / "cue_pulls_rocketman.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2))
    t, nz, stick = shared[:, 0], shared[:, 1], shared[:, 2]
    assert np.allclose(nz, synthetic.pull_sequence([3.0, 7.0, 5.0], dt)[1], rtol=0, atol=1e-12)
    base = {"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick}
    # The default conditioning (mode auto) applies to these filters: the references get the
    # input conditioned by scipy's Butterworth (tools/reference.py: condition).
    nz_c, stick_c = ref.condition(nz, stick, dt)
    # A 3 deg CAZ, so that the tube guard acts in every case (predictive's plan keeps a 5 deg
    # tube on these pulls by itself).
    caz = 3.0
    write_csv(
        "cue_pulls_coham-smooth.csv", {**base, **reference_smooth.cue_smooth(nz_c, stick_c, dt, None, caz)}
    )
    write_csv(
        "cue_pulls_desdemona_coham-smooth.csv",
        {**base, **reference_smooth.cue_smooth(nz_c, stick_c, dt, ref.DESDEMONA, caz)},
    )
    write_csv(
        "cue_pulls_desdemona_predictive.csv",
        {**base, **reference_predictive.cue_predictive(nz_c, stick_c, dt, ref.DESDEMONA, caz)},
    )
    write_toml(
        "cue_pulls_new_filters.toml",
        """# coham-smooth and predictive on the 3/7/5 G pull sequence of cue_pulls.toml, default
# parameters, with the default input conditioning (mode auto: 5 Hz fourth-order Butterworth on
# Nz and stick). References: tools/reference.py's condition (scipy.signal.butter and sosfilt),
# then tools/reference_smooth.py (plain Python loops, scipy LP2) and
# tools/reference_predictive.py (the horizon problems solved by Clarabel, not the core's
# interior point).
dt_s = 0.02
# coham-smooth: the same arithmetic in another order (1e-9 deg, as cue_pulls.toml).
smooth_tolerance_deg = 1e-9
smooth_tolerance_deg_s = 1e-7
smooth_tolerance_deg_s2 = 1e-4
# predictive: two solvers (interior-point tolerances 1e-9 and 1e-10) give commands that differ
# by at most 8.0e-6 deg, 8.7e-5 deg/s and 2.1e-3 deg/s^2 on this case (measured with the
# default weights; the plans are flatter near their optimum than with the earlier ones); ~10x.
predictive_tolerance_deg = 1e-4
predictive_tolerance_deg_s = 1e-3
predictive_tolerance_deg_s2 = 2e-2

# The case's CAZ: 3 deg at every G (narrower than the default 5, so that the guard acts).
[caz]
g_sim_g = [1.0, 3.0]
half_width_deg = [3.0, 3.0]
""",
    )


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    kinematics()
    lp2()
    lookup_and_stick()
    holly()
    cue_pulls()
    cue_pulls_new_filters()
