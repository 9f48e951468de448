"""Deterministic synthetic pilot logs: stick pulls and the Nz an Nz-commanding aircraft returns.

The stick force for a target G inverts the default stick law (2 lbf breakout, 30 lbf for +8 G);
the aircraft is a second-order lag (wn 4 rad/s, damping 0.8: Nz t63 ~0.45 s, as measured for the
JSBSim F-16 with an Nz law, docs/physics.md §4) from the commanded Nz, so the stick leads Nz as in the
paper. Used for the golden vectors (no noise) and the shipped example log (seeded tremor).
"""

from __future__ import annotations

import numpy as np
from scipy import signal


def stick_for_nz_lbf(nz_g):
    """Aft stick [lbf] that commands ``nz_g`` through the default law (inverse on its aft branch)."""
    return 2.0 + 30.0 * (np.asarray(nz_g, dtype=float) - 1.0) / 8.0


def _ramp(t, t0, width):
    x = np.clip((t - t0) / width, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def pull_sequence(
    peaks_g,
    dt_s,
    onset_s=1.2,
    hold_s=2.5,
    release_s=1.5,
    gap_s=6.0,
    lead_in_s=4.0,
    tremor_lbf=0.0,
    nz_noise_g=0.0,
    seed=0,
):
    """A log of pulls to ``peaks_g``; returns ``(t_s, nz_g, stick_pitch_lbf)``.

    Between pulls the stick rests at 0 lbf (1 G). Noise is seeded and optional.
    """
    period = onset_s + hold_s + release_s + gap_s
    duration = lead_in_s + period * len(peaks_g)
    t = np.arange(int(round(duration / dt_s))) * dt_s
    stick = np.zeros_like(t)
    for i, peak in enumerate(peaks_g):
        t0 = lead_in_s + i * period
        up = _ramp(t, t0, onset_s)
        down = 1.0 - _ramp(t, t0 + onset_s + hold_s, release_s)
        stick += stick_for_nz_lbf(peak) * up * down
    rng = np.random.default_rng(seed)
    if tremor_lbf > 0:
        stick = stick + tremor_lbf * signal.lfilter([0.1], [1.0, -0.9], rng.standard_normal(t.size))
    nz_cmd = 1.0 + np.interp(stick, [-17.0, -1.0, 2.0, 32.0], [-4.0, 0.0, 0.0, 8.0])
    wn, z = 4.0, 0.8
    aircraft = signal.cont2discrete(([wn * wn], [1.0, 2 * z * wn, wn * wn]), dt_s, method="zoh")
    num, den = np.squeeze(aircraft[0]), aircraft[1]
    zi = signal.lfilter_zi(num, den) * nz_cmd[0]
    nz = signal.lfilter(num, den, nz_cmd, zi=zi)[0]
    if nz_noise_g > 0:
        nz = nz + nz_noise_g * rng.standard_normal(t.size)
    return t, nz, stick
