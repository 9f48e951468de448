"""Throughput of ``coham.cue`` against an equivalent numpy/scipy pipeline, in the same run.

Input: 1 kHz x 1 h = 3.6 M samples of a fixed, deterministic pull pattern (no random numbers).
The numpy/scipy pipeline is ``tools/reference.py``: vectorised numpy, ``scipy.signal.lfilter``
for LP2. On the ideal platform it needs no sequential step; with Desdemona's drive limits the
yaw and tilt followers are sequential, so there it runs them as Python loops (numpy cannot
vectorise them). Both are compared with ``coham.cue`` on the same case in the same run. Reports
wall time (best of ``--repeat``; the looped pipeline once), ns/sample and the ratio.
Run: ``make bench-py`` (writes nothing; paste the printed table into BENCHMARKS.md).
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
import coham  # noqa: E402
import reference  # noqa: E402
import synthetic  # noqa: E402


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
    for plat in ("ideal", "desdemona"):
        platform_dict = None if plat == "ideal" else reference.DESDEMONA
        repeat_ref = args.repeat if plat == "ideal" else 1
        for filt in ("rocketman", "coham"):
            print(f"  {plat} {filt} ...", flush=True)
            t_ref, ref = best_of(
                repeat_ref,
                lambda f=filt, p=platform_dict: reference.cue_reference(
                    log["nz_g"], log["stick_pitch_lbf"], dt_s, f, platform=p
                ),
            )
            t_core, out = best_of(args.repeat, lambda f=filt, p=plat: coham.cue(log, filter=f, platform=p))
            agree = float(np.max(np.abs(out["theta_cabin_deg"].to_numpy() - ref["theta_cabin_deg"])))
            rows.append((plat, filt, t_ref, t_core, agree))

    n = args.samples
    print()
    print(
        "| platform | filter | numpy/scipy [s] | coham.cue [s] | coham.cue [ns/sample] | speed-up "
        "| max abs theta_cabin diff [deg] |"
    )
    print("|---|---|---|---|---|---|---|")
    for plat, filt, t_ref, t_core, agree in rows:
        print(
            f"| {plat} | {filt} | {t_ref:.3f} | {t_core:.3f} | {t_core / n * 1e9:.0f} "
            f"| {t_ref / t_core:.2f}x | {agree:.1e} |"
        )
    print(
        f"\nmachine: {cpu_name()}, {platform.system()} {platform.machine()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}; date {date.today().isoformat()}"
    )


if __name__ == "__main__":
    main()
