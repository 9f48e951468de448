"""Every filter and the acausal bound on the benchmark flights, on the ideal platform and on
Desdemona's limits: the table of BENCHMARKS.md ("Filters against the bound").

Flights: the canyon round (seeds 1 and 2), the dogfight (seed 1), the pulls scenario (JSBSim
F-16, pilot model), and the shipped example log. For each flight and platform: every filter
cued, the peak-rate and peak-coriolis bounds solved, and the measures of the issue's floors:

- per-onset peak cabin rate / RM (median over onsets where RM's peak is at least 5 deg/s: the
  trivial 1.4 -> 1.5 G onsets, where every filter and even a still cabin do nothing, are left
  out), and the gap closed towards the per-onset bound (median);
- peak |Omega theta_dot| / RM, RMS cabin rate / RM, max |mismatch|, time beyond the CAZ, peak
  cabin acceleration (< 5 Hz).

Run: ``.venv/bin/python benchmarks/bench_filters.py [--quick]`` (``make bench-filters``); writes
``out/bench_filters.json`` and prints the markdown table.
"""

from __future__ import annotations

import argparse
import json
import platform as pyplatform
import time
from pathlib import Path

import coham
import numpy as np
import pandas as pd
from coham.bound import solve_bound
from coham.cli import example_log_path
from coham.config import FILTERS
from coham.metrics import gap_closed, json_safe, summarize

MIN_RM_PEAK_DEG_S = 5.0


def flights(quick: bool) -> dict[str, dict]:
    from coham.sim import load_scenario, simulate

    out = {}
    cases = [
        ("canyon s1", "canyon", 1),
        ("canyon s2", "canyon", 2),
        ("dogfight s1", "dogfight", 1),
        ("pulls", "pulls", None),
    ]
    if quick:
        cases = cases[:1]
    for label, sc, seed in cases:
        t0 = time.perf_counter()
        df, _ = simulate(load_scenario(sc), seed=seed)
        print(f"flew {label}: {df.t_s.iloc[-1]:.0f} s in {time.perf_counter() - t0:.1f} s", flush=True)
        out[label] = {
            "t_s": df.t_s.to_numpy(),
            "nz_g": df.nz_pilot_g.to_numpy(),
            "stick_pitch_lbf": df.stick_pitch_lbf.to_numpy(),
        }
    ex = pd.read_csv(example_log_path())
    out["example log"] = {c: ex[c].to_numpy() for c in ("t_s", "nz_g", "stick_pitch_lbf")}
    return out


def onset_medians(s: dict, rm: dict, bound_onsets: list[dict], key: str) -> tuple[float | None, float | None]:
    ratios, gaps = [], []
    for o, r, b in zip(s["onsets"], rm["onsets"], bound_onsets, strict=False):
        if r["peak_cabin_rate_deg_s"] < MIN_RM_PEAK_DEG_S:
            continue
        ratios.append(o[key] / r[key])
        g = gap_closed(r[key], o[key], b[key])
        if g is not None:
            gaps.append(g)
    med = lambda v: float(np.median(v)) if v else None  # noqa: E731
    return med(ratios), med(gaps)


def run(quick: bool) -> tuple[dict, dict]:
    results = {}
    logs = flights(quick)
    for flight, log in logs.items():
        for plat in ("ideal", "desdemona"):
            cfg = coham.default_config(plat)
            runs, times = {}, {}
            for f in FILTERS:
                t0 = time.perf_counter()
                runs[f] = coham.cue(log, config=cfg.with_filter(f))
                times[f] = time.perf_counter() - t0
            caz = (cfg.caz.g_sim_g, cfg.caz.half_width_deg)
            bounds = {}
            for obj in ("peak-rate", "peak-coriolis"):
                t0 = time.perf_counter()
                path, info = solve_bound(runs["rocketman"], obj, tilt=cfg.platform, caz=caz)
                bounds[obj] = (summarize(path), info, time.perf_counter() - t0)
            rm = summarize(runs["rocketman"])
            b_rate, b_cor = bounds["peak-rate"][1]["onsets"], bounds["peak-coriolis"][1]["onsets"]
            rows = {}
            for f in (*FILTERS, "bound"):
                s = bounds["peak-rate"][0] if f == "bound" else summarize(runs[f])
                on_rate, gap_rate = onset_medians(
                    s, rm, [{"peak_cabin_rate_deg_s": o["bound"]} for o in b_rate], "peak_cabin_rate_deg_s"
                )
                on_cor, gap_cor = onset_medians(
                    s, rm, [{"peak_coriolis_deg_s2": o["bound"]} for o in b_cor], "peak_coriolis_deg_s2"
                )
                peak_cor = bounds["peak-coriolis"][1]["bound"] if f == "bound" else s["peak_coriolis_deg_s2"]
                rows[f] = {
                    "onset_peak_rate_ratio_median": on_rate,
                    "onset_peak_rate_gap_closed_median": gap_rate,
                    "onset_peak_coriolis_gap_closed_median": gap_cor,
                    "peak_coriolis_ratio": peak_cor / rm["peak_coriolis_deg_s2"],
                    "rms_rate_ratio": s["rms_cabin_rate_deg_s"] / rm["rms_cabin_rate_deg_s"],
                    "max_abs_mismatch_deg": s["max_abs_mismatch_deg"],
                    "time_beyond_caz_s": s["time_beyond_caz_s"],
                    "peak_cabin_acc_deg_s2": s["peak_cabin_acc_deg_s2"],
                    "cue_time_s": times.get(f),
                }
            rows["bound"]["bound_tube_violation_deg"] = bounds["peak-rate"][1]["tube_violation_deg"]
            rows["bound"]["bound_solve_time_s"] = bounds["peak-rate"][2]
            results[f"{flight} | {plat}"] = rows
            print(f"done {flight} on {plat}", flush=True)
    return results, presets(logs)


def presets(logs: dict) -> dict:
    """Max |mismatch| [deg] of every filter on every platform preset, per flight."""
    out = {}
    for flight, log in logs.items():
        for plat in coham.config.PLATFORMS:
            out[f"{flight} | {plat}"] = {
                f: float(coham.cue(log, filter=f, platform=plat).mismatch_deg.abs().max()) for f in FILTERS
            }
    return out


def preset_table(rows: dict) -> str:
    lines = ["| flight | platform | " + " | ".join(FILTERS) + " |", "|---|---|" + "---|" * len(FILTERS)]
    for key, r in rows.items():
        flight, plat = key.split(" | ")
        lines.append(f"| {flight} | {plat} | " + " | ".join(f"{r[f]:.2f}" for f in FILTERS) + " |")
    return "\n".join(lines)


def table(results: dict) -> str:
    head = (
        "| flight | platform | filter | per-onset peak rate ÷ RM (median) "
        "| gap closed, per onset (rate / Ω·θ̇) | peak Ω·θ̇ ÷ RM | RMS rate ÷ RM "
        "| max mismatch [deg] | beyond CAZ [s] | peak acc < 5 Hz [deg/s²] |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|"]

    def f2(x):
        return "–" if x is None else f"{x:.2f}"

    for key, rows in results.items():
        flight, plat = key.split(" | ")
        for f, r in rows.items():
            gaps = (r["onset_peak_rate_gap_closed_median"], r["onset_peak_coriolis_gap_closed_median"])
            gap = "–" if f in ("rocketman", "bound") else f"{f2(gaps[0])} / {f2(gaps[1])}"
            cells = [
                flight,
                plat,
                f,
                f2(r["onset_peak_rate_ratio_median"]),
                gap,
                f2(r["peak_coriolis_ratio"]),
                f2(r["rms_rate_ratio"]),
                f"{r['max_abs_mismatch_deg']:.2f}",
                f"{r['time_beyond_caz_s']:.2f}",
                f"{r['peak_cabin_acc_deg_s2']:.0f}",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="one canyon round and the example log only")
    args = ap.parse_args()
    t0 = time.perf_counter()
    results, by_preset = run(args.quick)
    out = Path("out/bench_filters.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "machine": pyplatform.processor() or pyplatform.machine(),
        "python": pyplatform.python_version(),
        "date": time.strftime("%Y-%m-%d"),
        "version": coham.__version__,
    }
    out.write_text(
        json.dumps(
            json_safe({"meta": meta, "results": results, "presets": by_preset}), indent=1, allow_nan=False
        )
    )
    print(table(results))
    print("\nmax |mismatch| [deg] on every preset\n")
    print(preset_table(by_preset))
    print(f"\n{time.perf_counter() - t0:.0f} s; wrote {out}")


if __name__ == "__main__":
    main()
