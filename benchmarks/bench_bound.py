"""Wall time, peak memory and tightness of ``coham.bound.solve_bound`` on a 1 h log at 100 Hz.

The log tiles the shipped example log's Nz and stick (``python/coham/data/example_pulls.csv``,
93.6 s, 8 pulls) and re-times it to 360 000 samples at 100 Hz; it is cued with Rocket Man on
Desdemona's limits, and the bound is solved for ``peak-rate`` and ``rms-rate`` (CAZ 5 deg). Each
objective runs in a fresh process, so its peak RSS (``resource.getrusage``) is its own; the RSS
before the solve (the log, the cued run, the imports) is printed beside it. If a canyon round
from ``coham simulate`` exists at ``out/demo/canyon.parquet`` (``make demo`` writes it;
``--canyon PATH`` for another), it is bounded too (its RM run), and with ``--whole`` also
without decomposition, for comparison.
Run: ``.venv/bin/python benchmarks/bench_bound.py [--whole]`` (writes nothing).
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import time
from datetime import date
from pathlib import Path

import coham
import numpy as np
import pandas as pd
from coham.bound import measure, run_from_simulation, solve_bound

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "python" / "coham" / "data" / "example_pulls.csv"
OBJECTIVES = ("peak-rate", "rms-rate")


def hour_log(duration_s: float = 3600.0, rate_hz: float = 100.0) -> pd.DataFrame:
    """The example log's Nz and stick tiled to ``duration_s`` [s] at ``rate_hz`` [Hz]."""
    ex = pd.read_csv(EXAMPLE)
    n = int(round(duration_s * rate_hz))
    reps = -(-n // len(ex))
    return pd.DataFrame(
        {
            "t_s": np.arange(n) / rate_hz,
            "nz_g": np.tile(ex["nz_g"].to_numpy(), reps)[:n],
            "stick_pitch_lbf": np.tile(ex["stick_pitch_lbf"].to_numpy(), reps)[:n],
        }
    )


def rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def current_rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return float(line.split()[1]) / 1024.0
    return float("nan")


def one(objective: str, source: str, decompose: bool) -> dict:
    if source == "hour":
        rm = coham.cue(hour_log(), filter="rocketman", platform="desdemona")
        other = None
    else:
        sim = pd.read_parquet(source)
        rm = run_from_simulation(sim, "rm")
        other = run_from_simulation(sim, "coham")
    rss_before = current_rss_mib()
    t0 = time.perf_counter()
    path, info = solve_bound(rm, objective, tilt="desdemona", caz=5.0, decompose=decompose)
    wall = time.perf_counter() - t0
    s_rm = coham.summarize(rm)
    key = info["measure"]
    rm_onsets = [o[key] for o in s_rm["onsets"]] if key in s_rm else []
    ratios = [b["bound"] / r for b, r in zip(info["onsets"], rm_onsets, strict=True) if r > 0]
    out = {
        "objective": objective,
        "source": source,
        "decompose": decompose,
        "samples": info["samples"],
        "dt_s": info["dt_s"],
        "wall_s": wall,
        "rss_before_mib": rss_before,
        "peak_rss_mib": rss_mib(),
        "bound": info["bound"],
        "achieved": info["achieved"],
        "gap_rel": info["gap_rel"],
        "rm": measure(rm, objective),
        "rm_max_mismatch_deg": float(np.max(np.abs(rm["mismatch_deg"]))),
        "n_segments": info["n_segments"],
        "n_onsets": len(info["onsets"]),
        "onset_ratio_min": min(ratios) if ratios else float("nan"),
        "onset_ratio_median": float(np.median(ratios)) if ratios else float("nan"),
        "onset_ratio_max": max(ratios) if ratios else float("nan"),
        "statuses": info["statuses"],
        "tube_violation_deg": info["tube_violation_deg"],
    }
    if other is not None:
        out["coham"] = measure(other, objective)
        out["coham_max_mismatch_deg"] = float(np.max(np.abs(other["mismatch_deg"])))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--source", default="hour", help=argparse.SUPPRESS)
    ap.add_argument(
        "--whole", action="store_true", help="also solve the canyon round without decomposition (slow)"
    )
    ap.add_argument("--canyon", default="out/demo/canyon.parquet", help="a `coham simulate` run to bound too")
    args = ap.parse_args()
    if args.one:
        decompose = not args.one.endswith(":whole")
        print(json.dumps(one(args.one.split(":")[0], args.source, decompose)))
        return
    cases = [(obj, "hour") for obj in OBJECTIVES]
    if Path(args.canyon).exists():
        cases += [(obj, args.canyon) for obj in OBJECTIVES]
        if args.whole:
            cases += [(f"{obj}:whole", args.canyon) for obj in OBJECTIVES]
    print(f"coham.bound benchmark, {date.today().isoformat()}, {platform.node()}, {platform.processor()}")
    for obj, source in cases:
        res = subprocess.run(
            [sys.executable, __file__, "--one", obj, "--source", source],
            capture_output=True,
            text=True,
            check=True,
        )
        r = json.loads(res.stdout.strip().splitlines()[-1])
        name = "1 h at 100 Hz" if source == "hour" else Path(source).name
        line = (
            f"{name:14s} {obj:15s} n={r['samples']:7d} segments={r['n_segments']:4d} "
            f"wall {r['wall_s']:6.1f} s  peak RSS {r['peak_rss_mib']:6.0f} MiB "
            f"(before solve {r['rss_before_mib']:.0f})  bound {r['bound']:.4f} achieved {r['achieved']:.4f} "
            f"(gap {r['gap_rel']:.1e})  RM {r['rm']:.4f}  bound/RM {r['bound'] / r['rm']:.3f}  "
            f"per onset ({r['n_onsets']}) bound/RM {r['onset_ratio_min']:.3f}-{r['onset_ratio_max']:.3f} "
            f"(median {r['onset_ratio_median']:.3f})"
        )
        if "coham" in r:
            line += f"  COHAM {r['coham']:.4f} (max |mismatch| {r['coham_max_mismatch_deg']:.2f} deg)"
        print(line, flush=True)
        print(
            f"    RM max |mismatch| {r['rm_max_mismatch_deg']:.2f} deg; statuses {r['statuses']}", flush=True
        )


if __name__ == "__main__":
    main()
