"""`make bench-batch`: configuration-samples per second on one core, many configurations over
one log: a loop of ``coham.cue`` against ``coham.cue_batch`` (the core's multi-configuration
batch), side by side in one run, interleaved, best of ``--repeat``.

Rows: the cueing alone (``cue`` returns every column; the batch with every column, and with the
summary's six), and what a sweep task does per run (cue + ``summarize`` against ``cue_batch`` +
``summarize_runs``). Floor (issue 13): 3x configuration-samples per second of the loop.

Usage: python benchmarks/bench_batch.py [--configs 64] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from datetime import date
from pathlib import Path

import coham
import numpy as np
import pandas as pd
from coham.cueing import SUMMARY_COLUMNS

EXAMPLE = Path(__file__).parents[1] / "python" / "coham" / "data" / "example_pulls.csv"


#: Configuration-samples per second of cue_batch against a loop of coham.cue (the floor).
FLOOR_X = 3.0


def configs(n: int, filter: str) -> list[coham.CueConfig]:
    rng = np.random.default_rng(1)
    base = coham.default_config("desdemona", filter)
    out = []
    for _ in range(n):
        caz = float(rng.uniform(3.0, 6.0))
        out.append(
            base.replace(
                caz={"half_width_deg": [caz, caz]},
                coham={
                    "lp2_natural_freq_rad_s": float(rng.uniform(0.3, 3.0)),
                    "lp2_damping": float(rng.uniform(0.5, 1.5)),
                },
            )
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=64)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--filter", default="coham")
    args = ap.parse_args()
    log = pd.read_csv(EXAMPLE)
    cfgs = configs(args.configs, args.filter)
    every = [*coham.output_columns(args.filter), "status_flags"]

    def loop_cue():
        for c in cfgs:
            coham.cue(log, config=c)

    def loop_cue_summary():
        for c in cfgs:
            coham.summarize(coham.cue(log, config=c))

    def batch_summary():
        b = coham.cue_batch(log, cfgs)
        coham.summarize_runs(b.t_s, *(b.columns[c] for c in SUMMARY_COLUMNS), arm_group=b.arm_group)

    cases = {
        "loop of cue (every column)": loop_cue,
        "cue_batch, every column": lambda: coham.cue_batch(log, cfgs, columns=every),
        "cue_batch, the summary's 6 columns": lambda: coham.cue_batch(log, cfgs),
        "loop of cue + summarize": loop_cue_summary,
        "cue_batch + summarize_runs": batch_summary,
    }
    best = dict.fromkeys(cases, float("inf"))
    for _ in range(args.repeat):
        for name, fn in cases.items():
            t = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t)
    samples = len(log) * len(cfgs)
    print(f"{len(cfgs)} {args.filter} configurations x {len(log)} samples, best of {args.repeat}")
    print("| path | ms per configuration | M configuration-samples/s | vs the loop |")
    print("|---|---:|---:|---:|")
    cueing, summarised = best["loop of cue (every column)"], best["loop of cue + summarize"]
    for name, s in best.items():
        base = summarised if name.endswith(("+ summarize", "+ summarize_runs")) else cueing
        print(f"| {name} | {s / len(cfgs) * 1e3:.3f} | {samples / s / 1e6:.2f} | {base / s:.2f}x |")
    # The floor of the issue that asked for the batch, printed with its verdict (BENCHMARKS.md).
    ratio = cueing / best["cue_batch, the summary's 6 columns"]
    task = summarised / best["cue_batch + summarize_runs"]
    print(
        f"floor: cue_batch (the summary's columns) >= {FLOOR_X:g}x the configuration-samples/s of a loop "
        f"of cue: {ratio:.2f}x, {'met' if ratio >= FLOOR_X else 'NOT MET'}; "
        f"a sweep task (cue_batch + summarize_runs against cue + summarize): {task:.2f}x (no floor)"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}; "
        f"date {date.today().isoformat()}"
    )
    print(json.dumps({k: v / len(cfgs) for k, v in best.items()}))


if __name__ == "__main__":
    main()
