"""`make bench-sweep`: runs per second of `coham sweep` over the example log (COHAM, random
LP2 and CAZ), on a local Dask cluster of 1 and of 2 worker processes, side by side.

Usage: python benchmarks/bench_sweep.py [--runs N] (default 10000: about 10 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from coham.sweep import sweep
from coham.sweep.spec import parse

EXAMPLE = Path(__file__).parents[1] / "python" / "coham" / "data" / "example_pulls.csv"


#: Runs per second of this benchmark before the batch (2026-12-14, this VM; BENCHMARKS.md).
BEFORE_THE_BATCH_RUNS_PER_S = {1: 164.0, 2: 304.0}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=10_000)
    args = ap.parse_args()
    doc = {
        "sweep": {"inputs": [str(EXAMPLE)], "filters": ["coham"], "platform": "desdemona"},
        "random": {
            "n": args.runs,
            "seed": 1,
            "coham.lp2_natural_freq_rad_s": [0.3, 3.0],
            "coham.lp2_damping": [0.5, 1.5],
            "caz.half_width_deg": [3.0, 6.0],
        },
    }
    spec = parse(doc, "bench", Path("."))
    out = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            r = sweep(spec, Path(d) / "res.parquet", workers=workers)
            s = time.perf_counter() - t
        out[workers] = {
            "runs": r["runs"],
            "seconds": s,
            "runs_per_s": r["runs"] / s,
            "batch_size": r["batch_size"],
        }
        print(
            f"{workers} worker(s): {r['runs']} runs in {s:.1f} s = {r['runs'] / s:.1f} runs/s "
            f"(batch {r['batch_size']})"
        )
    print(f"scaling 1 -> 2 workers: {out[2]['runs_per_s'] / out[1]['runs_per_s']:.2f}x")
    # The speed-up the batch gave, against the rate recorded before it (BENCHMARKS.md, same
    # machine); there is no floor for the sweep itself.
    for w, before in BEFORE_THE_BATCH_RUNS_PER_S.items():
        print(
            f"{w} worker(s): {out[w]['runs_per_s'] / before:.2f}x the {before:g} runs/s recorded before the "
            "batch (2026-12-14; no floor)"
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
