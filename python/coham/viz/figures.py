"""The paper's figures from our own runs, as a library: each ``fig_*`` function takes one run or
several (files, DataFrames, :class:`coham.runs.Run` records, or a list of them) and returns a
matplotlib :class:`~matplotlib.figure.Figure`; :func:`figures` writes them all. Every axis
carries a unit, a filter has one colour everywhere (:mod:`coham.viz.style`), and layouts are
constrained, so labels do not collide.

- ``caz``: the Coherent Alignment Zone: θ_true against G with the ±CAZ band;
- ``onset``: one G onset (default: the one with the highest peak) with every filter's cabin,
  Rocket Man ("filter off") included: G, cabin pitch in the CAZ band, rate, Ω·θ̇;
- ``lead_lag``: the paper's illustration of the same onset: nominal, leading, lagging and
  two-tailed peak flattening (TTPF) cabin paths (angle, rate, acceleration, with Ω and
  dΩ/dt); hypothetical, made with full knowledge of the onset, all starting and ending on the
  nominal and staying inside the CAZ;
- ``g_coordination``: the onset zoomed, three panels: G_act and G_lead; G_maxunf and G_max;
  U_COHAM with the ±CAZ it is clamped to;
- ``lookup``: COHAM's dynamic lookup table, U against G_act for several G_max;
- ``theta_traces``: θ_true with the CAZ band and each filter's cabin; the mismatch with the
  run's own CAZ lines (one pair of panels per flight);
- ``pitch_rate``: cabin pitch rate of every run;
- ``holly``: Holly's three head angular accelerations of every run;
- ``g_peaks``: one point per aircraft G peak (:func:`coham.metrics.g_peaks`), scatter,
  histogram and box per flight (and, for one flight, the centrifuge's G peaks per onset);
- ``rotation_boxplots``: cabin rotation per onset and rotation rate, over the manoeuvring
  segments only (onset windows), one box per run.

The rating charts of an experiment database are in :mod:`coham.viz.ratings`.
"""

from __future__ import annotations

import functools
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from coham.errors import InputError
from coham.io import replace_into
from coham.metrics import ACC_BANDWIDTH_HZ, band_limited_acc_deg_s2, find_onsets, g_peaks
from coham.metrics.onsets import excursions
from coham.runs import Run
from coham.viz import style
from coham.viz.canvas import new_figure as new_figure
from coham.viz.canvas import styled
from coham.viz.runs import (
    AnyRuns,
    Onset,
    as_runs,
    caz_deg,
    choose_onset,
    flight_labels,
    group_logs,
    nz_aircraft_g,
)

FORMATS: tuple[str, ...] = ("png", "svg", "pdf")
#: Written by default (and by ``coham.figures(run, out_dir)`` since the first version).
DEFAULT_FORMATS: tuple[str, ...] = ("png", "svg")
#: The resolution of an SVG's rasterised (dense) artists; its vector parts do not depend on it.
#: Lower than the PNGs' 150 dpi so that every SVG stays under :data:`SVG_MAX_BYTES`.
SVG_RASTER_DPI = 100
#: What an SVG of a figure may weigh at most (a test checks every one the figures command writes).
SVG_MAX_BYTES = 500_000
SIG = style.SIGNAL_COLOR


def _note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.3")


#: mathtext names of the signals (subscripts, not underscores).
TH_TRUE = r"$\theta_{true}$"
OMEGA_THETA_DOT = r"$\Omega\cdot\dot{\theta}$"
#: A trace with more samples than this is drawn as its envelope (per-bucket min and max, the
#: band) and the bucket means (the line), both rasterised: a noisy full run drawn sample by
#: sample is a solid block, and an SVG of 10^5 vertices per line is megabytes.
DENSE_POINTS = 3000
#: Buckets of an envelope.
ENVELOPE_BUCKETS = 700
ENVELOPE_LABEL = "dense run: its mean per bucket (line) and range (band)"


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = ENVELOPE_BUCKETS):
    """Per bucket of consecutive samples: the mid time, the minimum, the maximum and the mean
    of ``y`` (NaN ignored)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    n = y.size
    edges = np.linspace(0, n, min(buckets, n) + 1).astype(np.int64)
    edges = np.unique(edges)
    lo = np.fmin.reduceat(y, edges[:-1])
    hi = np.fmax.reduceat(y, edges[:-1])
    finite = np.where(np.isfinite(y), y, 0.0)
    count = np.add.reduceat(np.isfinite(y).astype(float), edges[:-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.add.reduceat(finite, edges[:-1]) / count
    mid = 0.5 * (t[edges[:-1]] + t[np.minimum(edges[1:], n) - 1])
    return mid, lo, hi, mean


def trace(ax, t, y, color, ls="-", lw=1.0, label=None, band_alpha=0.2, **kw):
    """Draw ``y`` against ``t``: as it is when short; when dense (> :data:`DENSE_POINTS`), its
    envelope (a light band from each bucket's minimum to its maximum, rasterised: every peak
    still shows) and the bucket means as the line."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if y.size <= DENSE_POINTS:
        return ax.plot(t, y, color=color, ls=ls, lw=lw, label=label, **kw)
    mid, lo, hi, mean = envelope(t, y)
    ax.fill_between(mid, lo, hi, color=color, alpha=band_alpha, lw=0, rasterized=True)
    ax._coham_enveloped = True  # the legend explains the bands (see _handles)
    return ax.plot(mid, mean, color=color, ls=ls, lw=lw, label=label, **kw)


def band(ax, t, lo, hi, **kw):
    """``fill_between`` of a band, decimated to its envelope when dense (rasterised)."""
    t, lo, hi = (np.asarray(a, float) for a in (t, lo, hi))
    if t.size > DENSE_POINTS:
        mid, lo, _, _ = envelope(t, lo)
        _, _, hi, _ = envelope(t, hi)
        t = mid
        kw["rasterized"] = True
    return ax.fill_between(t, lo, hi, **kw)


# -- picking runs ----------------------------------------------------------------------------


def _runs(runs: AnyRuns) -> list[Run]:
    return as_runs(runs)


def _reference(group: list[Run]) -> Run:
    """The run whose G and θ_true a figure takes for its log: Rocket Man when present (the
    simulator G does not depend on the filter)."""
    return next((r for r in group if r.filter == "rocketman"), group[0])


def _first_log(runs: list[Run]) -> list[Run]:
    return group_logs(runs)[0]


def _style_of(runs: list[Run]) -> dict[str, tuple[str, str]]:
    """Run label -> (colour, line style): colour by filter; a second run of a filter, or a
    run of another flight, gets the next line style."""
    seen: dict[str, int] = {}
    out = {}
    for r in runs:
        key = style.base_filter(r.filter)
        n = seen.get(key, 0)
        seen[key] = n + 1
        out[r.label] = (style.color(r.filter), style.dash_mpl(n))
    return out


def _legend_name(r: Run) -> str:
    name = style.label(r.filter)
    if r.filter == "rocketman":
        name += " (filter off)"
    return name if r.label == r.filter else f"{name}: {r.label}"


def _caz_scalar(run: Run) -> float:
    return float(np.median(caz_deg(run)))


def _config(run: Run) -> dict:
    return ((run.meta or {}).get("config") or {}).get("coham") or {}


def _window(run: Run, onset: int | None, t0_s: float | None, t1_s: float | None) -> Onset | None:
    return choose_onset(run, onset, t0_s, t1_s)


def _onset_title(run: Run, w: Onset) -> str:
    g = run.data["g_sim_g"].to_numpy(float)
    t = run.data["t_s"].to_numpy(float)
    which = f"G onset {w.number} of {w.count}" if w.number else "window"
    return f"{which}: {w.t0_s:.1f} to {w.t1_s:.1f} s, peak {g[w.peak]:.2f} G at {t[w.peak]:.1f} s"


# -- figures --------------------------------------------------------------------------------


@styled
def fig_caz(runs: AnyRuns, **_) -> Figure:
    """θ_true = arccos(1/G) with the ±CAZ band, and where each filter sits at the baseline: RM
    on θ_true, COHAM at the band's upper edge (it leads by the CAZ before an onset)."""
    run = _reference(_first_log(_runs(runs)))
    caz = _caz_scalar(run)
    g_low = float(_config(run).get("g_low_g", 1.4))
    g = np.linspace(1.0, 3.2, 300)
    th = np.degrees(np.arccos(1.0 / g))
    fig = new_figure(5.5, 3.6)
    ax = fig.subplots()
    ax.fill_between(g, th - caz, th + caz, color=SIG["caz"], alpha=0.2, lw=0, label=f"CAZ ±{caz:g}°")
    ax.plot(g, th, color=SIG["theta_true"], lw=1.8, label=TH_TRUE + " = arccos(1/G)")
    base = np.degrees(np.arccos(1 / g_low))
    ax.plot([g_low], [base], "o", color=style.color("rocketman"), label=f"Rocket Man at {g_low:g} G")
    ax.plot([g_low], [base + caz], "s", color=style.color("coham"), label=f"COHAM at {g_low:g} G")
    ax.set(xlabel="Simulator G-level [G]", ylabel="Cabin pitch [deg]", title="Coherent Alignment Zone")
    ax.legend(loc="lower right")
    return fig


@styled
def fig_onset(runs: AnyRuns, onset: int | None = None, t0_s=None, t1_s=None, **_) -> Figure:
    """One G onset as flown: the simulator G, θ_true with its CAZ band and every run's cabin
    (Rocket Man is the filter off), the cabin rate and the cross-coupled Ω·θ̇ that causes the
    Coriolis effect. Default onset: the highest peak."""
    group = _first_log(_runs(runs))
    ref = _reference(group)
    fig = new_figure(7.0, 8.0)
    axes = fig.subplots(4, 1, sharex=True, height_ratios=[1, 2, 1.5, 1.5])
    w = _window(ref, onset, t0_s, t1_s)
    if w is None:
        _note(axes[1], "no G onset in this run")
        _label_onset_axes(axes)
        return fig
    sl = slice(w.lo, w.hi)
    t = ref.data["t_s"].to_numpy(float)[sl]
    th = ref.data["theta_true_deg"].to_numpy(float)[sl]
    caz = caz_deg(ref)[sl]
    trace(axes[0], t, ref.data["g_sim_g"].to_numpy(float)[sl], SIG["g_act"], lw=1.4)
    band(axes[1], t, th - caz, th + caz, color=SIG["caz"], alpha=0.18, lw=0, label=TH_TRUE + " ± CAZ")
    looks = _style_of(group)
    for r in group:
        c, ls = looks[r.label]
        d = r.data.iloc[sl]
        trace(axes[1], t, d["theta_cabin_deg"], c, ls, 1.4, label=_legend_name(r))
        trace(axes[2], t, d["cabin_rate_deg_s"], c, ls, 1.2)
        trace(axes[3], t, d["coriolis_deg_s2"], c, ls, 1.2)
    trace(axes[1], t, th, SIG["theta_true"], ":", 1.6, label=TH_TRUE, zorder=5)  # over the cabins
    axes[0].set_title(_onset_title(ref, w))
    _label_onset_axes(axes)
    fig.legend(loc="outside upper center", ncol=3, **_legend_kw(axes[:2]))
    return fig


def _handles(axes) -> list:
    """The legend entries of ``axes``, each label once."""
    out, seen = [], set()
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in seen:
                seen.add(lab)
                out.append(h)
    return out


def _legend_kw(axes) -> dict:
    """``fig.legend`` arguments: the entries of ``axes``, and, when a trace of the figure was
    drawn as an envelope, an entry saying what the band around a line is (a line over a band,
    unlike the plain band of θ_true ± CAZ)."""
    from matplotlib.legend_handler import HandlerTuple
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = _handles(axes)
    labels = [h.get_label() for h in handles]
    figure = axes[0].figure if len(axes) else None
    if figure is not None and any(getattr(ax, "_coham_enveloped", False) for ax in figure.axes):
        handles.append((Patch(color="0.5", alpha=0.25, lw=0), Line2D([], [], color="0.3", lw=1.0)))
        labels.append(ENVELOPE_LABEL)
    return {"handles": handles, "labels": labels, "handler_map": {tuple: HandlerTuple(ndivide=1)}}


def _label_onset_axes(axes) -> None:
    axes[0].set(ylabel="Simulator G [G]")
    axes[1].set(ylabel="Cabin pitch [deg]")
    axes[2].set(ylabel="Pitch rate [deg/s]")
    axes[3].set(ylabel=OMEGA_THETA_DOT + " [deg/s²]", xlabel="Time [s]")


MAX_STRETCH_S = 6.0
#: The shortest quiet stretch [s] kept before a leading path starts to rotate.
MIN_LEAD_IN_S = 0.2
STRETCH_STEP_S = 0.05


def warp(t: np.ndarray, theta: np.ndarray, src_s: Sequence[float], dst_s: Sequence[float]) -> np.ndarray:
    """θ re-timed so that it reaches at ``dst_s[i]`` the value the nominal has at ``src_s[i]``
    (piecewise linear between the knots). With the first and last knots equal in both, the
    warped path starts and ends exactly on the nominal."""
    tau = np.interp(t, dst_s, src_s)
    return np.interp(tau, t, theta)


def _rise(t: np.ndarray, th: np.ndarray) -> tuple[float, float]:
    """When the onset's rotation starts and ends: around its fastest moment, the last and the
    first sample turning at under 2 % of that peak rate. Outside them the path is (nearly) at
    rest, so re-timing it there adds no rate of its own."""
    rate = np.abs(np.gradient(th, t))
    pk = int(np.argmax(rate))
    slow = rate < 0.02 * rate[pk]
    before = np.flatnonzero(slow[:pk])
    after = np.flatnonzero(slow[pk:])
    start = t[before[-1]] if before.size else t[0]
    end = t[pk + after[0]] if after.size else t[-1]
    return float(start), float(end)


def _largest(ok: Callable[[float], bool]) -> float:
    """The largest stretch [s] (steps of :data:`STRETCH_STEP_S`) for which ``ok`` holds."""
    best = 0.0
    for extra in np.arange(STRETCH_STEP_S, MAX_STRETCH_S, STRETCH_STEP_S):
        if not ok(float(extra)):
            break
        best = float(extra)
    return best


def lead_lag_paths(t: np.ndarray, th: np.ndarray, caz: float) -> dict[str, np.ndarray]:
    """The nominal onset and its leading, lagging and two-tailed peak flattening (TTPF) paths:
    the rotation started earlier, finished later, or both, each by the most that keeps it
    within ``caz`` of the nominal. ``th`` is the onset up to its peak, held after it."""
    t0, t1 = _rise(t, th)
    a, b = t[0], t[-1]

    def path(lead: float, lag: float) -> np.ndarray:
        return warp(t, th, [a, t0, t1, b], [a, t0 - lead, t1 + lag, b])

    def inside(lead: float, lag: float) -> bool:
        return t0 - lead > a + MIN_LEAD_IN_S and t1 + lag < b and np.abs(path(lead, lag) - th).max() <= caz

    lead = _largest(lambda e: inside(e, 0.0))
    lag = _largest(lambda e: inside(0.0, e))
    # TTPF: the split of lead and lag with the longest total stretch (on a short onset the two
    # tails share the CAZ, so the single-sided optima do not simply add up).
    splits = [(x, _largest(lambda e, x=x: inside(x, e))) for x in np.arange(0.0, lead + 1e-9, STRETCH_STEP_S)]
    both = max(splits, key=lambda s: s[0] + s[1])
    return {"nominal": th, "lead": path(lead, 0.0), "lag": path(0.0, lag), "ttpf": path(*both)}


LEAD_LAG_NAMES = {"nominal": f"nominal ({TH_TRUE})", "lead": "leading", "lag": "lagging", "ttpf": "TTPF"}


@styled
def fig_lead_lag(runs: AnyRuns, onset: int | None = None, t0_s=None, t1_s=None, **_) -> Figure:
    """The paper's lead / lag / TTPF illustration on a real onset: how much the peak rate and
    acceleration drop when the cabin may lead, lag, or both, by up to the CAZ. Hypothetical
    (made with full knowledge of the onset), as in the paper; Ω and dΩ/dt on the right axes
    show what the rate couples with."""
    ref = _reference(_first_log(_runs(runs)))
    fig = new_figure(7.0, 7.5)
    axes = fig.subplots(3, 1, sharex=True)
    w = _window(ref, onset, t0_s, t1_s)
    t_all = ref.data["t_s"].to_numpy(float)
    if w is None or w.peak <= w.lo + 2:
        _note(axes[0], "no G onset in this run")
        _label_lead_lag(axes)
        return fig
    dt = float(t_all[1] - t_all[0])
    # From the onset window's start (quiet: padded before the excursion, never into the previous
    # onset) to a while after the peak, where the path is held so the lag has an end to reach.
    sl = slice(w.lo, min(len(t_all), w.peak + int((MAX_STRETCH_S + 2) / dt)))
    t = t_all[sl]
    th = ref.data["theta_true_deg"].to_numpy(float)[sl]
    th = np.where(t > t_all[w.peak], th[np.searchsorted(t, t_all[w.peak])], th)  # the peak, held
    paths = lead_lag_paths(t, th, _caz_scalar(ref))
    settled = np.flatnonzero(np.any([np.abs(c - th[-1]) > 0.01 for c in paths.values()], axis=0))
    end = min(t.size, (settled[-1] if settled.size else t.size) + int(1.5 / dt))
    t, th, sl = t[:end], th[:end], slice(sl.start, sl.start + end)
    for key, c in paths.items():
        c = c[:end]
        rate = np.gradient(c, dt)
        # The rate's kinks would be spikes of 1/dt, hence the band limit; and the window starts
        # mid-run: its first rate differenced against the run's rest (0) would be a spike of
        # rate[0]/dt at the window's edge, so the acceleration starts from the window's own rate.
        acc = band_limited_acc_deg_s2(rate - rate[0], dt)
        name = f"{LEAD_LAG_NAMES[key]}: peak {np.abs(rate).max():.1f} deg/s"
        for ax, y in zip(axes, (c, rate, acc), strict=True):
            ax.plot(
                t,
                y,
                color=SIG[key],
                lw=1.6 if key == "nominal" else 1.3,
                label=name if ax is axes[0] else None,
            )
    caz = _caz_scalar(ref)
    band(axes[0], t, th - caz, th + caz, color=SIG["caz"], alpha=0.15, lw=0, label=f"CAZ ±{caz:g}°")
    for ax, col, lab in (
        (axes[1], "omega_centrifuge_rad_s", r"$\Omega$ [deg/s]"),
        (axes[2], "omega_dot_centrifuge_rad_s2", r"d$\Omega$/dt [deg/s²]"),
    ):
        tw = ax.twinx()
        tw.plot(t, np.degrees(ref.data[col].to_numpy(float)[sl]), "-.", color=SIG["omega"], lw=1.0)
        tw.set_ylabel(lab, color=SIG["omega"])
        tw.grid(False)
    axes[0].set_title(f"Lead, lag and TTPF within the CAZ ({_onset_title(ref, w)})")
    _label_lead_lag(axes)
    fig.legend(loc="outside upper center", ncol=3, **_legend_kw(axes[:1]))
    return fig


def _label_lead_lag(axes) -> None:
    axes[0].set(ylabel="Cabin pitch [deg]")
    axes[1].set(ylabel="Pitch rate [deg/s]")
    axes[2].set(ylabel=f"Pitch acc. < {ACC_BANDWIDTH_HZ:g} Hz [deg/s²]", xlabel="Time [s]")


def _coham_like(group: list[Run]) -> list[Run]:
    return [r for r in group if {"g_max_unf_g", "g_max_filt_g", "u_cmd_deg"} <= set(r.data.columns)]


@styled
def fig_g_coordination(runs: AnyRuns, onset: int | None = None, t0_s=None, t1_s=None, **_) -> Figure:
    """COHAM's G coordination, zoomed on one onset (over a whole run G_lead's lead of a few
    tenths of a second is invisible): G_act and the stick's G_lead; the unfiltered and LP2
    filtered G_max; and U_COHAM, the lookup's deviation, clamped to ±CAZ."""
    group = _first_log(_runs(runs))
    fig = new_figure(7.0, 7.0)
    axes = fig.subplots(3, 1, sharex=True)
    _label_g_coordination(axes)
    coham = _coham_like(group)
    if not coham:
        _note(axes[0], "no COHAM run (G_max, U columns) among these runs")
        return fig
    r = next((c for c in coham if c.filter == "coham"), coham[0])
    w = _window(r, onset, t0_s, t1_s)
    sl = slice(w.lo, w.hi) if w is not None else slice(None)
    d = r.data.iloc[sl]
    t = d["t_s"]
    trace(axes[0], t, d["g_act_g"], SIG["g_act"], lw=1.5, label=r"$G_{act}$")
    trace(axes[0], t, d["g_lead_g"], SIG["g_lead"], "--", 1.3, label=r"$G_{lead}$ (from the stick)")
    trace(axes[1], t, d["g_max_unf_g"], SIG["g_max_unf"], lw=1.3, label=r"$G_{max,unf}$")
    trace(axes[1], t, d["g_max_filt_g"], SIG["g_max"], lw=1.5, label=r"$G_{max}$ (LP2)")
    caz = caz_deg(r)[sl]
    trace(axes[2], t, d["u_cmd_deg"], style.color(r.filter), lw=1.5, label=f"U ({style.label(r.filter)})")
    trace(axes[2], t, caz, SIG["caz"], ":", 1.0, label="±CAZ")
    trace(axes[2], t, -caz, SIG["caz"], ":", 1.0)
    for ax in axes:  # beside the panel, never over the data
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    axes[0].set_title("COHAM G coordination" + (f": {_onset_title(r, w)}" if w is not None else ""))
    return fig


def _label_g_coordination(axes) -> None:
    axes[0].set(ylabel="G [G]")
    axes[1].set(ylabel=r"$G_{max}$ [G]")
    axes[2].set(ylabel=r"$U_{COHAM}$ [deg]", xlabel="Time [s]")


def lookup_deg(g_act_g: np.ndarray, g_max_g: float, caz_deg: float, g_low_g: float = 1.4) -> np.ndarray:
    """COHAM's dynamic lookup: U = +CAZ at ``g_low_g``, falling linearly to -CAZ at the
    expected peak G_max, clamped beyond both ends (the paper's Fig. lookup)."""
    return np.interp(np.asarray(g_act_g, float), [g_low_g, max(g_max_g, g_low_g + 1e-6)], [caz_deg, -caz_deg])


@styled
def fig_lookup(runs: AnyRuns, **_) -> Figure:
    """The dynamic lookup table for several G_max (from the lowest the config allows to the
    highest the run reached), with the run's own (G_act, U) samples behind: how one onset walks
    the cabin from leading (+CAZ) to lagging (-CAZ)."""
    group = _first_log(_runs(runs))
    coham = _coham_like(group)
    r = next((c for c in coham if c.filter == "coham"), coham[0] if coham else _reference(group))
    cfg = _config(r)
    g_low = float(cfg.get("g_low_g", 1.4))
    caz = _caz_scalar(r)
    g_top = float(r.data["g_max_filt_g"].max()) if "g_max_filt_g" in r.data else 3.0
    g_floor = float(cfg.get("g_floor_g", min(1.8, g_top)))
    levels = np.unique(np.round(np.linspace(g_floor, max(g_top, g_floor + 0.4), 4), 2))
    fig = new_figure(5.5, 3.8)
    ax = fig.subplots()
    if "u_cmd_deg" in r.data and "g_act_g" in r.data:
        k = max(1, len(r.data) // 4000)
        ax.scatter(
            r.data["g_act_g"].iloc[::k],
            r.data["u_cmd_deg"].iloc[::k],
            s=2,
            color="0.75",
            label="run samples",
            rasterized=True,
        )
    g = np.linspace(1.0, float(levels.max()) + 0.5, 300)
    for i, gm in enumerate(levels):  # the project's categorical palette, as every figure
        ax.plot(
            g,
            lookup_deg(g, gm, caz, g_low),
            color=style.CATEGORICAL[i % len(style.CATEGORICAL)],
            lw=1.6,
            label=rf"$G_{{max}}$ = {gm:g} G",
        )
    ax.axvline(g_low, color=SIG["caz"], ls=":", lw=0.8)
    ax.set(
        xlabel=r"$G_{act}$ [G]",
        ylabel="U [deg]",
        title=f"COHAM dynamic lookup (CAZ {caz:g}°, from {g_low:g} G)",
    )
    ax.legend(loc="upper right")
    return fig


@styled
def fig_theta_traces(runs: AnyRuns, **_) -> Figure:
    """θ_true with its CAZ band and every run's cabin, and the mismatch against the run's own
    CAZ (its ``caz_deg`` column: a G-dependent CAZ shows as curved lines); one pair of panels
    per flight."""
    groups = group_logs(_runs(runs))[:3]
    names = flight_labels(groups)
    fig = new_figure(8.0, 3.6 * len(groups) + 0.6)
    axes = fig.subplots(2 * len(groups), 1, sharex=True, height_ratios=[2, 1] * len(groups))
    for i, (group, name) in enumerate(zip(groups, names, strict=True)):
        a, b = axes[2 * i], axes[2 * i + 1]
        ref = _reference(group)
        t = ref.data["t_s"].to_numpy(float)
        th = ref.data["theta_true_deg"].to_numpy(float)
        caz = caz_deg(ref)
        band(a, t, th - caz, th + caz, color=SIG["caz"], alpha=0.18, lw=0, label=TH_TRUE + " ± CAZ")
        looks = _style_of(group)
        for r in group:
            c, ls = looks[r.label]
            trace(a, t, r.data["theta_cabin_deg"], c, ls, 1.0, label=_legend_name(r))
            trace(b, t, r.data["mismatch_deg"], c, ls, 0.9)
        trace(a, t, th, SIG["theta_true"], ":", 1.2, label=TH_TRUE, zorder=5)  # over the cabins
        trace(b, t, caz, SIG["caz"], "--", 0.9)
        trace(b, t, -caz, SIG["caz"], "--", 0.9)
        a.set(ylabel="Cabin pitch [deg]", title=f"True alignment and cabin angle: {name}")
        b.set(ylabel="Mismatch [deg]")
    axes[-1].set(xlabel="Time [s]")
    fig.legend(loc="outside upper center", ncol=4, **_legend_kw([axes[0]]))
    return fig


def _overlay(axes, runs: list[Run], column: str) -> None:
    looks = _style_of(runs)
    for r in runs:
        c, ls = looks[r.label]
        trace(axes, r.data["t_s"], r.data[column], c, ls, 0.9, label=_legend_name(r), band_alpha=0.2)


@styled
def fig_pitch_rate(runs: AnyRuns, **_) -> Figure:
    """Cabin pitch rate of every run: what the pilot's head turns at in the spinning arm."""
    rs = _runs(runs)
    fig = new_figure(8.0, 3.6)
    ax = fig.subplots()
    _overlay(ax, rs, "cabin_rate_deg_s")
    ax.set(xlabel="Time [s]", ylabel="Cabin pitch rate [deg/s]", title="Cabin pitch rate")
    fig.legend(loc="outside upper center", ncol=4, **_legend_kw([ax]))
    return fig


@styled
def fig_holly(runs: AnyRuns, **_) -> Figure:
    """Holly's three head angular accelerations of every run (the Coriolis cross-coupling)."""
    rs = _runs(runs)
    fig = new_figure(8.0, 6.5)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, axis in zip(axes, ("x", "y", "z"), strict=True):
        _overlay(ax, rs, f"alpha_{axis}_deg_s2")
        ax.set(ylabel=rf"$\alpha_{axis}$ [deg/s²]")
    axes[0].set(title="Head angular accelerations (Holly)")
    axes[-1].set(xlabel="Time [s]")
    fig.legend(loc="outside upper center", ncol=4, **_legend_kw([axes[0]]))
    return fig


#: Colours of flights (not filters) in the G-peaks figure.
FLIGHT_COLORS = style.CATEGORICAL


def peak_times(t: np.ndarray, g: np.ndarray, threshold_g: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and values [G] of the G peaks above ``threshold_g``, one per excursion, the
    same peaks as :func:`coham.metrics.g_peaks`."""
    spans = excursions(g, threshold_g)
    idx = np.array([a + int(np.argmax(g[a:b])) for a, b in spans], dtype=int)
    return t[idx], g[idx]


def _peak_groups(runs: list[Run]) -> list[tuple[str, np.ndarray, np.ndarray, str]]:
    """(name, peak times, peak G, colour) per box: each flight's aircraft G peaks; for a single
    flight also the centrifuge's G peak of each onset (one box per distinct simulator G)."""
    groups = group_logs(runs)
    out = []
    for i, (g, name) in enumerate(zip(groups, flight_labels(groups), strict=True)):
        ref = _reference(g)
        t = ref.data["t_s"].to_numpy(float)
        tp, gp = peak_times(t, nz_aircraft_g(ref))
        assert np.allclose(gp, g_peaks(nz_aircraft_g(ref)))  # one definition of a peak
        out.append(
            (
                f"aircraft: {name}" if len(groups) > 1 else "aircraft",
                tp,
                gp,
                FLIGHT_COLORS[i % len(FLIGHT_COLORS)],
            )
        )
    if len(groups) == 1:
        seen: list[np.ndarray] = []
        for r in groups[0]:
            g = r.data["g_sim_g"].to_numpy(float)
            if any(np.allclose(g, s) for s in seen):
                continue
            seen.append(g)
            t = r.data["t_s"].to_numpy(float)
            pk = np.array([p for _, _, p in find_onsets(t, g)], dtype=int)
            name = (
                "centrifuge"
                if len(groups[0]) == 1 or all(np.allclose(g, x.data["g_sim_g"]) for x in groups[0])
                else f"centrifuge: {style.label(r.filter)}"
            )
            out.append((name, t[pk], g[pk], SIG["caz"] if name == "centrifuge" else style.color(r.filter)))
    return out


@styled
def fig_g_peaks(runs: AnyRuns, **_) -> Figure:
    """One point per G peak (not per sample above 2 G: a sustained 7 G turn is one peak, not
    a thousand samples): when each came and how high, its distribution and a box per flight,
    as the paper compares the G peaks flown in the Dome and in Desdemona."""
    boxes = _peak_groups(_runs(runs))
    fig = new_figure(8.5, 3.8)
    a, h, b = fig.subplots(1, 3, sharey=True, width_ratios=[2.6, 1.0, 2.0])
    # The axis spans the data (peaks are above 2 G by definition), not a fixed 0-9 G.
    values = [float(v) for _, _, gp, _ in boxes for v in gp]
    low = min(values, default=2.0)
    top = max(values, default=3.0)
    pad = max(0.1, 0.06 * (top - low))
    bins = np.arange(np.floor(4 * low) / 4, top + 0.25, 0.25)
    for name, tp, gp, c in boxes:
        a.scatter(tp, gp, s=14, color=c, alpha=0.8, label=f"{name} ({gp.size} peaks)")
        h.hist(gp, bins=bins, orientation="horizontal", histtype="step", color=c, lw=1.4)
    a.set_ylim(low - pad, top + pad)
    b.boxplot(
        [gp for _, _, gp, _ in boxes],
        tick_labels=[_tick_name(name, 11) for name, _, _, _ in boxes],
        whis=(0, 100),
        widths=0.6,
        medianprops={"color": "k"},
        showfliers=False,
    )
    for i, (_, _, gp, c) in enumerate(boxes):
        jitter = np.random.default_rng(i).uniform(-0.15, 0.15, gp.size)  # display only
        b.scatter(np.full(gp.size, i + 1) + jitter, gp, s=6, color=c, alpha=0.6)
    a.set(xlabel="Time of the peak [s]", ylabel="Peak G [G]", title="G peaks, one point each")
    h.set(xlabel="Peaks [count]", title="Histogram")
    h.xaxis.set_major_locator(MaxNLocator(integer=True))
    b.set(title="Boxes")
    b.tick_params(axis="x", labelsize=7)
    fig.legend(loc="outside upper center", ncol=min(3, len(boxes)), handles=a.get_legend_handles_labels()[0])
    return fig


def _tick_name(name: str, width: int = 18) -> str:
    """A box's name as a tick label: wrapped onto lines of about ``width`` characters."""
    import textwrap

    return "\n".join(textwrap.wrap(name, width, break_on_hyphens=False, break_long_words=False)) or name


def manoeuvring(run: Run) -> list[slice]:
    """The run's onset windows (:func:`coham.metrics.find_onsets` on its simulator G): where
    the cabin works. Cruise, most of a flight, would pull every box to zero."""
    t = run.data["t_s"].to_numpy(float)
    return [slice(lo, hi) for lo, hi, _ in find_onsets(t, run.data["g_sim_g"].to_numpy(float))]


def rotation_per_onset_deg(run: Run) -> np.ndarray:
    """The angle the cabin turns through in each onset window, ∫|θ̇| dt [deg]."""
    t = run.data["t_s"].to_numpy(float)
    rate = run.data["cabin_rate_deg_s"].to_numpy(float)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    return np.array([np.abs(rate[s]).sum() * dt for s in manoeuvring(run)])


@styled
def fig_rotation_boxplots(runs: AnyRuns, **_) -> Figure:
    """How much each filter rotates the cabin, over the manoeuvring segments only: the angle
    turned per onset and the |rotation rate| there, one box per run (COHAM should rotate less
    than Rocket Man)."""
    rs = _runs(runs)
    fig = new_figure(8.0, 1.6 + 0.45 * len(rs))
    a, b = fig.subplots(1, 2, sharey=True)
    rot = [rotation_per_onset_deg(r) for r in rs]
    rate = [
        np.concatenate(
            [np.abs(r.data["cabin_rate_deg_s"].to_numpy(float)[s]) for s in manoeuvring(r)] or [np.zeros(0)]
        )
        for r in rs
    ]
    ticks = [_tick_name(_legend_name(r), 24) for r in rs]
    for ax, data in ((a, rot), (b, rate)):
        parts = ax.boxplot(
            data,
            tick_labels=ticks if ax is a else None,
            manage_ticks=ax is a,  # the axis is shared: one set of names
            whis=(1, 99),
            widths=0.6,
            orientation="horizontal",  # the runs' names side by side on the left, never overprinted
            patch_artist=True,
            medianprops={"color": "k"},
            flierprops={"marker": ".", "markersize": 2, "alpha": 0.3},
        )
        for patch, r in zip(parts["boxes"], rs, strict=True):
            patch.set_facecolor(style.color(r.filter))
            patch.set_alpha(0.55)
    a.invert_yaxis()  # the first run on top, as listed
    a.set(xlabel="Cabin rotation per onset [deg]", title="Rotation per onset")
    b.set(xlabel="|Cabin rotation rate| [deg/s]", title="Rotation rate in onsets")
    return fig


#: Name -> figure function of runs, in the order they are written.
FIGURES: dict[str, Callable[..., Figure]] = {
    "caz": fig_caz,
    "onset": fig_onset,
    "lead_lag": fig_lead_lag,
    "g_coordination": fig_g_coordination,
    "lookup": fig_lookup,
    "theta_traces": fig_theta_traces,
    "pitch_rate": fig_pitch_rate,
    "holly": fig_holly,
    "g_peaks": fig_g_peaks,
    "rotation_boxplots": fig_rotation_boxplots,
}


def draw(
    runs: AnyRuns, onset: int | None = None, t0_s: float | None = None, t1_s: float | None = None
) -> dict[str, Figure]:
    """Every figure of :data:`FIGURES` of ``runs``, by name (runs read once)."""
    rs = _runs(runs)
    return {name: make(rs, onset=onset, t0_s=t0_s, t1_s=t1_s) for name, make in FIGURES.items()}


def save(fig: Figure, out_dir: str | Path, name: str, formats: Sequence[str] = DEFAULT_FORMATS) -> list[Path]:
    """Write ``fig`` as ``out_dir/name.<format>`` for each format, each atomically (a reader
    never sees half a file)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in formats:
        if ext not in FORMATS:
            raise InputError(f"--format: expected {', '.join(FORMATS)}; got {ext!r}")
        path = out / f"{name}.{ext}"
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=f".{ext}", dir=out)
        os.close(fd)
        try:
            with matplotlib.rc_context(style.RC_PARAMS):
                fig.savefig(tmp, dpi=SVG_RASTER_DPI if ext == "svg" else 150, format=ext)
            replace_into(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        paths.append(path)
    return paths


def figures(
    run: AnyRuns | None,
    out_dir: str | Path,
    progress=None,
    formats: Sequence[str] = DEFAULT_FORMATS,
    onset: int | None = None,
    t0_s: float | None = None,
    t1_s: float | None = None,
    experiment=None,
) -> list[Path]:
    """Write every figure of :data:`FIGURES` (and, given an experiment database or
    :class:`~coham.experiment.storage.Store`, the rating charts of
    :data:`coham.viz.ratings.RATING_FIGURES`) into ``out_dir``; returns the paths. ``run``: a
    ``coham simulate`` run, or runs of one log or several (cue outputs, bounds...), as files,
    DataFrames or :class:`~coham.runs.Run` records."""
    from coham.viz import ratings

    makers: list[tuple[str, Callable[[], Figure]]] = []
    if run is not None:
        rs = _runs(run)
        makers += [
            (n, functools.partial(f, rs, onset=onset, t0_s=t0_s, t1_s=t1_s)) for n, f in FIGURES.items()
        ]
    if experiment is not None:
        makers += [(n, functools.partial(f, experiment)) for n, f in ratings.RATING_FIGURES.items()]
    if not makers:
        raise InputError("give runs, an experiment database, or both")
    paths: list[Path] = []
    for i, (name, make) in enumerate(makers):
        paths += save(make(), out_dir, name, formats)
        if progress is not None:
            progress(i + 1, len(makers))
    return paths
