"""The pilot model's inversion of the stick law, for any monotone table."""

from __future__ import annotations

import numpy as np
import pytest
from coham.aircraft.pilot import Pilot, inverse_stick_law
from coham.config import default_config
from coham.errors import ConfigError


def pilot_with(stick_lbf, nz_inc_g) -> Pilot:
    cfg = default_config().replace(stick_law={"stick_pitch_lbf": stick_lbf, "nz_incremental_g": nz_inc_g})
    return Pilot(cfg, 1 / 120, 400.0, 15000.0, 0.5)


def test_default_table_with_breakout():
    p = pilot_with([-17.0, -1.0, 2.0, 32.0], [-4.0, 0.0, 0.0, 8.0])
    assert p.feedforward_lbf(5.0) == pytest.approx(2.0 + 30.0 * 4 / 8)  # out of the breakout
    assert p.feedforward_lbf(1.0) == 0.0
    assert p.feedforward_lbf(-1.0) == pytest.approx(-1.0 - 16.0 * 2 / 4)
    assert p.feedforward_lbf(12.0) == 32.0, "full aft stick beyond the table"


def test_table_without_breakout():
    p = pilot_with([-60.0, 0.0, 60.0], [-4.0, 0.0, 8.0])
    assert p.feedforward_lbf(5.0) == pytest.approx(30.0)  # was full aft stick for any positive G
    assert p.feedforward_lbf(2.0) == pytest.approx(7.5)
    assert p.feedforward_lbf(-1.0) == pytest.approx(-30.0)
    assert p.feedforward_lbf(1.0) == 0.0


def test_table_whose_zero_is_off_neutral_and_saturates():
    # Zero increment at +5 lbf (a trimmed stick), saturated at 6 G from 40 lbf on.
    aft, fwd, zero = inverse_stick_law(np.array([-20.0, 5.0, 40.0, 60.0]), np.array([-3.0, 0.0, 5.0, 5.0]))
    assert zero == pytest.approx(5.0)
    assert np.interp(5.0, *aft) == pytest.approx(40.0), "the near end of a saturation"
    assert np.interp(2.5, *aft) == pytest.approx(22.5)
    assert np.interp(-1.5, *fwd) == pytest.approx(-7.5)


def test_non_monotone_table_is_refused():
    with pytest.raises(ConfigError, match="non-decreasing"):
        pilot_with([-10.0, 0.0, 10.0, 20.0], [-2.0, 0.0, 4.0, 3.0])
