"""Real-time factor of the full closed loop: JSBSim F-16, pilot model, flight control law and
both filters through the platform limits, at 120 Hz. One canyon round, best of ``--repeat``.
Floor 50x real time on the project machine, target 150x. Run: ``make bench-sim``.
"""

from __future__ import annotations

import argparse
import platform
import time
from datetime import date

import jsbsim
from coham.sim import load_scenario, simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenario", default="canyon")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    best, summary = float("inf"), None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        df, summary = simulate(sc, seed=1)
        best = min(best, time.perf_counter() - t0)
    flown = float(df.t_s.iloc[-1])
    print(
        f"| {args.scenario} | {flown:.0f} | {len(df):,} | {best:.2f} | {flown / best:.0f}x | "
        f"{best / len(df) * 1e6:.1f} |"
    )
    print(
        f"(scenario, flown [s], steps at 120 Hz, wall [s] best of {args.repeat}, real-time factor, us/step)"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"jsbsim {jsbsim.__version__}; date {date.today().isoformat()}"
    )


if __name__ == "__main__":
    main()
