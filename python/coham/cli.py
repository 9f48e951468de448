"""The ``coham`` command line: cue logs, summarise runs, compare filters, run the demo."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from coham import __version__
from coham.cli_common import console
from coham.cli_common import fail as _fail
from coham.config import FILTERS, PLATFORMS, CueConfig, default_config, load_config
from coham.cueing import cue
from coham.errors import CohamError
from coham.io import read_table, write_table, write_text
from coham.metrics import METRIC_KEYS, METRIC_LABELS, compare, summarize

app = typer.Typer(
    help="Motion cueing for centrifuge flight simulators: Rocket Man and COHAM.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _config(filter: str | None, platform: str, config: Path | None) -> CueConfig:
    if config is not None:
        return load_config(config, platform=platform, filter=filter)
    return default_config(platform, filter or "coham")


def _version(value: bool) -> None:
    if value:
        console.print(f"coham {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Motion cueing for centrifuge flight simulators."""


@app.command("cue")
def cue_cmd(
    input: Annotated[Path, typer.Argument(help="Log with t_s, nz_g, stick_pitch_lbf (.csv or .parquet).")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Where to write the cueing (.csv or .parquet).")
    ],
    filter: Annotated[
        str | None, typer.Option("--filter", help=f"One of: {', '.join(FILTERS)} (default coham).")
    ] = None,
    platform: Annotated[
        str, typer.Option("--platform", help=f"Platform preset: {', '.join(PLATFORMS)}.")
    ] = "desdemona",
    config: Annotated[
        Path | None, typer.Option("--config", help="TOML overriding the preset's fields.")
    ] = None,
    resample: Annotated[
        float | None, typer.Option("--resample", metavar="HZ", help="Resample the log to HZ first.")
    ] = None,
) -> None:
    """Cue a recorded log: cabin and centrifuge commands with Coriolis measures."""
    try:
        cfg = _config(filter, platform, config)
        with console.status(f"reading {input}"):
            log = read_table(input)
        with console.status(f"cueing {len(log):,} samples with {cfg.filter}"):
            out = cue(log, config=cfg, resample_hz=resample)
        write_table(out, output)
    except CohamError as e:
        raise _fail(e) from None
    dt_s = out.t_s.iloc[1] - out.t_s.iloc[0]
    console.print(f"wrote {output} ({len(out):,} samples, filter {cfg.filter}, dt {dt_s:g} s)")


def _summary_table(title: str, s: dict[str, Any]) -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("measure")
    table.add_column("value", justify="right")
    for k in METRIC_KEYS:
        table.add_row(escape(METRIC_LABELS[k]), f"{s[k]:.2f}")
    return table


def _onset_table(onsets: list[dict[str, Any]]) -> Table:
    table = Table(title="per G onset", title_justify="left")
    for col in (
        "t peak [s]",
        "peak G",
        "peak rate [deg/s]",
        "peak acc [deg/s²]",
        "peak |Ω·θ̇| [deg/s²]",
        "max |mismatch| [deg]",
    ):
        table.add_column(escape(col), justify="right")
    for o in onsets:
        table.add_row(
            *(
                f"{o[k]:.2f}"
                for k in (
                    "t_peak_s",
                    "peak_g_sim_g",
                    "peak_cabin_rate_deg_s",
                    "peak_cabin_acc_deg_s2",
                    "peak_coriolis_deg_s2",
                    "max_abs_mismatch_deg",
                )
            )
        )
    return table


@app.command("summary")
def summary_cmd(
    output: Annotated[Path, typer.Argument(help="A file written by `coham cue`.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of tables.")] = False,
    caz_deg: Annotated[float, typer.Option("--caz-deg", help="CAZ half-width [deg].")] = 5.0,
    onset_threshold_g: Annotated[
        float, typer.Option("--onset-threshold-g", help="G above which an onset counts.")
    ] = 1.5,
) -> None:
    """Peak and RMS cabin rate, peak acceleration, peak Ω·θ̇, mismatch: per run and per onset."""
    try:
        s = summarize(read_table(output), caz_deg=caz_deg, onset_threshold_g=onset_threshold_g)
    except CohamError as e:
        raise _fail(e) from None
    if as_json:
        typer.echo(json.dumps(s, indent=2))
        return
    console.print(_summary_table(f"{output}: {s['duration_s']:.1f} s, {len(s['onsets'])} G onsets", s))
    console.print(_onset_table(s["onsets"]))


def _ratio(a: float, b: float) -> str:
    return f"{b / a:.2f}" if a else "–"


def _comparison(runs: dict[str, tuple[dict[str, Any], dict[str, Any]]]) -> Table:
    """Whole-run table; ``runs`` maps a label (platform) to (Rocket Man, COHAM) summaries."""
    table = Table(title="Rocket Man vs COHAM, whole run", title_justify="left")
    table.add_column("measure")
    for label in runs:
        for col in ("RM", "COHAM", "ratio"):
            table.add_column(escape(f"{label}\n{col}" if col == "RM" else col), justify="right")
    for k in METRIC_KEYS:
        cells = []
        for rm, co in runs.values():
            cells += [f"{rm[k]:.2f}", f"{co[k]:.2f}", _ratio(rm[k], co[k])]
        table.add_row(escape(METRIC_LABELS[k]), *cells)
    for name in ("tilt_acc_limit", "tilt_rate_limit", "yaw_acc_limit"):
        cells = []
        for rm, co in runs.values():
            cells += [str(rm["flag_counts"][name]), str(co["flag_counts"][name]), ""]
        table.add_row(f"samples at {name.replace('_', ' ')}", *cells)
    return table


def _onset_comparison(runs: dict[str, tuple[dict[str, Any], dict[str, Any]]]) -> Table:
    """Per-onset peak cabin rate, RM against COHAM, for each label (platform)."""
    table = Table(title="per G onset: peak cabin rate [deg/s]", title_justify="left")
    table.add_column(escape("t peak [s]"), justify="right")
    table.add_column("peak G", justify="right")
    for label in runs:
        for col in ("RM", "COHAM", "ratio"):
            table.add_column(escape(f"{label}\n{col}" if col == "RM" else col), justify="right")
    first_rm = next(iter(runs.values()))[0]
    for i, o in enumerate(first_rm["onsets"]):
        cells = [f"{o['t_peak_s']:.1f}", f"{o['peak_g_sim_g']:.2f}"]
        for rm, co in runs.values():
            if i < len(rm["onsets"]) and i < len(co["onsets"]):
                a, b = rm["onsets"][i]["peak_cabin_rate_deg_s"], co["onsets"][i]["peak_cabin_rate_deg_s"]
                cells += [f"{a:.1f}", f"{b:.1f}", _ratio(a, b)]
            else:
                cells += ["–", "–", "–"]
        table.add_row(*cells)
    return table


@app.command("compare")
def compare_cmd(
    rocketman: Annotated[Path, typer.Argument(help="`coham cue --filter rocketman` output.")],
    coham: Annotated[Path, typer.Argument(help="`coham cue --filter coham` output of the same log.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Compare Rocket Man and COHAM runs of the same log, with ratios."""
    try:
        rm, co = summarize(read_table(rocketman)), summarize(read_table(coham))
    except CohamError as e:
        raise _fail(e) from None
    if as_json:
        typer.echo(json.dumps({"rocketman": rm, "coham": co, "ratio": compare(rm, co)}, indent=2))
        return
    console.print(_comparison({"": (rm, co)}))
    console.print(_onset_comparison({"": (rm, co)}))


def example_log_path() -> Path:
    """The shipped example log (synthetic pulls; see README)."""
    return Path(str(resources.files("coham") / "data" / "example_pulls.csv"))


def _progress_runner(label: str):
    """A rich progress bar and the callback that drives it."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    bar = Progress(
        TextColumn(label),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
    task = bar.add_task(label, total=1)

    def update(done: int, total: int) -> None:
        bar.update(task, completed=done, total=total)

    return bar, update


@app.command("simulate")
def simulate_cmd(
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Run file (.parquet or .csv); run.json beside it.")
    ],
    scenario: Annotated[
        str, typer.Option("--scenario", help="canyon, pulls, onset or a .toml file.")
    ] = "canyon",
    rounds: Annotated[int, typer.Option("--rounds", help="Rounds of the scenario.")] = 1,
    seed: Annotated[
        int | None, typer.Option("--seed", help="Seed for human variability (none: nominal).")
    ] = None,
    platform: Annotated[
        str, typer.Option("--platform", help=f"Platform preset: {', '.join(PLATFORMS)}.")
    ] = "desdemona",
    config: Annotated[
        Path | None, typer.Option("--config", help="TOML overriding the preset's fields.")
    ] = None,
) -> None:
    """Fly a scenario with the JSBSim F-16 and a pilot model; cue it with RM and COHAM."""
    from coham.sim import load_scenario, simulate

    try:
        sc = load_scenario(scenario)
        cfg = _config(None, platform, config)
        bar, update = _progress_runner(f"flying {sc.name} x{rounds}")
        with bar:
            df, summary = simulate(
                sc, rounds=rounds, seed=seed, platform=platform, config=cfg, progress=update
            )
        write_table(df, output)
        json_path = output.with_suffix(".json")
        write_text(json.dumps(summary, indent=2), json_path)
    except CohamError as e:
        raise _fail(e) from None
    console.print(
        f"wrote {output} ({len(df):,} samples, {df.t_s.iloc[-1]:.0f} s flown, "
        f"{summary['realtime_factor']:.0f}x real time) and {json_path}"
    )
    console.print(f"aircraft G peaks above 2 G: {', '.join(f'{g:.1f}' for g in summary['g_peaks_g'])}")
    console.print(_comparison({platform: (summary["rm"], summary["coham"])}))


@app.command("figures")
def figures_cmd(
    run: Annotated[Path, typer.Argument(help="A `coham simulate` run (.parquet or .csv).")],
    out_dir: Annotated[Path, typer.Option("-o", "--out-dir", help="Folder for the PNG and SVG files.")],
) -> None:
    """The paper's figures from a run: CAZ, onset lead/lag, traces, G coordination, rates, Holly, boxplots."""
    from coham.viz.figures import FIGURES, figures

    try:
        bar, update = _progress_runner(f"drawing {len(FIGURES)} figures")
        with bar:
            paths = figures(run, out_dir, progress=update)
    except CohamError as e:
        raise _fail(e) from None
    console.print(f"wrote {len(paths)} files to {out_dir}: " + ", ".join(sorted({p.stem for p in paths})))


@app.command("report")
def report_cmd(
    run: Annotated[Path, typer.Argument(help="A `coham simulate` run (.parquet or .csv).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The HTML file to write.")],
) -> None:
    """One self-contained, offline HTML report: summary, linked time series, onsets, animation."""
    from coham.viz.html import report

    try:
        with console.status("writing the report"):
            path = report(run, output)
    except CohamError as e:
        raise _fail(e) from None
    console.print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, works offline)")


def _cue_flight_summaries(df, platform: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """Cue a simulated flight again on another platform (the flight does not depend on it)."""
    log = {"t_s": df["t_s"], "nz_g": df["nz_pilot_g"], "stick_pitch_lbf": df["stick_pitch_lbf"]}
    return (
        summarize(cue(log, filter="rocketman", platform=platform)),
        summarize(cue(log, filter="coham", platform=platform)),
    )


@app.command("demo")
def demo_cmd(
    out_dir: Annotated[Path, typer.Option("-o", "--out-dir", help="Where to write the demo's files.")] = Path(
        "out/demo"
    ),
    log: Annotated[
        bool, typer.Option("--log", help="Cue the shipped example log instead of simulating.")
    ] = False,
) -> None:
    """One canyon round flown by the pilot model in the JSBSim F-16, cued with Rocket Man and
    COHAM: on Desdemona's drive limits and, for the same flight, on the ideal platform (the
    paper's algorithms as written). ``--log`` cues the shipped example log instead."""
    runs: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {}
    try:
        if log:
            data = read_table(example_log_path())
            console.print(
                f"example log: {example_log_path().name} (synthetic), {len(data):,} samples, "
                f"{data.t_s.iloc[-1] - data.t_s.iloc[0]:.0f} s, peak Nz {data.nz_g.max():.1f} G"
            )
            for p in ("ideal", "desdemona"):
                pair = []
                for name in ("rocketman", "coham"):
                    out = cue(data, filter=name, platform=p)
                    write_table(out, out_dir / f"{p}_{name}.csv")
                    pair.append(summarize(out))
                runs[p] = (pair[0], pair[1])
        else:
            from coham.sim import load_scenario, simulate

            sc = load_scenario("canyon")
            bar, update = _progress_runner("flying one canyon round")
            with bar:
                df, summary = simulate(sc, platform="desdemona", progress=update)
            path = write_table(df, out_dir / "canyon.parquet")
            write_text(json.dumps(summary, indent=2), out_dir / "canyon.json")
            console.print(
                f"flew {sc.name}: {df.t_s.iloc[-1]:.0f} s at {summary['realtime_factor']:.0f}x real time; "
                f"aircraft G peaks {', '.join(f'{g:.1f}' for g in summary['g_peaks_g'])}"
            )
            console.print(f"wrote {path} and {out_dir / 'canyon.json'}")
            runs["ideal"] = _cue_flight_summaries(df, "ideal")
            runs["desdemona"] = (summary["rm"], summary["coham"])
    except CohamError as e:
        raise _fail(e) from None
    console.print(_comparison(runs))
    console.print(_onset_comparison(runs))
    if not log:
        from coham.viz.html import report

        with console.status("writing the report"):
            html_path = report(path, out_dir / "report.html")
        console.print(f"report: {html_path.resolve()}")


def main() -> None:
    """Console entry point."""
    app()


from coham.experiment.cli import app as _experiment_app  # noqa: E402

app.add_typer(_experiment_app, name="experiment")
