"""``coham report RUN [RUN ...] -o report.html``: one self-contained HTML file of any set of runs
(cue outputs, simulate runs, bounds, a sweep's best runs), and ``coham report --experiment DB``:
the rating tables and charts of a campaign.

The page opens with each run's provenance (platform, filter, config, input and its sha256,
scenario, seed, version), then the summary and per-onset tables, computed from the full data;
then linked, zoomable time series with one legend group per run, decimated per bucket to its
minimum and maximum (:mod:`coham.viz.decimate`) so every peak is drawn at its true height; the
perception panel when the runs carry ``perceived_*`` columns; and an animated top view of the
arm with side views of the cabins and the GIA. plotly.js is inlined once (facilities are often
offline); ``plotly="cdn"`` links it instead, for a smaller file.
"""

from __future__ import annotations

import hashlib
import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio
from plotly.offline import get_plotlyjs, get_plotlyjs_version
from plotly.subplots import make_subplots

from coham import provenance
from coham.errors import CohamError, InputError
from coham.io import write_text
from coham.metrics import (
    GAP_KEYS,
    METRIC_KEYS,
    METRIC_LABELS,
    g_peaks,
    gap_closed,
    median_or_none,
    onset_ratios,
    summarize,
)
from coham.metrics.comparison import NEAR_ZERO, RATIO_KEYS
from coham.runs import Run
from coham.viz import style
from coham.viz.decimate import minmax, minmax_indices
from coham.viz.runs import AnyRuns, as_runs, caz_deg, flight_labels, group_logs, nz_aircraft_g

#: Points per trace in the time series (per-bucket min/max: peaks are kept exactly).
MAX_POINTS = 4000
ANIMATION_FRAMES = 240
#: Most cabins drawn side by side in the animation.
ANIMATION_CABINS = 4
PLOTLY_MODES = ("inline", "cdn")
#: Digits of a sha256 shown in the provenance table (8 are enough to tell files apart by eye).
SHA_DIGITS = 12


def _esc(v: Any) -> str:
    return html.escape(str(v))


def _table(head: list[str], rows: list[list[Any]], cls: str = "") -> str:
    """An HTML table in a horizontally scrolling box (wide tables stay readable on a phone)."""
    th = "".join(f"<th>{_esc(h)}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    table = f'<table class="{cls}"><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>'
    return f'<div class="scroll">{table}</div>'


# -- provenance --------------------------------------------------------------------------------


def _file_sha(path: str | None) -> str:
    if not path or path == "run" or not Path(path).is_file():
        return "-"
    return provenance.sha256_file(path)[:SHA_DIGITS]


def _config_cell(meta: dict[str, Any]) -> str:
    """The config's digest, its CAZ and COHAM fields, and the whole config on a click."""
    cfg = meta.get("config") or (meta.get("bound") or {}).get("caz")
    if not cfg:
        return "-"
    text = json.dumps(cfg, sort_keys=True, default=str)
    digest = hashlib.sha256(text.encode()).hexdigest()[:SHA_DIGITS]
    caz = (cfg.get("caz") or cfg) if isinstance(cfg, dict) else {}
    widths = caz.get("half_width_deg") if isinstance(caz, dict) else None
    summary = f"CAZ {min(widths):g}-{max(widths):g}°" if widths else ""
    full = html.escape(json.dumps(cfg, indent=1, sort_keys=True, default=str))
    return f"<details><summary><code>{digest}</code> {summary}</summary><pre>{full}</pre></details>"


def _provenance_row(r: Run) -> list[str]:
    m = r.meta or {}
    inp = m.get("input") or {}
    scen = m.get("scenario")
    seed = m.get("seed")
    made = f"{scen} / seed {seed if seed is not None else 'none'}" if scen else "-"
    return [
        _esc(r.label),
        _esc(Path(r.path).name if r.path and r.path != "run" else "-"),
        f"<code>{_file_sha(r.path)}</code>",
        _esc(r.filter),
        _esc((m.get("platform") or {}).get("name") or "-"),
        _config_cell(m),
        _esc(Path(inp["path"]).name if inp.get("path") else "-"),
        f"<code>{_esc((inp.get('sha256') or '-')[:SHA_DIGITS])}</code>",
        _esc(made),
        _esc(f"{m.get('version', '-')} {(m.get('git_revision') or '')[:8]}".strip()),
        _esc(m.get("created_utc") or "-"),
    ]


def _provenance_table(runs: list[Run]) -> str:
    """One row per run: its file and the file's sha256, filter, platform, config (digest, CAZ,
    the full record on a click), input and its sha256, scenario and seed, coham version and git
    revision, creation time: what is needed to make the run again."""
    head = [
        "run",
        "file",
        "file sha256",
        "filter",
        "platform",
        "config",
        "input",
        "input sha256",
        "scenario / seed",
        "coham",
        "created (UTC)",
    ]
    return _table(head, [_provenance_row(r) for r in runs], "provenance")


# -- tables ------------------------------------------------------------------------------------


def _summaries(runs: list[Run]) -> dict[str, dict[str, Any]]:
    return {r.label: summarize(r.data, caz_deg=float(np.median(caz_deg(r))), source=r.label) for r in runs}


def _reference_of(group: list[Run]) -> Run | None:
    return next((r for r in group if r.filter == "rocketman"), None)


#: Per-onset measures whose median ratio (and gap closed) the summary shows.
ONSET_KEYS = ("peak_cabin_rate_deg_s", "peak_coriolis_deg_s2")


def _bound_of(group: list[Run]) -> Run | None:
    return next((r for r in group if r.filter.startswith("bound")), None)


def _bound_onsets(bound: Run, s: dict[str, Any]) -> list[dict[str, Any]]:
    """The bound's per-onset values: the certified window optima ``coham bound`` stores when
    present (matched by onset order), else its path's own."""
    stored = ((bound.meta or {}).get("bound") or {}).get("onsets")
    own = s[bound.label]["onsets"]
    if stored and len(stored) == len(own):
        return [{k: o.get(k) for k in ONSET_KEYS} for o in stored]
    return own


def _fmt(v: float | None, digits: int = 2) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def _summary_table(runs: list[Run], s: dict[str, dict[str, Any]]) -> str:
    """Measures per run (columns), with the ratio to Rocket Man of the same log in brackets;
    the onset count, the median per-onset ratios to Rocket Man, the gap closed towards a bound
    (when a ``coham bound`` run is among the runs of the log) and the perception measures
    (when the runs carry perceived columns)."""
    groups = group_logs(runs)
    ref_of = {r.label: _reference_of(g) for g in groups for r in g}
    bound_of = {r.label: _bound_of(g) for g in groups for r in g}
    rows = []
    for k in METRIC_KEYS:
        cells = [_esc(METRIC_LABELS[k])]
        largest = max(abs(float(s[r.label][k])) for r in runs)
        for r in runs:
            v = s[r.label][k]
            ref = ref_of[r.label]
            ratio = ""
            # The ratios `coham compare` gives: the cabin's motion and the cross-coupling, not a
            # reference near zero (coham.metrics.comparison.RATIO_KEYS, NEAR_ZERO).
            meaningful = k in RATIO_KEYS and ref is not None and abs(s[ref.label][k]) >= NEAR_ZERO * largest
            if meaningful and ref.label != r.label and s[ref.label][k]:
                ratio = f' <span class="ratio">({v / s[ref.label][k]:.2f})</span>'
            cells.append(f"{v:.2f}{ratio}")
        rows.append(cells)
    rows.append(["G onsets [count]", *(f"{len(s[r.label]['onsets'])}" for r in runs)])
    if any(ref_of[r.label] is not None and ref_of[r.label].label != r.label for r in runs):
        for k in ONSET_KEYS:
            cells = [_esc(f"{METRIC_LABELS[k].split(' [')[0]} per onset, median ratio to Rocket Man [-]")]
            for r in runs:
                ref = ref_of[r.label]
                if ref is None or ref.label == r.label:
                    cells.append("–")
                    continue
                cells.append(_fmt(median_or_none(onset_ratios(s[ref.label], s[r.label], k))))
            rows.append(cells)
    if any(bound_of[r.label] is not None and ref_of[r.label] is not None for r in runs):
        for k in GAP_KEYS:
            cells = [_esc(f"gap closed towards the bound: {METRIC_LABELS[k].split(' [')[0]} [-]")]
            for r in runs:
                ref, b = ref_of[r.label], bound_of[r.label]
                if ref is None or b is None or r.label in (ref.label, b.label):
                    cells.append("–")
                    continue
                cells.append(_fmt(gap_closed(s[ref.label][k], s[r.label][k], s[b.label][k])))
            rows.append(cells)
        for k in ONSET_KEYS:
            cells = [_esc(f"gap closed per onset, median: {METRIC_LABELS[k].split(' [')[0]} [-]")]
            for r in runs:
                ref, b = ref_of[r.label], bound_of[r.label]
                if ref is None or b is None or r.label in (ref.label, b.label):
                    cells.append("–")
                    continue
                vals = []
                for o, ro, bo in zip(
                    s[r.label]["onsets"], s[ref.label]["onsets"], _bound_onsets(b, s), strict=False
                ):
                    if bo.get(k) is not None:
                        g = gap_closed(ro[k], o[k], bo[k])
                        if g is not None:
                            vals.append(g)
                cells.append(_fmt(median_or_none(vals)))
            rows.append(cells)
    perceived = {r.label: _perception_metrics(r) for r in runs}
    if any(perceived.values()):
        from coham.perception import METRIC_KEYS as P_KEYS
        from coham.perception import METRIC_LABELS as P_LABELS

        for k in P_KEYS:
            vals = [(perceived[r.label] or {}).get(k) for r in runs]
            if all(v is None for v in vals):
                continue
            rows.append([_esc(P_LABELS[k]), *(_fmt(v) for v in vals)])
    return _table(["measure", *(r.label for r in runs)], rows, "summary")


def _perception_metrics(r: Run) -> dict[str, Any] | None:
    """The perception measures of a run with perceived columns (``coham perceive``), else None."""
    if not any(c.startswith("perceived_") or c in ("msi_pct", "above_threshold") for c in r.data.columns):
        return None
    from coham.perception import metrics

    try:
        return metrics(r.data)
    except CohamError:  # a run whose time base the perception measures refuse: no row for it
        return None


def _input_table(runs: list[Run]) -> str:
    """What happened to each run's log (coham.metrics.inputs): noise, conditioning, faults,
    the share of samples at each drive limit, the CAZ, and the warnings."""
    from coham.metrics.inputs import input_report, warnings_of

    head = [
        "run",
        "Nz / stick noise > 5 Hz",
        "conditioning",
        "input faults",
        "at the drive limits",
        "beyond the CAZ [s]",
        "warnings",
    ]
    rows = []
    for r in runs:
        if "mismatch_deg" not in r.data:
            continue
        config = (r.meta or {}).get("config")
        rep = input_report(r.data, config if isinstance(config, dict) else None)
        cond = rep.get("conditioning")
        c = (
            "unknown"
            if cond is None
            else (
                f"{cond['nz_cutoff_hz']:g} Hz, {1000 * cond['nz_lag_s']:.0f} ms" if cond["active"] else "off"
            )
        )
        noise = " / ".join(
            "–" if v is None else f"{v:.3f}" for v in (rep["nz_noise_g"], rep["stick_noise_lbf"])
        )
        limits = ", ".join(f"{k} {100 * v:.1f} %" for k, v in rep["at_limit_share"].items()) or "–"
        rows.append(
            [
                _esc(r.label),
                _esc(noise + " (G / lbf RMS)"),
                _esc(c),
                f"{rep['fault_samples']:,}",
                _esc(limits),
                f"{rep['time_beyond_caz_s']:.2f}",
                "<br>".join(_esc(w) for w in warnings_of(rep, r.filter)) or "none",
            ]
        )
    return _table(head, rows, "inputs") if rows else ""


def _onset_table(runs: list[Run], s: dict[str, dict[str, Any]]) -> str:
    """Per G onset of the first log: its peak, and per run the peak rate, peak |Ω·θ̇| and the
    largest mismatch in it (a header row of runs over a row of measures: the table stays
    narrow enough for the page)."""
    group = group_logs(runs)[0]
    ref = _reference_of(group) or group[0]
    measures = ("peak rate [deg/s]", "peak |Ω·θ̇| [deg/s²]", "max |mismatch| [deg]")
    top = '<th rowspan="2">#</th><th rowspan="2">t peak [s]</th><th rowspan="2">peak G [G]</th>'
    top += "".join(f'<th class="run" colspan="3">{_esc(r.label)}</th>' for r in group)
    sub = "".join(f"<th>{_esc(m)}</th>" for _ in group for m in measures)
    rows = []
    for i, o in enumerate(s[ref.label]["onsets"]):
        row = [str(i + 1), f"{o['t_peak_s']:.1f}", f"{o['peak_g_sim_g']:.2f}"]
        for r in group:
            ons = s[r.label]["onsets"]
            if i < len(ons):
                x = ons[i]
                row += [
                    f"{x['peak_cabin_rate_deg_s']:.1f}",
                    f"{x['peak_coriolis_deg_s2']:.1f}",
                    f"{x['max_abs_mismatch_deg']:.2f}",
                ]
            else:
                row += ["-", "-", "-"]
        rows.append(row)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    table = f'<table class="onsets"><thead><tr>{top}</tr><tr>{sub}</tr></thead><tbody>{body}</tbody></table>'
    return f'<div class="scroll">{table}</div>'


# -- time series -------------------------------------------------------------------------------

PANELS = ("G-levels", "Cabin pitch in the CAZ band", "Mismatch and CAZ", "Cabin pitch rate", "Ω·θ̇")
UNITS = ("[G]", "[deg]", "[deg]", "[deg/s]", "[deg/s²]")

#: Perceived columns the report draws: (column, legend name, unit key); rad/s are drawn in deg/s.
PERCEPTION_NAMES: dict[str, str] = {
    "perceived_pitch_deg": "perceived pitch",
    "perceived_roll_deg": "perceived roll",
    "perceived_mismatch_deg": "perceived G-vector mismatch",
    "perceived_cross_coupled_deg_s": "perceived cross-coupled rotation",
    "perceived_omega_x_rad_s": "perceived roll rate",
    "perceived_omega_y_rad_s": "perceived pitch rate",
    "perceived_omega_z_rad_s": "perceived yaw rate",
}
#: The perception panels, one per unit (title, unit): angles, and angular velocities (columns
#: in rad/s are converted to deg/s, so no axis mixes units).
PERCEPTION_PANELS = (("Perceived angles", "[deg]"), ("Perceived angular velocity", "[deg/s]"))


def _perception_columns(runs: list[Run]) -> list[str]:
    cols: list[str] = []
    for r in runs:
        cols += [c for c in r.data.columns if c.startswith("perceived_") and c not in cols]
    return cols


def _perception_unit(col: str) -> int | None:
    """Which perception panel (index into :data:`PERCEPTION_PANELS`) draws ``col``."""
    if col.endswith(("_deg_s", "_rad_s")):
        return 1
    if col.endswith("_deg"):
        return 0
    return None


def _perception_panels(cols: list[str]) -> list[int]:
    return sorted({u for c in cols if (u := _perception_unit(c)) is not None})


def _perception_name(col: str) -> str:
    if col in PERCEPTION_NAMES:
        return PERCEPTION_NAMES[col]
    return col.removeprefix("perceived_").rsplit("_rad_s", 1)[0].rsplit("_deg", 1)[0].replace("_", " ")


def _line(
    t: np.ndarray,
    y: np.ndarray,
    name: str,
    group: str,
    color: str,
    dash: str = "solid",
    width: float = 1.0,
    **kw,
) -> go.Scattergl | go.Scatter:
    """One decimated trace, in a legend group; ``meta`` names what it draws (the tests compare
    its extrema with the data's)."""
    x, v = minmax(t, np.asarray(y, dtype=float), MAX_POINTS)
    return go.Scatter(
        x=x,
        y=v,
        name=name,
        legendgroup=group,
        legendgrouptitle_text=group,
        line=dict(color=color, dash=dash, width=width),
        meta=kw.pop("meta", None),
        **kw,
    )


def _band(fig, t: np.ndarray, lo: np.ndarray, hi: np.ndarray, name: str, group: str, meta, row: int) -> None:
    """A filled band from ``lo`` to ``hi`` (both decimated at the same samples: the envelope of
    each bucket's extrema)."""
    i = np.unique(np.concatenate([minmax_indices(lo, MAX_POINTS // 2), minmax_indices(hi, MAX_POINTS // 2)]))
    common = dict(legendgroup=group, legendgrouptitle_text=group, hoverinfo="skip", mode="lines")
    fig.add_trace(
        go.Scatter(
            x=t[i],
            y=lo[i],
            line=dict(width=0, color=style.SIGNAL_COLOR["caz"]),
            showlegend=False,
            meta=[meta[0], meta[1] + " low"],
            **common,
        ),
        row,
        1,
    )
    fig.add_trace(
        go.Scatter(
            x=t[i],
            y=hi[i],
            line=dict(width=0, color=style.SIGNAL_COLOR["caz"]),
            fill="tonexty",
            fillcolor="rgba(119, 119, 119, 0.22)",
            name=name,
            meta=meta,
            **common,
        ),
        row,
        1,
    )


def _flight_traces(fig, group: list[Run], name: str) -> None:
    """A log's own traces, once: the aircraft's G, the simulator G, the stick's G_lead, the
    θ_true ± CAZ band and the CAZ lines (θ_true itself is drawn last, over the cabins)."""
    ref = _reference_of(group) or group[0]
    t = ref.data["t_s"].to_numpy(float)
    lg = f"flight: {name}"
    caz = caz_deg(ref)
    th = ref.data["theta_true_deg"].to_numpy(float)
    _band(fig, t, th - caz, th + caz, "θ_true ± CAZ [deg]", lg, [ref.label, "caz_band"], 2)
    lead = next((r for r in group if "g_lead_g" in r.data and r.filter != "rocketman"), None)
    traces = [
        (1, nz_aircraft_g(ref), "aircraft Nz [G]", style.SIGNAL_COLOR["nz_aircraft"], "solid", "nz_aircraft"),
        (1, ref.data["g_sim_g"], "simulator G [G]", style.SIGNAL_COLOR["g_act"], "solid", "g_sim_g"),
    ]
    if lead is not None:  # from the stick: the same for every filter of the log
        traces.append(
            (1, lead.data["g_lead_g"], "G_lead [G]", style.SIGNAL_COLOR["g_lead"], "solid", "g_lead_g")
        )
    traces += [
        (3, caz, "+CAZ [deg]", style.SIGNAL_COLOR["caz"], "dash", "+caz"),
        (3, -caz, "-CAZ [deg]", style.SIGNAL_COLOR["caz"], "dash", "-caz"),
    ]
    for row, y, label, color, dash, col in traces:
        src = lead if col == "g_lead_g" else ref
        width = 0.8 if col == "g_lead_g" else 1.0
        fig.add_trace(_line(t, y, label, lg, color, dash, width, meta=[src.label, col]), row, 1)


def _theta_true_trace(fig, group: list[Run], name: str) -> None:
    ref = _reference_of(group) or group[0]
    t = ref.data["t_s"].to_numpy(float)
    th = ref.data["theta_true_deg"].to_numpy(float)
    color = style.SIGNAL_COLOR["theta_true"]
    fig.add_trace(
        _line(
            t, th, "θ_true [deg]", f"flight: {name}", color, "dot", 1.6, meta=[ref.label, "theta_true_deg"]
        ),
        2,
        1,
    )


def _run_traces(fig, r: Run, dash: str, perception_rows: dict[int, int]) -> None:
    t = r.data["t_s"].to_numpy(float)
    c = style.color(r.filter)
    cols = [
        (1, "g_max_filt_g", "G_max [G]"),
        (2, "theta_cabin_deg", "cabin [deg]"),
        (3, "mismatch_deg", "mismatch [deg]"),
        (4, "cabin_rate_deg_s", "rate [deg/s]"),
        (5, "coriolis_deg_s2", "Ω·θ̇ [deg/s²]"),
    ]
    for row, col, label in cols:
        if col not in r.data or (row == 1 and r.filter == "rocketman"):
            continue  # RM has no G coordination of its own
        width = 0.8 if row == 1 else 1.2
        fig.add_trace(_line(t, r.data[col], label, r.label, c, dash, width, meta=[r.label, col]), row, 1)
    for k, col in enumerate(p for p in r.data.columns if p.startswith("perceived_")):
        unit = _perception_unit(col)
        if unit is None:
            continue
        y = r.data[col].to_numpy(float)
        meta = [r.label, col]
        if col.endswith("_rad_s"):
            y, meta = np.degrees(y), [r.label, col + " in deg/s"]
        name = f"{_perception_name(col)} {PERCEPTION_PANELS[unit][1]}"
        fig.add_trace(
            _line(t, y, name, r.label, c, style.dash_plotly(k), 1.0, meta=meta), perception_rows[unit], 1
        )


def time_series(runs: AnyRuns) -> go.Figure:
    """Linked time series of every run, one legend group per run (click a group's title to hide
    it), the flight's own traces (its G, the stick's G_lead, θ_true ± CAZ) in a group per log."""
    rs = as_runs(runs)
    units = _perception_panels(_perception_columns(rs))
    titles = PANELS + tuple(PERCEPTION_PANELS[u][0] for u in units)
    perception_rows = {u: len(PANELS) + 1 + k for k, u in enumerate(units)}
    fig = make_subplots(
        rows=len(titles), cols=1, shared_xaxes=True, vertical_spacing=0.03, subplot_titles=titles
    )
    groups = group_logs(rs)
    names = flight_labels(groups)
    seen: dict[str, int] = {}
    for gi, (group, name) in enumerate(zip(groups, names, strict=True)):
        _flight_traces(fig, group, name)
        for r in group:
            n = seen.get(style.base_filter(r.filter), 0)
            seen[style.base_filter(r.filter)] = n + 1
            _run_traces(fig, r, style.dash_plotly(n + gi), perception_rows)
    for group, name in zip(groups, names, strict=True):  # over every cabin, never hidden under one
        _theta_true_trace(fig, group, name)
    for row, unit in enumerate(UNITS + tuple(PERCEPTION_PANELS[u][1] for u in units), start=1):
        fig.update_yaxes(title_text=unit, row=row, col=1)
    fig.update_xaxes(title_text="Time [s]", row=len(titles), col=1)
    fig.update_layout(
        height=230 * len(titles) + 150,
        margin=dict(l=60, r=20, t=40, b=40),
        # "grouped": plotly would reverse the legend for the band's fill="tonexty" otherwise.
        legend=dict(groupclick="togglegroup", tracegroupgap=6, traceorder="grouped"),
        hovermode="x unified",
    )
    return fig


# -- animation -----------------------------------------------------------------------------------


def _cabin_shapes(theta_deg: float, x0: float) -> tuple[list[float], list[float], list[float], list[float]]:
    """Outline of a cabin pitched by theta around (x0, 0), and a pilot (body line + head)."""
    th = math.radians(theta_deg)
    c, s = math.cos(th), math.sin(th)

    def rot(x, z):
        return x0 + c * x + s * z, -s * x + c * z

    box = [rot(x, z) for x, z in ((-0.6, -1.0), (0.6, -1.0), (0.6, 1.0), (-0.6, 1.0), (-0.6, -1.0))]
    body = [rot(0.0, -0.6), rot(0.0, 0.45)]
    return [p[0] for p in box], [p[1] for p in box], [p[0] for p in body], [p[1] for p in body]


def _cabin_traces(r: Run, i: int, x0: float) -> list[go.Scatter]:
    theta = float(r.data["theta_cabin_deg"].iloc[i])
    bx, bz, px, pz = _cabin_shapes(theta, x0)
    gt = math.radians(float(r.data["theta_true_deg"].iloc[i]))
    common = dict(showlegend=False, xaxis="x2", yaxis="y2")
    return [
        go.Scatter(x=bx, y=bz, mode="lines", fill="toself", line=dict(color=style.color(r.filter)), **common),
        go.Scatter(
            x=px,
            y=pz,
            mode="lines+markers",
            line=dict(color="white", width=5),
            marker=dict(size=[4, 14], color="white"),
            **common,
        ),
        go.Scatter(
            x=[x0, x0 + 1.4 * math.sin(gt)],
            y=[0, 1.4 * math.cos(gt)],
            mode="lines",
            line=dict(color=style.OKABE_ITO["bluish_green"], width=2, dash="dot"),
            **common,
        ),
    ]


def animation(runs: AnyRuns) -> go.Figure:
    """Top view of the arm and side views of up to :data:`ANIMATION_CABINS` cabins of the first
    log with the GIA direction, driven by a time slider and a play button."""
    group = group_logs(as_runs(runs))[0][:ANIMATION_CABINS]
    ref = _reference_of(group) or group[0]
    t = ref.data["t_s"].to_numpy(float)
    omega = ref.data["omega_centrifuge_rad_s"].to_numpy(float)
    psi = np.concatenate(([0.0], np.cumsum(omega[1:] * np.diff(t))))
    idx = np.linspace(0, len(t) - 1, min(ANIMATION_FRAMES, len(t))).astype(int)
    x0s = [3.2 * (k - (len(group) - 1) / 2) for k in range(len(group))]
    names = ", ".join(style.label(r.filter) for r in group)
    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.35, 0.65],
        subplot_titles=("Top view: arm", f"Side view, left to right: {names}"),
    )

    def traces(i: int) -> list[go.Scatter]:
        p = psi[i]
        out = [
            go.Scatter(
                x=[0, math.cos(p)],
                y=[0, math.sin(p)],
                mode="lines+markers",
                line=dict(color="black", width=4),
                marker=dict(size=[6, 16]),
                showlegend=False,
            )
        ]
        for r, x0 in zip(group, x0s, strict=True):
            out += _cabin_traces(r, i, x0)
        return out

    for tr in traces(0):
        fig.add_trace(tr.update(xaxis=tr.xaxis or "x", yaxis=tr.yaxis or "y"))

    def title(i: int) -> str:
        cabins = "   ".join(
            f"{style.label(r.filter)} {r.data['theta_cabin_deg'].iloc[i]:.1f}°" for r in group
        )
        return (
            f"t = {t[i]:.1f} s   sim G {ref.data['g_sim_g'].iloc[i]:.2f}   "
            f"true {ref.data['theta_true_deg'].iloc[i]:.1f}°   {cabins}"
        )

    frames = [
        go.Frame(data=traces(i), name=f"{t[i]:.1f}", layout=go.Layout(title_text=title(i))) for i in idx
    ]
    fig.frames = frames
    steps = [
        dict(
            method="animate",
            label=f.name,
            args=[
                [f.name],
                dict(mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0)),
            ],
        )
        for f in frames
    ]
    half = 1.6 * len(group) + 0.2
    fig.update_layout(
        height=520,
        margin=dict(l=40, r=20, t=90, b=40),
        title=dict(text=frames[0].layout.title.text if frames else "", y=0.98, font=dict(size=13)),
        xaxis=dict(range=[-1.3, 1.3], scaleanchor="y", title="x [arm radii]"),
        yaxis=dict(range=[-1.3, 1.3], title="y [arm radii]"),
        xaxis2=dict(range=[-half, half], scaleanchor="y2", title="towards the arm's centre → [m, schematic]"),
        yaxis2=dict(range=[-1.6, 1.8], title="up [m, schematic]"),
        updatemenus=[
            dict(
                type="buttons",
                showactive=False,
                x=0.0,
                y=-0.12,
                xanchor="left",
                buttons=[
                    dict(
                        label="▶ play",
                        method="animate",
                        args=[
                            None,
                            dict(
                                frame=dict(duration=60, redraw=True),
                                fromcurrent=True,
                                transition=dict(duration=0),
                            ),
                        ],
                    ),
                    dict(
                        label="❚❚ pause",
                        method="animate",
                        args=[[None], dict(mode="immediate", frame=dict(duration=0, redraw=False))],
                    ),
                ],
            )
        ],
        sliders=[
            dict(active=0, y=-0.05, x=0.12, len=0.88, currentvalue=dict(prefix="t [s] = "), steps=steps)
        ],
    )
    return fig


# -- pages ---------------------------------------------------------------------------------------

CSS = """
*, *::before, *::after { box-sizing: border-box; }
body { font-family: system-ui, sans-serif; margin: 1.5rem auto; max-width: 1200px; padding: 0 1.5rem;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.25rem; margin-top: 2rem; }
.scroll { overflow-x: auto; max-width: 100%; margin: 0.5rem 0 1.5rem; border: 1px solid #eee; }
table { border-collapse: collapse; font-size: 0.85rem; }
th { max-width: 12rem; white-space: normal; }
th.run { text-align: center; border-bottom: 2px solid #ccc; }
td { white-space: nowrap; }
table.provenance { font-size: 0.78rem; }
table.inputs td { white-space: normal; min-width: 5rem; }
table.provenance td { white-space: normal; overflow-wrap: break-word; max-width: 14rem; }
table.provenance td details pre { white-space: pre; max-width: 40rem; }
#plotly-missing { display: none; border: 2px solid #D55E00; background: #fff4ec; padding: 0.75rem 1rem;
                  margin: 1rem 0; }
th, td { border-bottom: 1px solid #ddd; padding: 0.25rem 0.6rem; text-align: right; vertical-align: top; }
th:first-child, td:first-child { text-align: left; }
table.provenance td, table.provenance th { text-align: left; }
details pre { max-height: 20rem; overflow: auto; font-size: 0.75rem; text-align: left; }
.ratio { color: #666; }
.note { color: #555; font-size: 0.9rem; }
figure { margin: 1rem 0; } figure svg { max-width: 100%; height: auto; }
@media (max-width: 960px) { body { padding: 0 1rem; margin-top: 1rem; } h1 { font-size: 1.3rem; } }
"""

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
{script}</head>
<body>
<h1>{title}</h1>
{missing}
{body}
<p class="note">Generated by coham {version}.</p>
{check}
</body></html>
"""

#: Shown when plotly.js did not load (``--plotly cdn`` offline): the page says so instead of
#: leaving blank boxes where the plots go.
PLOTLY_MISSING = (
    '<div id="plotly-missing" role="alert"><strong>The interactive plots could not be drawn:</strong> '
    "plotly.js did not load (this report links it from the plotly CDN, which needs a network "
    "connection). The tables below are complete; for the plots, open the page online or make the "
    "report again with <code>--plotly inline</code>.</div>"
)
PLOTLY_CHECK = (
    "<script>if (typeof window.Plotly === 'undefined') "
    "{ document.getElementById('plotly-missing').style.display = 'block'; }</script>"
    '<noscript><p id="plotly-noscript" style="border:2px solid #D55E00;padding:0.75rem">'
    "The interactive plots need JavaScript.</p></noscript>"
)


def _script(plotly: str) -> str:
    if plotly not in PLOTLY_MODES:
        raise InputError(f"--plotly: expected inline or cdn, got {plotly!r}")
    if plotly == "cdn":
        url = f"https://cdn.plot.ly/plotly-{get_plotlyjs_version()}.min.js"
        return f'<script src="{url}" charset="utf-8"></script>'
    return f"<script>{get_plotlyjs()}</script>"


def _page(title: str, body: str, script: str, plots: bool = True) -> str:
    from coham._version import __version__

    return PAGE.format(
        title=html.escape(title),
        css=CSS,
        script=script,
        body=body,
        version=__version__,
        missing=PLOTLY_MISSING if plots else "",
        check=PLOTLY_CHECK if plots else "",
    )


def _plot(fig: go.Figure, **kw) -> str:
    cfg = {"displaylogo": False, "responsive": True}
    return pio.to_html(fig, include_plotlyjs=False, full_html=False, config=cfg, **kw)


def report_html(runs: AnyRuns, title: str | None = None, plotly: str = "inline") -> str:
    """The report page of :func:`report`, as text."""
    rs = as_runs(runs)
    s = _summaries(rs)
    files = list(dict.fromkeys(Path(r.path).name for r in rs if r.path and r.path != "run"))
    name = title or (f"coham report: {', '.join(files)}" if files else "coham report")
    groups = group_logs(rs)
    first = groups[0][0]
    peaks = g_peaks(nz_aircraft_g(first))
    meta = (
        f"{len(rs)} run(s) of {len(groups)} log(s); first log: {len(first.data):,} samples over "
        f"{first.data['t_s'].iloc[-1]:.0f} s, {len(peaks)} aircraft G peaks above 2 G "
        f"(highest {max(peaks, default=0):.1f} G). Measures are computed from the full data, of what the "
        "platform achieves."
    )
    perception = (
        ""
        if _perception_columns(rs)
        else '<p class="note">These runs carry no perception model output (<code>coham perceive</code>): '
        "no perception panels.</p>"
    )
    body = "\n".join(
        [
            f'<p class="note">{_esc(meta)}</p>',
            "<h2>Runs: how each was made</h2>",
            _provenance_table(rs),
            "<h2>Summary</h2>",
            '<p class="note">In brackets: the ratio to Rocket Man of the same log.</p>'
            if any(r.filter == "rocketman" for r in rs)
            else "",
            _summary_table(rs, s),
            "<h2>Time series</h2>",
            f'<p class="note">Drag to zoom; the time axes are linked. Each trace is drawn from the '
            f"minimum and maximum of every bucket of samples (at most {MAX_POINTS} points): every "
            "peak shows at its true height. The grey band on the cabin panel is θ_true ± the run's "
            "CAZ; θ_true (dotted black) is drawn over the cabins.</p>",
            perception,
            _plot(time_series(rs)),
            "<h2>Per G onset</h2>",
            _onset_table(rs, s),
            "<h2>The input and the drives</h2>",
            _input_table(rs),
            "<h2>Arm and cabins</h2>",
            '<p class="note">Dotted green: the GIA direction (θ_true).</p>',
            _plot(animation(rs), auto_play=False),
        ]
    )
    return _page(name, body, _script(plotly))


def report(run, output: str | Path, title: str | None = None, plotly: str = "inline") -> Path:
    """Write the self-contained HTML report of any set of runs (a ``coham simulate`` run,
    ``coham cue`` outputs, bounds, ... of one log or several); returns its path."""
    return write_text(report_html(run, title, plotly), output)


def _svg(fig) -> str:
    """A matplotlib figure as inline SVG (no script, no external file)."""
    import io

    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    text = buf.getvalue()
    return text[text.index("<svg") :]


CHART_TITLES = {
    "ratings_misc": "MISC over the rounds, per subject and filter",
    "ratings_aws": "Accumulated Well-being Scores (AWS)",
    "ratings_pbws": "Preference-Based Well-being Scores (PBWS)",
    "ratings_alac": "Accumulated G-ALignment Coherency (ALAC)",
}


def experiment_report(experiment, output: str | Path, title: str | None = None) -> Path:
    """Write the HTML report of an experiment campaign: the paper's rating tables (MISC, AWS,
    PBWS, ALAC, AMS, preference) and the rating charts, from a database, a
    :class:`~coham.experiment.storage.Store` or ``"paper"`` (the shipped dataset)."""
    from coham.viz import ratings

    with ratings.opened(experiment) as store:
        tabs, _ = ratings.tables(store)
        charts = [(n, f(store)) for n, f in ratings.RATING_FIGURES.items()]
    where = "database" if hasattr(experiment, "query") else Path(str(experiment)).name
    name = title or f"coham experiment report: {where}"
    parts = [f"<h2>{_esc(CHART_TITLES.get(n, n))}</h2><figure>{_svg(fig)}</figure>" for n, fig in charts]
    for t in tabs.values():
        rows = [[_esc(c) for c in row] for row in t.rows + t.footer]
        parts.append(f"<h2>{_esc(t.title)}</h2>" + _table(t.columns, rows))
    return write_text(_page(name, "\n".join(parts), "", plots=False), output)
