"""Thresholds as the paper's kind of table, a figure, and the CAZ table for the filters.

The **margin rule** of :func:`caz_table`: per G-level, the CAZ half-width is the lower bound of
the population threshold's confidence interval (default), or the threshold less ``margin_deg``,
or the threshold times ``1 - margin_frac``; the minimum over axes and conditions at that
G-level (the cabin may deviate about either axis, and the least tolerant condition rules),
rounded down to 0.01 deg. The default ties the margin to how well the threshold is known: few
subjects give a wide interval and so a narrower CAZ.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coham.config import default_config
from coham.errors import ConfigError
from coham.experiment.storage import ExperimentError
from coham.experiment.tables import TableData
from coham.io import replace_into, write_text

#: The choices of ``--axis``: one axis's thresholds, or the minimum over both (the default).
AXES: tuple[str, ...] = ("pitch", "roll", "min")
#: The config's bound on a CAZ half-width [deg].
HALF_WIDTH_MAX_DEG = 45.0


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}"


def threshold_table(result: dict[str, Any]) -> TableData:
    """Population thresholds per axis, condition, G-level and method (the paper's table, with
    the interval and counts the paper leaves out)."""
    rows = []
    for t in sorted(
        result["thresholds"], key=lambda t: (t["method"], t["axis"], t["g_level_g"], t["condition"])
    ):
        ci = "-" if t["ci_low_deg"] is None else f"{t['ci_low_deg']:.2f}-{t['ci_high_deg']:.2f}"
        rows.append(
            [
                t["axis"],
                t["condition"],
                f"{t['g_level_g']:g}",
                t["method"],
                _fmt(t["threshold_deg"]),
                ci,
                _fmt(t.get("sd_between_subjects_deg")),
                str(t["n_subjects"]),
                str(t["n_trials"]),
                str(t["n_censored"]),
                str(t["n_direction_errors"]),
            ]
        )
    level = result["settings"]["ci_level"]
    return TableData(
        "tilt_thresholds",
        f"Tilt-detection thresholds (mean over subjects; {level:.0%} bootstrap CI over subjects)",
        [
            "axis",
            "condition",
            "G [G]",
            "method",
            "thr. [deg]",
            "CI [deg]",
            "SD [deg]",
            "subj.",
            "trials",
            "cens.",
            "dir. err.",
        ],
        rows,
    )


def subject_table(result: dict[str, Any]) -> TableData:
    """Each subject's threshold per cell and method ("≥" marks a median with most trials
    censored, a lower bound)."""
    rows = []
    order = lambda t: (t["subject"], t["method"], t["axis"], t["g_level_g"], t["condition"])  # noqa: E731
    for t in sorted(result["subjects"], key=order):
        mark = ">= " if t.get("lower_bound") else ""
        fa = t.get("false_alarm_rate")
        rows.append(
            [
                t["subject"],
                t["axis"],
                t["condition"],
                f"{t['g_level_g']:g}",
                t["method"],
                mark + _fmt(t["threshold_deg"]),
                str(t["n_trials"]),
                str(t["n_censored"]),
                str(t["n_direction_errors"]),
                "-" if fa is None else f"{fa:.2f} ({t['n_catch']})",
            ]
        )
    return TableData(
        "tilt_subjects",
        "Tilt-detection thresholds per subject",
        [
            "subject",
            "axis",
            "condition",
            "G [G]",
            "method",
            "threshold [deg]",
            "trials",
            "censored",
            "direction errors",
            "false alarms (catch)",
        ],
        rows,
    )


# -- the CAZ table -----------------------------------------------------------------------


def caz_points(
    result: dict[str, Any],
    method: str | None = None,
    margin_deg: float | None = None,
    margin_frac: float | None = None,
    axis: str = "min",
) -> tuple[list[float], list[float], list[str]]:
    """G-levels, half-widths [deg] and one explanatory line per G-level (see the module docs
    for the margin rule). ``method`` defaults to ``psychometric`` when present, else the first
    method of the result. ``axis``: ``"min"`` (the default) takes the minimum over pitch and
    roll; ``"pitch"`` or ``"roll"`` only that axis's thresholds (a cabin that tilts about one
    axis)."""
    if axis not in AXES:
        raise ExperimentError(f"--axis: expected one of {', '.join(AXES)}, got {axis!r}")
    if margin_deg is not None and margin_frac is not None:
        raise ExperimentError("--margin-deg and --margin-frac: give one of them, not both")
    if margin_deg is not None and not 0 <= margin_deg < 45:
        raise ExperimentError(f"--margin-deg: expected 0 to below 45 [deg], got {margin_deg:g}")
    if margin_frac is not None and not 0 <= margin_frac < 1:
        raise ExperimentError(f"--margin-frac: expected 0 to below 1, got {margin_frac:g}")
    methods = [t["method"] for t in result["thresholds"]]
    method = method or ("psychometric" if "psychometric" in methods else methods[0])
    rows = [t for t in result["thresholds"] if t["method"] == method and axis in ("min", t["axis"])]
    if not rows:
        measured = sorted({t["axis"] for t in result["thresholds"]})
        raise ExperimentError(
            f"--axis {axis}: no {axis} trials in the data (axes measured: {', '.join(measured) or 'none'})"
        )
    by_g: dict[float, list[tuple[float, str]]] = {}
    for t in rows:
        if margin_deg is not None:
            value = t["threshold_deg"] - margin_deg
        elif margin_frac is not None:
            value = t["threshold_deg"] * (1.0 - margin_frac)
        elif t["ci_low_deg"] is None:
            raise ExperimentError(
                f"--caz-table: {t['axis']}/{t['condition']} at {t['g_level_g']:g} G has no confidence "
                f"interval ({t['n_subjects']} subject(s)); give --margin-deg or --margin-frac"
            )
        else:
            value = t["ci_low_deg"]
        note = f"{t['axis']}/{t['condition']} {t['threshold_deg']:.2f}" + (
            "" if t["ci_low_deg"] is None else f" [{t['ci_low_deg']:.2f}, {t['ci_high_deg']:.2f}]"
        )
        by_g.setdefault(t["g_level_g"], []).append((value, note))
    g_levels, widths, notes = [], [], []
    for g in sorted(by_g):
        value = min(v for v, _ in by_g[g])
        if value <= 0:
            raise ExperimentError(
                f"--caz-table: at {g:g} G the margin leaves no CAZ ({value:.2f} deg); a smaller margin "
                "or more data is needed"
            )
        width = min(math.floor(value * 100) / 100, HALF_WIDTH_MAX_DEG)
        g_levels.append(float(g))
        widths.append(width)
        notes.append(f"{g:g} G: " + "; ".join(n for _, n in by_g[g]) + f" -> {width:.2f} deg")
    if len(g_levels) == 1:  # the table needs two points: a flat one
        g_levels.append(g_levels[0] + 1.0)
        widths.append(widths[0])
        notes.append(f"one G-level measured: the same half-width at {g_levels[1]:g} G (held beyond)")
    return g_levels, widths, notes


def margin_text(result: dict[str, Any], margin_deg: float | None, margin_frac: float | None) -> str:
    if margin_deg is not None:
        return f"the population threshold less {margin_deg:g} deg"
    if margin_frac is not None:
        return f"the population threshold times {1 - margin_frac:g} (margin {margin_frac:.0%})"
    level = result["settings"]["ci_level"]
    return f"the lower bound of the {level:.0%} bootstrap CI of the population threshold"


def caz_toml(
    result: dict[str, Any],
    source: str,
    method: str | None = None,
    margin_deg: float | None = None,
    margin_frac: float | None = None,
    axis: str = "min",
) -> str:
    """The ``[caz]`` section as TOML the config reads as it is, with a comment header saying
    how it was made; checked by the config's own validation before it is returned."""
    g, w, notes = caz_points(result, method, margin_deg, margin_frac, axis)
    try:
        default_config("desdemona", "coham-smooth").replace(caz={"g_sim_g": g, "half_width_deg": w})
    except ConfigError as e:
        raise ExperimentError(f"--caz-table: the table would be refused by the config: {e}") from None
    s = result["settings"]
    used = method or ("psychometric" if "psychometric" in s["methods"] else s["methods"][0])
    from coham._version import __version__

    fit = (
        f", F {s['function']}, direction errors as {s['direction_errors']}" if used == "psychometric" else ""
    )
    lines = [
        "# CAZ table from tilt-detection thresholds (coham experiment thresholds --caz-table).",
        f"# data: {source}",
        f"# method: {used}{fit}; bootstrap over subjects, {s['n_boot']} resamples, seed {s['seed']}",
        f"# margin: {margin_text(result, margin_deg, margin_frac)}, per G-level, "
        + ("minimum over axes" if axis == "min" else f"{axis} axis only, minimum over"),
        "#   and conditions, rounded down to 0.01 deg",
        f"# made: {_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')} by coham {__version__}",
        "# per G-level: axis/condition threshold [CI] -> half-width (deg):",
        *(f"#   {n}" for n in notes),
        "[caz]",
        "g_sim_g = [" + ", ".join(repr(float(x)) for x in g) + "]",
        "half_width_deg = [" + ", ".join(repr(float(x)) for x in w) + "]",
        "",
    ]
    return "\n".join(lines)


def write_caz_table(path: str | Path, text: str) -> Path:
    """Write the table atomically."""
    return write_text(text, path)


# -- figure -------------------------------------------------------------------------------


def figure(df: pd.DataFrame, result: dict[str, Any], path: str | Path) -> Path:
    """Left: every trial's angle at detection per subject (filled: detected, open triangle:
    censored at the maximum tilt, cross: wrong direction reported), by G-level; right: the
    population thresholds against G with their intervals, per method, axis and condition.
    Written atomically (PNG, or by the suffix). Drawn in the project's palette and style
    (:mod:`coham.viz.style`), like every figure of coham."""
    import matplotlib

    from coham.viz import style
    from coham.viz.canvas import new_figure

    path = Path(path)
    with matplotlib.rc_context(style.RC_PARAMS):
        fig = new_figure(11, 4.4)
        _draw_thresholds(fig, df, result)
        return _save(fig, path)


def _draw_thresholds(fig, df: pd.DataFrame, result: dict[str, Any]) -> None:
    from coham.viz import style

    a1, a2 = fig.subplots(1, 2)
    real = df[~df["catch"]]
    subjects = sorted(real["subject"].unique())
    levels = sorted(real["g_level_g"].unique())
    colours = style.CATEGORICAL
    for k, g in enumerate(levels):
        sel = real[real["g_level_g"] == g]
        x = np.array([subjects.index(s) for s in sel["subject"]]) + (k - (len(levels) - 1) / 2) * 0.15
        c = colours[k % len(colours)]
        det = sel["detected"].to_numpy() == 1
        err = sel["direction_error"].to_numpy()
        y = sel["angle_deg"].to_numpy()
        a1.scatter(x[det & ~err], y[det & ~err], s=14, color=c, label=f"{g:g} G")
        a1.scatter(x[err], y[err], s=22, color=c, marker="x")
        a1.scatter(x[~det], y[~det], s=22, facecolors="none", edgecolors=c, marker="^")
    a1.set_xticks(range(len(subjects)), subjects)
    a1.set_xlabel("Subject [code]")
    a1.set_ylabel("Angle at detection [deg]")
    a1.set_title("Trials (triangle: censored at max tilt, x: wrong direction)")
    a1.legend(title="G-level", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    series: dict[tuple, list[dict[str, Any]]] = {}
    for t in result["thresholds"]:
        series.setdefault((t["method"], t["axis"]), []).append(t)
    span = max(levels) - min(levels) if len(levels) > 1 else 1.0
    methods = sorted({m for m, _ in series})
    for i, (key, ts) in enumerate(sorted(series.items())):
        ts = sorted(ts, key=lambda t: (t["g_level_g"], t["condition"]))
        g = np.array([t["g_level_g"] for t in ts]) + (i - (len(series) - 1) / 2) * 0.012 * span
        y = np.array([t["threshold_deg"] for t in ts])
        lo = np.array([t["ci_low_deg"] if t["ci_low_deg"] is not None else t["threshold_deg"] for t in ts])
        hi = np.array([t["ci_high_deg"] if t["ci_high_deg"] is not None else t["threshold_deg"] for t in ts])
        a2.errorbar(
            g,
            y,
            yerr=[np.maximum(y - lo, 0), np.maximum(hi - y, 0)],
            marker="o" if key[1] == "pitch" else "s",
            linestyle="-" if key[1] == "pitch" else "--",
            color=colours[methods.index(key[0]) % len(colours)],
            capsize=3,
            label=f"{key[0]}, {key[1]}",
        )
    a2.set_xlabel("G-level [G]")
    a2.set_ylabel("Threshold [deg]")
    a2.set_title(f"Population threshold, {result['settings']['ci_level']:.0%} CI over subjects")
    a2.legend(title="method, axis", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fmt = path.suffix.lstrip(".") or "png"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".{fmt}", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=150, format=fmt, bbox_inches="tight")
        replace_into(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)
    return path
