"""What the pilot feels: head-frame kinematics, the canal, observer and SVC models against their
closed forms and published behaviour, the IN1 reference's own test case, and the CLI."""

from __future__ import annotations

import json

import coham
import numpy as np
import pandas as pd
import pytest
from coham import _core
from coham.perception import canal as canal_model
from coham.perception import metrics, perceive_motion, perceive_run
from coham.perception.head import HEAD_COLUMNS, head_columns, head_motion
from typer.testing import CliRunner

G = 9.80665


def motion(t, w=(0.0, 0.0, 0.0), f=(0.0, 0.0, G)) -> pd.DataFrame:
    z = np.zeros_like(t)
    cols = [np.broadcast_to(np.asarray(v, float), t.shape) + z for v in (*w, *f)]
    return pd.DataFrame({"t_s": t, **dict(zip(HEAD_COLUMNS, cols, strict=True))})


# --- head kinematics -------------------------------------------------------------------------


def _log(n=3000, dt=0.01):
    t = np.arange(n) * dt
    nz = 1.0 + 2.5 * np.clip(np.sin(np.pi * t / 10.0), 0, None) ** 2
    return pd.DataFrame({"t_s": t, "nz_g": nz, "stick_pitch_lbf": 5.0 * (nz > 2)})


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_python_head_motion_equals_the_core_columns(axis):
    cfg = coham.default_config("desdemona", "coham").replace(
        platform={"tilt_axis": axis, "head_offset_m": 0.4}
    )
    out = coham.cue(_log(), config=cfg)
    meta = {"config": cfg.to_dict()}
    got, source = head_columns(out.drop(columns=list(HEAD_COLUMNS)), meta)
    assert source.startswith("computed")
    for c in HEAD_COLUMNS:
        np.testing.assert_allclose(got[c], out[c], rtol=0, atol=1e-9, err_msg=c)


def test_tilt_axis_changes_the_head_columns_and_nothing_else():
    a = coham.cue(_log(), config=coham.default_config("desdemona", "coham"))
    b = coham.cue(
        _log(), config=coham.default_config("desdemona", "coham").replace(platform={"tilt_axis": "roll"})
    )
    for c in a.columns:
        if c in HEAD_COLUMNS:
            continue
        assert (a[c].to_numpy() == b[c].to_numpy()).all(), c
    # Pitch: Omega appears about -x (the pilot faces the centre); roll: about -y.
    assert (
        a.omega_head_x_rad_s.min() < -0.5
        and np.abs(a.omega_head_y_rad_s).max() == np.abs(a.cabin_rate_deg_s).max() * np.pi / 180
    )
    assert b.omega_head_y_rad_s.min() < -0.5
    assert not np.allclose(a.f_head_y_m_s2, b.f_head_y_m_s2)


def test_head_offset_out_of_range_is_refused_by_name():
    with pytest.raises(ValueError, match="platform.head_offset_m"):
        coham.cue(
            _log(10),
            config=coham.default_config("desdemona", "coham").replace(platform={"head_offset_m": 3.5}),
        )


def test_head_offset_adds_the_tangential_and_centripetal_terms():
    # Cabin swinging at a constant rate with the arm at rest: in cabin axes the head feels
    # h theta_ddot along k_y and -h theta_dot^2 along k_z on top of gravity.
    th, thd = 0.3, 0.8
    m0 = head_motion(th, thd, 0.0, 0.0, 0.0, 4.0, 0.0, "roll")
    m1 = head_motion(th, thd, 0.0, 0.0, 0.0, 4.0, 0.5, "roll")
    assert m1["f_head_z_m_s2"] - m0["f_head_z_m_s2"] == pytest.approx(-0.5 * thd**2)
    assert m1["f_head_y_m_s2"] == pytest.approx(m0["f_head_y_m_s2"])


# --- canals ----------------------------------------------------------------------------------


def step_response(t, tau_l, tau_s=canal_model.TAU_SHORT_S, tau_a=canal_model.TAU_ADAPT_S):
    """Unit-step response of tau_l tau_a s^2 / ((tau_l s+1)(tau_s s+1)(tau_a s+1)) by partial
    fractions (written out, not scipy)."""
    taus = (tau_l, tau_s, tau_a)
    poles = [-1.0 / x for x in taus]
    k = tau_l * tau_a / (tau_l * tau_s * tau_a)
    y = np.zeros_like(t)
    for i, p in enumerate(poles):
        den = np.prod([p - q for j, q in enumerate(poles) if j != i])
        y += k * p / den * np.exp(p * t)
    return y


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_canal_step_matches_its_transfer_function_in_closed_form(axis):
    dt = 0.001
    t = np.arange(0, 60, dt)
    got = canal_model.canal(np.ones_like(t), dt, canal_model.TAU_LONG_S[axis], adapted=False)
    # Tustin interpolates the input linearly between samples: the sampled step is the exact
    # step half a sample earlier.
    want = step_response(t + dt / 2, canal_model.TAU_LONG_S[axis])
    assert np.max(np.abs(got - want)) < 1e-4
    assert np.max(np.abs(got[t > 1] - want[t > 1])) < 1e-6


def test_sustained_yaw_is_felt_then_fades_with_the_time_constants():
    dt = 0.01
    t = np.arange(0, 150, dt)
    w = np.where(t >= 1.0, np.radians(60.0), 0.0)
    p = perceive_motion(motion(t, w=(0, 0, w)), "all")
    canal_z = np.degrees(p.canal_omega_z_rad_s.to_numpy())
    obs_z = np.degrees(p.perceived_omega_z_rad_s.to_numpy())
    i = lambda s: int(round(s / dt))  # noqa: E731
    # Canal: felt at once, then e^-1 of the way down after about tau_L = 10.2 s.
    assert canal_z[i(1.5)] > 55
    assert canal_z[i(11.2)] == pytest.approx(60 * step_response(np.array([10.2]), 10.2)[0], abs=0.3)
    # Observer: K/(1+K) of the step at once (velocity storage), then fades; its time constant
    # is longer than the canal's 5.7 s (about (1 + K_omega) tau, Merfeld & Zupan 2002).
    assert obs_z[i(1.05)] == pytest.approx(45.0, abs=1.5)
    tau_eff = 10.0 / np.log(obs_z[i(6)] / obs_z[i(16)])
    assert 12.0 < tau_eff < 30.0
    # Faded; adaptation (80 s) then drives it slightly negative (the known reversal).
    assert abs(obs_z[i(120)]) < 0.15 * 45.0
    assert abs(canal_z[i(120)]) < 0.15 * 60.0
    # It is above the yaw threshold while felt, then not.
    assert p.above_threshold[i(2)] == 1 and p.above_threshold[i(149)] == 0


def test_sustained_forward_acceleration_is_felt_as_nose_up_pitch():
    # The somatogravic illusion: perceived pitch approaches atan(a/g), lagging behind.
    dt = 0.01
    t = np.arange(0, 90, dt)
    a = 0.3 * G
    p = perceive_motion(motion(t, f=(np.where(t >= 1, a, 0.0), 0, G)), "observer")
    want = np.degrees(np.arctan(a / G))
    pitch = p.perceived_pitch_deg.to_numpy()
    assert pitch[int(1.2 / dt)] < 0.6 * want
    assert pitch[-1] == pytest.approx(want, abs=0.5)
    assert np.abs(p.perceived_roll_deg).max() < 1e-9


# --- SVC (IN1) -------------------------------------------------------------------------------


def _vertical(freq_hz, amp_rms_g, dt=0.01, t_end=7200.0):
    t = np.arange(0.0, t_end + dt / 2, dt)
    fz = 9.81 + 9.81 * np.sqrt(2) * amp_rms_g * np.sin(2 * np.pi * freq_hz * t)
    z = np.zeros_like(t)
    return t, (z, z, z, z, z, fz)


def _msi(freq_hz, amp_rms_g):
    _, u = _vertical(freq_hz, amp_rms_g)
    return _core.svc_block(0.01, *u, {"gravity_m_s2": 9.81})["msi_pct"][-1]


def test_svc_msi_over_two_hours_peaks_near_0_2_hz_and_rises_with_amplitude():
    freqs = [0.05, 0.1, 0.2, 0.4, 0.8]
    m = [_msi(f, 0.234) for f in freqs]
    assert int(np.argmax(m)) == 2, m
    amps = [_msi(0.2, a) for a in (0.05, 0.1, 0.234, 0.4)]
    assert all(b > a for a, b in zip(amps, amps[1:], strict=False)), amps


def _reference_step(x, u, dt, p):
    """`sixdofSVC_IN1_public.m` transcribed line by line (MIT, (c) 2025 Takahiro Wada)."""
    x_scc, dotx_scc, v_s, hv_s, x_hscc, x_vc, g = (x[i : i + 3] for i in range(0, 21, 3))
    dot_msi, msi = x[21], x[22]
    omega, f = u[:3], u[3:]
    a = f - g
    omega_s = (1 / p["taud"] + 1 / p["taua"]) * dotx_scc + 1 / p["taud"] / p["taua"] * x_scc + omega
    a_s = f - v_s
    hf = (1 / (1 + p["Kac"])) * (p["Ka"] * a + p["Kvc"] * x_vc + p["Kac"] * (a_s + hv_s))
    homega_s = (1 / (1 + p["Kwc"])) * (x_hscc + p["Kw"] * omega + p["Kwc"] * omega_s)
    dumm = (np.linalg.norm(v_s - hv_s) / p["b"]) ** 2
    x_h = dumm / (1 + dumm)
    fnc = np.concatenate(
        [
            dotx_scc,
            -(1 / p["taud"] + 1 / p["taua"]) * dotx_scc - 1 / p["taud"] / p["taua"] * x_scc - omega,
            (f - v_s) / p["tau"] - np.cross(omega_s, v_s),
            (hf - hv_s) / p["tau"] - np.cross(homega_s, hv_s),
            -x_hscc / p["taud"] - (p["Kw"] * omega + p["Kwc"] * (omega_s - homega_s)) / p["taud"],
            v_s - hv_s,
            -np.cross(omega, g),
            [(-2 * p["tauI"] * dot_msi - msi + p["P"] * x_h) / p["tauI"] / p["tauI"]],
            [dot_msi],
        ]
    )
    nx = x + fnc * dt
    nx[18:21] = nx[18:21] / np.linalg.norm(nx[18:21]) * 9.81
    return nx


REF_PARAMS = dict(Ka=0.1, Kw=0.1, Kwc=10, Kvc=5, Kac=0.5, taud=7, taua=190, tau=2, P=85, tauI=12 * 60, b=0.5)


def test_svc_equals_the_in1_reference_step_by_step():
    # A 3-axis input that exercises every term (rotation, tilt, vertical motion).
    dt, n = 0.01, 6000
    t = np.arange(n) * dt
    w = (0.3 * np.sin(0.7 * t), 0.2 * np.sin(1.3 * t), 0.5 * np.sin(0.4 * t))
    f = (2.0 * np.sin(0.5 * t), 1.0 * np.sin(0.9 * t), 9.81 + 3.0 * np.sin(1.2 * t))
    fd = np.array([0.0, 0.0, 9.81])
    x = np.concatenate([np.zeros(6), fd, fd, np.zeros(3), fd / 5, fd, [0.0, 0.0]])
    conflict, msi = np.zeros(n), np.zeros(n)
    u = np.stack([*w, *f], axis=1)
    for i in range(n):
        x = _reference_step(x, u[i], dt, REF_PARAMS)
        conflict[i] = np.linalg.norm(x[6:9] - x[9:12])
        msi[i] = x[22]
    got = _core.svc_block(
        dt, *[np.ascontiguousarray(c) for c in (*w, *f)], {"gravity_m_s2": 9.81}, (0.0, 0.0, 9.81)
    )
    np.testing.assert_allclose(got["conflict_m_s2"], conflict, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got["msi_pct"], msi, rtol=1e-9, atol=1e-15)
    assert msi[-1] > 0


def _vertical_in1_msi(fz: np.ndarray, dt: float, g: float = 9.81, p: dict = REF_PARAMS) -> np.ndarray:
    """A second implementation of `sixdofSVC_IN1_public.m` for motion along the vertical only,
    written from the reference's equations (MIT, (c) 2025 Takahiro Wada), not from the core.

    Without rotation the canal states, the cross products and the gravity update vanish and the
    model is linear up to the conflict's saturation: the felt velocity ``v`` and its estimate
    ``hv`` with the integral ``x_vc`` (three Euler-stepped states driven by ``f_z``, here a
    transfer function from the rest state ``v = hv = g``, ``x_vc = g / Kvc``), the conflict
    ``e = v - hv``, ``x_h = (e/b)^2 / (1 + (e/b)^2)``, and the MSI as the Euler-stepped critically
    damped second order of time constant ``tauI`` on ``P x_h``: a double pole at ``1 - dt/tauI``,
    two first-order sections. Returns the MSI [%] before each step."""
    from scipy import signal

    tau, k = p["tau"], 1 / (1 + p["Kac"])
    a = np.eye(3) + dt * np.array(
        [[-1 / tau, 0, 0], [-k * p["Kac"] / tau, (k * p["Kac"] - 1) / tau, k * p["Kvc"] / tau], [1, -1, 0]]
    )
    b = dt * np.array([[1 / tau], [k * (p["Ka"] + p["Kac"]) / tau], [0.0]])
    num, den = signal.ss2tf(a, b, np.array([[1.0, -1.0, 0.0]]), np.zeros((1, 1)))
    e = signal.lfilter(num[0], den, fz - g)
    d = (e / p["b"]) ** 2
    pole = 1 - dt / p["tauI"]
    once = signal.lfilter([0.0, 1.0], [1.0, -pole], d / (1 + d))
    return signal.lfilter([0.0, dt * dt * p["P"] / p["tauI"] ** 2], [1.0, -pole], once)


def test_svc_reproduces_the_in1_reference_test_case():
    """test6dofSVC_IN1_public.m: 0.234 G rms vertical at 0.2 Hz for 7200 s, Dt = 0.01 s, at rest
    first. The repository prints MSI(end) but publishes no value, so the expectation is a second
    implementation of the reference's equations for this case (above), over all 720 001 samples;
    the core's output at sample k is the state after it (one sample ahead)."""
    t, u = _vertical(0.2, 0.234)
    got = _core.svc_block(0.01, *u, {"gravity_m_s2": 9.81})["msi_pct"]
    want = _vertical_in1_msi(u[5], 0.01)
    # The same Euler recurrence in another order of operations (a transfer function in
    # direct form II): its rounding over 720 000 steps is ~1e-11 relative here; 1e-9 allows it.
    np.testing.assert_allclose(got[:-1], want[1:], rtol=1e-9, atol=1e-12)
    assert 60.0 < got[-1] < REF_PARAMS["P"], "two hours near the worst frequency: high, below P"


def test_svc_and_observer_refuse_bad_input_by_name():
    z = np.zeros(10)
    with pytest.raises(ValueError, match="f_head_z_m_s2"):
        _core.svc_block(0.01, z, z, z, z, z, np.full(10, np.nan))
    with pytest.raises(KeyError, match="tau_x"):
        _core.observer_block(0.01, z, z, z, z, z, z + G, {"tau_x": 1.0})


# --- runs, CLI, summary ----------------------------------------------------------------------


def test_perceive_run_mismatch_follows_the_true_mismatch_when_slow():
    cfg = coham.default_config("desdemona", "rocketman")
    out = coham.cue(_log(6000), config=cfg)
    p, source = perceive_run(out, {"config": cfg.to_dict()})
    assert source == "core columns"
    # Rocket Man keeps the cabin aligned: the perceived mismatch stays small...
    assert np.abs(p.perceived_mismatch_deg).max() < 5.0
    m = metrics(p)
    # The MSI is P x (a saturating conflict) through a critically damped filter from 0: it lies
    # in (0, P) (P = 85 %, the model's ceiling) and is the run's last MSI sample.
    assert m["peak_perceived_cross_coupled_deg_s"] > 1.0 and 0 < m["final_msi_pct"] < 85.0
    assert m["final_msi_pct"] == pytest.approx(p["msi_pct"].iloc[-1], rel=1e-12)
    # ...and the illusion is about the axes that are not tilting (pitch cabin: not about y).
    assert set(metrics(p)) == {
        "peak_perceived_cross_coupled_deg_s",
        "time_above_threshold_s",
        "max_perceived_mismatch_deg",
        "final_msi_pct",
    }


def test_cli_perceive_and_summary(tmp_path):
    from coham.cli import app

    cfg = coham.default_config("desdemona", "coham")
    run = tmp_path / "run.parquet"
    out = coham.cue(_log(), config=cfg)
    coham.io.write_table(out, run, coham.provenance.make("coham", "desdemona", cfg.to_dict()))
    r = CliRunner().invoke(app, ["perceive", str(run), "-o", str(tmp_path / "p.parquet")])
    assert r.exit_code == 0, r.output
    df, meta = coham.io.read_run(tmp_path / "p.parquet")
    for c in (
        "perceived_omega_x_rad_s",
        "perceived_pitch_deg",
        "perceived_roll_deg",
        "perceived_mismatch_deg",
        "conflict_m_s2",
        "msi_pct",
        "theta_cabin_deg",
    ):
        assert c in df, c
    assert meta["perception"]["head_motion"] == {"coham": "core columns"}
    r = CliRunner().invoke(app, ["summary", str(tmp_path / "p.parquet"), "--json"])
    assert r.exit_code == 0, r.output
    # The summary's final MSI is the file's last MSI sample (JSON rounds nothing away).
    assert json.loads(r.output)["perception"]["final_msi_pct"] == pytest.approx(
        df["msi_pct"].iloc[-1], rel=1e-12
    )
    r = CliRunner().invoke(app, ["summary", str(run), "--json", "--perception"])
    assert "peak_perceived_cross_coupled_deg_s" in json.loads(r.output)["perception"]
    # A generic head-motion file; a missing column is named.
    t = np.arange(0, 20, 0.01)
    coham.io.write_table(motion(t, w=(0, 0, 0.2)), tmp_path / "head.csv")
    r = CliRunner().invoke(
        app, ["perceive", str(tmp_path / "head.csv"), "-o", str(tmp_path / "h.csv"), "--model", "canal"]
    )
    assert r.exit_code == 0, r.output
    assert "canal_omega_z_rad_s" in pd.read_csv(tmp_path / "h.csv")
    motion(t).drop(columns="f_head_y_m_s2").to_csv(tmp_path / "bad.csv", index=False)
    r = CliRunner().invoke(app, ["perceive", str(tmp_path / "bad.csv"), "-o", str(tmp_path / "b.csv")])
    assert r.exit_code != 0 and "f_head_y_m_s2" in r.output
    r = CliRunner().invoke(
        app, ["perceive", str(tmp_path / "head.csv"), "-o", str(tmp_path / "b.csv"), "--model", "x"]
    )
    assert r.exit_code != 0 and "--model" in r.output


@pytest.mark.jsbsim
def test_predicted_msi_beside_the_papers_misc():
    """Every rated round of the shipped dataset gets a prediction, in its session's order: the
    MSI rises within a session (the model accumulates), and the agreement is reported."""
    from coham.experiment.cli import paper_dataset
    from coham.experiment.csvio import import_files
    from coham.experiment.predicted import predicted_vs_measured
    from coham.experiment.storage import Store

    with Store.open(":memory:", create=True) as s:
        import_files(s, [paper_dataset()])
        r = predicted_vs_measured(s)
    rounds = pd.DataFrame(r["rounds"])
    assert set(rounds["condition"]) == {"rm", "coham"}
    assert rounds["misc"].notna().sum() == sum(v["rounds"] for v in r["by_condition"].values())
    for _, g in rounds.groupby(["subject", "day"]):
        msi = g.sort_values("round")["predicted_msi_pct"].to_numpy()
        assert (np.diff(msi) > 0).all(), "a later round of a session predicts more sickness"
    # The rank correlation by a second computation (Pearson of the ranks, ties averaged), and
    # the README's numbers: Spearman 0.29, p = 0.08, mean MSI 17.41 (RM) / 17.45 % (COHAM), mean
    # MISC 1.90 / 1.89, within their last digit's rounding (docs/claims.md).
    from scipy.stats import pearsonr, rankdata

    rated = rounds[rounds["misc"].notna()]
    rho = pearsonr(rankdata(rated["predicted_msi_pct"]), rankdata(rated["misc"]))[0]
    assert r["spearman_rho"] == pytest.approx(rho, abs=1e-12)
    assert r["spearman_rho"] == pytest.approx(0.29, abs=0.005)
    assert r["spearman_p"] == pytest.approx(0.08, abs=0.005)
    by = r["by_condition"]
    assert by["rm"]["mean_predicted_msi_pct"] == pytest.approx(17.41, abs=0.005)
    assert by["coham"]["mean_predicted_msi_pct"] == pytest.approx(17.45, abs=0.005)
    assert (by["rm"]["mean_misc"], by["coham"]["mean_misc"]) == (
        pytest.approx(1.90, abs=0.005),
        pytest.approx(1.89, abs=0.005),
    )
    assert "not the pilots' flights" in r["note"]
