"""README claims that needed a test of their own. The map of every claim of README.md and
BENCHMARKS.md to the test or benchmark line that checks it is docs/claims.md."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import ROOT

#: The bands the README states under the demo's table: a ratio within 0.05 of the one printed,
#: a value within 5 % of it (or 0.05 of a value near zero).
RATIO_BAND, VALUE_REL, VALUE_ABS = 0.05, 0.05, 0.05


def _readme_demo_block() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = text.split("prints (abridged):", 1)[1].split("```text", 1)[1].split("```", 1)[0]
    return block.strip("\n").splitlines()


def _readme_tables(lines: list[str]) -> dict[str, list[list[str]]]:
    """The README's abridged tables: title -> rows of cells (label first), split where two or more
    spaces separate them; '...' lines are the abridgement."""
    tables: dict[str, list[list[str]]] = {}
    current = None
    for line in lines:
        if line.startswith(("Rocket Man vs COHAM", "every filter and the bound")):
            current = tables.setdefault(line.split(",")[0].split(" (")[0], [])
        elif current is not None and line.startswith(" ") and line.strip() != "...":
            current.append(re.split(r"\s{2,}", line.strip()))
        elif not line.startswith(" "):
            current = None
    return tables


def _demo_tables(output: str) -> dict[str, list[list[str]]]:
    """The demo's rich tables: title -> rows of cells (label first), header rows included."""
    tables: dict[str, list[list[str]]] = {}
    current = None
    for line in output.splitlines():
        if line.startswith(("Rocket Man vs COHAM", "every filter and the bound", "per G onset")):
            current = tables.setdefault(line.split(",")[0].split(" (")[0].strip(), [])
        elif current is not None and line.startswith(("│", "┃")):
            current.append([c.strip() for c in line.strip("│┃").split("│" if "│" in line else "┃")])
        elif current is not None and line.startswith("└"):
            current = None
    return tables


def _number(cell: str) -> tuple[float, float | None]:
    """'30.96 (0.82)' -> (30.96, 0.82); '0.86' -> (0.86, None)."""
    m = re.fullmatch(r"(-?[\d.]+)(?: \((-?[\d.]+)\))?", cell)
    assert m, cell
    return float(m[1]), (float(m[2]) if m[2] else None)


def _close(got: str, want: str, is_ratio: bool, where: str) -> None:
    if want in ("–", "") or not re.match(r"-?[\d.]", want):  # a dash, or words (the input row)
        assert got == want, where
        return
    (g, gr), (w, wr) = _number(got), _number(want)
    if is_ratio:
        assert abs(g - w) <= RATIO_BAND, f"{where}: {got} against the README's {want}"
    else:
        assert abs(g - w) <= max(VALUE_REL * abs(w), VALUE_ABS), f"{where}: {got} against the README's {want}"
    if wr is not None:
        assert gr is not None and abs(gr - wr) <= RATIO_BAND, f"{where}: {got} against the README's {want}"


@pytest.mark.jsbsim
@pytest.mark.slow
def test_the_demo_prints_the_readme_headline_table(tmp_path):
    """`coham demo` (one canyon round, every filter and the bound; ~20 s): the README's first
    example has the rows and columns the demo prints, every ratio within 0.05 of the printed one
    and every value within 5 %, the flight's length and G peaks as printed, and the per-onset cut
    of the peak rate on Desdemona the README states (6-72 %)."""
    from coham.cli import app
    from coham.cli_common import console

    saved = console._width
    console.width = 200  # tables adapt to the width: read their cells at a fixed one
    try:
        r = CliRunner().invoke(app, ["demo", "-o", str(tmp_path)])
    finally:
        console._width = saved
    assert r.exit_code == 0, r.output
    lines = _readme_demo_block()
    flew = re.search(r"flew canyon: (\d+) s at [\d.]+x real time; aircraft G peaks ([\d., ]+)", r.output)
    want = re.search(r"flew canyon: (\d+) s at [\d.]+x real time; aircraft G peaks ([\d., ]+)", lines[0])
    assert flew and want, r.output[:500]
    assert flew[1] == want[1]
    got_peaks = [float(x) for x in flew[2].split(",")]
    want_peaks = [float(x) for x in want[2].split(",")]
    assert (
        len(got_peaks) == len(want_peaks)
        and max(abs(a - b) for a, b in zip(got_peaks, want_peaks, strict=True)) <= 0.1
    )
    readme, demo = _readme_tables(lines), _demo_tables(r.output)
    assert set(readme) == {"Rocket Man vs COHAM", "every filter and the bound on desdemona"}
    for title, rows in readme.items():
        got = demo[title]
        header = [c.replace(" (ref)", "") for c in next(row for row in got if row[0] == "measure")]
        want_header = next(row for row in rows if row[0] == "measure")
        assert header == want_header, title
        ratio_cols = {i for i, c in enumerate(header) if c == "ratio"}
        for row in rows:
            if row[0] == "measure":
                continue
            if row == ["ideal", "desdemona"]:  # the platforms over the columns
                assert [c for c in got[0] if c] == row, title
                continue
            match = [g for g in got if g[0].startswith(row[0])]
            assert len(match) == 1, f"{title}: row {row[0]!r} not printed once"
            cells = match[0]
            if len(cells) != len(row):  # a row with empty cells (gap closed: no RM, no bound)
                cells = [cells[0], *(c for c in cells[1:] if c)]
            assert len(cells) == len(row), f"{title}: {row[0]}: {cells} against {row}"
            for i, (g, w) in enumerate(zip(cells[1:], row[1:], strict=True), start=1):
                ratio = i in ratio_cols or row[0].startswith(("per-onset", "gap closed"))
                _close(g, w, ratio, f"{title}: {row[0]} column {i}")
    # "coham compare out/demo/desdemona_*.parquet shows the same table again".
    every = demo["every filter and the bound on desdemona"]
    console.width = 200
    try:
        c = CliRunner().invoke(
            app, ["compare", *sorted(str(p) for p in tmp_path.glob("desdemona_*.parquet"))]
        )
    finally:
        console._width = saved
    assert c.exit_code == 0, c.output
    again = next(
        iter(_demo_tables("every filter and the bound on desdemona\n" + c.output.split("\n", 1)[1]).values())
    )

    def by_column(rows: list[list[str]]) -> dict[str, dict[str, str]]:
        header = next(r for r in rows if r[0] == "measure")
        return {r[0]: dict(zip(header[1:], r[1:], strict=True)) for r in rows if r[0] != "measure"}

    assert by_column(again) == by_column(every), "the same table, columns in the files' order"
    # "cuts the per-onset peak rate by 6-72 %" (Desdemona's per-onset ratios).
    onset_ratios = [
        float(row[-1]) for row in demo["per G onset: peak cabin rate"] if re.fullmatch(r"[\d.]+", row[-1])
    ]
    assert len(onset_ratios) == 16
    assert round(100 * (1 - max(onset_ratios))) == 6 and round(100 * (1 - min(onset_ratios))) == 72


def _benchmarks_table(heading: str) -> list[dict[str, str]]:
    """The first Markdown table after ``heading`` in BENCHMARKS.md, as dicts by column."""
    text = (ROOT / "BENCHMARKS.md").read_text().split(heading, 1)[1]
    lines: list[list[str]] = []
    for ln in text.splitlines():
        if ln.startswith("|"):
            lines.append([c.strip() for c in ln.strip().strip("|").split("|")])
        elif lines:
            break
    header, body = lines[0], [r for r in lines[2:] if len(r) == len(lines[0])]
    return [dict(zip(header, r, strict=True)) for r in body]


def _printed(value: float, cell: str) -> bool:
    """Whether ``value`` prints as ``cell`` at the cell's own number of decimals."""
    decimals = len(cell.split(".")[1]) if "." in cell else 0
    return abs(value - float(cell)) <= 0.5 * 10**-decimals + 1e-9


@pytest.mark.jsbsim
@pytest.mark.slow
def test_the_perception_table_of_benchmarks_md():
    """BENCHMARKS.md "Perception: filters ranked by what the pilot feels": one canyon round on
    Desdemona cued by every filter, the perception models on each run's head motion (and that
    motion tiled 10 times for the 10-round MSI); every cell as printed, to its last digit."""
    import numpy as np
    import pandas as pd
    from coham import provenance
    from coham import runs as runs_mod
    from coham.config import default_config
    from coham.perception import metrics, perceive_motion, perceive_run
    from coham.perception.head import head_columns
    from coham.sim import load_scenario, simulate

    filters = ("rocketman", "coham", "coham-smooth", "predictive")
    df, _ = simulate(load_scenario("canyon"), platform="desdemona", filters=filters)
    meta = provenance.make(
        "simulate", "desdemona", default_config("desdemona").to_dict(), None, 120.0, filters=list(filters)
    )
    table = {row["filter"]: row for row in _benchmarks_table("## Perception: filters ranked")}
    assert set(table) == set(filters)
    for run in runs_mod.split(df, meta, "canyon"):
        want = table[run.filter]
        p, source = perceive_run(run.data, meta)
        assert source == "core columns"
        m = metrics(p)
        motion, _ = head_columns(run.data, meta)
        dt = float(motion.t_s.iloc[1] - motion.t_s.iloc[0])
        tiled = pd.concat([motion] * 10, ignore_index=True)
        tiled["t_s"] = np.arange(len(tiled)) * dt
        run10 = pd.concat([run.data] * 10, ignore_index=True)
        msi10 = perceive_motion(tiled, "all", run=run10, tilt_axis="pitch")["msi_pct"].iloc[-1]
        got = {
            "MSI after 10 rounds [%]": msi10,
            "MSI after 1 round [%]": m["final_msi_pct"],
            "peak perceived cross-coupled rotation [deg/s]": m["peak_perceived_cross_coupled_deg_s"],
            "time above canal threshold [s]": m["time_above_threshold_s"],
            "max perceived mismatch [deg]": m["max_perceived_mismatch_deg"],
            "max true mismatch [deg]": float(np.abs(run.data["mismatch_deg"]).max()),
        }
        for column, value in got.items():
            assert _printed(value, want[column]), (
                f"{run.filter}: {column} {value:.4g}, BENCHMARKS.md {want[column]}"
            )


def test_provenance_says_everything_the_readme_lists(tmp_path):
    """README "Provenance": filter, platform (name and every field), the full resolved config,
    the input's name and content SHA-256, sample rate, coham version and git revision, command
    line and UTC time, beside a CSV output as OUT.csv.json (in Parquet: metadata key `coham`)."""
    import hashlib
    import json
    from datetime import datetime

    import coham
    from coham.cli import app
    from coham.io import read_run

    log = ROOT / "python" / "coham" / "data" / "example_pulls.csv"
    out = tmp_path / "rm.csv"
    # The installed command in a child process, so that its command line is a real one.
    exe = str(Path(sys.executable).with_name("coham"))
    p = subprocess.run(
        [exe, "cue", str(log), "-o", str(out), "--filter", "rm", "--platform", "nastar"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    meta = json.loads((tmp_path / "rm.csv.json").read_text())
    assert meta["filter"] == "rocketman"

    def strict(x):  # strict JSON: an infinite limit is written "inf"
        if isinstance(x, dict):
            return {k: strict(v) for k, v in x.items()}
        if isinstance(x, list):
            return [strict(v) for v in x]
        return "inf" if x == float("inf") else x

    config = strict(coham.default_config("nastar", "rocketman").to_dict())
    assert meta["platform"] == {"name": "nastar", **config["platform"]}
    assert meta["config"] == config
    assert meta["input"]["path"].endswith("example_pulls.csv")
    assert meta["input"]["sha256"] == hashlib.sha256(log.read_bytes()).hexdigest()
    assert meta["sample_rate_hz"] == pytest.approx(100.0)
    assert meta["version"] == coham.__version__
    rev = meta["git_revision"]  # None outside a git checkout (or one git will not read)
    assert rev is None or re.fullmatch(r"[0-9a-f]{40}", rev), rev
    assert meta["command"] == f"{exe} cue {log} -o {out} --filter rm --platform nastar"
    assert datetime.fromisoformat(meta["created_utc"]).utcoffset().total_seconds() == 0
    r = CliRunner().invoke(app, ["cue", str(log), "-o", str(tmp_path / "rm.parquet"), "--filter", "rm"])
    assert r.exit_code == 0, r.output
    assert read_run(tmp_path / "rm.parquet")[1]["input"]["sha256"] == meta["input"]["sha256"]
