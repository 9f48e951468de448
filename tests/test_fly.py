"""Flying in JSBSim: the pilot and the Nz law as a generated ``<system>`` fly the same flight as
the Python reference, double for double (marked ``jsbsim``).

The equality is exact, not within a tolerance: the system evaluates the reference's own
operations in the reference's order (``coham.aircraft.jsbsim_system``), reads the Auxiliary
values (Nz, alpha, qbar, airspeed) of the previous frame as the Python loop does after
``run()``, and takes the Propagate state (altitude, climb rate, attitude, rates) from a latch
computed at the end of the previous frame. Any change that breaks one of these shows here as
a difference in the first affected sample.
"""

from __future__ import annotations

import json
import math
import re
import shutil

import numpy as np
import pandas as pd
import pytest
from coham import _core
from coham.adapters import jsbsim_f16
from coham.adapters.jsbsim_f16 import F16, AircraftError
from coham.aircraft import jsbsim_system
from coham.aircraft.fcs import FcsGains
from coham.aircraft.pilot import Pilot, PilotGains
from coham.config import default_config
from coham.errors import ConfigError
from coham.sim import flight, fly, load_scenario, simulate
from coham.sim.loop import FLIGHT_COLUMNS, cue_columns, cue_flight
from coham.sim.scenario import scenario_from_dict

pytestmark = pytest.mark.jsbsim
DT = 1 / 120


def both(scenario, seed=None):
    a, ia = fly(scenario, seed=seed, engine="python")
    b, ib = fly(scenario, seed=seed, engine="jsbsim")
    assert (ia["engine"], ib["engine"]) == ("python", "jsbsim")
    assert ia["steps"] == ib["steps"] == len(a) == len(b)
    return a, b


def assert_same_flight(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns) == [*FLIGHT_COLUMNS, "phase"]
    for c in FLIGHT_COLUMNS:
        diff = np.abs(a[c].to_numpy() - b[c].to_numpy())
        assert np.array_equal(a[c].to_numpy(), b[c].to_numpy()), (
            f"{c}: max difference {diff.max():.3g} from t = {a.t_s.iloc[int(np.argmax(diff > 0))]:.3f} s"
        )
    pd.testing.assert_series_equal(a["phase"], b["phase"])


@pytest.mark.parametrize("seed", [None, 3])
def test_engines_fly_the_same_pulls(seed):
    """Without a seed (no tremor) and with one (the tremor's draws reach the engine)."""
    a, b = both(load_scenario("pulls"), seed)
    assert_same_flight(a, b)
    assert a.nz_cg_g.max() > 6.5 and a.bank_deg.abs().max() > 60.0  # it did fly the pulls


def test_engines_fly_the_same_canyon_round():
    a, b = both(load_scenario("canyon"), seed=1)
    assert_same_flight(a, b)
    assert len(a) > 50_000


PUSH_OVERS = {
    "name": "push-overs",
    "airspeed_kt": 450.0,
    "altitude_ft": 8000.0,
    "lead_in_s": 2.0,
    "phase": [
        {
            "kind": "random",
            "duration_s": 45.0,
            "peak_g": [3.0, 5.0],
            "onset_s": [0.6, 1.2],
            "hold_s": [0.5, 1.5],
            "release_s": [0.6, 1.2],
            "gap_s": [1.0, 2.0],
            "p_push": 0.9,
            "push_g": [-1.5, 0.0],
            "push_hold_s": [0.8, 1.5],
        }
    ],
}


def test_engines_fly_the_same_push_overs():
    """Targets below 1 G: wings level, the altitude let go, then the rate-limited recovery."""
    sc = scenario_from_dict(PUSH_OVERS)
    a, b = both(sc, seed=5)
    assert a.nz_target_g.min() < 0.0 and (a.nz_target_g < 1.0).mean() > 0.1
    assert a.nz_cg_g.min() < 0.3
    assert_same_flight(a, b)


def test_engines_fly_the_same_at_the_limits():
    """A 9 G pull at 400 kt and 35000 ft that the aircraft cannot fly: the elevator saturates
    (the law's anti-windup) and alpha passes its limit (the limiter)."""
    sc = scenario_from_dict(
        {
            "name": "limits",
            "airspeed_kt": 400.0,
            "altitude_ft": 35000.0,
            "lead_in_s": 1.0,
            "phase": [{"pulls_g": [9.0], "onset_s": 1.0, "hold_s": 1.0, "release_s": 1.0, "gap_s": 3.0}],
        }
    )
    a, b = both(sc)
    assert (a.elevator_norm.abs() >= 1.0).sum() > 100
    assert (a.alpha_deg > FcsGains().alpha_limit_deg).sum() > 100
    assert_same_flight(a, b)


def test_same_seed_same_flight_other_seed_other_flight():
    sc = load_scenario("pulls")
    a, _ = fly(sc, seed=3)
    b, _ = fly(sc, seed=3)
    c, _ = fly(sc, seed=4)
    pd.testing.assert_frame_equal(a, b)
    assert not np.array_equal(a.stick_pitch_lbf, c.stick_pitch_lbf[: len(a)])


def test_tremor_draws_are_the_pilots():
    """The engine gets rng.standard_normal(n), one draw per step, and the tremor is what
    PilotGains documents, an RMS of ``tremor_lbf``: Pilot's tremor is exactly a first-order
    autoregression of those draws, ``x[k] = a x[k-1] + b z[k]`` (fitted here, not restated), with
    0 < a < 1 and the stationary variance of such a process, ``b^2 / (1 - a^2)``, equal to
    ``tremor_lbf^2``; 20 000 steps have that RMS within their sampling error."""
    gains = flight.pilot_gains(9)
    assert gains.tremor_lbf > 0
    cfg = default_config("desdemona")
    pilot = Pilot(cfg, DT, 400.0, 3000.0, 0.5, gains, seed=9)
    s = {
        "pitch_deg": 2.0,
        "altitude_ft": 3000.0,
        "climb_rate_ft_s": 0.0,
        "bank_deg": 0.0,
        "nz_cg_g": 1.0,
        "airspeed_true_kt": 400.0,
    }
    n = 20_000
    got = []
    for _ in range(n):
        pilot.step(1.0, 1.0, s)
        got.append(pilot._tremor)
    x = np.array(got)
    z = np.random.default_rng(9).standard_normal(n)  # the engine's draws
    design = np.column_stack([np.r_[0.0, x[:-1]], z])  # the tremor starts at rest
    (a, b), *_ = np.linalg.lstsq(design, x, rcond=None)
    np.testing.assert_allclose(design @ [a, b], x, rtol=0, atol=1e-12)  # exactly these draws
    assert 0 < a < 1 and b > 0
    assert b**2 / (1 - a**2) == pytest.approx(gains.tremor_lbf**2, rel=1e-9)
    # RMS of n correlated samples: its relative standard error is about
    # sqrt((1 + a^2) / (2 n (1 - a^2))) (Bartlett), 2.2 % here; 4 standard errors.
    se = math.sqrt((1 + a * a) / (2 * n * (1 - a * a)))
    assert np.sqrt(np.mean(x[1000:] ** 2)) == pytest.approx(gains.tremor_lbf, rel=4 * se)


@pytest.mark.parametrize("breakout", [True, False])
def test_batch_cueing_equals_the_streaming_loop(breakout):
    """Every filter over the whole log equals ``_core.Cueing.step`` sample by sample, trimmed
    as the streaming loop was (on the trimmed aircraft: its Nz, stick 0), bit for bit; also
    with a stick law without a breakout (the pilot's first stick force is then not inside one)."""
    sc = load_scenario("pulls")
    cfg = default_config("desdemona")
    if not breakout:
        cfg = cfg.replace(
            stick_law={"stick_pitch_lbf": [-20.0, 0.0, 30.0], "nz_incremental_g": [-4.0, 0.0, 8.0]}
        )
    flight, info = fly(sc, seed=2, config=cfg)
    trim = F16(DT).trim(sc.airspeed_kt, sc.altitude_ft)
    assert info["trim_nz_pilot_g"] == trim["nz_pilot_g"]
    filters = (
        ("rm", "rocketman"),
        ("coham", "coham"),
        ("smooth", "coham-smooth"),
        ("predictive", "predictive"),
    )
    cued = cue_flight(flight, cfg, DT, filters, info["trim_nz_pilot_g"])
    nz, stick = flight.nz_pilot_g.tolist(), flight.stick_pitch_lbf.tolist()
    for prefix, flt in filters:
        stream = _core.Cueing(cfg.with_filter(flt).to_dict(), DT, trim["nz_pilot_g"], 0.0)
        steps = [stream.step(x, y) for x, y in zip(nz, stick, strict=True)]
        for c in cue_columns(flt):
            np.testing.assert_array_equal(cued[f"{prefix}_{c}"], np.array([o[c] for o in steps]), err_msg=c)


def test_simulate_engines_give_the_same_run():
    sc = load_scenario("pulls")
    a, sa = simulate(sc, seed=1, engine="python")
    b, sb = simulate(sc, seed=1)
    pd.testing.assert_frame_equal(a, b)
    for key in ("rm", "coham", "g_peaks_g"):
        assert sa[key] == sb[key]


@pytest.mark.parametrize(
    "pilot,fcs,needle",
    [
        (
            PilotGains(kp_lbf_per_g=math.nan),
            FcsGains(),
            r"pilot\.kp_lbf_per_g: expected a finite number, got nan",
        ),
        (PilotGains(), FcsGains(kq_s=math.inf), r"fcs\.kq_s: expected a finite number, got inf"),
        (
            PilotGains(neuromuscular_tau_s=0.0),
            FcsGains(),
            r"pilot\.neuromuscular_tau_s: expected a time constant",
        ),
        (PilotGains(push_bank_full_deg=50.0), FcsGains(), r"pilot\.push_bank_full_deg"),
    ],
)
def test_bad_gains_are_refused_before_jsbsim(pilot, fcs, needle):
    with pytest.raises(ConfigError, match=needle):
        jsbsim_system.system_xml(default_config(), DT, pilot, fcs, tremor=True)


def test_bad_stick_law_and_step_are_refused():
    cfg = default_config().replace(
        stick_law={"stick_pitch_lbf": [-17.0, 0.0, 32.0], "nz_incremental_g": [-4.0, 0.0, 8.0]}
    )
    jsbsim_system.system_xml(cfg, DT)  # a table without a breakout is fine
    with pytest.raises(ConfigError, match="dt_s"):
        jsbsim_system.system_xml(cfg, math.nan)


def test_system_file_is_per_flight_and_every_constant_is_a_number():
    xml = jsbsim_system.system_xml(default_config(), DT, PilotGains(tremor_lbf=0.3), tremor=True)
    numbers = re.findall(r"<(?:v|min|max)>([^<]*)</(?:v|min|max)>", xml)
    assert len(numbers) > 50 and all(math.isfinite(float(x)) for x in numbers)
    assert repr(math.exp(-DT / PilotGains().neuromuscular_tau_s)) in xml  # generated, not copied
    a, b = F16(DT, system_xml=xml), F16(DT, system_xml=xml)
    assert a._out.name != b._out.name  # each flight its own systems folder


def test_envelope_error_fires_the_same_in_both_engines(monkeypatch):
    """The first time it is left, with the Python loop's message (the JSBSim engine checks its
    log chunk by chunk)."""
    monkeypatch.setitem(flight.ENVELOPE, "altitude_ft", (300.0, 3100.0))  # pulls climb to ~3230 ft
    sc = load_scenario("pulls")
    with pytest.raises(AircraftError, match="left its envelope: altitude_ft") as python:
        fly(sc, engine="python")
    with pytest.raises(AircraftError) as jsb:
        fly(sc)
    assert str(jsb.value) == str(python.value)
    assert "(expected 300-3100)" in str(python.value)


def test_a_flight_logging_only_the_cue_inputs_is_the_same_flight():
    """A sweep's flights read only the cueing's inputs (and the envelope) each step: the same
    doubles as the whole log's columns; unknown columns are refused."""
    sc = load_scenario("pulls")
    whole, _ = fly(sc, seed=3)
    few, _ = fly(sc, seed=3, columns=flight.CUE_INPUTS)
    assert list(few.columns) == [*flight.CUE_INPUTS, "phase"]
    for c in flight.CUE_INPUTS:
        assert np.array_equal(few[c].to_numpy(), whole[c].to_numpy()), c
    with_cmd, _ = fly(sc, seed=3, columns=("nz_command_g", "t_s"))
    assert list(with_cmd.columns) == ["t_s", "nz_command_g", "phase"]  # in FLIGHT_COLUMNS' order
    assert np.array_equal(with_cmd.nz_command_g.to_numpy(), whole.nz_command_g.to_numpy())
    with pytest.raises(AircraftError, match="columns: expected some of t_s, .*got speed"):
        fly(sc, columns=("t_s", "speed"))


def test_unknown_engine_is_refused():
    with pytest.raises(AircraftError, match="engine: expected one of jsbsim, python"):
        fly(load_scenario("pulls"), engine="fortran")


def test_a_cache_from_before_the_variant_is_completed(tmp_path):
    """A derived model folder of an earlier version (no f16-coham, a manifest without it) is
    derived again with the variant, under the same name."""
    root = jsbsim_f16.patched_root(tmp_path)
    variant = root / "aircraft" / jsbsim_f16.MODEL_WITH_SYSTEM
    shutil.rmtree(variant)
    manifest = json.loads((root / jsbsim_f16.MANIFEST).read_text())
    older = {
        k: v for k, v in manifest.items() if not k.startswith(f"aircraft/{jsbsim_f16.MODEL_WITH_SYSTEM}/")
    }
    (root / jsbsim_f16.MANIFEST).write_text(json.dumps(older))
    assert jsbsim_f16.patched_root(tmp_path) == root
    assert (variant / f"{jsbsim_f16.MODEL_WITH_SYSTEM}.xml").read_text().count(jsbsim_f16.SYSTEM_FILE) == 1
