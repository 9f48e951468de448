"""The reference's two routes (dlsim, per-sample lookup vs lfilter, vectorised) agree, so the
benchmark's numpy/scipy pipeline computes what the golden vectors check."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import reference  # noqa: E402
import synthetic  # noqa: E402


def test_fast_and_literal_reference_agree():
    t, nz, stick = synthetic.pull_sequence([3.0, 7.0], 0.01)
    slow = reference.cue_reference(nz, stick, 0.01, "coham", fast=False)
    fast = reference.cue_reference(nz, stick, 0.01, "coham", fast=True)
    # lfilter's transfer-function form rounds differently (~1e-12 G); each differentiation
    # divides by dt = 0.01 s, so rates get 100x and accelerations 10^4x the angle tolerance.
    tol = {"_deg": 1e-9, "_deg_s": 1e-7, "_deg_s2": 1e-4, "_g": 1e-10, "_rad_s": 1e-12}
    for col in slow:
        unit = next(u for u in ("_deg_s2", "_deg_s", "_deg", "_rad_s", "_g") if col.endswith(u))
        assert np.max(np.abs(slow[col] - fast[col])) < tol[unit], col
