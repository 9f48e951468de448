"""The paper's figures from our own runs (matplotlib, PNG and SVG, units on every axis).

``coham figures RUN -o DIR`` writes:

- ``caz``: the Coherent Alignment Zone: true cabin angle against G with the +-CAZ band;
- ``onset``: one onset with the nominal, a leading and a lagging cabin response (angle, rate,
  acceleration, with the centrifuge's Omega and dOmega/dt), the paper's illustration made with
  full knowledge of the onset: the lead and lag curves are the true onset stretched earlier or
  later by the largest amount that keeps them inside the CAZ (hypothetical, as in the paper);
- ``theta_traces``: theta_true and theta_COHAM with the mismatch;
- ``g_coordination``: G_act, G_lead, G_maxunf and the filtered G_max;
- ``pitch_rate``: cabin pitch rate, Rocket Man against COHAM;
- ``holly``: Holly's three head angular accelerations for both filters;
- ``g_peaks``: scatter-histogram and boxplot of the aircraft's G above 2 G;
- ``rotation_boxplots``: boxplots of cabin rotation and rotation rate for both filters.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from coham.io import replace_into  # noqa: E402
from coham.metrics import find_onsets  # noqa: E402
from coham.viz.runs import COLOR, FILTERS, LABEL, load_run, view  # noqa: E402

plt.rcParams.update(
    {
        "font.size": 10,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "figure.dpi": 100,
        "savefig.bbox": "tight",
        "axes.spines.top": False,
        "axes.spines.right": False,
    }
)


def _save(fig, out_dir: Path, name: str) -> list[Path]:
    paths = []
    for ext in ("png", "svg"):
        path = out_dir / f"{name}.{ext}"
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=f".{ext}", dir=out_dir)
        os.close(fd)
        try:
            fig.savefig(tmp, dpi=150, format=ext)
            replace_into(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        paths.append(path)
    plt.close(fig)
    return paths


def _caz_deg(df: pd.DataFrame) -> float:
    u = df["coham_u_cmd_deg"].abs().max()
    return float(round(u, 3)) if u > 0 else 5.0


def fig_caz(df: pd.DataFrame):
    caz = _caz_deg(df)
    g = np.linspace(1.0, 3.2, 300)
    th = np.degrees(np.arccos(1.0 / g))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.fill_between(g, th - caz, th + caz, color="#9ecae1", alpha=0.5, label=f"CAZ ±{caz:g}°")
    ax.plot(g, th, color=COLOR["true"], lw=2, label="θ_true = arccos(1/G)")
    ax.plot([1.4], [np.degrees(np.arccos(1 / 1.4))], "o", color=COLOR["rm"], label="RM at the 1.4 G baseline")
    ax.plot(
        [1.4],
        [np.degrees(np.arccos(1 / 1.4)) + caz],
        "s",
        color=COLOR["coham"],
        label="COHAM at the baseline",
    )
    ax.set(xlabel="Simulator G-level [G]", ylabel="Cabin pitch [deg]", title="Coherent Alignment Zone")
    ax.legend(loc="lower right")
    return fig


def _onset_window(df: pd.DataFrame):
    t = df["t_s"].to_numpy()
    g = df["rm_g_sim_g"].to_numpy()
    onsets = find_onsets(t, g)
    if not onsets:
        return None
    lo, hi, pk = onsets[0]
    return lo, pk


def _stretch(t, theta, t0, t1, dt_extra, lead: bool):
    """The onset between t0 and t1 stretched by dt_extra: starting earlier (lead) or ending
    later (lag). A continuous time warp of the nominal curve, held at its ends."""
    new0, new1 = (t0 - dt_extra, t1) if lead else (t0, t1 + dt_extra)
    tau = t0 + np.clip((t - new0) / (new1 - new0), 0.0, 1.0) * (t1 - t0)
    return np.interp(tau, t, theta)


MAX_STRETCH_S = 6.0


def fig_onset(df: pd.DataFrame):
    win = _onset_window(df)
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    if win is None:
        axes[0].text(0.5, 0.5, "no G onset in this run", ha="center", transform=axes[0].transAxes)
        return fig
    lo, pk = win
    rm = view(df, "rm")
    t_all = rm["t_s"].to_numpy()
    th_all = rm["theta_true_deg"].to_numpy()
    dt = t_all[1] - t_all[0]
    base, top = th_all[max(0, lo - 1)], th_all[pk]
    rise = np.flatnonzero(th_all[lo : pk + 1] > base + 0.02 * (top - base))
    full = np.flatnonzero(th_all[lo : pk + 1] >= base + 0.98 * (top - base))
    t0, t1 = t_all[lo + rise[0]], t_all[lo + full[0]]
    seg = (t_all >= t0 - MAX_STRETCH_S - 1.0) & (t_all <= t1 + MAX_STRETCH_S + 1.0)
    # Hold the peak value after the peak so the lag curve has a settled end to reach.
    t = t_all[seg]
    th = np.where(t > t_all[pk], top, th_all[seg])
    caz = _caz_deg(df)
    curves = {"true": th}
    for key, lead in (("lead", True), ("lag", False)):
        best = 0.0
        for extra in np.arange(0.05, MAX_STRETCH_S, 0.05):
            if np.abs(_stretch(t, th, t0, t1, extra, lead) - th).max() > caz:
                break
            best = extra
        curves[key] = _stretch(t, th, t0, t1, best, lead)
    names = {"true": "nominal (θ_true)", "lead": "leading", "lag": "lagging"}
    omega = np.degrees(rm["omega_centrifuge_rad_s"].to_numpy()[seg])
    omega_dot = np.degrees(rm["omega_dot_centrifuge_rad_s2"].to_numpy()[seg])
    for key, c in curves.items():
        rate = np.gradient(c, dt)
        acc = np.gradient(rate, dt)
        axes[0].plot(t, c, color=COLOR[key], lw=2, label=names[key])
        axes[1].plot(t, rate, color=COLOR[key], lw=2)
        axes[2].plot(t, acc, color=COLOR[key], lw=2)
    axes[0].plot(t, th + caz, "k--", lw=0.8, label=f"CAZ ±{caz:g}°")
    axes[0].plot(t, th - caz, "k--", lw=0.8)
    for ax, y, lab in ((axes[1], omega, "Ω [deg/s]"), (axes[2], omega_dot, "dΩ/dt [deg/s²]")):
        tw = ax.twinx()
        tw.plot(t, y, "-.", color="0.4", lw=1.2)
        tw.set_ylabel(lab)
        tw.grid(False)
    axes[0].set(
        ylabel="Cabin pitch [deg]",
        title="One G onset: nominal, leading and lagging cabin rotation\n"
        "(hypothetical, with full knowledge of the onset, as in the paper)",
    )
    axes[1].set(ylabel="Cabin pitch rate [deg/s]")
    axes[2].set(ylabel="Cabin pitch acc. [deg/s²]", xlabel="Time [s]")
    axes[0].legend(loc="upper left", fontsize=8)
    return fig


def fig_theta_traces(df: pd.DataFrame):
    co = view(df, "coham")
    caz = _caz_deg(df)
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True, height_ratios=[2, 1])
    a.plot(co.t_s, co.theta_true_deg, color=COLOR["true"], lw=1.2, label="θ_true")
    a.plot(co.t_s, co.theta_cabin_deg, color=COLOR["coham"], lw=1.2, label="θ_COHAM (cabin)")
    a.set(ylabel="Cabin pitch [deg]", title="True alignment and COHAM cabin angle")
    a.legend(loc="upper right")
    b.plot(co.t_s, co.mismatch_deg, color=COLOR["coham"], lw=1)
    b.axhline(caz, color="k", ls="--", lw=0.8)
    b.axhline(-caz, color="k", ls="--", lw=0.8, label=f"CAZ ±{caz:g}°")
    b.set(ylabel="Mismatch [deg]", xlabel="Time [s]")
    b.legend(loc="upper right")
    return fig


def fig_g_coordination(df: pd.DataFrame):
    co = view(df, "coham")
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(co.t_s, co.g_max_unf_g, color="#c51b8a", lw=0.8, label="G_maxunf")
    ax.plot(co.t_s, co.g_lead_g, color="#e6ab02", lw=1.0, label="G_lead (from the stick)")
    ax.plot(co.t_s, co.g_act_g, color=COLOR["rm"], lw=1.4, label="G_act")
    ax.plot(co.t_s, co.g_max_filt_g, color="k", lw=1.4, label="G_max (LP2)")
    ax.set(xlabel="Time [s]", ylabel="Simulator G-level [G]", title="COHAM G coordination")
    ax.legend(loc="upper right", ncol=2)
    return fig


def fig_pitch_rate(df: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(9, 4))
    for f in FILTERS:
        v = view(df, f)
        ax.plot(v.t_s, v.cabin_rate_deg_s, color=COLOR[f], lw=1.0, label=LABEL[f])
    ax.set(xlabel="Time [s]", ylabel="Cabin pitch rate [deg/s]", title="Cabin pitch rate")
    ax.legend(loc="upper right")
    return fig


def fig_holly(df: pd.DataFrame):
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i, axis in enumerate(("x", "y", "z")):
        for f in FILTERS:
            v = view(df, f)
            axes[i].plot(v.t_s, v[f"alpha_{axis}_deg_s2"], color=COLOR[f], lw=0.9, label=LABEL[f])
        axes[i].set(ylabel=f"α_{axis} [deg/s²]")
    axes[0].set(title="Head angular accelerations (Holly)")
    axes[-1].set(xlabel="Time [s]")
    axes[0].legend(loc="upper right")
    return fig


def fig_g_peaks(df: pd.DataFrame):
    nz = df["nz_cg_g"].to_numpy()
    above = nz[nz > 2.0]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 4), width_ratios=[2, 1])
    if above.size:
        a.hist(above, bins=np.arange(2.0, max(9.0, above.max()) + 0.25, 0.25), color="#6baed6", edgecolor="w")
        rng = np.random.default_rng(0)  # jitter for display only
        a2 = a.twinx()
        a2.scatter(above[::20], rng.uniform(0, 1, above[::20].size), s=3, color="k", alpha=0.3)
        a2.set_yticks([])
        a2.grid(False)
    a.set(
        xlabel="Aircraft G above 2 G [G]", ylabel="Samples", title=f"F-16 G above 2 G ({above.size} samples)"
    )
    groups = [above] + [view(df, f).g_sim_g.to_numpy() for f in FILTERS]
    groups = [g[g > 1.5] if i else g for i, g in enumerate(groups)]
    b.boxplot(groups, tick_labels=["F-16", "RM sim.", "COHAM sim."], whis=(1, 99), flierprops=_FLIERS)
    b.set(ylabel="G-level [G]", title="Boxplots")
    return fig


_FLIERS = {"marker": ".", "markersize": 2, "alpha": 0.3}  # whiskers at the 1st and 99th percentiles


def fig_rotation_boxplots(df: pd.DataFrame):
    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 4))
    labels = [LABEL[f] for f in FILTERS]
    a.boxplot(
        [view(df, f).theta_cabin_deg for f in FILTERS], tick_labels=labels, whis=(1, 99), flierprops=_FLIERS
    )
    a.set(ylabel="Cabin rotation [deg]", title="Cabin rotation")
    b.boxplot(
        [view(df, f).cabin_rate_deg_s.abs() for f in FILTERS],
        tick_labels=labels,
        whis=(1, 99),
        flierprops=_FLIERS,
    )
    b.set(ylabel="|Cabin rotation rate| [deg/s]", title="Cabin rotation rate")
    return fig


FIGURES = {
    "caz": fig_caz,
    "onset": fig_onset,
    "theta_traces": fig_theta_traces,
    "g_coordination": fig_g_coordination,
    "pitch_rate": fig_pitch_rate,
    "holly": fig_holly,
    "g_peaks": fig_g_peaks,
    "rotation_boxplots": fig_rotation_boxplots,
}


def figures(run, out_dir: str | Path, progress=None) -> list[Path]:
    """Write every figure of :data:`FIGURES` as PNG and SVG into ``out_dir``; returns the paths.
    ``run``: a ``coham simulate`` run, or a list of runs of one log (``coham cue`` outputs of
    Rocket Man and COHAM...), as files or DataFrames."""
    df = load_run(run)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for i, (name, make) in enumerate(FIGURES.items()):
        paths += _save(make(df), out, name)
        if progress is not None:
            progress(i + 1, len(FIGURES))
    return paths
