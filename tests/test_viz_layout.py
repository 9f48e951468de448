"""The sweep's Pareto figure and the tilt-threshold figure: labels inside the axes and clear of
each other, only the fields a filter reads, and the project's palette and fonts."""

from __future__ import annotations

import numpy as np
import pandas as pd
from coham.sweep.pareto import pareto_figure
from coham.viz import style


def _crowded_sweep() -> pd.DataFrame:
    """Four filters' runs with fronts close together. Rocket Man's rows carry a value for COHAM's
    field too (as a sweep that filled every field would): it must not be named on its points."""
    rng = np.random.default_rng(2)
    rows = []
    for filt, n, shift in (
        ("rocketman", 4, 0.0),
        ("coham", 12, 0.4),
        ("coham-smooth", 8, 0.2),
        ("predictive", 16, 0.25),
    ):
        for i in range(n):
            caz = 3.0 + (i % 4)
            rows.append(
                {
                    "filter": filt,
                    "caz.half_width_deg": caz,
                    "coham.lp2_natural_freq_rad_s": 0.5 * (1 + i // 4),
                    "coham_smooth.soft_clamp_width_norm": 0.1 + 0.2 * (i % 2) if filt != "coham" else np.nan,
                    "predictive.horizon_s": 1.0 + (i // 8) if filt == "predictive" else np.nan,
                    "max_abs_mismatch_deg": caz + rng.normal(0, 0.05),
                    "peak_cabin_rate_deg_s": 30.0 / caz + shift + rng.normal(0, 0.05),
                }
            )
    return pd.DataFrame(rows)


def test_pareto_labels_lie_inside_the_axes_and_do_not_overlap(tmp_path):
    fig = pareto_figure(_crowded_sweep())
    fig.savefig(tmp_path / "p.png")  # the saved layout is the one the labels were placed on
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    inside = ax.get_window_extent(renderer)
    boxes = [t.get_window_extent(renderer) for t in ax.texts if t.get_text()]
    assert len(boxes) >= 6
    for b in boxes:
        assert b.x0 >= inside.x0 - 0.5 and b.x1 <= inside.x1 + 0.5, "label runs past the axes"
        assert b.y0 >= inside.y0 - 0.5 and b.y1 <= inside.y1 + 0.5, "label runs past the axes"
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not (a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1), "labels overprint"


def test_pareto_labels_name_only_the_fields_the_filter_reads():
    fig = pareto_figure(_crowded_sweep())
    rm = style.color("rocketman").lower()
    texts = [t for t in fig.axes[0].texts]
    keyed = [t.get_text() for lg in fig.legends for t in lg.get_texts()]
    rm_labels = [t.get_text() for t in texts if str(t.get_color()).lower() == rm]
    assert rm_labels and all("lp2" not in t and "horizon" not in t for t in rm_labels), rm_labels
    for t in texts + []:
        if "horizon_s" in t.get_text():
            assert str(t.get_color()).lower() == style.color("predictive").lower()
    assert all("lp2" not in k for k in keyed if "horizon" in k)


def test_threshold_figure_in_the_project_palette_and_sans_serif(tmp_path):
    import matplotlib
    from coham.experiment import tilt, tilt_report
    from coham.viz.canvas import new_figure

    rng = np.random.default_rng(3)
    subjects = {
        f"S{i + 1}": {
            (ax, c, g): rng.normal(5.0 - 1.5 * (g - 1), 1.0)
            for ax in ("pitch", "roll")
            for c, g in (("static", 1.0), ("centrifuge", 1.4))
        }
        for i in range(5)
    }
    df = tilt.simulate_trials(rng, subjects, trials_per_cell=8, direction_error=0.05)
    fits = tilt.subject_thresholds(df, "median")
    pops = tilt.population_thresholds(fits, 50)
    result = {
        "thresholds": [
            {
                "method": "median",
                "axis": p.axis,
                "g_level_g": p.g_level_g,
                "condition": p.condition,
                "threshold_deg": p.threshold_deg,
                "ci_low_deg": p.ci_low_deg,
                "ci_high_deg": p.ci_high_deg,
            }
            for p in pops
        ],
        "settings": {"ci_level": 0.95},
    }
    with matplotlib.rc_context(style.RC_PARAMS):
        fig = new_figure(11, 4.4)
        tilt_report._draw_thresholds(fig, df, result)
    allowed = {c.lower() for c in style.CATEGORICAL}
    for ax in fig.axes:
        for coll in ax.collections:
            for c in coll.get_facecolors().tolist() + coll.get_edgecolors().tolist():
                if c[3] > 0:
                    assert matplotlib.colors.to_hex(c).lower() in allowed
        legend = ax.get_legend()
        assert legend is not None
        for t in legend.get_texts():
            assert "serif" not in t.get_fontname().lower() or "sans" in t.get_fontname().lower()
            assert t.get_fontfamily()[0] == "sans-serif"
    out = tilt_report.figure(df, result, tmp_path / "thr.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
