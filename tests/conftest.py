"""Shared fixtures: golden vectors and small logs; the Hypothesis profiles."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import settings

# Property tests are deterministic in CI and `make test`: the profile "ci" derandomises the
# draws (the same examples on every machine and run, so CI cannot pass or fail on the draw) and
# keeps no example database (nothing written into the checkout). `make fuzz` runs the profile
# "fuzz": random draws and EXAMPLES_FACTOR times as many examples per test.
settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True)
settings.register_profile("fuzz", derandomize=False, database=None, deadline=None, print_blob=True)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)
EXAMPLES_FACTOR = 25 if PROFILE == "fuzz" else 1


def examples(n: int) -> int:
    """A property test's example count: ``n`` in CI, 25 times that under ``make fuzz``."""
    return n * EXAMPLES_FACTOR


ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "testdata" / "golden"


@pytest.fixture(scope="session")
def golden_dir() -> Path:
    return GOLDEN


@pytest.fixture(scope="session")
def golden_cfg() -> dict:
    return tomllib.loads((GOLDEN / "cue_pulls.toml").read_text())


def golden(name: str) -> pd.DataFrame:
    return pd.read_csv(GOLDEN / name)


@pytest.fixture()
def pull_log() -> pd.DataFrame:
    """A short deterministic log with one 5 G pull (stick leads Nz by a first-order lag)."""
    t = np.arange(0, 20, 0.01)
    stick = 17.0 * np.clip((t - 3) / 1.0, 0, 1) * np.clip((9 - t) / 1.5, 0, 1)
    inc = np.interp(stick, [-17, -1, 2, 32], [-4, 0, 0, 8])
    nz = 1.0 + np.convolve(inc, np.full(60, 1 / 60))[: t.size]
    return pd.DataFrame({"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick})
