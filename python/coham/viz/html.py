"""``coham report RUN -o report.html``: one self-contained HTML file that works offline.

plotly.js is inlined once (no network fetches). Sections: the summary table RM against COHAM
with ratios; linked, zoomable time series; the per-onset table; and an animated top view of the
arm with side views of the tilted cabins (RM and COHAM) and the GIA, driven by a time slider and
a play button.
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import plotly.graph_objects as go
import plotly.io as pio
from plotly.offline import get_plotlyjs
from plotly.subplots import make_subplots

from coham.io import write_text
from coham.metrics import METRIC_KEYS, METRIC_LABELS, compare, g_peaks, summarize
from coham.viz.runs import COLOR, FILTERS, LABEL, load_runs, view

MAX_POINTS = 6000  # per trace in the time series: keeps the file small, zoom stays useful
ANIMATION_FRAMES = 240


def _stride(n: int, most: int) -> int:
    return max(1, math.ceil(n / most))


def _summary_table(s: dict[str, dict[str, Any]]) -> str:
    ratio = compare(s["rm"], s["coham"])
    rows = "".join(
        f"<tr><td>{html.escape(METRIC_LABELS[k])}</td><td>{s['rm'][k]:.2f}</td><td>{s['coham'][k]:.2f}</td>"
        f"<td>{'–' if ratio[k] is None else f'{ratio[k]:.2f}'}</td></tr>"
        for k in METRIC_KEYS
    )
    return (
        "<table><thead><tr><th>measure</th><th>Rocket Man</th><th>COHAM</th><th>COHAM / RM</th></tr>"
        f"</thead><tbody>{rows}</tbody></table>"
    )


def _onset_table(s: dict[str, dict[str, Any]]) -> str:
    head = (
        "<tr><th>t peak [s]</th><th>peak G</th><th>RM peak rate [deg/s]</th><th>COHAM peak rate [deg/s]</th>"
        "<th>ratio</th><th>RM peak |Ω·θ̇| [deg/s²]</th><th>COHAM peak |Ω·θ̇| [deg/s²]</th>"
        "<th>COHAM max |mismatch| [deg]</th></tr>"
    )
    rows = []
    for a, b in zip(s["rm"]["onsets"], s["coham"]["onsets"], strict=False):
        r = (
            b["peak_cabin_rate_deg_s"] / a["peak_cabin_rate_deg_s"]
            if a["peak_cabin_rate_deg_s"]
            else float("nan")
        )
        rows.append(
            f"<tr><td>{a['t_peak_s']:.1f}</td><td>{a['peak_g_sim_g']:.2f}</td><td>{a['peak_cabin_rate_deg_s']:.1f}</td>"
            f"<td>{b['peak_cabin_rate_deg_s']:.1f}</td><td>{r:.2f}</td><td>{a['peak_coriolis_deg_s2']:.1f}</td>"
            f"<td>{b['peak_coriolis_deg_s2']:.1f}</td><td>{b['max_abs_mismatch_deg']:.2f}</td></tr>"
        )
    return f"<table><thead>{head}</thead><tbody>{''.join(rows)}</tbody></table>"


def time_series(df: pd.DataFrame) -> go.Figure:
    k = _stride(len(df), MAX_POINTS)
    d = df.iloc[::k]
    rm, co = view(d, "rm"), view(d, "coham")
    fig = make_subplots(
        rows=5,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.03,
        subplot_titles=("G-levels", "Cabin pitch", "Mismatch", "Cabin pitch rate", "Ω·θ̇"),
    )
    t = d["t_s"]
    fig.add_trace(go.Scatter(x=t, y=d["nz_cg_g"], name="F-16 Nz [G]", line=dict(color="#999", width=1)), 1, 1)
    fig.add_trace(go.Scatter(x=t, y=co["g_act_g"], name="G_act [G]", line=dict(color=COLOR["rm"])), 1, 1)
    fig.add_trace(
        go.Scatter(x=t, y=co["g_lead_g"], name="G_lead [G]", line=dict(color="#e6ab02", width=1)), 1, 1
    )
    fig.add_trace(
        go.Scatter(x=t, y=co["g_max_filt_g"], name="G_max [G]", line=dict(color="black", width=1)), 1, 1
    )
    fig.add_trace(
        go.Scatter(x=t, y=rm["theta_true_deg"], name="θ_true [deg]", line=dict(color=COLOR["true"])), 2, 1
    )
    for f, v in (("rm", rm), ("coham", co)):
        fig.add_trace(
            go.Scatter(
                x=t,
                y=v["theta_cabin_deg"],
                name=f"{LABEL[f]} cabin [deg]",
                line=dict(color=COLOR[f], width=1.2),
            ),
            2,
            1,
        )
        fig.add_trace(
            go.Scatter(
                x=t,
                y=v["mismatch_deg"],
                name=f"{LABEL[f]} mismatch [deg]",
                line=dict(color=COLOR[f], width=1),
            ),
            3,
            1,
        )
        fig.add_trace(
            go.Scatter(
                x=t,
                y=v["cabin_rate_deg_s"],
                name=f"{LABEL[f]} rate [deg/s]",
                line=dict(color=COLOR[f], width=1),
            ),
            4,
            1,
        )
        fig.add_trace(
            go.Scatter(
                x=t,
                y=v["coriolis_deg_s2"],
                name=f"{LABEL[f]} Ω·θ̇ [deg/s²]",
                line=dict(color=COLOR[f], width=1),
            ),
            5,
            1,
        )
    for row, unit in enumerate(("[G]", "[deg]", "[deg]", "[deg/s]", "[deg/s²]"), start=1):
        fig.update_yaxes(title_text=unit, row=row, col=1)
    fig.update_xaxes(title_text="Time [s]", row=5, col=1)
    fig.update_layout(
        height=1100,
        margin=dict(l=60, r=20, t=40, b=40),
        legend=dict(orientation="h", y=-0.05),
        hovermode="x unified",
    )
    return fig


def _cabin_shapes(theta_deg: float, x0: float) -> tuple[list[float], list[float], list[float], list[float]]:
    """Outline of a cabin pitched by theta around (x0, 0), and a pilot (body line + head)."""
    th = math.radians(theta_deg)
    c, s = math.cos(th), math.sin(th)

    def rot(x, z):
        return x0 + c * x + s * z, -s * x + c * z

    box = [rot(x, z) for x, z in ((-0.6, -1.0), (0.6, -1.0), (0.6, 1.0), (-0.6, 1.0), (-0.6, -1.0))]
    body = [rot(0.0, -0.6), rot(0.0, 0.45)]
    return [p[0] for p in box], [p[1] for p in box], [p[0] for p in body], [p[1] for p in body]


def animation(df: pd.DataFrame) -> go.Figure:
    t = df["t_s"].to_numpy()
    rm, co = view(df, "rm"), view(df, "coham")
    omega = rm["omega_centrifuge_rad_s"].to_numpy()
    psi = np.concatenate(([0.0], np.cumsum(omega[1:] * np.diff(t))))
    idx = np.linspace(0, len(t) - 1, min(ANIMATION_FRAMES, len(t))).astype(int)
    radius = 1.0
    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.4, 0.6],
        subplot_titles=("Top view: arm", "Side view: cabins and GIA (RM left, COHAM right)"),
    )

    def traces(i: int) -> list[go.Scatter]:
        p = psi[i]
        out = [
            go.Scatter(
                x=[0, radius * math.cos(p)],
                y=[0, radius * math.sin(p)],
                mode="lines+markers",
                line=dict(color="black", width=4),
                marker=dict(size=[6, 16]),
                showlegend=False,
            )
        ]
        for f, v, x0 in (("rm", rm, -1.6), ("coham", co, 1.6)):
            bx, bz, px, pz = _cabin_shapes(float(v["theta_cabin_deg"].iloc[i]), x0)
            out.append(
                go.Scatter(
                    x=bx,
                    y=bz,
                    mode="lines",
                    fill="toself",
                    line=dict(color=COLOR[f]),
                    name=f"{LABEL[f]} cabin",
                    showlegend=False,
                    xaxis="x2",
                    yaxis="y2",
                )
            )
            out.append(
                go.Scatter(
                    x=[px[0], px[1]],
                    y=[pz[0], pz[1]],
                    mode="lines+markers",
                    line=dict(color="white", width=5),
                    marker=dict(size=[4, 14], color="white"),
                    showlegend=False,
                    xaxis="x2",
                    yaxis="y2",
                )
            )
            gt = math.radians(float(v["theta_true_deg"].iloc[i]))
            out.append(
                go.Scatter(
                    x=[x0, x0 + 1.4 * math.sin(gt)],
                    y=[0, 1.4 * math.cos(gt)],
                    mode="lines",
                    line=dict(color="#2ca02c", width=2, dash="dot"),
                    showlegend=False,
                    xaxis="x2",
                    yaxis="y2",
                )
            )
        return out

    for tr in traces(0):
        axes = {"xaxis": "x", "yaxis": "y"} if tr.xaxis is None else {}
        fig.add_trace(tr.update(**axes))

    def title(i: int) -> str:
        return (
            f"t = {t[i]:.1f} s   F-16 Nz {df['nz_cg_g'].iloc[i]:.1f} G   sim G {rm['g_sim_g'].iloc[i]:.2f}   "
            f"RM {rm['theta_cabin_deg'].iloc[i]:.1f}°   COHAM {co['theta_cabin_deg'].iloc[i]:.1f}°   "
            f"true {rm['theta_true_deg'].iloc[i]:.1f}°"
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
    fig.update_layout(
        height=520,
        margin=dict(l=40, r=20, t=80, b=40),
        xaxis=dict(range=[-1.3, 1.3], scaleanchor="y", title="x [arm radii]"),
        yaxis=dict(range=[-1.3, 1.3], title="y [arm radii]"),
        xaxis2=dict(range=[-3.2, 3.2], scaleanchor="y2", title="towards the arm's centre → [m, schematic]"),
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
        title_text=frames[0].layout.title.text if frames else "",
    )
    fig.add_annotation(
        text="dotted green: GIA direction (θ_true)",
        xref="paper",
        yref="paper",
        x=1.0,
        y=1.08,
        showarrow=False,
        font=dict(size=11),
    )
    return fig


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 1.5rem auto; max-width: 1200px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5rem 0 1.5rem; font-size: 0.9rem; }}
th, td {{ border-bottom: 1px solid #ddd; padding: 0.25rem 0.6rem; text-align: right; }}
th:first-child, td:first-child {{ text-align: left; }}
.note {{ color: #555; font-size: 0.9rem; }}
</style>
<script>{plotlyjs}</script></head>
<body>
<h1>{title}</h1>
<p class="note">{meta}</p>
<h2>Runs: how each was made</h2>
{provenance}
<h2>Summary: Rocket Man against COHAM</h2>
{summary}
<h2>Time series (drag to zoom; the axes are linked)</h2>
{series}
<h2>Per G onset</h2>
{onsets}
<h2>Arm and cabins</h2>
{anim}
<p class="note">Generated by coham {version}. Measures are computed from what the platform achieves.</p>
</body></html>
"""


def _provenance_table(runs) -> str:
    """One row per run: its file, filter, platform, input (and the first 12 hex digits of its
    sha256), scenario and seed, coham version and creation time, from its provenance."""
    head = ("run", "file", "filter", "platform", "input", "sha256", "scenario / seed", "coham", "created")
    rows = []
    for r in runs:
        m = r.meta or {}
        inp = m.get("input") or {}
        scen = m.get("scenario")
        rows.append(
            (
                r.label,
                Path(r.path).name if r.path and r.path != "run" else "-",
                r.filter,
                (m.get("platform") or {}).get("name") or "-",
                Path(inp["path"]).name if inp.get("path") else "-",
                (inp.get("sha256") or "-")[:12],
                f"{scen} / {m.get('seed')}" if scen else "-",
                f"{m.get('version', '-')} {(m.get('git_revision') or '')[:8]}".strip(),
                m.get("created_utc") or "-",
            )
        )
    cells = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>" for row in rows
    )
    return "<table><tr>" + "".join(f"<th>{h}</th>" for h in head) + f"</tr>{cells}</table>"


def report(run, output: str | Path, title: str | None = None) -> Path:
    """Write the self-contained HTML report of runs of one log (a ``coham simulate`` run, or
    ``coham cue`` outputs of Rocket Man and COHAM, ...); returns its path."""
    from coham import __version__

    df, runs = load_runs(run)
    s = {f: summarize(view(df, f)) for f in FILTERS}
    files = sorted({Path(r.path).name for r in runs if r.path and r.path != "run"})
    name = title or (f"coham report: {', '.join(files)}" if files else "coham report")
    peaks = g_peaks(df["nz_cg_g"].to_numpy())
    meta = (
        f"{len(df):,} samples over {df['t_s'].iloc[-1]:.0f} s; {len(peaks)} aircraft G peaks above 2 G "
        f"(highest {max(peaks, default=0):.1f} G)"
    )
    cfg = {"displaylogo": False, "responsive": True}
    page = PAGE.format(
        title=html.escape(name),
        meta=html.escape(meta),
        plotlyjs=get_plotlyjs(),
        summary=_summary_table(s),
        provenance=_provenance_table(runs),
        series=pio.to_html(time_series(df), include_plotlyjs=False, full_html=False, config=cfg),
        onsets=_onset_table(s),
        anim=pio.to_html(animation(df), include_plotlyjs=False, full_html=False, config=cfg, auto_play=False),
        version=__version__,
    )
    return write_text(page, output)
