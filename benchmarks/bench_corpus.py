"""Every filter and the bound over the corpus of realistic logs (docs/corpus.md): the table of
BENCHMARKS.md ("The corpus: guarantees and gains on realistic logs").

For each log, on Desdemona's limits and with the conditioning on for every filter (so Rocket Man,
COHAM, coham-smooth, predictive and the bound all see the same arm): the per-onset gap closed
towards the bound (peak rate and peak |Omega theta_dot|), the per-onset peak rate / Rocket Man,
max |mismatch|, the CAZ excess where Rocket Man can follow the arm, and the share of samples at
the tilt acceleration limit. Then the issue's floors, each with its verdict:

- median gap closed >= 0.6 on every log for predictive, >= 0.4 for coham-smooth (aim 0.85);
- predictive's per-onset median peak rate never above COHAM's (same conditioning) on every log
  where that COHAM stays inside the CAZ.

Run: ``.venv/bin/python benchmarks/bench_corpus.py [--logs a,b] [--out out/bench_corpus.json]``
(``make bench-corpus``); prints the markdown tables. About 10 min on the 2-core VM, most of it the
bound (two linear programs per log).
"""

from __future__ import annotations

import argparse
import json
import platform as pyplatform
import time
from pathlib import Path

import numpy as np
import pandas as pd
from coham.corpus import generate
from coham.corpus.score import CAZ_TOL_DEG, find_logs, score_log
from coham.metrics import json_safe

FILTERS = ("coham", "coham-smooth", "predictive")
#: The logs each filter's default parameters were searched on (docs/filters.md, "How the
#: defaults were chosen"): the rest of the corpus is data the search did not see.
TUNED_ON = {
    "coham-smooth": {
        "dogfight-100hz",
        "dogfight-60hz-facility",
        "gentle-50hz-facility",
        "gentle-60hz-facility-ms",
        "gentle-120hz-noisy-dropouts",
        "hard-100hz",
        "hard-500hz-buffet",
        "jsbsim-canyon",
        "jsbsim-dogfight",
        "pushovers-120hz",
        "slow-aircraft-100hz",
        "rapid-onset-500hz",
        "mixed-50hz",
        "gradual-onset-100hz",
    },
}
TUNED_ON["predictive"] = TUNED_ON["coham-smooth"] - {"gentle-60hz-facility-ms", "gradual-onset-100hz"}
FLOORS = {"predictive": 0.6, "coham-smooth": 0.4}
AIM = 0.85


def fmt(x, d=2) -> str:
    return "–" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{d}f}"


def floors(df: pd.DataFrame) -> list[tuple[str, str, str]]:
    """(floor, where it fails, verdict) rows."""
    out = []
    for f, floor in FLOORS.items():
        sub = df[df["filter"] == f]
        bad = sub[~(np.minimum(sub.gap_closed_rate, sub.gap_closed_coriolis) >= floor)]
        worst = (
            sub.assign(g=np.minimum(sub.gap_closed_rate, sub.gap_closed_coriolis)).sort_values("g").iloc[0]
        )
        out.append(
            (
                f"{f}: median gap closed >= {floor} on every log (rate and |Ω·θ̇|)",
                ", ".join(
                    f"{r.log} ({fmt(min(r.gap_closed_rate, r.gap_closed_coriolis))})"
                    for r in bad.itertuples()
                )
                or f"none (lowest {worst.log}: {fmt(worst.g)})",
                "met" if bad.empty else f"**not met** on {len(bad)} of {len(sub)} logs",
            )
        )
        aim = sub[np.minimum(sub.gap_closed_rate, sub.gap_closed_coriolis) >= AIM]
        out.append((f"{f}: aim {AIM} everywhere", f"reached on {len(aim)} of {len(sub)} logs", ""))
    pr = df[df["filter"] == "predictive"].set_index("log")
    co = df[df["filter"] == "coham"].set_index("log")
    inside = co[co.caz_excess_followable_deg <= CAZ_TOL_DEG].index
    worse = [lg for lg in inside if pr.loc[lg, "onset_peak_rate_ratio"] > co.loc[lg, "onset_peak_rate_ratio"]]
    out.append(
        (
            "predictive's per-onset peak rate <= COHAM's where COHAM keeps the CAZ",
            f"COHAM keeps the CAZ on {len(inside)} logs; predictive worse on: "
            + (
                ", ".join(
                    f"{lg} ({fmt(pr.loc[lg, 'onset_peak_rate_ratio'])} vs "
                    f"{fmt(co.loc[lg, 'onset_peak_rate_ratio'])})"
                    for lg in worse
                )
                or "none"
            ),
            "met" if not worse else f"**not met** on {len(worse)}",
        )
    )
    for f in ("coham-smooth", "predictive"):
        sub = df[df["filter"] == f]
        kept = (
            (sub.caz_excess_followable_deg <= CAZ_TOL_DEG)
            & (sub.limit_violations == 0)
            & (sub.at_acc_limit_share <= 0.02)
            & (sub.non_finite == 0)
        )
        out.append(
            (
                f"{f}: guarantees (CAZ where followable, limits, <= 2 % at the acceleration limit, finite)",
                f"worst at-limit share {100 * sub.at_acc_limit_share.max():.1f} %, worst CAZ excess "
                f"{sub.caz_excess_followable_deg.max():.2g} deg",
                "met" if kept.all() else f"**not met** on {int((~kept).sum())}",
            )
        )
    return out


def markdown(df: pd.DataFrame) -> str:
    lines = [
        "| log | filter | gap closed, rate | gap closed, \\|Ω·θ̇\\| | onset peak rate ÷ RM "
        "| max \\|mismatch\\| [deg] | beyond CAZ where followable [deg] | at acc limit [%] | searched on |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in df.itertuples():
        if r.filter == "rocketman":
            continue
        lines.append(
            f"| {r.log} | {r.filter} | {fmt(r.gap_closed_rate)} | {fmt(r.gap_closed_coriolis)} | "
            f"{fmt(r.onset_peak_rate_ratio)} | {fmt(r.max_abs_mismatch_deg)} | "
            f"{fmt(getattr(r, 'caz_excess_followable_deg', None), 3) if r.filter != 'bound' else '–'} | "
            f"{fmt(100 * r.at_acc_limit_share, 1) if r.filter != 'bound' else '–'} | "
            f"{'yes' if r.log in TUNED_ON.get(r.filter, ()) else ''} |"
        )
    lines += ["", "| floor | where | verdict |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in floors(df)]
    summary = (
        df[df["filter"].isin(FILTERS)]
        .groupby("filter")[["gap_closed_rate", "gap_closed_coriolis", "onset_peak_rate_ratio"]]
        .agg(["min", "median"])
    )
    lines += [
        "",
        "| filter | gap closed rate, min / median | \\|Ω·θ̇\\| min / median | onset ratio min / median |",
        "|---|---|---|---|",
    ]
    for f, r in summary.iterrows():
        lines.append(
            f"| {f} | {fmt(r[('gap_closed_rate', 'min')])} / {fmt(r[('gap_closed_rate', 'median')])} | "
            f"{fmt(r[('gap_closed_coriolis', 'min')])} / {fmt(r[('gap_closed_coriolis', 'median')])} | "
            f"{fmt(r[('onset_peak_rate_ratio', 'min')])} / {fmt(r[('onset_peak_rate_ratio', 'median')])} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", default="out/corpus", help="corpus folder (made if missing)")
    ap.add_argument("--logs", default=None, help="comma-separated log names (default: all)")
    ap.add_argument("--out", default="out/bench_corpus.json")
    args = ap.parse_args()
    generate(args.dir, progress=lambda n: print(f"making {n}", flush=True))
    logs = find_logs(args.dir)
    if args.logs:
        keep = set(args.logs.split(","))
        logs = [lg for lg in logs if lg.name in keep]
    rows = []
    t0 = time.perf_counter()
    for i, log in enumerate(logs):
        rows += score_log(log, FILTERS, "desdemona", {"conditioning": {"mode": "on"}}, bound=True)
        print(f"[{i + 1}/{len(logs)}] {log.name} ({time.perf_counter() - t0:.0f} s)", flush=True)
    df = pd.DataFrame(rows)
    md = markdown(df)
    print(md)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "machine": f"{pyplatform.node()} ({pyplatform.machine()}, Python {pyplatform.python_version()})",
        "date": time.strftime("%Y-%m-%d"),
        "rows": json_safe(df.to_dict("records")),
        "floors": floors(df),
    }
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=1, default=str))
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
