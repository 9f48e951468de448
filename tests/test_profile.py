"""The scenario's target profile against what its files and docs/scenarios.md say it is, not
against a copy of its formula: 1 G between manoeuvres, a raised-cosine ramp up of ``onset_s``
(half way at half the onset), the peak held for ``hold_s``, the same ramp mirrored down over
``release_s``, pulls one after another with ``gap_s`` between them, the turn alternating."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from coham.sim import load_scenario
from coham.sim.scenario import SHIPPED

from tests.conftest import ROOT

SCENARIO_DIR = ROOT / "python" / "coham" / "scenarios"

DT = 1 / 120
# The samples fall on k * DT: a few ulps from the instants below, where the ramps' slope is at
# most (peak - 1) * pi / (2 * onset) ~ 10 G/s: 1e-9 G is far above that rounding and far below
# any real error (a sample's step is ~0.1 G).
TOL_G = 1e-9


def at(time: np.ndarray, t_s: float) -> int:
    """The sample at time ``t_s`` (which the grid must hold, to within rounding)."""
    i = int(round(t_s / DT))
    assert abs(time[i] - t_s) < 1e-9, (time[i], t_s)
    return i


def test_the_pulls_follow_their_toml_in_closed_form():
    spec = tomllib.loads((SCENARIO_DIR / "pulls.toml").read_text())
    (ph,) = spec["phase"]
    onset, hold, release, gap = ph["onset_s"], ph["hold_s"], ph["release_s"], ph["gap_s"]
    time, nz, turn, phase = load_scenario("pulls").profile(DT, 1, None)
    t0 = spec["lead_in_s"]
    assert np.all(nz[time < t0 - 1e-9] == 1.0) and set(phase[time < t0 - 1e-9]) == {"lead_in"}
    signs = []
    for peak in ph["pulls_g"]:
        up_end, down_start = t0 + onset, t0 + onset + hold
        end = down_start + release
        # Half way up and half way down: exactly half the increment (cos(pi/2) = 0).
        assert nz[at(time, t0 + onset / 2)] == pytest.approx(1 + (peak - 1) / 2, abs=TOL_G)
        assert nz[at(time, down_start + release / 2)] == pytest.approx(1 + (peak - 1) / 2, abs=TOL_G)
        # A quarter of the way: (1 - cos(pi/4)) / 2 of the increment.
        quarter = (1 - math.cos(math.pi / 4)) / 2
        assert nz[at(time, t0 + onset / 4)] == pytest.approx(1 + (peak - 1) * quarter, abs=TOL_G)
        # The hold at the peak, the ramps monotonic, 1 G through the gap.
        hold_i = (time >= up_end + 1e-9) & (time <= down_start - 1e-9)
        np.testing.assert_allclose(nz[hold_i], peak, rtol=0, atol=TOL_G)
        assert np.all(np.diff(nz[(time >= t0) & (time <= up_end)]) >= 0)
        assert np.all(np.diff(nz[(time >= down_start) & (time <= end)]) <= 0)
        gap_i = (time > end + 1e-9) & (time < end + gap - 1e-9)
        assert gap_i.sum() > 0.9 * gap / DT and np.all(nz[gap_i] == 1.0)
        assert set(phase[(time >= t0) & (time <= end)]) == {"pulls"}
        signs.append(set(turn[(time >= t0) & (time < end - 1e-9)]))
        t0 = end + gap
    assert signs == [{1.0}, {-1.0}, {1.0}], "the turn alternates pull by pull"


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("seed", [None, 1, 7])
def test_every_manoeuvre_holds_its_peak_and_1_g_lies_between(name, seed):
    """Every scenario and seed, from the manoeuvres the scenario draws: the peak held through
    each full hold, the target at 1 G wherever no manoeuvre is active, within the manoeuvres'
    extremes everywhere, and no step between samples steeper than the steepest ramp allows."""
    sc = load_scenario(name)
    time, nz, turn, phase = sc.profile(DT, 2, seed)
    events, _, _ = sc.events(2, seed)
    assert len(events) >= 2
    active = np.zeros(time.size, dtype=bool)
    steepest = 0.0
    for t0, onset, hold, release, peak, sgn, _name, frac, _turn_from in events:
        end = t0 + frac * onset + hold + release
        active |= (time >= t0 - 1e-9) & (time <= end + 1e-9)
        # Raised cosine: the largest slope is pi / 2 x increment / ramp time.
        steepest = max(steepest, math.pi / 2 * abs(peak - 1) / min(onset, release))
        if frac == 1.0 and hold > 2 * DT:
            i = (time > t0 + onset + 1e-9) & (time < t0 + onset + hold - 1e-9)
            np.testing.assert_allclose(nz[i], peak, rtol=0, atol=TOL_G)
            assert np.all(turn[i] == sgn)
    assert np.all(nz[~active] == 1.0)
    peaks = [e[4] for e in events]
    assert nz.min() >= min(1.0, *peaks) - TOL_G and nz.max() <= max(1.0, *peaks) + TOL_G
    # A sample's step is at most the steepest slope times the sample time (1 % for rounding).
    assert np.abs(np.diff(nz)).max() <= steepest * DT * 1.01
