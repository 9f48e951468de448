"""Tilt-detection thresholds: from trial data to the CAZ (the issue "The CAZ from data").

A trial tilts the cabin away from the G-aligned angle at a constant rate ``tilt_rate_deg_s``
up to ``max_tilt_deg`` (then holds); the subject presses when the tilt is felt and says which
way. The **angle at detection** is rate x response time, capped at the maximum tilt (a press
during the hold is at the maximum); a trial without a response is **censored** at the maximum
tilt: the threshold of that trial lies above it. A **catch trial** (rate 0 and maximum 0) does
not tilt at all; a response in it is a false alarm.

Two estimates per subject and cell (axis, condition, G-level), and the population's:

- ``median`` (the earlier study's method): the median angle at detection over the subject's
  trials, censored trials counting at their maximum tilt (the median is then still exact while
  fewer than half are censored; beyond that it is the maximum, a lower bound, and flagged).
  ``median-correct`` is the same without the trials whose reported direction was wrong.
- ``psychometric``: maximum likelihood over each subject's trials (see :func:`trial_likelihood`
  for the model), the threshold the 50 % point of the detection-angle distribution F, with a
  false-alarm rate ``gamma`` (from catch trials and early spontaneous presses) and a lapse rate
  ``lambda`` (no response at all), as in Wichmann & Hill (2001).

The population threshold of a cell is the mean of its subjects' thresholds; its confidence
interval is an expanded percentile bootstrap over subjects (resampled with replacement,
seeded; :func:`bootstrap_mean_ci`). Fitting
each subject once and resampling the subjects' estimates is the bootstrap over subjects: the
subjects are the sampling unit, and the within-subject uncertainty is part of each estimate's
spread across subjects.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from scipy import optimize, special, stats

from coham.experiment.csvio import KINDS
from coham.experiment.storage import ExperimentError, Store

#: Threshold methods: the paper's median (with and without direction errors) and the fit.
METHODS: tuple[str, ...] = ("median", "median-correct", "psychometric")
#: Shapes of the detection-angle distribution F.
FUNCTIONS: tuple[str, ...] = ("gauss", "weibull")
#: Upper bound on the lapse rate (Wichmann & Hill 2001 constrain it to [0, 0.06]).
LAPSE_MAX = 0.06
#: Upper bound on the false-alarm rate per trial.
FALSE_ALARM_MAX = 0.5
#: Cell of a trial: the fields thresholds are given per.
CELL = ("axis", "condition", "g_level_g")


# -- trials -------------------------------------------------------------------------------


def trials_frame(store: Store) -> pd.DataFrame:
    """Every tilt trial of a database with the derived columns of :func:`derive`."""
    rows = store.query(
        "SELECT j.code subject, x.session, x.trial, x.condition, x.axis, x.g_level_g, x.direction, "
        "x.tilt_rate_deg_s, x.max_tilt_deg, x.response_time_s, x.detected, x.reported_direction "
        "FROM tilt_trial x JOIN subject j ON j.id = x.subject_id ORDER BY j.code, x.session, x.trial"
    )
    return derive(pd.DataFrame(rows, columns=_COLUMNS))


_COLUMNS = list(KINDS["tilt_trials"])  # the import format's columns, in its order


def derive(df: pd.DataFrame) -> pd.DataFrame:
    """Add ``catch`` (no tilt), ``angle_deg`` (rate x time capped at the maximum, or the
    maximum when censored), ``censored`` (no response), ``on_ramp`` (the press came while the
    cabin still tilted, so the angle is a point; otherwise it is only known to be at most the
    maximum) and ``direction_error`` (a response naming the wrong way; never in a catch trial)."""
    df = df.copy()
    df["g_level_g"] = df["g_level_g"].astype(float).round(6)
    rate = df["tilt_rate_deg_s"].astype(float)
    top = df["max_tilt_deg"].astype(float)
    det = df["detected"].astype(int) == 1
    df["catch"] = (rate == 0) | (top == 0)
    raw = rate * df["response_time_s"].astype(float).fillna(np.inf)
    df["angle_deg"] = np.where(det, np.minimum(raw.fillna(np.inf), top), top)
    df["censored"] = ~det
    df["on_ramp"] = det & (raw < top)
    df["direction_error"] = det & ~df["catch"] & (df["reported_direction"] != df["direction"])
    return df


# -- the model ----------------------------------------------------------------------------


def _cdf(x: np.ndarray, loc: np.ndarray, scale: float, function: str) -> np.ndarray:
    """F(x): the probability that a trial's detection angle is at most ``x`` [deg].

    ``gauss``: a cumulative Gaussian of mean ``loc`` and SD ``scale``, truncated to angles
    above 0 (an angle below zero cannot be detected; the mass there would otherwise vanish from
    the likelihood). ``weibull``: 1 - exp(-(x/a)^b), ``loc`` the 50 % point and ``scale`` the
    shape b."""
    x = np.maximum(x, 0.0)
    if function == "gauss":
        f0 = special.ndtr(-loc / scale)
        return (special.ndtr((x - loc) / scale) - f0) / (1.0 - f0)
    a = loc / math.log(2.0) ** (1.0 / scale)
    return -np.expm1(-((x / a) ** scale))


def _pdf(x: np.ndarray, loc: np.ndarray, scale: float, function: str) -> np.ndarray:
    """dF/dx [1/deg] of :func:`_cdf`."""
    x = np.maximum(x, 1e-12)
    if function == "gauss":
        f0 = special.ndtr(-loc / scale)
        return np.exp(-0.5 * ((x - loc) / scale) ** 2) / (scale * math.sqrt(2 * math.pi) * (1.0 - f0))
    a = loc / math.log(2.0) ** (1.0 / scale)
    z = (x / a) ** scale
    return scale / x * z * np.exp(-z)


def trial_likelihood(
    kind: np.ndarray,
    angle_deg: np.ndarray,
    max_tilt_deg: np.ndarray,
    loc_deg: np.ndarray,
    scale: float,
    false_alarm: float,
    lapse: float,
    function: str = "gauss",
) -> np.ndarray:
    """The likelihood of each trial under the detection model.

    In a trial the subject, with probability ``1 - gamma - lambda``, detects the tilt when it
    reaches an angle drawn from F; with probability ``gamma`` presses spontaneously at a time
    uniform over the tilt (a false alarm; its angle uniform on [0, max]); with probability
    ``lambda`` lapses and does not respond. ``kind`` codes what was seen:

    - 0, a press on the ramp at angle a (point datum): ``(1-g-l) f(a) + g / max``
    - 1, a press during the hold (only "at most max" is known): ``(1-g-l) F(max) + g``
    - 2, no press, censored at max: ``(1-g-l) (1 - F(max)) + l``
    - 3, a catch trial with a press (false alarm): ``g``; 4, a catch trial without: ``1 - g``

    These are the probabilities (densities for kind 0) of the outcomes, so they sum (integrate)
    to one per trial, and a non-detected trial contributes the survival probability at the
    maximum tilt: censoring is in the likelihood, not ignored.
    """
    keep = 1.0 - false_alarm - lapse
    top = np.maximum(max_tilt_deg, 1e-9)
    out = np.empty(len(kind))
    k0, k1, k2 = kind == 0, kind == 1, kind == 2
    out[k0] = keep * _pdf(angle_deg[k0], loc_deg[k0], scale, function) + false_alarm / top[k0]
    out[k1] = keep * _cdf(top[k1], loc_deg[k1], scale, function) + false_alarm
    out[k2] = keep * (1.0 - _cdf(top[k2], loc_deg[k2], scale, function)) + lapse
    out[kind == 3] = false_alarm
    out[kind == 4] = 1.0 - false_alarm
    return out


def outcome_kind(df: pd.DataFrame, direction_errors: str = "detected") -> np.ndarray:
    """The ``kind`` of :func:`trial_likelihood` per trial. ``direction_errors``: ``detected``
    counts a press naming the wrong way as a detection (it was felt; conservative for the
    CAZ), ``censored`` as censored at its angle (coded as no press with that angle as the
    maximum: the true detection had not come yet)."""
    kind = np.where(df["catch"], np.where(df["detected"] == 1, 3, 4), np.where(df["on_ramp"], 0, 2))
    kind = np.where(~df["catch"] & (df["detected"] == 1) & ~df["on_ramp"], 1, kind)
    if direction_errors == "censored":
        kind = np.where(df["direction_error"], 2, kind)
    return kind


@dataclass
class SubjectFit:
    """One subject's maximum-likelihood fit: a threshold per cell, shared spread, rates."""

    subject: str
    thresholds_deg: dict[tuple, float]
    scale: float
    false_alarm: float
    lapse: float
    neg_log_likelihood: float
    converged: bool
    #: Parameters that ended on a bound other than 0 (``spread``, ``false_alarm``, ``lapse``,
    #: ``threshold``): a sign that the model does not describe this subject's trials well
    #: (e.g. more non-responses at large angles than the lapse bound allows).
    at_bounds: tuple[str, ...] = ()


def fit_subject(
    df: pd.DataFrame,
    function: str = "gauss",
    direction_errors: str = "detected",
    censoring: bool = True,
) -> SubjectFit:
    """Fit one subject's trials (all cells at once): a 50 % point per cell, one spread (SD
    [deg] for ``gauss``, shape for ``weibull``), one false-alarm rate and one lapse rate
    (bounded to [0, 0.5] and [0, 0.06]). Sharing the spread and rates across cells keeps the
    fit stable with 10-20 trials per cell.

    ``censoring=False`` drops the non-detected trials (and the lapse), the fit that ignores
    censoring: kept only to show its bias in the tests and docs.
    """
    if function not in FUNCTIONS:
        raise ExperimentError(f"function: expected one of {', '.join(FUNCTIONS)}, got {function!r}")
    kind = outcome_kind(df, direction_errors)
    angle = df["angle_deg"].to_numpy(float)
    top = np.where(kind == 2, angle, df["max_tilt_deg"].to_numpy(float))
    if not censoring:
        keep = kind != 2
        df, kind, angle, top = df[keep], kind[keep], angle[keep], top[keep]
    real = ~df["catch"].to_numpy()
    keys = list(
        zip(df["axis"].to_numpy(), df["condition"].to_numpy(), df["g_level_g"].to_numpy(), strict=True)
    )
    cells = sorted({k for k, r in zip(keys, real, strict=True) if r})
    if not cells:
        raise ExperimentError(f"subject {df['subject'].iloc[0]}: no trial with a tilt to fit")
    index = {c: i for i, c in enumerate(cells)}
    cell_of = np.array([index.get(k, 0) for k in keys])
    start = [float(np.clip(np.median(angle[real & (cell_of == i)]), 0.3, 60.0)) for i in range(len(cells))]
    detected = df["detected"].to_numpy() == 1
    fa0 = (detected[~real].sum() + 0.5) / ((~real).sum() + 10.0)
    scale0 = 1.0 if function == "gauss" else 3.0
    x0 = np.array([*start, math.log(scale0 * max(1.0, np.median(start) / 4)), fa0, 0.01])
    lo_scale, hi_scale = (
        (math.log(0.05), math.log(30.0)) if function == "gauss" else (math.log(0.5), math.log(20))
    )
    bounds = [(0.05, 90.0)] * len(cells) + [(lo_scale, hi_scale), (0.0, FALSE_ALARM_MAX), (0.0, LAPSE_MAX)]
    if not censoring:
        bounds[-1] = (0.0, 0.0)
        x0[-1] = 0.0

    def nll(p: np.ndarray) -> float:
        loc = p[: len(cells)][cell_of]
        lik = trial_likelihood(kind, angle, top, loc, math.exp(p[-3]), p[-2], p[-1], function)
        return float(-np.sum(np.log(np.maximum(lik, 1e-300))))

    # SLSQP: bounded, gradient-based, and here several times faster than L-BFGS-B per call.
    res = optimize.minimize(nll, x0, method="SLSQP", bounds=bounds, options={"maxiter": 200, "ftol": 1e-9})
    p = res.x
    names = ["threshold"] * len(cells) + ["spread", "false_alarm", "lapse"]
    at = {
        n
        for n, v, (lo, hi) in zip(names, p, bounds, strict=True)
        if hi > 0 and v >= hi - 1e-6 * max(1, abs(hi))
    }
    at |= {
        n
        for n, v, (lo, _) in zip(names, p, bounds, strict=True)
        if n in ("threshold", "spread") and v <= lo + 1e-6
    }
    return SubjectFit(
        str(df["subject"].iloc[0]),
        {c: float(p[i]) for i, c in enumerate(cells)},
        float(math.exp(p[-3])),
        float(p[-2]),
        float(p[-1]),
        float(res.fun),
        bool(res.success),
        tuple(sorted(at)),
    )


# -- thresholds ---------------------------------------------------------------------------


@dataclass
class CellThreshold:
    """A threshold of one subject (``subject`` set) or of the population (``subject`` None)."""

    axis: str
    condition: str
    g_level_g: float
    method: str
    threshold_deg: float
    n_trials: int
    ci_low_deg: float | None = None
    ci_high_deg: float | None = None
    n_subjects: int = 1
    subject: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        d = asdict(self)
        extra = d.pop("extra")
        if self.subject is None:
            d.pop("subject")
        return {k: _clean(v) for k, v in {**d, **extra}.items()}


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def median_threshold(
    angle_deg: np.ndarray, censored: np.ndarray, direction_error: np.ndarray, correct_only: bool = False
) -> tuple[float, bool]:
    """The median angle at detection of one subject's trials in a cell (censored trials at
    their maximum), and whether more than half were censored (then it is a lower bound)."""
    if correct_only:
        keep = ~direction_error
        angle_deg, censored = angle_deg[keep], censored[keep]
    if len(angle_deg) == 0:
        return math.nan, False
    return float(np.median(angle_deg)), bool(censored.mean() > 0.5)


def subject_thresholds(
    df: pd.DataFrame,
    method: str = "psychometric",
    function: str = "gauss",
    direction_errors: str = "detected",
) -> list[CellThreshold]:
    """Every subject's threshold per cell by ``method``, with counts (trials, censored,
    direction errors) and the subject's false-alarm rate in catch trials. (Plain arrays
    rather than pandas groups: the power simulation calls this for every simulated study.)"""
    if method not in METHODS:
        raise ExperimentError(f"--method: expected one of {', '.join(METHODS)}, got {method!r}")
    subject = df["subject"].to_numpy()
    catch = df["catch"].to_numpy(bool)
    detected = df["detected"].to_numpy() == 1
    angle = df["angle_deg"].to_numpy(float)
    censored = df["censored"].to_numpy(bool)
    wrong = df["direction_error"].to_numpy(bool)
    keys = list(
        zip(df["axis"].to_numpy(), df["condition"].to_numpy(), df["g_level_g"].to_numpy(), strict=True)
    )
    out: list[CellThreshold] = []
    for s in sorted(set(subject)):
        mine = subject == s
        n_catch = int((mine & catch).sum())
        fa_rate = float(detected[mine & catch].mean()) if n_catch else math.nan
        real = mine & ~catch
        if not real.any():
            continue
        fit = fit_subject(df[mine], function, direction_errors) if method == "psychometric" else None
        cells: dict[tuple, list[int]] = {}
        for i in np.flatnonzero(real):
            cells.setdefault(keys[i], []).append(i)
        for key in sorted(cells):
            idx = np.array(cells[key])
            extra = {
                "n_censored": int(censored[idx].sum()),
                "n_direction_errors": int(wrong[idx].sum()),
                "false_alarm_rate": fa_rate,
                "n_catch": n_catch,
            }
            if fit is not None:
                value = fit.thresholds_deg[key]
                extra |= {
                    "function": function,
                    "spread": fit.scale,
                    "lapse_rate": fit.lapse,
                    "false_alarm_fit": fit.false_alarm,
                    "converged": fit.converged,
                    "at_bounds": list(fit.at_bounds),
                }
            else:
                value, lower_bound = median_threshold(
                    angle[idx], censored[idx], wrong[idx], method == "median-correct"
                )
                extra["lower_bound"] = lower_bound
            ax, cond, g = key
            out.append(
                CellThreshold(ax, cond, float(g), method, value, len(idx), subject=str(s), extra=extra)
            )
    return out


def bootstrap_mean_ci(
    values: np.ndarray, n_boot: int, rng: np.random.Generator, level: float = 0.95
) -> tuple[float, float]:
    """Bootstrap interval of the mean of ``values`` (the subjects' thresholds), resampling
    subjects with replacement; NaN with fewer than two subjects.

    The percentile interval is *expanded* (Hesterberg 2015): its tail probability is the one
    at which a normal quantile equals ``sqrt(n/(n-1)) t_{n-1}``, so that with few subjects it
    is as wide as the t interval instead of too narrow (the plain percentile interval of a
    mean covers about 88 % instead of 95 % with ten subjects)."""
    values = np.asarray(values, float)
    n = len(values)
    if n < 2 or n_boot < 1:
        return math.nan, math.nan
    idx = rng.integers(0, n, size=(n_boot, n))
    means = values[idx].mean(axis=1)
    z = math.sqrt(n / (n - 1)) * stats.t.ppf(0.5 + level / 2.0, n - 1)
    q = float(stats.norm.sf(z))
    return float(np.quantile(means, q)), float(np.quantile(means, 1.0 - q))


def population_thresholds(
    subjects: list[CellThreshold], n_boot: int = 2000, seed: int = 0, level: float = 0.95
) -> list[CellThreshold]:
    """Per cell and method: the mean of the subjects' thresholds and its bootstrap interval
    over subjects. The generator is seeded once, cells taken in sorted order, so a run is
    reproducible."""
    rng = np.random.default_rng(seed)
    groups: dict[tuple, list[CellThreshold]] = {}
    for t in subjects:
        if math.isfinite(t.threshold_deg):
            groups.setdefault((t.method, t.axis, t.condition, t.g_level_g), []).append(t)
    out = []
    for (method, ax, cond, g), ts in sorted(groups.items()):
        values = np.array([t.threshold_deg for t in ts])
        lo, hi = bootstrap_mean_ci(values, n_boot, rng, level)
        out.append(
            CellThreshold(
                ax,
                cond,
                g,
                method,
                float(values.mean()),
                sum(t.n_trials for t in ts),
                lo,
                hi,
                len(ts),
                extra={
                    "sd_between_subjects_deg": float(values.std(ddof=1)) if len(ts) > 1 else math.nan,
                    "ci_level": level,
                    "n_boot": n_boot,
                    "n_censored": sum(t.extra["n_censored"] for t in ts),
                    "n_direction_errors": sum(t.extra["n_direction_errors"] for t in ts),
                },
            )
        )
    return out


def false_alarms(df: pd.DataFrame) -> list[dict[str, Any]]:
    """False-alarm rate of the catch trials per condition and G-level (pooled over subjects
    and axes: a catch trial does not tilt, so its axis is only a label)."""
    out = []
    for (cond, g), c in df[df["catch"]].groupby(["condition", "g_level_g"], sort=True):
        out.append(
            {
                "condition": cond,
                "g_level_g": float(g),
                "n_catch": len(c),
                "n_false_alarms": int(c["detected"].sum()),
                "false_alarm_rate": float(c["detected"].mean()),
                "n_subjects": int(c["subject"].nunique()),
            }
        )
    return out


def analyse(
    df: pd.DataFrame,
    methods: Iterable[str] = ("psychometric",),
    function: str = "gauss",
    direction_errors: str = "detected",
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> dict[str, Any]:
    """Subject and population thresholds for ``methods``, and the false-alarm rates: the
    ``--json`` document of ``coham experiment thresholds``."""
    if df.empty:
        raise ExperimentError("thresholds: the database has no tilt trials (import tilt_trials.csv)")
    if df["catch"].all():
        raise ExperimentError("thresholds: only catch trials; no trial with a tilt")
    subjects: list[CellThreshold] = []
    for m in methods:
        subjects += subject_thresholds(df, m, function, direction_errors)
    pop = population_thresholds(subjects, n_boot, seed, level)
    return {
        "thresholds": [t.as_json() for t in pop],
        "subjects": [t.as_json() for t in subjects],
        "false_alarms": false_alarms(df),
        "settings": {
            "methods": list(methods),
            "function": function,
            "direction_errors": direction_errors,
            "n_boot": n_boot,
            "seed": seed,
            "ci_level": level,
        },
    }


# -- synthetic trials ---------------------------------------------------------------------


def simulate_trials(
    rng: np.random.Generator,
    thresholds_deg: dict[str, dict[tuple, float]],
    spread_deg: float = 1.5,
    false_alarm: float = 0.03,
    lapse: float = 0.02,
    trials_per_cell: int = 12,
    catch_per_subject: int = 4,
    tilt_rate_deg_s: float = 0.4,
    max_tilt_deg: float = 20.0,
    direction_error: float = 0.0,
) -> pd.DataFrame:
    """Trials drawn from the model of :func:`trial_likelihood` (Gaussian F): per subject and
    cell (axis, condition, G) a true 50 % point; ``direction_error`` is the chance a true
    detection is reported the wrong way (spontaneous presses name a random way). Used by the
    tests and by ``tilt-power``; the rows have the import format's columns."""
    rows = []
    for subject, cells in thresholds_deg.items():
        n = 0
        for (axis, cond, g), mu in cells.items():
            for _ in range(trials_per_cell):
                n += 1
                d = int(rng.choice((-1, 1)))
                rows.append(
                    _draw(
                        rng,
                        subject,
                        n,
                        axis,
                        cond,
                        g,
                        d,
                        mu,
                        spread_deg,
                        false_alarm,
                        lapse,
                        tilt_rate_deg_s,
                        max_tilt_deg,
                        direction_error,
                    )
                )
        axis, cond, g = next(iter(cells))
        for _ in range(catch_per_subject):
            n += 1
            fa = rng.random() < false_alarm
            rows.append(
                _row(
                    subject,
                    n,
                    axis,
                    cond,
                    g,
                    1,
                    0.0,
                    0.0,
                    float(rng.uniform(0, max_tilt_deg / tilt_rate_deg_s)) if fa else None,
                    int(rng.choice((-1, 1))) if fa else 0,
                )
            )
    return derive(pd.DataFrame(rows, columns=_COLUMNS))


def _row(subject, n, axis, cond, g, d, rate, top, rt, rep) -> list:
    return [subject, "B1", n, cond, axis, float(g), d, rate, top, rt, int(rt is not None), rep]


def _draw(rng, subject, n, axis, cond, g, d, mu, sd, fa, lapse, rate, top, p_err) -> list:
    """One trial of :func:`simulate_trials`."""
    u = rng.random()
    if u < fa:
        angle = rng.uniform(0, top)
        return _row(subject, n, axis, cond, g, d, rate, top, angle / rate, int(rng.choice((-1, 1))))
    if u < fa + lapse:
        return _row(subject, n, axis, cond, g, d, rate, top, None, 0)
    while True:  # the truncated Gaussian of _cdf
        angle = rng.normal(mu, sd)
        if angle > 0:
            break
    if angle > top:
        return _row(subject, n, axis, cond, g, d, rate, top, None, 0)
    rep = -d if rng.random() < p_err else d
    return _row(subject, n, axis, cond, g, d, rate, top, angle / rate, rep)


def import_rows(df: pd.DataFrame) -> list[dict[str, object]]:
    """Trials (as :func:`simulate_trials` gives them) in the import format of
    ``tilt_trials.csv``, for :func:`coham.experiment.csvio.to_csv`."""
    out = []
    for r in df[_COLUMNS].itertuples(index=False):
        det = int(r.detected)
        out.append(
            {
                "subject": r.subject,
                "session": r.session,
                "trial": int(r.trial),
                "condition": r.condition,
                "axis": r.axis,
                "g_level_g": repr(float(r.g_level_g)),
                "direction": f"{int(r.direction):+d}",
                "tilt_rate_deg_s": repr(float(r.tilt_rate_deg_s)),
                "max_tilt_deg": repr(float(r.max_tilt_deg)),
                "response_time_s": repr(round(float(r.response_time_s), 3)) if det else "",
                "detected": det,
                "reported_direction": f"{int(r.reported_direction):+d}" if det else "0",
            }
        )
    return out
