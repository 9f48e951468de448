"""Write the shipped example log ``python/coham/data/example_pulls.csv``.

A synthetic recording (not a real pilot's): 100 Hz, pulls with canyon-like peaks (3-5 G with
two 7 G extremes) and stick tremor from a fixed seed; Nz is the smooth output of an aircraft
model, as a simulator records it. See ``synthetic.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import synthetic  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "python" / "coham" / "data" / "example_pulls.csv"

if __name__ == "__main__":
    t, nz, stick = synthetic.pull_sequence(
        [3.5, 4.5, 3.0, 7.0, 4.0, 5.0, 3.5, 7.0], dt_s=0.01, tremor_lbf=0.4, seed=2019
    )
    data = np.column_stack([t, nz, stick])
    tmp = OUT.with_suffix(".tmp")
    np.savetxt(
        tmp, data, delimiter=",", header="t_s,nz_g,stick_pitch_lbf", comments="", fmt=["%.2f", "%.5f", "%.4f"]
    )
    tmp.replace(OUT)
    print(f"wrote {OUT} ({t.size} samples, {t[-1]:.0f} s)")
