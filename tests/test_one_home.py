"""The physics has one home, the core: Python's perception, head-motion and bound code call it
rather than computing it again (issue 23). These tests pin what that means: the numbers Python
gets are the core's, and the core's canal is the filter scipy would run."""

from __future__ import annotations

import coham
import numpy as np
import pytest
from coham import _core
from coham.bound import path_frame
from coham.perception import canal as canal_model
from coham.perception.head import HEAD_COLUMNS
from scipy import signal

from tests.test_perception import _log


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_the_cores_canal_is_scipys_bilinear_filter(axis):
    # The cascade of first-order sections is the same transfer function as scipy's bilinear
    # cubic run by lfilter: equal to the cubic's own rounding (about 1e-9 of the signal at
    # 100 Hz; the cascade is the better conditioned of the two), on a random walk.
    dt = 0.01
    tau = canal_model.TAU_LONG_S[axis]
    b, a = signal.bilinear(*canal_model.transfer(tau), fs=1.0 / dt)
    x = np.cumsum(np.random.default_rng(axis).normal(size=20_000)) * 1e-3
    want, _ = signal.lfilter(b, a, x, zi=signal.lfilter_zi(b, a) * x[0])
    got = canal_model.canal(x, dt, tau)
    assert np.max(np.abs(got - want)) < 1e-8 * np.max(np.abs(want))
    # Adapted: a constant input is felt as nothing at all.
    assert np.max(np.abs(_core.linear_canal(np.full(1000, 0.3), dt, tau))) < 1e-15


def test_the_canal_refuses_a_time_constant_naming_it():
    with pytest.raises(ValueError, match="tau_short_s"):
        _core.linear_canal(np.zeros(3), 0.01, 6.1, 0.0)


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_the_bounds_path_columns_are_the_cores(axis):
    # A run's own cabin path through path_frame gives the core's Holly, cross-coupled and head
    # columns back (the rates by backward differences, as the core's columns define them).
    cfg = coham.default_config("desdemona", "coham-smooth").replace(
        platform={"tilt_axis": axis, "head_offset_m": 0.3}
    )
    run = coham.cue(_log(), config=cfg)
    path = path_frame(run, run["theta_cabin_deg"].to_numpy(), cfg.to_dict()["platform"])
    for c in ("alpha_x_deg_s2", "alpha_y_deg_s2", "alpha_z_deg_s2", "coriolis_deg_s2", *HEAD_COLUMNS):
        scale = max(1.0, float(np.max(np.abs(run[c]))))
        np.testing.assert_allclose(path[c], run[c], rtol=0, atol=1e-7 * scale, err_msg=c)


def test_cabin_motion_names_a_short_array():
    z = np.zeros(4)
    with pytest.raises(ValueError, match="omega_rad_s has 3 samples"):
        _core.cabin_motion(z, z, z, np.zeros(3), z, 4.0)
    with pytest.raises(ValueError, match="tilt_axis"):
        _core.cabin_motion(z, z, z, z, z, 4.0, 0.0, "yaw")
