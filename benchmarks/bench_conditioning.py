"""The input-conditioning alternatives measured on the corpus (docs/conditioning.md's table).

Each design is prototyped with scipy on the log's inputs, which then go through the core with its
own conditioning off (so the core's is measured by the same yardstick: its row runs the core's
stage instead). For each design: its delay of slow signals (DC group delay), its attenuation at
8, 10 and 15 Hz, and over the corpus on Desdemona's limits the share of samples at the tilt
acceleration limit (Rocket Man, coham-smooth, predictive), the largest CAZ excess where Rocket
Man can follow the arm (coham-smooth, predictive) and the per-onset peak rate / Rocket Man.

Run: ``.venv/bin/python benchmarks/bench_conditioning.py [--logs a,b]``; about 8 min on the
2-core VM.
"""

from __future__ import annotations

import argparse
import time

import coham
import numpy as np
import pandas as pd
from coham.config import merge
from coham.corpus import generate
from coham.corpus.build import nz_for_stick_g
from coham.corpus.score import find_logs, guarantees, onset_gains
from coham.io import read_table
from coham.logs import prepare_log
from scipy import signal

OFF = {"conditioning": {"mode": "off"}}


def analog(name: str, fc_hz: float):
    w = 2 * np.pi * fc_hz
    if name == "butter2":
        return signal.butter(2, w, analog=True)
    if name == "critical2":
        return [w * w], [1, 2 * w, w * w]
    if name == "butter2+lp1":
        b, a = signal.butter(2, w, analog=True)
        return np.polymul(b, [w]), np.polymul(a, [1, w])
    if name == "bessel4":
        return signal.bessel(4, w, analog=True, norm="mag")
    if name in ("butter4", "complementary"):
        return signal.butter(4, w, analog=True)
    raise ValueError(name)


def lag_s(ba) -> float:
    b, a = (np.atleast_1d(np.asarray(x, float)) for x in ba)
    return float(a[-2] / a[-1] - (b[-2] / b[-1] if b.size > 1 else 0.0))


def attenuation_db(ba) -> list[float]:
    _, h = signal.freqs(*ba, worN=2 * np.pi * np.array([8.0, 10.0, 15.0]))
    return [float(20 * np.log10(abs(x))) for x in h]


def lowpass(x: np.ndarray, dt: float, ba) -> np.ndarray:
    bz, az, _ = signal.cont2discrete(ba, dt, method="bilinear")
    bz = np.squeeze(bz)
    return signal.lfilter(bz, az, x, zi=signal.lfilter_zi(bz, az) * x[0])[0]


def aircraft(x: np.ndarray, dt: float, wn: float = 4.0, z: float = 0.8) -> np.ndarray:
    b, a, _ = signal.cont2discrete(([wn * wn], [1, 2 * z * wn, wn * wn]), dt, method="zoh")
    b = np.squeeze(b)
    return signal.lfilter(b, a, x, zi=signal.lfilter_zi(b, a) * x[0])[0]


DESIGNS = [
    ("none", None, None, {}),
    ("butter2", 3.0, None, {}),
    ("critical2", 3.0, None, {}),
    ("butter2+lp1", 3.0, None, {}),
    ("bessel4", 4.0, None, {}),
    ("butter4", 4.0, None, {}),
    ("butter4", 6.0, None, {}),
    ("complementary", 4.0, None, {}),
    ("jerk-limited arm", None, None, {"platform": {"yaw_jerk_max_deg_s3": 100.0}}),
    ("core: butter4", 5.0, "core", {}),
]


def held(a: np.ndarray) -> np.ndarray:
    """NaN (bridged) samples replaced by the last valid one, as the core holds them."""
    a = a.copy()
    m = np.isnan(a)
    if m.any():
        idx = np.where(~m, np.arange(a.size), 0)
        np.maximum.accumulate(idx, out=idx)
        a = a[idx]
    return a


def run_design(logs, name, fc, kind, extra) -> dict:
    rows = []
    plat = coham.default_config("desdemona").to_dict()["platform"]
    for log in logs:
        p = prepare_log(read_table(log.path), **log.read_options)
        t = np.arange(p.t_s.size) * p.dt_s
        nz, st = held(p.nz_g), held(p.stick_pitch_lbf)
        over = dict(OFF)
        if kind == "core":
            over = {"conditioning": {"mode": "on", "nz_cutoff_hz": fc, "stick_cutoff_hz": fc}}
        elif fc is not None:
            ba = analog(name, fc)
            lp_nz = lowpass(nz, p.dt_s, ba)
            if name == "complementary":  # the stick's model of Nz fills in what the low-pass delays
                m = aircraft(nz_for_stick_g(st), p.dt_s)
                lp_nz = lp_nz + m - lowpass(m, p.dt_s, ba)
            nz, st = lp_nz, lowpass(st, p.dt_s, ba)
        over = {**over, **extra}
        d = {"t_s": t, "nz_g": nz, "stick_pitch_lbf": st}
        runs = {
            f: coham.cue(d, config=merge(coham.default_config("desdemona", f), over))
            for f in ("rocketman", "coham-smooth", "predictive")
        }
        rm = coham.summarize(runs["rocketman"])
        for f, r in runs.items():
            g = guarantees(r, runs["rocketman"], plat)
            o = onset_gains(coham.summarize(r), rm, None, None)
            rows.append({"filter": f, **g, "ratio": o["onset_peak_rate_ratio"]})
    df = pd.DataFrame(rows)
    out = {}
    for f, sub in df.groupby("filter"):
        out[f] = {
            "acc_median": float(sub.at_acc_limit_share.median()),
            "acc_max": float(sub.at_acc_limit_share.max()),
            "excess_max": float(sub.caz_excess_followable_deg.max()),
            "ratio_median": float(sub.ratio.median()),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", default="out/corpus")
    ap.add_argument("--logs", default=None)
    args = ap.parse_args()
    generate(args.dir)
    logs = find_logs(args.dir)
    if args.logs:
        logs = [lg for lg in logs if lg.name in set(args.logs.split(","))]
    print(
        "| design | cut-off [Hz] | delay [ms] | 8 / 10 / 15 Hz [dB] | RM at acc limit, median / max [%] "
        "| coham-smooth: at limit max [%], CAZ excess max [deg] | predictive: at limit max [%], CAZ excess "
        "max [deg] | onset peak rate ÷ RM, coham-smooth / predictive |"
    )
    print("|---|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for name, fc, kind, extra in DESIGNS:
        r = run_design(logs, name, fc, kind, extra)
        if fc is None:
            delay, att = "0", "0 / 0 / 0"
        else:
            ba = analog("butter4" if kind == "core" else name, fc)
            delay = "~0 where the model holds" if name == "complementary" else f"{1000 * lag_s(ba):.0f}"
            att = " / ".join(f"{x:.0f}" for x in attenuation_db(ba))
        rm, cs, pr = r["rocketman"], r["coham-smooth"], r["predictive"]
        print(
            f"| {name} | {fc if fc is not None else '–'} | {delay} | {att} | "
            f"{100 * rm['acc_median']:.1f} / {100 * rm['acc_max']:.1f} | "
            f"{100 * cs['acc_max']:.1f}, {cs['excess_max']:.3f} | "
            f"{100 * pr['acc_max']:.1f}, {pr['excess_max']:.3f} | "
            f"{cs['ratio_median']:.2f} / {pr['ratio_median']:.2f} |",
            flush=True,
        )
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
