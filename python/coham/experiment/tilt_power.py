"""Planning a tilt-detection study: how many subjects (and trials) detect a G effect.

A simulated study: each subject has a threshold at 1 G drawn from N(``threshold_deg``,
``sd_between_deg``) and a G slope from N(``g_effect_deg_per_g``, ``slope_sd_deg_per_g``); at
each G-level the subject flies ``trials`` trials (tilt rate and maximum as in the protocol)
plus catch trials, drawn from the detection model of :func:`coham.experiment.tilt.trial_likelihood`
(trial-to-trial spread ``spread_deg``, lapse and false-alarm rates). Each subject is fitted
(:func:`coham.experiment.tilt.fit_subject`, or the median method), the subject's slope of
threshold against G is taken by least squares, and the G effect is **detected** when a
two-sided one-sample t-test of the subjects' slopes against 0 gives p < ``alpha``: with two
G-levels this is the paired t-test over subjects. No mixed model is needed: the subject is the
unit of the test, so between-subject spread in the slope is in its error term. Power is the
share of simulated studies that detect the effect, with a Wilson interval.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from coham.experiment import tilt
from coham.experiment.storage import ExperimentError


@dataclass(frozen=True)
class Assumptions:
    """What a power simulation assumes (every default is an assumption, not a measurement)."""

    threshold_deg: float = 5.0
    g_effect_deg_per_g: float = -2.0
    sd_between_deg: float = 1.0
    slope_sd_deg_per_g: float = 1.0
    spread_deg: float = 1.5
    lapse: float = 0.02
    false_alarm: float = 0.03
    g_levels_g: tuple[float, ...] = (1.0, 1.4)
    tilt_rate_deg_s: float = 0.4
    max_tilt_deg: float = 20.0
    catch_per_subject: int = 4

    def check(self) -> None:
        options = {
            "threshold_deg": "--threshold-deg",
            "g_effect_deg_per_g": "--g-effect-deg-per-g",
            "sd_between_deg": "--sd-between-deg",
            "slope_sd_deg_per_g": "--slope-sd-deg-per-g",
            "spread_deg": "--spread-deg",
            "lapse": "--lapse",
            "false_alarm": "--false-alarm",
            "tilt_rate_deg_s": "tilt_rate_deg_s",
            "max_tilt_deg": "max_tilt_deg",
        }
        for name, option in options.items():
            if not math.isfinite(getattr(self, name)):
                raise ExperimentError(f"{option}: expected a finite number, got {getattr(self, name)}")
        bad = [g for g in self.g_levels_g if not (math.isfinite(g) and 1.0 <= g <= 15.0)]
        if bad:
            raise ExperimentError(f"--g-levels: expected G-levels from 1 to 15 [G], got {bad[0]:g}")
        if len(set(self.g_levels_g)) < 2:
            raise ExperimentError(f"--g-levels: expected two or more G-levels, got {list(self.g_levels_g)}")
        if not 0 <= self.lapse <= tilt.LAPSE_MAX:
            raise ExperimentError(f"--lapse: expected 0-{tilt.LAPSE_MAX:g}, got {self.lapse:g}")
        if not 0 <= self.false_alarm < 0.5:
            raise ExperimentError(f"--false-alarm: expected 0 to below 0.5, got {self.false_alarm:g}")
        for name in ("sd_between_deg", "slope_sd_deg_per_g"):
            if getattr(self, name) < 0:
                raise ExperimentError(f"--{name.replace('_', '-')}: expected 0 or more")
        if self.spread_deg <= 0 or self.threshold_deg <= 0:
            raise ExperimentError("--threshold-deg and --spread-deg: expected above 0")


def simulate_study(
    rng: np.random.Generator, n_subjects: int, trials: int, a: Assumptions, method: str = "psychometric"
) -> float:
    """The p-value of the G effect in one simulated study (see the module docs)."""
    base = rng.normal(a.threshold_deg, a.sd_between_deg, n_subjects)
    slope = rng.normal(a.g_effect_deg_per_g, a.slope_sd_deg_per_g, n_subjects)
    truth = {
        f"S{i + 1}": {
            ("pitch", "centrifuge", g): max(0.3, base[i] + slope[i] * (g - 1.0)) for g in a.g_levels_g
        }
        for i in range(n_subjects)
    }
    df = tilt.simulate_trials(
        rng,
        truth,
        a.spread_deg,
        a.false_alarm,
        a.lapse,
        trials,
        a.catch_per_subject,
        a.tilt_rate_deg_s,
        a.max_tilt_deg,
    )
    est = tilt.subject_thresholds(df, method)
    g = np.array(a.g_levels_g)
    slopes = []
    for s in truth:
        per = {t.g_level_g: t.threshold_deg for t in est if t.subject == s}
        y = np.array([per.get(round(x, 6), math.nan) for x in g])
        if np.isfinite(y).all():
            slopes.append(np.polyfit(g, y, 1)[0])
    if len(slopes) < 2:
        return 1.0
    return float(stats.ttest_1samp(slopes, 0.0).pvalue)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    # The exact ends at k = 0 and k = n (rounding would put them a hair inside the estimate).
    return (0.0 if k == 0 else max(0.0, c - h)), (1.0 if k == n else min(1.0, c + h))


def power_curve(
    subjects: list[int],
    trials: list[int],
    a: Assumptions,
    n_studies: int = 100,
    alpha: float = 0.05,
    target: float = 0.8,
    method: str = "psychometric",
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Power for every subject count x trials per G-level, and the fewest subjects reaching
    ``target`` power for each trial count (None when none of ``subjects`` does). Each grid
    point has its own seeded generator, so adding points leaves the others' results as they were."""
    a.check()
    if not subjects or min(subjects) < 2:
        raise ExperimentError(f"--subjects: expected counts of 2 or more, got {subjects}")
    if not trials or min(trials) < 2:
        raise ExperimentError(f"--trials: expected 2 or more trials per G-level, got {trials}")
    if n_studies < 1:
        raise ExperimentError(f"--studies: expected 1 or more, got {n_studies}")
    if not 0 < alpha < 1 or not 0 < target < 1:
        raise ExperimentError("--alpha and --target: expected between 0 and 1")
    total = len(subjects) * len(trials) * n_studies
    done = 0
    rows = []
    for t in sorted(set(trials)):
        for n in sorted(set(subjects)):
            rng = np.random.default_rng([seed, t, n])
            hits = 0
            for _ in range(n_studies):
                hits += simulate_study(rng, n, t, a, method) < alpha
                done += 1
                if progress is not None:
                    progress(done, total)
            lo, hi = wilson(hits, n_studies)
            rows.append(
                {
                    "n_subjects": n,
                    "trials_per_g_level": t,
                    "power": hits / n_studies,
                    "ci_low": lo,
                    "ci_high": hi,
                }
            )
    required = {}
    for t in sorted(set(trials)):
        ok = [r["n_subjects"] for r in rows if r["trials_per_g_level"] == t and r["power"] >= target]
        required[str(t)] = min(ok) if ok else None
    return {
        "power": rows,
        "required_subjects": required,
        "assumptions": asdict(a),
        "settings": {
            "n_studies": n_studies,
            "alpha": alpha,
            "target": target,
            "method": method,
            "seed": seed,
        },
    }


def power_figure(result: dict[str, Any], path: str | Path) -> Path:
    """Power against the number of subjects, one line per trial count, with Wilson intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coham.experiment.tilt_report import _save

    fig, ax = plt.subplots(figsize=(6, 4))
    for t in sorted({r["trials_per_g_level"] for r in result["power"]}):
        rs = [r for r in result["power"] if r["trials_per_g_level"] == t]
        n = np.array([r["n_subjects"] for r in rs])
        p = np.array([r["power"] for r in rs])
        lo = np.array([r["ci_low"] for r in rs])
        hi = np.array([r["ci_high"] for r in rs])
        ax.errorbar(
            n,
            p,
            yerr=[np.maximum(p - lo, 0), np.maximum(hi - p, 0)],
            marker="o",
            capsize=3,
            label=f"{t} trials per G-level",
        )
    ax.axhline(result["settings"]["target"], color="0.5", linestyle="--", linewidth=1)
    a = result["assumptions"]
    ax.set_title(
        f"G effect {a['g_effect_deg_per_g']:g} deg/G, SD between {a['sd_between_deg']:g} deg, "
        f"lapse {a['lapse']:g}",
        fontsize=9,
    )
    ax.set_xlabel("subjects [count]")
    ax.set_ylabel("power [fraction of studies]")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, Path(path))
