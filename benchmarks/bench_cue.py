"""Throughput of ``coham.cue`` against an equivalent numpy/scipy pipeline, in the same run.

Input: 1 kHz x 1 h = 3.6 M samples of a fixed, deterministic pull pattern (no random numbers).
The numpy/scipy pipeline is ``tools/reference.py`` (vectorised numpy, scipy ``dlsim`` for LP2)
on the ideal platform, the only platform it can model; ``coham.cue`` runs the same case and,
for information, Desdemona's limits. Reports wall time (best of ``--repeat``), ns/sample and
the ratio. Run: ``make bench-py`` (writes nothing; paste the printed row into BENCHMARKS.md).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import reference  # noqa: E402
import synthetic  # noqa: E402

import coham  # noqa: E402


def pattern(n: int, dt_s: float) -> dict[str, np.ndarray]:
    """Tile a 10-pull segment (3-7 G) to ``n`` samples."""
    _, nz, stick = synthetic.pull_sequence([3.0, 5.0, 7.0, 4.0, 3.5, 6.0, 3.0, 5.0, 4.5, 7.0], dt_s)
    reps = -(-n // nz.size)
    return {
        "t_s": np.arange(n) * dt_s,
        "nz_g": np.tile(nz, reps)[:n],
        "stick_pitch_lbf": np.tile(stick, reps)[:n],
    }


def best_of(repeat: int, fn) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=3_600_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    dt_s = 1e-3
    log = pattern(args.samples, dt_s)
    print(f"{args.samples:,} samples at {1 / dt_s:.0f} Hz; best of {args.repeat}; {cpu_name()}")

    rows = []
    for filt in ("rocketman", "coham"):
        t_ref, ref = best_of(
            args.repeat, lambda f=filt: reference.cue_reference(log["nz_g"], log["stick_pitch_lbf"], dt_s, f)
        )
        t_core, out = best_of(args.repeat, lambda f=filt: coham.cue(log, filter=f, platform="ideal"))
        t_des, _ = best_of(args.repeat, lambda f=filt: coham.cue(log, filter=f, platform="desdemona"))
        agree = float(np.max(np.abs(out["theta_cabin_deg"].to_numpy() - ref["theta_cabin_deg"])))
        rows.append((filt, t_ref, t_core, t_des, agree))

    n = args.samples
    print()
    print(
        "| filter | numpy/scipy [s] | coham.cue ideal [s] | ns/sample | speed-up | coham.cue desdemona [s] "
        "| max abs theta_cabin diff [deg] |"
    )
    print("|---|---|---|---|---|---|---|")
    for filt, t_ref, t_core, t_des, agree in rows:
        print(
            f"| {filt} | {t_ref:.3f} | {t_core:.3f} | {t_core / n * 1e9:.0f} | {t_ref / t_core:.2f}x "
            f"| {t_des:.3f} | {agree:.1e} |"
        )
    print(
        f"\nmachine: {cpu_name()}, {platform.system()} {platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}; date {date.today().isoformat()}"
    )


if __name__ == "__main__":
    main()
