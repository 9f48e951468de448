"""Figures and the HTML report, the report checked in headless Chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import coham
import matplotlib.image as mpimg
import numpy as np
import pytest
from coham.cli import app
from coham.errors import InputError
from coham.sim import load_scenario, simulate
from coham.viz.figures import FIGURES
from typer.testing import CliRunner

pytestmark = pytest.mark.jsbsim


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("run") / "pulls.parquet"
    df, _ = simulate(load_scenario("pulls"))
    df.to_parquet(path)
    return path


#: Axis labels that are counts, not quantities (no unit to show).
UNITLESS_LABELS = {"Samples"}


def test_every_figure_as_png_and_svg(run, tmp_path, monkeypatch):
    import matplotlib.figure

    saved = []
    original = matplotlib.figure.Figure.savefig

    def keep(fig, fname, *a, **k):
        saved.append((Path(fname).name.lstrip(".").split(".")[0], fig))  # temp names: .NAME.xyz.png.tmp
        return original(fig, fname, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    paths = coham.figures(run, tmp_path)
    assert {p.name for p in paths} == {f"{n}.{e}" for n in FIGURES for e in ("png", "svg")}
    for name in FIGURES:
        img = mpimg.imread(tmp_path / f"{name}.png")
        assert img.shape[0] > 300 and img.std() > 0.05, f"{name} looks blank"
        assert (tmp_path / f"{name}.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    assert {n for n, _ in saved} == set(FIGURES)
    for name, fig in saved:
        labels = [
            lab
            for ax in fig.axes
            for lab in (ax.get_xlabel(), ax.get_ylabel())
            if lab and ax.get_visible() and ax.axison
        ]
        assert labels, f"{name}: no axis labels"
        for lab in labels:
            assert lab in UNITLESS_LABELS or re.search(r"\[[^\]]+\]", lab), (
                f"{name}: axis {lab!r} has no unit"
            )


def test_report_is_self_contained(run, tmp_path):
    out = coham.report(run, tmp_path / "r.html")
    text = out.read_text()
    assert "Plotly" in text and "Rocket Man" in text and "Per G onset" in text
    assert not re.search(r"<script[^>]+src=", text), "no external scripts"
    assert not re.search(r"<link[^>]+href=", text), "no external stylesheets"
    assert text.count("Plotly.newPlot") >= 2


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail(
        "headless Chromium is needed for this test: `apt-get install chromium` (make test does it as root)"
    )


def load_in_chromium(url: str, profile, screenshot=None) -> list[str]:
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
        "--window-size=1300,2400",
        "--virtual-time-budget=8000",
    ]
    cmd += [f"--screenshot={screenshot}"] if screenshot else ["--dump-dom"]
    proc = subprocess.run([*cmd, url], capture_output=True, text=True, timeout=120)
    return [line for line in proc.stderr.splitlines() if ":CONSOLE" in line]


def test_console_check_catches_errors(tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>notDefined();</script></body></html>")
    assert any("notDefined" in m for m in load_in_chromium(bad.as_uri(), tmp_path / "p0"))


def test_report_loads_in_chromium_without_console_errors(run, tmp_path):
    out = coham.report(run, tmp_path / "r.html")
    shot = tmp_path / "shot.png"
    messages = load_in_chromium(out.as_uri(), tmp_path / "p1", screenshot=shot)
    assert messages == [], messages
    img = mpimg.imread(shot)
    assert img.shape[0] >= 2000
    # The COHAM traces are drawn in red (#d62728): the screenshot must show them.
    red = (np.abs(img[..., 0] - 0xD6 / 255) < 0.06) & (np.abs(img[..., 1] - 0x27 / 255) < 0.06)
    assert red.sum() > 500, "plots rendered"


def test_cli_figures_report_and_errors(run, tmp_path, pull_log):
    r = CliRunner().invoke(app, ["figures", str(run), "-o", str(tmp_path / "f")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "f" / "theta_traces.png").exists()
    r = CliRunner().invoke(app, ["report", str(run), "-o", str(tmp_path / "r.html")])
    assert r.exit_code == 0 and "works offline" in r.output
    not_a_run = tmp_path / "log.csv"
    pull_log.to_csv(not_a_run, index=False)
    r = CliRunner().invoke(app, ["report", str(not_a_run), "-o", str(tmp_path / "x.html")])
    assert r.exit_code == 2 and "coham simulate" in r.output
    with pytest.raises(InputError):
        coham.figures(not_a_run, tmp_path / "g")
