"""The ``coham`` command line: cue logs, summarise runs, compare filters, run the demo."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from coham import __version__
from coham.config import FILTERS, PLATFORMS, CueConfig, default_config, load_config
from coham.cueing import cue
from coham.errors import CohamError
from coham.io import read_table, write_table, write_text
from coham.metrics import METRIC_KEYS, compare, summarize

app = typer.Typer(
    help="Motion cueing for centrifuge flight simulators: Rocket Man and COHAM.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
err_console = Console(stderr=True)

LABELS = {
    "peak_cabin_rate_deg_s": "peak cabin rate [deg/s]",
    "rms_cabin_rate_deg_s": "RMS cabin rate [deg/s]",
    "peak_cabin_acc_deg_s2": "peak cabin acceleration [deg/s²]",
    "peak_coriolis_deg_s2": "peak |Ω·θ̇| [deg/s²]",
    "max_abs_mismatch_deg": "max |mismatch| [deg]",
    "time_at_caz_limit_s": "time at CAZ limit [s]",
}


def _fail(e: Exception) -> typer.Exit:
    err_console.print(f"[bold red]error:[/] {e}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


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
        table.add_row(escape(LABELS[k]), f"{s[k]:.2f}")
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
        table.add_row(escape(LABELS[k]), *cells)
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


@app.command("demo")
def demo_cmd(
    out_dir: Annotated[Path, typer.Option("-o", "--out-dir", help="Where to write the demo's files.")] = Path(
        "out/demo"
    ),
    platform: Annotated[
        list[str] | None, typer.Option("--platform", help=f"Platform preset(s): {', '.join(PLATFORMS)}.")
    ] = None,
) -> None:
    """Cue the shipped example log with Rocket Man and COHAM and compare them: on the ideal
    platform (the paper's algorithms as written) and on Desdemona's drive limits."""
    platforms = platform or ["ideal", "desdemona"]
    runs: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {}
    try:
        log = read_table(example_log_path())
        console.print(
            f"example log: {example_log_path().name} (synthetic), {len(log):,} samples, "
            f"{log.t_s.iloc[-1] - log.t_s.iloc[0]:.0f} s, peak Nz {log.nz_g.max():.1f} G"
        )
        for p in platforms:
            pair = []
            for name in ("rocketman", "coham"):
                with console.status(f"cueing on {p} with {name}"):
                    out = cue(log, filter=name, platform=p)
                    path = write_table(out, out_dir / f"{p}_{name}.csv")
                    s = summarize(out)
                    write_text(json.dumps(s, indent=2), out_dir / f"{p}_{name}.json")
                pair.append(s)
                console.print(f"wrote {path}")
            runs[p] = (pair[0], pair[1])
    except CohamError as e:
        raise _fail(e) from None
    console.print(_comparison(runs))
    console.print(_onset_comparison(runs))
    console.print(f"next: coham summary {out_dir / (platforms[-1] + '_coham.csv')}")


def main() -> None:
    """Console entry point."""
    app()


from coham.experiment.cli import app as _experiment_app  # noqa: E402

app.add_typer(_experiment_app, name="experiment")
