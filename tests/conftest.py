"""Shared fixtures: golden vectors and small logs."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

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
