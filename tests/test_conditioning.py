"""The core's input conditioning (coham_core::conditioning) from Python: the stage against its
definition written with scipy, its lag and attenuation as stated, paper mode, and what the command
line tells a user about their log (issue: robust on the logs facilities record)."""

from __future__ import annotations

import math

import coham
import numpy as np
import pytest
from coham import _core
from coham.cli import app
from coham.config import merge
from coham.io import read_meta, read_table
from coham.metrics.inputs import hf_rms, input_report, warnings_of
from scipy import signal
from typer.testing import CliRunner

runner = CliRunner()


def one_line(text: str) -> str:
    return " ".join(text.split())


def noisy_log(rate_hz=100.0, seconds=60.0, noise_g=0.03, seed=3, peak_g=4.0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate_hz)) / rate_hz
    nz = 1.0 + (peak_g - 1.0) * np.clip(np.sin(2 * np.pi * t / 20.0), 0, None) ** 2
    stick = 2.0 + 30.0 * (nz - 1.0) / 8.0
    return {"t_s": t, "nz_g": nz + noise_g * rng.standard_normal(t.size), "stick_pitch_lbf": stick}


@pytest.mark.parametrize("rate_hz,fc_hz", [(50.0, 5.0), (100.0, 5.0), (1000.0, 3.0), (200.0, 12.0)])
def test_the_stage_is_scipys_fourth_order_butterworth(rate_hz, fc_hz):
    """The cued Nz and stick equal scipy.signal.butter(4, fc, fs) run by sosfilt from a settled
    start (1e-12 G: the same recursion in another order)."""
    log = noisy_log(rate_hz, 20.0)
    cfg = merge(
        coham.default_config("desdemona", "predictive"),
        {"conditioning": {"nz_cutoff_hz": fc_hz, "stick_cutoff_hz": fc_hz}},
    )
    out = coham.cue(log, config=cfg)
    sos = signal.butter(4, fc_hz, fs=rate_hz, output="sos")
    for col, cued in (("nz_g", "nz_cued_g"), ("stick_pitch_lbf", "stick_pitch_cued_lbf")):
        x = log[col]
        ref = signal.sosfilt(sos, x, zi=signal.sosfilt_zi(sos) * x[0])[0]
        # 1e-11 G: scipy designs the sections another way (zpk to sos); at fc/fs = 0.003 the
        # poles sit at |z| ~ 0.98, where the recursion amplifies a coefficient's last bit.
        assert np.abs(out[cued].to_numpy() - ref).max() < 1e-11


def test_lag_and_attenuation_are_as_stated():
    cfg = coham.default_config("desdemona", "predictive").to_dict()
    info = _core.conditioning_info(cfg, 0.001)
    assert info["active"] and info["nz_cutoff_hz"] == 5.0
    # 2 (sin(pi/8) + sin(3pi/8)) / (2 fs tan(pi fc / fs)): 83.2 ms at 5 Hz (analog 2.613 / w).
    w_a = 2 * 1000.0 * math.tan(math.pi * 5.0 / 1000.0)
    assert info["nz_lag_s"] == pytest.approx(
        2 * (math.sin(math.pi / 8) + math.sin(3 * math.pi / 8)) / w_a, rel=1e-12
    )
    assert info["nz_lag_s"] == pytest.approx(0.0832, abs=2e-4)
    # Attenuation (docs/conditioning.md): -16 dB at 8 Hz, -24 dB at 10 Hz, -38 dB at 15 Hz.
    sos = signal.butter(4, 5.0, fs=1000.0, output="sos")
    _, h = signal.sosfreqz(sos, worN=[8.0, 10.0, 15.0], fs=1000.0)
    assert np.round(20 * np.log10(np.abs(h))).tolist() == [-16.0, -24.0, -38.0]
    # Measured on a sinusoid through the core: 10 Hz of buffet comes out 24 dB down.
    t = np.arange(20_000) / 1000.0
    log = {"t_s": t, "nz_g": 3.0 + 0.2 * np.sin(2 * np.pi * 10.0 * t), "stick_pitch_lbf": np.zeros_like(t)}
    out = coham.cue(log, filter="predictive")["nz_cued_g"].to_numpy()[5000:]
    amp = (out.max() - out.min()) / 2
    assert 20 * np.log10(amp / 0.2) == pytest.approx(-24.1, abs=0.2)


def test_paper_mode_leaves_rocket_man_and_coham_as_written_and_on_conditions_them():
    log = noisy_log()
    for f in ("rocketman", "coham"):
        paper = coham.cue(log, filter=f)
        assert np.array_equal(paper["nz_cued_g"].to_numpy(), log["nz_g"]), "auto: paper mode"
        on = coham.cue(
            log, config=merge(coham.default_config("desdemona", f), {"conditioning": {"mode": "on"}})
        )
        assert not np.array_equal(on["nz_cued_g"].to_numpy(), log["nz_g"])
    off = coham.cue(
        log, config=merge(coham.default_config("desdemona", "predictive"), {"conditioning": {"mode": "off"}})
    )
    assert np.array_equal(off["nz_cued_g"].to_numpy(), log["nz_g"])


def test_conditioning_removes_the_chatter_a_noisy_log_causes():
    """0.03 G of sensor noise at 100 Hz: unconditioned, Rocket Man's cabin sits at the tilt
    acceleration limit most of the time; coham-smooth and predictive, conditioned by default, stay
    off it. A filter that follows the true angle exactly (Rocket Man) still chatters at 5 Hz, as the
    noise left below 5 Hz has an acceleration above the drive's; at 2 Hz it does not."""
    log = noisy_log(noise_g=0.03)
    cfg = coham.default_config("desdemona").to_dict()

    def share(filter, conditioning):
        c = merge(coham.default_config("desdemona", filter), {"conditioning": conditioning})
        return input_report(coham.cue(log, config=c), cfg)["at_limit_share"]["tilt acceleration"]

    assert share("rocketman", {"mode": "off"}) > 0.5
    assert share("coham-smooth", {"mode": "off"}) > 0.1
    for f in ("coham-smooth", "predictive"):
        assert share(f, {"mode": "auto"}) < 0.02, f
    assert share("rocketman", {"mode": "on"}) > 0.05
    assert share("rocketman", {"mode": "on", "nz_cutoff_hz": 2.0, "stick_cutoff_hz": 2.0}) < 0.02


def test_config_refuses_cutoffs_out_of_range_naming_the_field():
    with pytest.raises(coham.ConfigError, match=r"conditioning\.nz_cutoff_hz.*0\.5 Hz"):
        merge(coham.default_config(), {"conditioning": {"nz_cutoff_hz": 0.1}})
    with pytest.raises(coham.ConfigError, match=r"conditioning\.mode"):
        merge(coham.default_config(), {"conditioning": {"mode": "sometimes"}})


def test_hf_rms_measures_white_noise_above_5_hz():
    rng = np.random.default_rng(0)
    x = 0.02 * rng.standard_normal(200_000)
    # White noise at 100 Hz: (50 - 5) / 50 of its power lies above 5 Hz.
    assert hf_rms(x, 0.01) == pytest.approx(0.02 * math.sqrt(45 / 50), rel=0.02)
    assert hf_rms(x, 0.1) is None, "a 10 Hz log holds nothing above 5 Hz to measure"


def write_log(path, log):
    import pandas as pd

    pd.DataFrame(log).to_csv(path, index=False)


def test_cue_tells_the_user_what_happened_to_a_noisy_log(tmp_path):
    src = tmp_path / "noisy.csv"
    write_log(src, noisy_log(noise_g=0.03))
    r = runner.invoke(app, ["cue", str(src), "-o", str(tmp_path / "rm.csv"), "--filter", "rocketman"])
    assert r.exit_code == 0, r.output
    text = one_line(r.output)
    assert "not conditioned (paper mode)" in text
    assert "the input is noisy" in text and "--conditioning on" in text
    assert "sits at the tilt acceleration limit" in text
    r = runner.invoke(
        app,
        ["cue", str(src), "-o", str(tmp_path / "rm.csv"), "--filter", "rocketman", "--conditioning", "on"],
    )
    text = one_line(r.output)
    assert r.exit_code == 0 and "conditioned (Nz 5 Hz, stick 5 Hz, delay" in text
    assert "the input is noisy" not in text
    assert "sits at the tilt acceleration limit" in text and "lower [conditioning] nz_cutoff_hz" in text
    meta = read_meta(tmp_path / "rm.csv")
    assert meta["config"]["conditioning"]["mode"] == "on"
    r = runner.invoke(app, ["cue", str(src), "-o", str(tmp_path / "cs.csv"), "--filter", "coham-smooth"])
    assert r.exit_code == 0 and "warning" not in one_line(r.output), r.output
    r = runner.invoke(app, ["cue", str(src), "-o", str(tmp_path / "x.csv"), "--conditioning", "maybe"])
    assert r.exit_code == 2 and "conditioning.mode" in one_line(r.output)


def test_a_log_above_the_plausible_nz_says_so(tmp_path):
    src = tmp_path / "13g.csv"
    write_log(src, noisy_log(noise_g=0.0, peak_g=13.0))
    r = runner.invoke(app, ["cue", str(src), "-o", str(tmp_path / "o.csv"), "--filter", "coham-smooth"])
    assert r.exit_code == 0, r.output
    text = one_line(r.output)
    assert "have Nz above input_limits.nz_max_g = 12 G" in text and "peak 13.00 G" in text
    assert "raise input_limits.nz_max_g" in text and "ramped to the safe state" in text
    rep = input_report(read_table(tmp_path / "o.csv"), coham.default_config().to_dict())
    assert rep["nz_above_max_samples"] > 0 and rep["safe_ramp_samples"] > 0
    assert any("nz_max_g" in w for w in warnings_of(rep))


def test_bound_takes_the_input_options_of_cue_and_records_them(tmp_path):
    import pandas as pd

    log = noisy_log(rate_hz=50.0, seconds=40.0, noise_g=0.01)
    facility = pd.DataFrame(
        {
            "Time [ms]": np.rint(log["t_s"] * 1000).astype(int),
            "Nz pilot": log["nz_g"] * 9.80665,
            "Fstick [N]": log["stick_pitch_lbf"] * 4.4482216152605,
        }
    )
    src = tmp_path / "facility.csv"
    facility.to_csv(src, sep=";", decimal=",", index=False)
    out = tmp_path / "bound.parquet"
    r = runner.invoke(
        app, ["bound", str(src), "-o", str(out), "--map", 'nz_g="Nz pilot"', "--nz-units", "m/s2"]
    )
    assert r.exit_code == 0, r.output
    assert "deg/s" in r.output, "the bound's unit is printed"
    meta = read_meta(out)
    assert meta["input_options"]["nz_units"] == "m/s2"
    assert meta["input_options"]["mapping"] == {"nz_g": "Nz pilot"}
    assert meta["config"]["conditioning"]["mode"] == "on"
    r_off = runner.invoke(
        app,
        [
            "bound",
            str(src),
            "-o",
            str(tmp_path / "b2.parquet"),
            "--map",
            'nz_g="Nz pilot"',
            "--nz-units",
            "m/s2",
            "--conditioning",
            "off",
        ],
    )
    assert (
        r_off.exit_code == 0 and read_meta(tmp_path / "b2.parquet")["config"]["conditioning"]["mode"] == "off"
    )
    # Without the mapping the error names the header it could not place.
    r = runner.invoke(app, ["bound", str(src), "-o", str(tmp_path / "b3.parquet")])
    assert r.exit_code == 2 and "Nz pilot" in one_line(r.output) or "nz_g" in one_line(r.output)


def test_compare_and_the_report_show_each_runs_input_and_drives(tmp_path):
    src = tmp_path / "noisy.csv"
    write_log(src, noisy_log(noise_g=0.03))
    for f in ("rocketman", "predictive"):
        assert (
            runner.invoke(
                app, ["cue", str(src), "-o", str(tmp_path / f"{f}.parquet"), "--filter", f]
            ).exit_code
            == 0
        )
    runs = [str(tmp_path / "rocketman.parquet"), str(tmp_path / "predictive.parquet")]
    r = runner.invoke(app, ["compare", *runs])
    assert r.exit_code == 0, r.output
    text = one_line(r.output)
    assert "rocketman: input:" in text and "not conditioned (paper mode)" in text
    assert "predictive: input:" in text and "conditioned (Nz 5 Hz" in text
    assert "rocketman: the cabin command sits at the tilt acceleration limit" in text
    r = runner.invoke(app, ["report", *runs, "-o", str(tmp_path / "r.html")])
    assert r.exit_code == 0, r.output
    html = (tmp_path / "r.html").read_text()
    assert "The input and the drives" in html and "tilt acceleration" in html and "paper mode" in html
