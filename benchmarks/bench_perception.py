"""Perception of a 1 h, 1 kHz head-motion record (3.6 M samples): canal, observer and SVC
(`coham.perception.perceive_motion(..., "all")`). Prints the wall time of the best of 3.

    python benchmarks/bench_perception.py
"""

from __future__ import annotations

import platform
import time

import numpy as np
import pandas as pd
from coham.perception import perceive_motion
from coham.perception.head import HEAD_COLUMNS


def record(hours: float = 1.0, rate_hz: float = 1000.0) -> pd.DataFrame:
    t = np.arange(int(hours * 3600 * rate_hz)) / rate_hz
    w = (0.2 * np.sin(0.7 * t), 0.3 * np.sin(0.3 * t), 2.0 + 0.1 * np.sin(0.05 * t))
    f = (0.5 * np.sin(0.2 * t), 1.0 * np.sin(0.1 * t), 13.7 + 2.0 * np.sin(0.4 * t))
    return pd.DataFrame({"t_s": t, **dict(zip(HEAD_COLUMNS, (*w, *f), strict=True))})


def main() -> None:
    df = record()
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        out = perceive_motion(df, "all")
        best = min(best, time.perf_counter() - t0)
    print(
        f"{len(df)} samples (1 h at 1 kHz), model all: {best:.2f} s best of 3 "
        f"({platform.processor() or platform.machine()}); final MSI {out.msi_pct.iloc[-1]:.2f} %"
    )


if __name__ == "__main__":
    main()
