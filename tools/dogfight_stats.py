"""Fly the ``dogfight`` scenario for some seeds and print what was flown, as the Markdown table
in ``docs/scenarios.md``.

    .venv/bin/python tools/dogfight_stats.py 1 2      # seeds; "none" for the default seed

Everything is measured on the flight (``coham.sim.engagement``), not read from the scenario.
"""

from __future__ import annotations

import sys

from coham.sim import load_scenario, simulate
from coham.sim.engagement import engagement_stats

ROWS = (
    ("duration [s]", lambda s: f"{s['duration_s']:.0f}"),
    ("pulls above 2 G", lambda s: f"{s['pulls']}"),
    ("G peaks [G], in order", lambda s: ", ".join(f"{g:.1f}" for g in s["g_peaks_g"])),
    ("highest / lowest Nz [G]", lambda s: f"{s['max_nz_g']:.2f} / {s['min_nz_g']:.2f}"),
    ("time above 6 G [s]", lambda s: f"{s['time_above_6g_s']:.1f}"),
    ("longest hold at >= 8.5 G [s]", lambda s: f"{s['longest_above_8_5g_s']:.1f}"),
    ("reversals", lambda s: f"{s['reversals']}"),
    ("push-overs below 0.5 G", lambda s: f"{s['push_overs']}"),
    ("airspeed min / max [kt]", lambda s: f"{s['min_airspeed_kt']:.0f} / {s['max_airspeed_kt']:.0f}"),
    ("altitude min / max [ft]", lambda s: f"{s['min_altitude_ft']:.0f} / {s['max_altitude_ft']:.0f}"),
    ("real-time factor (varies with the machine's load)", lambda s: f"{s['realtime_factor']:.0f}x"),
)


def main(argv: list[str]) -> None:
    seeds = [None if a.lower() == "none" else int(a) for a in argv] or [1, 2]
    sc = load_scenario("dogfight")
    stats = []
    for seed in seeds:
        df, summary = simulate(sc, seed=seed)
        stats.append({**engagement_stats(df), "realtime_factor": summary["realtime_factor"]})
    names = [f"seed {s}" if s is not None else f"no seed (default {sc.default_seed})" for s in seeds]
    print("| measured | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(seeds))
    for label, cell in ROWS:
        print(f"| {label} | " + " | ".join(cell(s) for s in stats) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
