"""Figures, rating charts and the HTML report; the report checked in headless Chromium."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import coham
import matplotlib.image as mpimg
import numpy as np
import pandas as pd
import pytest
from coham import provenance
from coham.cli import app
from coham.errors import InputError
from coham.io import read_meta, write_table
from coham.sim import load_scenario, simulate
from coham.viz import style
from coham.viz.decimate import minmax_indices
from coham.viz.figures import FIGURES, SVG_MAX_BYTES, TH_TRUE, lead_lag_paths
from coham.viz.html import MAX_POINTS, experiment_report, report_html, time_series
from coham.viz.ratings import RATING_FIGURES
from coham.viz.runs import as_runs, choose_onset, group_logs
from matplotlib.figure import Figure
from plotly.offline import get_plotlyjs
from typer.testing import CliRunner

pytestmark = pytest.mark.jsbsim


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A short simulate run with three filters (Rocket Man, COHAM, COHAM-smooth)."""
    path = tmp_path_factory.mktemp("run") / "pulls.parquet"
    df, _ = simulate(load_scenario("pulls"), filters=("rocketman", "coham", "coham-smooth"))
    write_table(
        df, path, provenance.make("simulate", "desdemona", None, None, 120.0, scenario="pulls", seed=None)
    )
    return path


def _cue_files(log: pd.DataFrame, folder: Path, filters: tuple[str, ...]) -> list[Path]:
    """Cue outputs of a log written with their provenance (input file and its sha256)."""
    folder.mkdir(parents=True, exist_ok=True)
    log_path = folder / "log.csv"
    log.to_csv(log_path, index=False)
    out = []
    for f in filters:
        path = folder / f"{f}.parquet"
        meta = provenance.make(
            f, "desdemona", coham.default_config("desdemona", f).to_dict(), log_path, 100.0
        )
        write_table(coham.cue(log, filter=f, platform="desdemona"), path, meta)
        out.append(path)
    return out


def _pull(t_end_s: float, peak_g: float, start_s: float) -> pd.DataFrame:
    t = np.arange(0, t_end_s, 0.01)
    ramp = np.clip((t - start_s) / 1.5, 0, 1) * np.clip((start_s + 6 - t) / 1.5, 0, 1)
    return pd.DataFrame({"t_s": t, "nz_g": 1.0 + (peak_g - 1.0) * ramp, "stick_pitch_lbf": 20.0 * ramp})


@pytest.fixture(scope="module")
def other_flight(tmp_path_factory):
    """Rocket Man and COHAM cue outputs of another log (a second flight to compare)."""
    return _cue_files(_pull(20.0, 6.0, 4.0), tmp_path_factory.mktemp("other"), ("rocketman", "coham"))


@pytest.fixture(scope="module")
def several(run, other_flight, tmp_path_factory):
    """A simulate run, a predictive cue output of its log, and another flight's two runs."""
    df = pd.read_parquet(run)
    log = pd.DataFrame({"t_s": df.t_s, "nz_g": df.nz_pilot_g, "stick_pitch_lbf": df.stick_pitch_lbf})
    extra = _cue_files(log, tmp_path_factory.mktemp("same"), ("predictive",))
    return [run, *extra, *other_flight]


#: Axis labels that are counts, not quantities (no unit to show).
UNITLESS_LABELS: set[str] = set()


def _check_units(name: str, fig: Figure) -> None:
    labels = [
        lab
        for ax in fig.axes
        for lab in (ax.get_xlabel(), ax.get_ylabel())
        if lab and ax.get_visible() and ax.axison
    ]
    assert labels, f"{name}: no axis labels"
    for lab in labels:
        assert lab in UNITLESS_LABELS or re.search(r"\[[^\]]+\]", lab), f"{name}: axis {lab!r} has no unit"


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _check_no_collisions(name: str, fig: Figure) -> None:
    """No two tick labels of an axis overlap, and no axis label overlaps a tick label of
    another axes (what made the old G-peaks figure unreadable)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        if not (ax.get_visible() and ax.axison):
            continue
        for ticks in (ax.get_xticklabels(), ax.get_yticklabels()):
            boxes = [t.get_window_extent(renderer) for t in ticks if t.get_visible() and t.get_text()]
            for i, a in enumerate(boxes):
                for b in boxes[i + 1 :]:
                    assert not _overlap(a, b), f"{name}: tick labels collide"
        titles = [t.get_window_extent(renderer) for t in (ax.title,) if t.get_text()]
        for other in fig.axes:
            if other is ax or not other.get_visible():
                continue
            for t in other.get_xticklabels() + [other.xaxis.label]:
                if t.get_text():
                    for box in titles:
                        assert not _overlap(box, t.get_window_extent(renderer)), f"{name}: title hits a label"


def _not_blank(name: str, fig: Figure) -> None:
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0
    assert img.std() > 0.05, f"{name} looks blank"


def test_every_figure_written_as_png_and_svg(run, tmp_path):
    paths = coham.figures(run, tmp_path)  # the entry point `make demo` and older scripts use
    assert {p.name for p in paths} == {f"{n}.{e}" for n in FIGURES for e in ("png", "svg")}
    for name in FIGURES:
        img = mpimg.imread(tmp_path / f"{name}.png")
        assert img.shape[0] > 300 and img.std() > 0.05, f"{name} looks blank"
        assert (tmp_path / f"{name}.svg").read_text().lstrip().startswith(("<?xml", "<svg"))


@pytest.mark.parametrize("which", ["one", "several"])
def test_every_figure_returns_a_figure_with_units_and_no_collisions(which, run, several):
    runs = as_runs(run if which == "one" else several)
    for name, make in FIGURES.items():
        fig = make(runs)
        assert isinstance(fig, Figure), name
        _check_units(name, fig)
        _check_no_collisions(name, fig)
        _not_blank(name, fig)


def test_figures_of_several_flights_compare_them(several):
    runs = as_runs(several)
    assert len(group_logs(runs)) == 2
    legend = [t.get_text() for t in FIGURES["g_peaks"](runs).legends[0].get_texts()]
    assert sum("aircraft:" in t for t in legend) == 2, legend  # one box per flight, per peak
    boxes = FIGURES["rotation_boxplots"](runs)
    names = [t.get_text() for t in boxes.axes[0].get_yticklabels()]
    assert len(names) == len(runs) and not any(n.isdigit() for n in names), "boxes named, not numbered"


def test_one_flight_g_peaks_are_per_peak_not_per_sample(run):
    fig = FIGURES["g_peaks"](run)
    scatter = fig.axes[0].collections[0]
    df = pd.read_parquet(run)
    assert len(scatter.get_offsets()) == len(coham.metrics.g_peaks(df.nz_cg_g.to_numpy()))


def test_a_filter_has_one_colour_in_figures_and_report(run):
    fig = FIGURES["theta_traces"](run)
    drawn = {line.get_label(): line.get_color() for line in fig.axes[0].get_lines()}
    assert drawn["Rocket Man (filter off)"].lower() == style.color("rocketman").lower()
    assert drawn["COHAM"].lower() == style.color("coham").lower()
    assert drawn[TH_TRUE].lower() == style.SIGNAL_COLOR["theta_true"].lower() != style.color("rocketman")
    traces = {t.meta[1]: t.line.color for t in time_series(run).data if t.meta and t.meta[0] == "coham"}
    assert traces["theta_cabin_deg"] == style.color("coham")


def test_onset_choice(run):
    r = as_runs(run)[0]
    t, g = r.data.t_s.to_numpy(), r.data.g_sim_g.to_numpy()
    default = choose_onset(r)
    onsets = coham.metrics.find_onsets(t, g)
    assert g[default.peak] == max(g[pk] for _, _, pk in onsets), "default: the highest peak, not the first"
    assert choose_onset(r, onset=1).number == 1
    w = choose_onset(r, t0_s=5.0, t1_s=15.0)
    assert w.number == 0 and 5.0 <= w.t0_s < w.t1_s <= 15.0
    with pytest.raises(InputError, match="--onset"):
        choose_onset(r, onset=len(onsets) + 1)


def test_lead_lag_and_ttpf_start_on_the_nominal_and_flatten_the_peak():
    t = np.arange(0, 12, 0.01)
    nominal = 44.4 + 23.0 * np.clip((t - 4.0) / 1.2, 0, 1)
    paths = lead_lag_paths(t, nominal, 5.0)
    peak = {k: np.abs(np.gradient(p, 0.01)).max() for k, p in paths.items()}
    for key, p in paths.items():
        assert p[0] == nominal[0] and p[-1] == nominal[-1], key
        assert np.abs(p - nominal).max() <= 5.0 + 1e-9, key
    assert peak["ttpf"] <= min(peak["lead"], peak["lag"]) and max(peak["lead"], peak["lag"]) < peak["nominal"]
    assert peak["ttpf"] < 0.8 * peak["nominal"]


def test_minmax_decimation_keeps_every_extremum():
    rng = np.random.default_rng(1)
    y = rng.normal(size=100_003)
    y[54_321] = 37.8
    i = minmax_indices(y, 4000)
    assert i.size <= 4002 and i[0] == 0 and i[-1] == y.size - 1 and np.all(np.diff(i) > 0)
    assert y[i].max() == y.max() and y[i].min() == y.min()
    assert minmax_indices(y[:100], 4000).size == 100


def test_report_traces_keep_the_data_peaks_exactly(several):
    runs = {r.label: r for r in as_runs(several)}
    fig = time_series(list(runs.values()))
    checked = 0
    for tr in fig.data:
        label, col = tr.meta
        if col not in runs[label].data:
            continue  # the flight's derived traces (±CAZ, aircraft Nz)
        data = runs[label].data[col].to_numpy(float)
        y = np.asarray(tr.y, dtype=float)
        assert y.size <= MAX_POINTS + 2
        assert y.max() == data.max() and y.min() == data.min(), f"{label} {col}"
        checked += 1
    assert checked >= 20
    groups = {tr.legendgroup for tr in fig.data}
    assert set(runs) <= groups, "one legend group per run, every filter present"


def test_report_names_provenance_and_is_self_contained(several, tmp_path):
    page = report_html(several)
    for path in several:
        meta = read_meta(path)
        assert provenance.sha256_file(path)[:12] in page, "the run file's own sha256"
        if meta.get("input"):
            assert meta["input"]["sha256"][:12] in page, "the input's sha256"
    assert "pulls / seed none" in page and "desdemona" in page
    for label in ("rocketman", "coham", "coham-smooth", "predictive"):
        assert f"<th>{label}</th>" in page or f">{label}<" in page
    assert not re.search(r"<script[^>]+src=", page), "no external scripts"
    assert not re.search(r"<link[^>]+href=", page), "no external stylesheets"
    assert page.count(get_plotlyjs()[:300]) == 1, "plotly.js inlined once"
    assert page.count("Plotly.newPlot") >= 2
    assert "No perception" not in page and "no perception model output" in page
    cdn = report_html(several[0], plotly="cdn")
    assert re.search(r'<script src="https://cdn\.plot\.ly/plotly-[\d.]+\.min\.js"', cdn)
    assert len(cdn) < len(page) / 2


def test_report_draws_a_perception_panel_when_the_runs_have_one(run):
    df = pd.read_parquet(run)
    df["coham_perceived_pitch_deg"] = df["coham_theta_cabin_deg"] * 0.5
    fig = time_series(df)
    perceived = [tr for tr in fig.data if tr.meta and tr.meta[1] == "perceived_pitch_deg"]
    assert (
        len(perceived) == 1 and np.asarray(perceived[0].y).max() == (df["coham_theta_cabin_deg"] * 0.5).max()
    )


def test_rating_charts_from_the_paper_dataset():
    for name, make in RATING_FIGURES.items():
        fig = make("paper")
        assert isinstance(fig, Figure), name
        _check_units(name, fig)
        _not_blank(name, fig)


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail(
        "headless Chromium is needed for this test: `apt-get install chromium` (make test does it as root)"
    )


def load_in_chromium(
    url: str, profile, screenshot=None, width_px: int = 1300, height_px: int = 2400
) -> list[str]:
    """Console messages of a page loaded in headless Chromium (and optionally a screenshot)."""
    cmd = [
        chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--enable-logging=stderr",
        "--v=0",
        f"--window-size={width_px},{height_px}",
        "--virtual-time-budget=8000",
    ]
    cmd += [f"--screenshot={screenshot}"] if screenshot else ["--dump-dom"]
    # Chromium's singleton socket lives in $TMPDIR, and a Unix socket's path has at most 107
    # bytes: under a long TMPDIR (a CI runner's) Chromium cannot start. It gets a short one.
    short = tempfile.mkdtemp(prefix="chr", dir="/tmp" if os.path.isdir("/tmp") else None)
    try:
        env = {**os.environ, "TMPDIR": short}
        proc = subprocess.run([*cmd, url], capture_output=True, text=True, timeout=120, env=env)
    finally:
        shutil.rmtree(short, ignore_errors=True)
    assert proc.returncode == 0, f"Chromium failed ({proc.returncode}): {proc.stderr[-2000:]}"
    # The page's own console, not Chromium's internal pages (chrome://...: offline, they log
    # "Slow network is detected" about their own fonts).
    return [
        line for line in proc.stderr.splitlines() if ":CONSOLE" in line and "source: chrome://" not in line
    ]


def test_console_check_catches_errors(tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>notDefined();</script></body></html>")
    assert any("notDefined" in m for m in load_in_chromium(bad.as_uri(), tmp_path / "p0"))


def _pixels_of(img: np.ndarray, hex_colour: str, tol: float = 0.06) -> np.ndarray:
    rgb = [int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5)]
    return np.all([np.abs(img[..., k] - rgb[k]) < tol for k in range(3)], axis=0)


def test_report_loads_in_chromium_and_its_panels_are_drawn(several, tmp_path):
    out = coham.report(several, tmp_path / "r.html")
    shot = tmp_path / "shot.png"
    messages = load_in_chromium(out.as_uri(), tmp_path / "p1", screenshot=shot, width_px=900)
    assert messages == [], messages
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[0] >= 2000
    for f in ("rocketman", "coham"):
        assert _pixels_of(img, style.color(f)).sum() > 300, f"{f}'s traces drawn"
    # Each time-series panel has drawn lines: the rows of the screenshot below the tables hold
    # coloured (non-grey) pixels in several separate bands.
    coloured = (img.max(axis=2) - img.min(axis=2)) > 0.25
    rows = np.flatnonzero(coloured.sum(axis=1) > 20)
    assert rows.size and np.count_nonzero(np.diff(rows) > 15) >= 3, "several panels drawn"
    # At 900 px the content keeps a margin: nothing but the page's white in the outer 10 px.
    assert np.all(img[:, :10] > 0.97) and np.all(img[:, -25:-15] > 0.97)


def test_experiment_report_of_the_paper_dataset(tmp_path):
    out = experiment_report("paper", tmp_path / "e.html")
    page = out.read_text()
    for title in ("MISC", "Accumulated Well-being Scores", "Preference-Based", "ALAC"):
        assert title in page
    assert page.count("<svg") == len(RATING_FIGURES) and "<script" not in page


def test_cli_figures_report_and_errors(run, other_flight, tmp_path, pull_log):
    cli = CliRunner()
    r = cli.invoke(app, ["figures", str(run), "-o", str(tmp_path / "f")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "f" / "theta_traces.png").exists()
    r = cli.invoke(
        app,
        [
            "figures",
            str(run),
            *map(str, other_flight),
            "-o",
            str(tmp_path / "p"),
            "--format",
            "pdf",
            "--onset",
            "1",
        ],
    )
    assert r.exit_code == 0, r.output
    assert {p.suffix for p in (tmp_path / "p").iterdir() if not p.name.startswith(".")} == {".pdf"}
    r = cli.invoke(app, ["figures", "--dataset", "paper", "-o", str(tmp_path / "e"), "--format", "svg"])
    assert r.exit_code == 0 and (tmp_path / "e" / "ratings_misc.svg").exists(), r.output
    r = cli.invoke(app, ["figures", str(run), "-o", str(tmp_path / "x"), "--onset", "99"])
    assert r.exit_code == 2 and "--onset" in r.output
    r = cli.invoke(app, ["report", str(run), "-o", str(tmp_path / "r.html")])
    assert r.exit_code == 0 and "works offline" in r.output
    r = cli.invoke(app, ["report", "--dataset", "paper", "-o", str(tmp_path / "e.html")])
    assert r.exit_code == 0 and "MISC" in (tmp_path / "e.html").read_text()
    not_a_run = tmp_path / "log.csv"
    pull_log.to_csv(not_a_run, index=False)
    r = cli.invoke(app, ["report", str(not_a_run), "-o", str(tmp_path / "x.html")])
    assert r.exit_code == 2 and "coham simulate" in r.output
    with pytest.raises(InputError):
        coham.figures(not_a_run, tmp_path / "g")


# -- the reviewer's defects (issue 24, item 4) ----------------------------------------------------


def _panel_check(page: str) -> str:
    """``page`` with a script that records, once loaded, whether plotly loaded and each plot's
    size and drawn panels into the body's ``data-check`` attribute (read from --dump-dom)."""
    script = (
        "<script>window.addEventListener('load', function () { setTimeout(function () {"
        "var plots = Array.prototype.slice.call(document.querySelectorAll('.js-plotly-plot'));"
        "var r = {plotly: typeof window.Plotly !== 'undefined', plots: plots.map(function (p) {"
        "var b = p.getBoundingClientRect();"
        "var panels = Array.prototype.slice.call(p.querySelectorAll('.draglayer .nsewdrag'));"
        "return {w: b.width, h: b.height, panels: panels.map(function (g) {"
        "var q = g.getBoundingClientRect(); return [q.left, q.top + window.scrollY, q.width, q.height]; }),"
        "traces: p.querySelectorAll('.scatterlayer .trace').length}; }),"
        "missing: getComputedStyle(document.getElementById('plotly-missing')).display};"
        "document.body.setAttribute('data-check', JSON.stringify(r)); }, 500); });</script>"
    )
    return page.replace("</body>", script + "</body>")


def _dom_check(path: Path, profile) -> dict:
    import html as html_mod
    import json

    cmd = [
        chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        f"--user-data-dir={profile}",
        "--window-size=1300,2400",
        "--virtual-time-budget=10000",
        "--dump-dom",
        path.as_uri(),
    ]
    short = tempfile.mkdtemp(prefix="chr", dir="/tmp" if os.path.isdir("/tmp") else None)
    try:
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=120, env={**os.environ, "TMPDIR": short}
        )
    finally:
        shutil.rmtree(short, ignore_errors=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    m = re.search(r'data-check="([^"]*)"', proc.stdout)
    assert m, "the page's check did not run"
    return json.loads(html_mod.unescape(m.group(1)))


def test_report_in_chromium_loads_plotly_and_every_panel_has_a_size(several, tmp_path):
    page = tmp_path / "r.html"
    page.write_text(_panel_check(report_html(several)))
    got = _dom_check(page, tmp_path / "p2")
    assert got["plotly"] is True and got["missing"] == "none"
    assert len(got["plots"]) == 2, "the time series and the animation"
    for plot in got["plots"]:
        assert plot["w"] > 300 and plot["h"] > 300 and plot["traces"] > 0, plot
        assert plot["panels"] and all(w > 50 and h > 50 for _, _, w, h in plot["panels"]), plot
    assert len(got["plots"][0]["panels"]) == 5, "the five time-series panels"
    # A screenshot of the whole page, cut into the panels: each has drawn (coloured or dark) lines.
    bottom = max(y + h for plot in got["plots"] for _, y, _, h in plot["panels"])
    shot = tmp_path / "page.png"
    cmd_messages = load_in_chromium(
        page.as_uri(), tmp_path / "p4", screenshot=shot, height_px=int(bottom) + 200
    )
    assert cmd_messages == [], cmd_messages
    img = mpimg.imread(shot)[..., :3]
    for k, (x, y, w, h) in enumerate(got["plots"][0]["panels"]):
        crop = img[int(y) + 2 : int(y + h) - 2, int(x) + 2 : int(x + w) - 2]
        plotly_bg = np.all(np.abs(crop - np.array([229, 236, 246]) / 255) < 0.03, axis=2)
        white = crop.min(axis=2) > 0.95
        drawn = ~(plotly_bg | white)
        assert drawn.mean() > 0.01, f"time-series panel {k + 1} is empty"


def test_report_says_so_when_plotly_does_not_load(several, tmp_path):
    page = report_html(several[0], plotly="cdn")
    # A CDN that cannot be reached (offline), made deterministic: a file that does not exist.
    page = re.sub(r'src="https://cdn\.plot\.ly/[^"]+"', f'src="{(tmp_path / "nope.js").as_uri()}"', page)
    path = tmp_path / "cdn.html"
    path.write_text(_panel_check(page))
    got = _dom_check(path, tmp_path / "p3")
    assert got["plotly"] is False and got["missing"] == "block", "a visible message, not a blank page"
    assert 'id="plotly-missing"' in page and "--plotly inline" in page


def test_report_has_the_caz_band_and_one_g_lead_per_log(several):
    runs = as_runs(several)
    fig = time_series(runs)
    logs = group_logs(runs)
    metas = [tr.meta for tr in fig.data if tr.meta]
    bands = [tr for tr in fig.data if tr.meta and tr.meta[1] == "caz_band"]
    assert len(bands) == len(logs) and all(b.fill == "tonexty" for b in bands)
    assert all(b.yaxis == "y2" for b in bands), "the band is on the cabin panel"
    assert sum(m[1] == "g_lead_g" for m in metas) == len(logs), "G_lead drawn once per log"
    # θ_true is drawn after (over) every cabin trace of the panel.
    order = [tr.meta[1] for tr in fig.data if tr.meta and tr.yaxis == "y2"]
    last_cabin = max(i for i, c in enumerate(order) if c == "theta_cabin_deg")
    assert all(i > last_cabin for i, c in enumerate(order) if c == "theta_true_deg")


def test_report_perception_panels_split_by_unit_with_readable_names(run):
    df = pd.read_parquet(run)
    df["coham_perceived_pitch_deg"] = df["coham_theta_cabin_deg"] * 0.5
    df["coham_perceived_omega_y_rad_s"] = np.radians(df["coham_cabin_rate_deg_s"])
    fig = time_series(df)
    traces = {tr.meta[1]: tr for tr in fig.data if tr.meta and "perceived" in tr.meta[1]}
    angle, rate = traces["perceived_pitch_deg"], traces["perceived_omega_y_rad_s in deg/s"]
    assert angle.yaxis != rate.yaxis, "deg and deg/s on separate axes"
    assert "_" not in angle.name and "_" not in rate.name and rate.name.endswith("[deg/s]")
    assert np.isclose(np.asarray(rate.y).max(), df["coham_cabin_rate_deg_s"].max())
    titles = [fig.layout[f"yaxis{i}"].title.text for i in range(1, 8)]
    assert titles[-2:] == ["[deg]", "[deg/s]"] and "[as recorded]" not in titles


def test_report_summary_has_onsets_ratios_gap_closed_and_no_developer_note(several):
    import dataclasses

    runs = as_runs(several)
    pred = next(r for r in runs if r.filter == "predictive")
    bound = dataclasses.replace(pred, label="bound-peak-rate", filter="bound-peak-rate", meta={})
    page = report_html([*runs, bound])
    summary = page[page.index("<h2>Summary</h2>") : page.index("<h2>Time series")]
    assert "G onsets [count]" in summary
    assert "per onset, median ratio to Rocket Man" in summary
    assert "gap closed towards the bound" in summary and "gap closed per onset" in summary
    assert "gap closed" not in report_html(runs), "no bound, no gap closed"
    headings = re.findall(r"<h2>(.*?)</h2>", page)
    assert "Time series" in headings and not any("(" in h for h in headings), headings


def test_report_tables_fit_or_scroll_inside_their_box(several):
    page = report_html(several)
    tables = page.count("<table")
    assert page.count('<div class="scroll"><table') == tables, "every table in a scrolling box"
    assert ".scroll { overflow-x: auto; max-width: 100%" in page
    assert '<th class="run" colspan="3">' in page, "onset table: a row of runs over the measures"


@pytest.fixture(scope="module")
def noisy_runs(tmp_path_factory):
    """Rocket Man, COHAM and COHAM-smooth cue outputs of a long noisy 200 Hz log (a facility's:
    what made 2.4 MB SVGs of solid blocks)."""
    rng = np.random.default_rng(5)
    t = np.arange(0, 400, 0.005)
    pulls = sum(
        (peak - 1.0) * np.clip((t - t0) / 1.5, 0, 1) * np.clip((t0 + 6 - t) / 1.5, 0, 1)
        for t0, peak in ((30, 5.0), (90, 7.0), (170, 4.0), (260, 6.0), (330, 3.0))
    )
    log = pd.DataFrame(
        {
            "t_s": t,
            "nz_g": 1.0 + pulls + rng.normal(0, 0.05, t.size),
            "stick_pitch_lbf": 20.0 * pulls / 6 + rng.normal(0, 0.5, t.size),
        }
    )
    return _cue_files(log, tmp_path_factory.mktemp("noisy"), ("rocketman", "coham", "coham-smooth"))


def test_every_svg_the_figures_command_writes_is_under_500_kb(noisy_runs, tmp_path):
    r = CliRunner().invoke(app, ["figures", *map(str, noisy_runs), "-o", str(tmp_path), "--format", "svg"])
    assert r.exit_code == 0, r.output
    svgs = sorted(tmp_path.glob("*.svg"))
    assert len(svgs) == len(FIGURES)
    sizes = {p.name: p.stat().st_size for p in svgs}
    assert max(sizes.values()) < SVG_MAX_BYTES == 500_000, sizes


def test_dense_overlays_are_drawn_as_envelopes_and_g_axes_fit_the_data(noisy_runs, run):
    fig = FIGURES["pitch_rate"](noisy_runs)
    lines = fig.axes[0].get_lines()
    assert lines and all(len(line.get_xdata()) <= 2000 for line in lines), "decimated, not 80 000 points"
    assert any(c.get_rasterized() for c in fig.axes[0].collections), "the envelope band is rasterised"
    g = FIGURES["g_peaks"](run)
    peaks = coham.metrics.g_peaks(pd.read_parquet(run).nz_cg_g.to_numpy())
    lo, hi = g.axes[0].get_ylim()
    assert hi < max(peaks) + 1.0 and lo > 1.0, (lo, hi)


def test_figure_labels_use_subscripts_and_legends_sit_beside_the_data(run):
    fig = FIGURES["g_coordination"](run)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        assert legend.get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1 - 1
        assert "_" not in ax.get_ylabel() or "$" in ax.get_ylabel()
    for name, make in FIGURES.items():
        f = make(run)
        texts = [ax.get_ylabel() for ax in f.axes] + [
            t.get_text() for lg in f.legends for t in lg.get_texts()
        ]
        texts += [t.get_text() for ax in f.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
        bad = [t for t in texts if re.search(r"(θ|G|U|α)_[a-zA-Z]", t) and "$" not in t]
        assert not bad, f"{name}: underscores for subscripts: {bad}"


def test_lead_lag_acceleration_has_no_spike_at_the_window_edge(run):
    fig = FIGURES["lead_lag"](run)
    acc = fig.axes[2].get_lines()
    for line in acc:
        y = np.abs(np.asarray(line.get_ydata(), float))
        if y.size > 20:
            assert y[:3].max() <= max(1.0, 0.2 * y.max()), "the first samples are not a spike"


def test_round_ticks_are_integers():
    fig = RATING_FIGURES["ratings_misc"]("paper")
    fig.canvas.draw()
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        lo, hi = ax.get_xlim()
        ticks = [x for x in ax.get_xticks() if lo <= x <= hi]
        assert ticks and all(float(x).is_integer() for x in ticks), ticks


def test_every_figure_draws_in_the_project_palette(run):
    allowed = {
        c.lower() for c in (*style.FILTER_COLOR.values(), *style.SIGNAL_COLOR.values(), *style.CATEGORICAL)
    }
    import matplotlib.colors as mcolors

    for name, make in FIGURES.items():
        for ax in make(run).axes:
            for line in ax.get_lines():
                c = mcolors.to_hex(line.get_color()).lower()
                grey = len({c[1:3], c[3:5], c[5:7]}) == 1
                assert c in allowed or grey, f"{name}: {c} is not in the palette"
