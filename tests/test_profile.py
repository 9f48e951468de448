"""The scenario's target profile, computed per manoeuvre window, equals the whole-grid formula
(the window is only a speed-up: the raised cosines are exactly 0 outside it)."""

from __future__ import annotations

import numpy as np
import pytest
from coham.sim import load_scenario
from coham.sim.scenario import SHIPPED

DT = 1 / 120


def whole_grid(
    time: np.ndarray, events: list[tuple], spans: list[tuple]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nz target, turn sign and phase from every event over every sample (no windows; the
    random phases' spans named first, by comparisons on the whole grid)."""
    nz, turn = np.ones(time.size), np.ones(time.size)
    phase = np.array(["lead_in"] * time.size, dtype=object)
    for t0, t1, name in spans:
        phase[(time >= t0) & (time < t1)] = name
    for t0, onset, hold, release, peak, sgn, name, frac, turn_from in events:
        up = 0.5 - 0.5 * np.cos(np.pi * np.clip((time - t0) / onset, 0, frac))
        down = 0.5 + 0.5 * np.cos(np.pi * np.clip((time - t0 - frac * onset - hold) / release, 0, 1))
        nz += (peak - 1.0) * (up * down)
        end = t0 + frac * onset + hold + release
        turn[(time >= turn_from) & (time < end)] = sgn
        phase[(time >= t0) & (time < end + 1e-9)] = name
    return nz, turn, phase


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("seed", [None, 1, 7])
def test_windowed_profile_equals_the_whole_grid(name, seed):
    sc = load_scenario(name)
    time, nz, turn, phase = sc.profile(DT, 2, seed)
    events, spans, _ = sc.events(2, seed)
    assert len(events) >= 2
    ref_nz, ref_turn, ref_phase = whole_grid(time, events, spans)
    np.testing.assert_array_equal(nz, ref_nz)
    np.testing.assert_array_equal(turn, ref_turn)
    np.testing.assert_array_equal(phase, ref_phase)
