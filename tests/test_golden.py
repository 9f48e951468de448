"""Python API against the independent numpy/scipy reference, and binding against core."""

from __future__ import annotations

import coham
import numpy as np
import pandas as pd
import pytest
from coham import _core

from tests.conftest import golden


def worst(got: np.ndarray, want: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    err = np.abs(np.asarray(got) - np.asarray(want))
    i = int(np.argmax(err))
    return float(err[i]), float(t[i])


@pytest.mark.parametrize("platform", ["ideal", "desdemona"])
@pytest.mark.parametrize("filter", ["rocketman", "coham"])
def test_cue_matches_reference(filter, platform, golden_cfg):
    name = f"cue_pulls_{filter}.csv" if platform == "ideal" else f"cue_pulls_{platform}_{filter}.csv"
    ref = golden(name)
    # The case's own [coham] and [caz] sections are its config (as in the Rust golden test).
    cfg = coham.default_config(platform, filter).replace(coham=golden_cfg["coham"], caz=golden_cfg["caz"])
    out = coham.cue(ref[["t_s", "nz_g", "stick_pitch_lbf"]], config=cfg)
    tol = {
        "_deg": golden_cfg["tolerance_deg"],
        "_deg_s": golden_cfg["tolerance_deg_s"],
        "_deg_s2": golden_cfg["tolerance_deg_s2"],
        "_g": 1e-12,
        "_rad_s": 1e-12,
    }
    checked = 0
    for col in ref.columns[3:]:
        unit = next(s for s in ("_deg_s2", "_deg_s", "_deg", "_rad_s", "_g") if col.endswith(s))
        err, at = worst(out[col], ref[col], ref["t_s"].to_numpy())
        assert err <= tol[unit], f"{filter}: column {col} off by {err:.3g} at t = {at} s"
        checked += 1
    assert checked == (15 if filter == "coham" else 11)
    assert "g_max_filt_g" in out if filter == "coham" else "g_max_filt_g" not in out
    if platform == "desdemona":  # the case must really exercise the drive limits
        assert (ref.cabin_acc_deg_s2.abs() > 89.999).sum() > 10
        assert (out.status_flags & (1 << 3)).any(), "yaw acceleration limit reached"
    if filter == "rocketman":
        assert (out.u_cmd_deg == 0.0).all()


def test_every_golden_toml_is_valid_toml():
    import tomllib

    from tests.conftest import GOLDEN

    files = sorted(GOLDEN.glob("*.toml"))
    assert len(files) >= 3
    for f in files:
        doc = tomllib.loads(f.read_text())  # raises on invalid TOML (np.float64(...) once)
        assert doc["dt_s"] > 0, f.name


def test_golden_config_sections_are_read(golden_cfg):
    """Changing the case's [coham] section must change the result: the section is used."""
    ref = golden("cue_pulls_coham.csv")
    other = dict(golden_cfg["coham"], g_floor_g=golden_cfg["coham"]["g_floor_g"] + 0.1)
    cfg = coham.default_config("ideal", "coham").replace(coham=other, caz=golden_cfg["caz"])
    out = coham.cue(ref[["t_s", "nz_g", "stick_pitch_lbf"]], config=cfg)
    assert np.abs(out.theta_cabin_deg - ref.theta_cabin_deg).max() > 1e-3


def test_streaming_equals_batch_exactly(pull_log):
    """The binding's step-by-step object and its batch loop run the same core: bit-equal."""
    batch = coham.cue(pull_log, filter="coham")
    c = coham.Cueing(0.01, nz_g=pull_log.nz_g[0], stick_pitch_lbf=pull_log.stick_pitch_lbf[0])
    rows = [c.step(n, s) for n, s in zip(pull_log.nz_g, pull_log.stick_pitch_lbf, strict=True)]
    stream = pd.DataFrame(rows)
    for col in stream.columns:
        np.testing.assert_array_equal(stream[col].to_numpy(), batch[col].to_numpy(), err_msg=col)


def test_kinematics_grid_through_binding():
    g = golden("omega_for_g.csv")
    for row in g.itertuples():
        assert _core.omega_for_g_rad_s(row.g_level_g, row.radius_m) == pytest.approx(
            row.omega_rad_s, abs=1e-12
        )
    # docs/physics.md §1 check values (quoted to 4 digits).
    assert _core.omega_for_g_rad_s(1.4, 4.0) == pytest.approx(1.550, abs=5e-4)
    assert _core.omega_for_g_rad_s(2.0, 4.0) == pytest.approx(2.061, abs=5e-4)
    assert np.degrees(_core.theta_true_from_g_rad(1.4)) == pytest.approx(44.42, abs=5e-3)
    assert np.degrees(_core.theta_true_from_g_rad(3.0)) == pytest.approx(70.53, abs=5e-3)
