"""The ``coham`` command line: cue logs, summarise runs, compare filters, run the demo."""

from __future__ import annotations

import json
import os
import re
import sys
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from coham import provenance
from coham._version import __version__
from coham.cli_common import console, echo, progress_runner, run_app
from coham.cli_common import fail as _fail
from coham.config import FILTERS, PLATFORMS, CueConfig, default_config, run_config
from coham.errors import CohamError, InputError
from coham.filters import ACCEPTED, PREFIXES, REGISTRY

app = typer.Typer(
    help="Motion cueing for centrifuge flight simulators: Rocket Man and COHAM.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help is plain text: units in brackets ([deg/s]) are not markup
)


def _config(
    filter: str | None, platform: str | None, config: Path | None, conditioning: str | None = None
) -> tuple[CueConfig, str]:
    """The config a command runs and its platform's name, by :func:`coham.config.run_config`'s
    precedence: explicit CLI options, then the file's fields, then the preset the file names,
    then Desdemona; ``--conditioning`` (checked by the core) over all of them."""
    options = {"--conditioning": {"conditioning": {"mode": conditioning}}} if conditioning is not None else {}
    return run_config(config, platform, filter, options)


RUNS_HELP = (
    "Runs of one log: a `coham simulate` run, or `coham cue` outputs of Rocket Man and COHAM "
    "(and others), in any mix (.parquet or .csv)."
)


def _platform_option(default_note: str = "desdemona, or the file's preset"):
    return typer.Option(
        "--platform", help=f"Platform preset: {', '.join(PLATFORMS)} (default {default_note})."
    )


# The options that say how a log is read and conditioned, shared by `cue` and `bound`.
ResampleOpt = Annotated[
    float | None, typer.Option("--resample", metavar="HZ", help="Resample the log to HZ first.")
]
MapOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--map",
        metavar='COLUMN="HEADER"',
        help='Which header holds an input column, e.g. nz_g="Nz pilot" or t_s="stamp [ms]" '
        "(repeatable; over the config's [columns]).",
    ),
]
NzUnitsOpt = Annotated[
    str | None,
    typer.Option("--nz-units", help="What a nz column without unit holds: g, or m/s2 (÷ 9.80665)."),
]
GapsOpt = Annotated[
    str,
    typer.Option("--gaps", help="Missing samples: refuse, or bridge (held and flagged by the core)."),
]
PrefilterOpt = Annotated[
    float | None,
    typer.Option(
        "--nz-prefilter-hz",
        metavar="HZ",
        help="Low-pass nz at HZ before the core (second order; off by default). The core's own "
        "conditioning (--conditioning) is the one the live server and the C ABI share.",
    ),
]
#: Which filters auto conditioning conditions, and which it leaves in paper mode (the registry).
_CONDITIONED = " and ".join(f.name for f in REGISTRY if not f.paper)  # coham-smooth and predictive
_PAPER_MODE = " and ".join(f.label for f in REGISTRY if f.paper)  # Rocket Man and COHAM
ConditioningOpt = Annotated[
    str | None,
    typer.Option(
        "--conditioning",
        help=f"Input conditioning in the core: auto ({_CONDITIONED}; {_PAPER_MODE} in paper mode), "
        "on (every filter) or off; default: the config's (auto).",
    ),
]


def _print_run_report(r: Any) -> None:
    """:func:`_print_report` for a run read from a file (its provenance's config)."""
    from coham.metrics.inputs import input_report

    if "mismatch_deg" not in r.data or "t_s" not in r.data:
        return
    config = (r.meta or {}).get("config")
    _print_report(input_report(r.data, config if isinstance(config, dict) else None), r.filter)


def _print_report(rep: dict[str, Any], filter: str | None) -> None:
    """What happened to the log (faults, noise, conditioning, drive limits, CAZ), one sentence
    per line, and the warnings with their fix on standard error."""
    from coham.cli_common import err_console
    from coham.metrics.inputs import report_lines, warnings_of

    for line in report_lines(rep, filter):
        console.print(escape(line), highlight=False, soft_wrap=True)
    for w in warnings_of(rep, filter):
        err_console.print(f"[bold yellow]warning:[/] {escape(w)}", highlight=False, soft_wrap=True)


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
    input: Annotated[
        Path,
        typer.Argument(help="Log with t_s, nz_g, stick_pitch_lbf, aliases or --map (.csv or .parquet)."),
    ],
    output: Annotated[
        Path,
        typer.Option(
            "-o",
            "--output",
            help="Where to write the cueing (.csv or .parquet); with --filter all, a directory.",
        ),
    ],
    filter: Annotated[
        str | None,
        typer.Option(
            "--filter",
            help=f"One of: {ACCEPTED} (default coham, or the file's); or all: every filter and "
            "the bound, their comparison and one report, into the directory -o names.",
        ),
    ] = None,
    platform: Annotated[str | None, _platform_option()] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="TOML overriding the preset's fields.")
    ] = None,
    resample: ResampleOpt = None,
    map_: MapOpt = None,
    nz_units: NzUnitsOpt = None,
    gaps: GapsOpt = "refuse",
    nz_prefilter_hz: PrefilterOpt = None,
    conditioning: ConditioningOpt = None,
) -> None:
    """Cue a recorded log: cabin and centrifuge commands with Coriolis measures, then what
    happened to the log (faults, noise, conditioning, drive limits, CAZ) with warnings. With
    ``--filter all``: every filter and the peak-rate bound on the log, each run written into the
    directory ``-o`` names, their comparison printed (and in comparison.json), and one report of
    all of them (report.html)."""
    import warnings

    from coham.cli_common import err_console
    from coham.cueing import cue, cue_chunks
    from coham.io import read_table, write_csv_chunks, write_table
    from coham.logs import column_mapping
    from coham.metrics.inputs import InputReport

    if filter == "all":
        _cue_all(
            input, output, platform, config, resample, map_, nz_units, gaps, nz_prefilter_hz, conditioning
        )
        return
    try:
        if output.resolve() == input.resolve():
            raise InputError(f"{output}: refusing to write the output onto the input log")
        cfg, platform_name = _config(filter, platform, config, conditioning)
        columns = column_mapping(map_, config)
        with console.status(f"reading {escape(str(input))}"):
            log = read_table(input)
        options = dict(
            config=cfg,
            resample_hz=resample,
            columns=columns,
            nz_units=nz_units,
            gaps=gaps,
            nz_prefilter_hz=nz_prefilter_hz,
            source=str(input),
        )
        with (
            console.status(f"cueing {len(log):,} samples with {cfg.filter}"),
            warnings.catch_warnings(record=True) as caught,
        ):
            warnings.simplefilter("always")
            if output.suffix.lower() == ".csv":
                # Streamed: the core cues a chunk while the last one is written (a 10^7-sample
                # run never sits whole in memory); the same values and text as write_table.
                names, chunks, samples, dt_s, input_options = cue_chunks(log, **options)
                del log
            else:
                out = cue(log, **options)
                samples, dt_s = len(out), float(out.t_s.iloc[1] - out.t_s.iloc[0])
                input_options = out.attrs.get("input_options")
        for w in caught:
            err_console.print(f"[bold yellow]warning:[/] {escape(str(w.message))}", highlight=False)
        config_dict = cfg.to_dict()  # the run's record and its report read the same dict
        meta = provenance.make(
            cfg.filter, platform_name, config_dict, input, 1.0 / dt_s, input_options=input_options
        )
        report = InputReport(dt_s, config_dict)
        with console.status(f"cueing and writing {samples:,} samples"):
            if output.suffix.lower() == ".csv":

                def reported(chunks=chunks):
                    for arrays in chunks:
                        report.update(dict(zip(names, arrays, strict=True)))
                        yield arrays

                write_csv_chunks(output, names, reported(), meta)
            else:
                report.update({c: out[c].to_numpy() for c in out.columns})
                write_table(out, output, meta)
    except CohamError as e:
        raise _fail(e) from None
    console.print(
        f"wrote {escape(str(output))} ({samples:,} samples, filter {cfg.filter}, platform "
        f"{platform_name}, dt {dt_s:g} s)",
        soft_wrap=True,
    )
    _print_report(report.result(), cfg.filter)


def _summary_table(title: str, s: dict[str, Any]) -> Table:
    from coham.metrics import METRIC_KEYS, METRIC_LABELS

    table = Table(title=escape(title), title_justify="left")
    table.add_column("measure")
    table.add_column("value", justify="right")
    for k in METRIC_KEYS:
        table.add_row(escape(METRIC_LABELS[k]), f"{s[k]:.2f}")
    return table


def _onset_table(onsets: list[dict[str, Any]]) -> Table:
    table = Table(title="per G onset", title_justify="left")
    for col in (
        "t peak [s]",
        "peak simulator G [G]",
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


def summary_columns(name: str) -> bool:
    """Is this a column `coham summary` reads (any filter's prefix in a simulate run): the
    measures' columns and, of a `coham perceive` run, the perceived ones?"""
    from coham.metrics.summary import REQUIRED as SUMMARY_REQUIRED
    from coham.runs import MARKER, PREFIXES

    base = name
    for p in PREFIXES.values():
        if name.startswith(p + "_"):
            base = name[len(p) + 1 :]
            break
    # The input report's: the log's nz and stick (noise, plausibility) and the cabin's
    # acceleration (chatter at the drive's limit).
    wanted = {
        "t_s",
        MARKER,
        "caz_deg",
        "status_flags",
        "nz_g",
        "nz_raw_g",
        "stick_pitch_lbf",
        "cabin_acc_deg_s2",
    }
    perceived = base.startswith("perceived_") or base in ("msi_pct", "above_threshold")
    return base in wanted or base in SUMMARY_REQUIRED or perceived


@app.command("summary")
def summary_cmd(
    output: Annotated[Path, typer.Argument(help="A run of `coham cue`, `coham bound` or `coham simulate`.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of tables.")] = False,
    fmt: FormatOpt = "table",
    caz_deg: Annotated[
        float,
        typer.Option(
            "--caz-deg", help="CAZ half-width [deg] for runs without a caz_deg column (older files)."
        ),
    ] = 5.0,
    onset_threshold_g: Annotated[
        float, typer.Option("--onset-threshold-g", help="G above which an onset counts.")
    ] = 1.5,
    perception: Annotated[
        bool,
        typer.Option(
            "--perception",
            help="Also run the perception models (canal, observer, SVC) on the run: peak perceived "
            "cross-coupled rotation, time above threshold, max perceived mismatch, final MSI. "
            "Without it these are shown when the run has perceived columns (`coham perceive`).",
        ),
    ] = False,
) -> None:
    """Peak and RMS cabin rate, peak acceleration, peak Ω·θ̇, mismatch: per run and per onset."""
    from coham.metrics import json_safe, summarize
    from coham.perception import metrics as perception_metrics
    from coham.perception import perceive_run
    from coham.runs import read_runs

    try:
        fmt = _check_format(fmt, as_json)
        # Only the columns a summary reads (unless --perception runs the models on the head's
        # motion): a 10^7-row run is then read in a fraction of its memory.
        runs = read_runs([output], columns=None if perception else summary_columns)
        summaries = {
            r.label: summarize(
                r.data, caz_deg=caz_deg, onset_threshold_g=onset_threshold_g, source=str(output)
            )
            for r in runs
        }
        for r in runs:
            if perception:
                p, _ = perceive_run(r.data, r.meta, "all")
            elif "msi_pct" in r.data or "perceived_cross_coupled_deg_s" in r.data:
                p = r.data
            else:
                continue
            summaries[r.label]["perception"] = perception_metrics(p)
    except CohamError as e:
        raise _fail(e) from None
    if fmt == "json":  # one run: its summary; a simulate run: one summary per filter
        doc = next(iter(summaries.values())) if len(summaries) == 1 else summaries
        echo(json.dumps(json_safe(doc), indent=2, allow_nan=False))
        return
    for r in runs:
        s = summaries[r.label]
        title = f"{output} ({r.label}): {s['duration_s']:.1f} s, {len(s['onsets'])} G onsets"
        _emit(_summary_table(escape(title), s), fmt)
        if fmt == "table":
            _print_run_report(r)
        if "perception" in s:
            _emit(_perception_table(s["perception"]), fmt)
        _emit(_onset_table(s["onsets"]), fmt)


def _perception_table(m: dict[str, Any]) -> Table:
    from coham.perception import METRIC_KEYS as PKEYS
    from coham.perception import METRIC_LABELS as PLABELS

    table = Table(title="what the pilot feels (docs/perception.md)", title_justify="left")
    table.add_column("measure")
    table.add_column("value", justify="right")
    for k in PKEYS:
        table.add_row(escape(PLABELS[k]), "-" if m.get(k) is None else f"{m[k]:.2f}")
    return table


@app.command("perceive")
def perceive_cmd(
    input: Annotated[
        Path,
        typer.Argument(
            help="A run of `coham cue`, `bound` or `simulate`, or a head-motion file (t_s, "
            "omega_head_x/y/z_rad_s, f_head_x/y/z_m_s2; specific force, (0, 0, +9.80665) at rest)."
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output file (.csv or .parquet).")],
    model: Annotated[
        str, typer.Option("--model", help="canal, observer, svc or all (docs/perception.md).")
    ] = "all",
    config: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="TOML whose [perception] section sets the models' parameters (over what the run "
            "was cued with; docs/configuration.md lists them).",
        ),
    ] = None,
) -> None:
    """What the pilot feels: perceived rotation and tilt, the cross-coupled illusion, the
    perceived G-vector mismatch, the sickness model's conflict and MSI. A run keeps its columns
    and gains the perceived ones (a simulate run: under each filter's prefix), so `coham summary`
    reads it; its head motion comes from the core's omega_head_*/f_head_* columns, or, for older
    runs, is computed from its cabin and arm columns with the same formulas."""
    from coham.io import write_table
    from coham.perception import metrics as perception_metrics
    from coham.perception import perceive_file
    from coham.runs import read_runs

    try:
        params = None
        if config is not None:
            import tomllib

            cfg, _ = run_config(config)  # validated: a value outside its range is refused by name
            if "perception" in tomllib.loads(config.read_text()):
                params = cfg.to_dict()["perception"]
        with console.status(f"perceiving {input}"):
            out, meta = perceive_file(input, model, params)
        write_table(out, output, meta)
    except CohamError as e:
        raise _fail(e) from None
    info = meta.get("perception") or {}
    console.print(
        f"wrote {escape(str(output))} ({len(out)} samples, model {model}; head motion: "
        f"{escape(str(info.get('head_motion')))})",
        highlight=False,
    )
    if info.get("input_kind") == "run":
        for r in read_runs([output]):
            console.print(_perception_table(perception_metrics(r.data)))


def _ratio(a: float, b: float) -> str:
    return f"{b / a:.2f}" if a else "–"


def _comparison(runs: dict[str, tuple[dict[str, Any], dict[str, Any]]]) -> Table:
    """Whole-run table; ``runs`` maps a label (platform) to (Rocket Man, COHAM) summaries."""
    from coham.metrics import METRIC_KEYS, METRIC_LABELS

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
    table.add_column(escape("peak simulator G [G]"), justify="right")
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


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


FORMATS = ("table", "markdown", "csv", "json")
FormatOpt = Annotated[
    str,
    typer.Option(
        "--format",
        help="table (the terminal's), markdown, csv (a table per block, its title a # line) or json.",
    ),
]


def _check_format(fmt: str, as_json: bool) -> str:
    """The output format of ``--format`` (``--json`` is ``--format json``), refused by name."""
    if fmt not in FORMATS:
        raise InputError(f"--format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
    return "json" if as_json else fmt


def _emit(table: Table, fmt: str) -> None:
    """Print a table as the terminal shows it, or as Markdown or CSV (the same cells, plain
    text, never cut)."""
    import csv as _csv
    import io as _io

    from rich.text import Text

    if fmt == "table":
        console.print(table)
        return

    def plain(x: Any) -> str:
        return Text.from_markup(str(x)).plain.replace("\n", " ")

    head = [plain(c.header) for c in table.columns]
    rows = [[plain(cell) for cell in cells] for cells in zip(*(c._cells for c in table.columns), strict=True)]
    title = plain(table.title or "")
    if fmt == "markdown":
        lines = ([f"**{title}**", ""] if title else []) + [
            "| " + " | ".join(h.replace("|", "\\|") for h in head) + " |",
            "|" + "---|" * len(head),
            *("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows),
            "",
        ]
        echo("\n".join(lines))
    else:
        # A cell "value (ratio)" becomes two columns, "<run>" and "<run> ratio": numbers only.
        pair = re.compile(r"^(-?[\d.]+) \((-?[\d.]+)\)$")
        split = [any(pair.match(r[j]) for r in rows) for j in range(len(head))]
        head_out, rows_out = [], [[] for _ in rows]
        for j, h in enumerate(head):
            head_out += [h, f"{h} ratio"] if split[j] else [h]
            for r, out in zip(rows, rows_out, strict=True):
                m = pair.match(r[j]) if split[j] else None
                out += [m[1], m[2]] if m else ([r[j], ""] if split[j] else [r[j]])
        buf = _io.StringIO()
        if title:
            buf.write(f"# {title}\n")
        w = _csv.writer(buf, lineterminator="\n")
        w.writerow(head_out)
        w.writerows(rows_out)
        echo(buf.getvalue())


def _runs_table(c: dict[str, Any], title: str) -> Table:
    """Every run's whole-run measures, each with its ratio to the reference, and gap closed."""
    from coham.metrics import METRIC_KEYS, METRIC_LABELS

    ref = c["reference"]
    table = Table(title=escape(title), title_justify="left")
    table.add_column("measure", overflow="fold")
    for lab in c["runs"]:
        table.add_column(escape(lab + (" (ref)" if lab == ref else "")), justify="right", overflow="fold")
    # Where the runs differ in more than their filter, a row says how (and a warning, too).
    described = c.get("described", {})
    for key in ("platform", "input"):
        values = [described.get(lab, {}).get(key, "") for lab in c["runs"]]
        if len(set(values)) > 1:
            table.add_row(key, *(escape(v) for v in values))
    for k in METRIC_KEYS:
        cells = []
        for lab, s in c["runs"].items():
            r = c["ratios"][lab][k]
            cells.append(f"{s[k]:.2f}" if lab == ref or r is None else f"{s[k]:.2f} ({r:.2f})")
        table.add_row(escape(METRIC_LABELS[k]), *cells)
    onset = c["onset_ratio_median"]
    table.add_row(
        "per-onset peak rate ÷ ref, median", *(_fmt(onset[lab]["peak_cabin_rate_deg_s"]) for lab in c["runs"])
    )
    if c["bound"] is not None:
        gaps = c["gap_closed"]
        for key, label in (
            ("peak_cabin_rate_deg_s", "gap closed, per-onset peak rate (median)"),
            ("peak_coriolis_deg_s2", "gap closed, per-onset peak |Ω·θ̇| (median)"),
        ):
            table.add_row(
                escape(label),
                *(_fmt(gaps[lab]["onset_median"][key]) if lab in gaps else "" for lab in c["runs"]),
            )
    return table


def _read_runs(paths: list[Path]) -> list[tuple[str, Any, dict[str, Any] | None]]:
    """(label, table, provenance) of every filter run in ``paths`` (a simulate run gives one
    per filter), labelled uniquely; runs of different logs are refused."""
    from coham.runs import read_runs

    return [(r.label, r.data, r.meta) for r in read_runs(paths)]


@app.command("compare")
def compare_cmd(
    runs: Annotated[
        list[Path],
        typer.Argument(
            help="Runs of one log (`coham cue`, `coham bound`, `coham simulate`: one per filter)."
        ),
    ],
    reference: Annotated[
        str | None, typer.Option("--reference", help="Label of the reference run (default: Rocket Man).")
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print strict JSON (null for undefined ratios).")
    ] = False,
    fmt: FormatOpt = "table",
) -> None:
    """Compare runs of one log side by side: ratios to the reference and, with a bound among
    them, the gap each filter closes towards it. Labels come from each file's provenance."""
    from coham.metrics import json_safe
    from coham.metrics.comparison import compare_runs

    try:
        fmt = _check_format(fmt, as_json)
        read = _read_runs(runs)
        c = compare_runs(read, reference)
    except CohamError as e:
        raise _fail(e) from None
    if fmt == "json":
        echo(json.dumps(json_safe(c), indent=2, allow_nan=False))
        return
    _emit(_runs_table(c, f"{len(c['runs'])} runs, whole run (value and ratio to {c['reference']})"), fmt)
    _print_differences(c)
    if fmt == "table":
        _print_input_lines(read)


def _print_differences(c: dict[str, Any]) -> None:
    """Warn where the compared runs differ in platform or input handling (not only in filter)."""
    from coham.cli_common import err_console

    for d in c.get("differences", []):
        err_console.print(f"[bold yellow]warning:[/] {escape(d)}", highlight=False, soft_wrap=True)


def _print_input_lines(read: list[tuple[str, Any, dict[str, Any] | None]]) -> None:
    """Per run, one line each: its input (noise, conditioning) and the drives' limits, then its
    warnings (coham.metrics.inputs)."""
    from coham.cli_common import err_console
    from coham.metrics.inputs import input_report, report_lines, warnings_of

    for label, data, meta in read:
        if "mismatch_deg" not in data or "status_flags" not in data:
            continue
        config = (meta or {}).get("config")
        filt = (meta or {}).get("filter")
        rep = input_report(data, config if isinstance(config, dict) else None)
        for line in report_lines(rep, filt):
            if line.startswith(("input:", "drives:")):
                console.print(escape(f"{label}: {line}"), highlight=False, soft_wrap=True)
        for w in warnings_of(rep, filt):
            err_console.print(
                f"[bold yellow]warning:[/] {escape(label)}: {escape(w)}", highlight=False, soft_wrap=True
            )


@app.command("bound")
def bound_cmd(
    input: Annotated[
        Path,
        typer.Argument(
            help="A log (t_s, nz_g, stick_pitch_lbf), a `coham cue` output or a `coham simulate` run."
        ),
    ],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Where to write the optimal path (.csv or .parquet).")
    ],
    platform: Annotated[str | None, _platform_option()] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="TOML: the platform's tilt limits and the [caz] table.")
    ] = None,
    objective: Annotated[
        str, typer.Option("--objective", help="peak-rate, peak-coriolis, rms-rate or rms-coriolis.")
    ] = "peak-rate",
    as_json: Annotated[bool, typer.Option("--json", help="Print the bound's record as JSON.")] = False,
    resample: ResampleOpt = None,
    map_: MapOpt = None,
    nz_units: NzUnitsOpt = None,
    gaps: GapsOpt = "refuse",
    nz_prefilter_hz: PrefilterOpt = None,
    conditioning: Annotated[
        str | None,
        typer.Option(
            "--conditioning",
            help="For a log: the arm's input conditioning, on (default: the bound of the filters "
            f"that run conditioned, {_CONDITIONED} by default) or off (the raw input, "
            f"as {_PAPER_MODE} in paper mode see it).",
        ),
    ] = None,
) -> None:
    """The acausal optimal cabin path for the log's own true angle, inside the CAZ and the tilt
    drive's limits: the limit of what any filter could achieve on this flight and platform.
    No online filter can beat it (any filter's path that stays inside the same CAZ and limits is
    one of the paths it optimises over). A log is read as `coham cue` reads it (the same input
    options, recorded in the provenance); a run's own true angle is used as it is."""
    from coham.bound import OBJECTIVES, solve_bound
    from coham.io import read_run, write_table
    from coham.logs import column_mapping
    from coham.metrics import json_safe

    try:
        if objective not in OBJECTIVES:
            raise InputError(f"--objective: expected one of {', '.join(OBJECTIVES)}, got {objective!r}")
        if output.resolve() == input.resolve():
            raise InputError(f"{output}: refusing to write the output onto the input")
        if conditioning not in (None, "on", "off"):
            raise InputError(f"--conditioning: expected on or off, got {conditioning!r}")
        cfg, platform_name = _config("rocketman", platform, config, "off" if conditioning == "off" else "on")
        options = {
            "resample_hz": resample,
            "columns": column_mapping(map_, config),
            "nz_units": nz_units,
            "gaps": gaps,
            "nz_prefilter_hz": nz_prefilter_hz,
        }
        with console.status(f"reading {escape(str(input))}"):
            df, input_meta = read_run(input)
            run = _bound_input(df, cfg, options, str(input))
        with console.status(f"solving the {objective} bound over {len(run):,} samples"):
            path, info = solve_bound(
                run, objective, tilt=cfg.platform, caz=(cfg.caz.g_sim_g, cfg.caz.half_width_deg)
            )
        dt_s = float(run.t_s.iloc[1] - run.t_s.iloc[0])
        meta = provenance.make(
            info["filter"],
            platform_name,
            cfg.to_dict(),
            input,
            1.0 / dt_s,
            bound=json_safe(info),
            input_options=run.attrs.get("input_options"),
        )
        if input_meta and input_meta.get("input"):
            # A bound on a run is a bound on that run's log: keep the log as the input (so the
            # bound compares with the other runs of it) and the run it was read from.
            meta["derived_from"] = meta["input"]
            meta["input"] = input_meta["input"]
        write_table(path, output, meta)
    except CohamError as e:
        raise _fail(e) from None
    if as_json:
        echo(json.dumps(json_safe(info), indent=2, allow_nan=False))
        return
    unit = "deg/s" if objective.endswith("rate") else "deg/s²"
    console.print(
        f"wrote {escape(str(output))}: {objective} bound {info['bound']:.3f} {unit} (path achieves "
        f"{info['achieved']:.3f} {unit}), tube violation {info['tube_violation_deg']:.3g} deg, "
        f"{info['n_segments']} segments, {info['solve_time_s']:.1f} s",
        soft_wrap=True,
    )


def _bound_input(df: Any, cfg: CueConfig, options: dict[str, Any] | None = None, source: str = "log") -> Any:
    """The run a bound is solved on: a cue output as it is, a simulate run's Rocket Man columns,
    or a raw log read with the input ``options`` (those of :func:`coham.cue`) and cued with
    Rocket Man on the platform and conditioning of ``cfg`` (the true angle does not depend on
    the filter, only on the arm's input)."""
    from coham.bound import REQUIRED_COLUMNS, run_from_simulation
    from coham.cueing import cue

    opts = {k: v for k, v in (options or {}).items() if v is not None}
    is_run = all(c in df.columns for c in REQUIRED_COLUMNS)
    prefixes = [c[: -len("_theta_true_deg")] for c in df.columns if str(c).endswith("_theta_true_deg")]
    if (is_run or prefixes) and {k for k in opts if k != "gaps" or opts[k] != "refuse"}:
        raise InputError(
            f"{source}: input options ({', '.join(sorted(opts))}) apply to a log; this is a run, "
            "whose true angle is used as it was cued"
        )
    if is_run:
        return df
    if prefixes:  # a simulate run: every filter's columns hold the same arm and true angle
        return run_from_simulation(df, prefixes[0])
    return cue(df, config=cfg.with_filter("rocketman"), source=source, **opts)


def example_log_path() -> Path:
    """The shipped example log (synthetic pulls; see README)."""
    return Path(str(resources.files("coham") / "data" / "example_pulls.csv"))


@app.command("simulate")
def simulate_cmd(
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Run file (.parquet or .csv); run.json beside it.")
    ],
    scenario: Annotated[
        str, typer.Option("--scenario", help="canyon, pulls, onset, dogfight or a .toml file.")
    ] = "canyon",
    rounds: Annotated[int, typer.Option("--rounds", min=1, help="Rounds of the scenario.")] = 1,
    seed: Annotated[
        int | None,
        typer.Option(
            "--seed",
            min=0,
            help="Seed for human variability (none: nominal pulls; random phases: the default_seed).",
        ),
    ] = None,
    platform: Annotated[str | None, _platform_option()] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="TOML overriding the preset's fields.")
    ] = None,
    filters: Annotated[
        str,
        typer.Option(
            "--filters",
            help=f"Comma-separated filters to cue, among {ACCEPTED} (their columns prefixed "
            f"{', '.join(f.prefix + '_' for f in REGISTRY)}).",
        ),
    ] = "rocketman,coham",
) -> None:
    """Fly a scenario with the JSBSim F-16 and a pilot model; cue it with RM and COHAM (or
    ``--filters``)."""
    from coham.io import write_table, write_text
    from coham.sim import load_scenario, simulate

    try:
        sc = load_scenario(scenario)
        cfg, platform = _config(None, platform, config)
        bar, update = progress_runner(f"flying {sc.name} x{rounds}")
        with bar:
            names = tuple(f.strip() for f in filters.split(",") if f.strip())
            df, summary = simulate(
                sc, rounds=rounds, seed=seed, platform=platform, config=cfg, progress=update, filters=names
            )
        meta = provenance.make(
            "simulate",
            platform,
            cfg.to_dict(),
            None,
            1.0 / float(df.t_s.iloc[1] - df.t_s.iloc[0]),
            scenario=sc.name,
            seed=seed,
            rounds=rounds,
            filters=list(names),
        )
        write_table(df, output, meta)
        json_path = output.with_suffix(".json")
        write_text(json.dumps(summary, indent=2), json_path)
    except CohamError as e:
        raise _fail(e) from None
    console.print(
        f"wrote {output} ({len(df):,} samples, {df.t_s.iloc[-1]:.0f} s flown, "
        f"{summary['realtime_factor']:.0f}x real time) and {json_path}"
    )
    console.print(f"aircraft G peaks above 2 G: {', '.join(f'{g:.1f}' for g in summary['g_peaks_g'])}")
    rm, co = PREFIXES["rocketman"], PREFIXES["coham"]  # a simulation's summary: one per prefix
    if rm in summary and co in summary:
        console.print(_comparison({platform: (summary[rm], summary[co])}))


def _experiment_source(experiment: Path | None, dataset: str | None):
    """The experiment a figures or report command draws: a database file, or the shipped
    paper dataset (``--dataset paper``)."""
    if dataset is not None:
        if dataset != "paper":
            raise InputError(f"--dataset: expected 'paper', got {dataset!r}")
        return "paper"
    if experiment is not None and not experiment.is_file():
        raise InputError(f"{experiment}: no such experiment database")
    return experiment


ANY_RUNS_HELP = (
    "Runs: `coham simulate` runs, `coham cue` outputs, bounds, in any mix (.parquet or .csv); "
    "runs of several logs (flights) are compared."
)
EXPERIMENT_HELP = "An experiment database (coham experiment): add its rating charts."
DATASET_HELP = "'paper': the rating charts of the paper's own data."


@app.command("figures")
def figures_cmd(
    out_dir: Annotated[Path, typer.Option("-o", "--out-dir", help="Folder for the figure files.")],
    runs: Annotated[list[Path] | None, typer.Argument(help=ANY_RUNS_HELP)] = None,
    fmt: Annotated[
        str, typer.Option("--format", help="png, svg or pdf, or several comma-separated.")
    ] = "png,svg",
    onset: Annotated[
        int | None,
        typer.Option(
            "--onset", help="Which G onset (1-based) the onset figures zoom on (default: the highest peak)."
        ),
    ] = None,
    t0: Annotated[
        float | None, typer.Option("--t0", help="Zoom window start instead of an onset [s].")
    ] = None,
    t1: Annotated[float | None, typer.Option("--t1", help="Zoom window end [s].")] = None,
    experiment: Annotated[Path | None, typer.Option("--experiment", help=EXPERIMENT_HELP)] = None,
    dataset: Annotated[str | None, typer.Option("--dataset", help=DATASET_HELP)] = None,
) -> None:
    """The paper's figures from runs (CAZ, onset, lead/lag/TTPF, G coordination, lookup, traces,
    rates, Holly, G peaks, boxplots) and the rating charts of an experiment."""
    from coham.viz.figures import FIGURES, figures
    from coham.viz.ratings import RATING_FIGURES

    try:
        if onset is not None and (t0 is not None or t1 is not None):
            raise InputError("--onset or --t0/--t1: give one")
        source = _experiment_source(experiment, dataset)
        formats = tuple(f.strip().lower() for f in fmt.split(",") if f.strip())
        count = (len(FIGURES) if runs else 0) + (len(RATING_FIGURES) if source is not None else 0)
        bar, update = progress_runner(f"drawing {count} figures")
        with bar:
            paths = figures(
                runs or None,
                out_dir,
                progress=update,
                formats=formats,
                onset=onset,
                t0_s=t0,
                t1_s=t1,
                experiment=source,
            )
    except CohamError as e:
        raise _fail(e) from None
    console.print(f"wrote {len(paths)} files to {out_dir}: " + ", ".join(sorted({p.stem for p in paths})))


@app.command("report")
def report_cmd(
    output: Annotated[Path, typer.Option("-o", "--output", help="The HTML file to write.")],
    runs: Annotated[list[Path] | None, typer.Argument(help=ANY_RUNS_HELP)] = None,
    experiment: Annotated[
        Path | None, typer.Option("--experiment", help="An experiment database: report its ratings instead.")
    ] = None,
    dataset: Annotated[
        str | None, typer.Option("--dataset", help="'paper': report the paper's own ratings.")
    ] = None,
    plotly: Annotated[
        str, typer.Option("--plotly", help="inline (works offline) or cdn (smaller; needs the network).")
    ] = "inline",
) -> None:
    """One self-contained HTML report of any set of runs (provenance, summary, linked time
    series, onsets, animation), or of an experiment's ratings (--experiment)."""
    from coham.viz.html import experiment_report, report

    try:
        source = _experiment_source(experiment, dataset)
        if any(
            output.resolve() == r.resolve() for r in [*(runs or []), *([experiment] if experiment else [])]
        ):
            raise InputError(f"{output}: refusing to write the report onto one of its runs")
        if source is not None and runs:
            raise InputError("give runs or --experiment, not both (two reports)")
        if source is None and not runs:
            raise InputError("give runs to report, or --experiment DB")
        with console.status("writing the report"):
            path = (
                experiment_report(source, output)
                if source is not None
                else report(runs, output, plotly=plotly)
            )
    except CohamError as e:
        raise _fail(e) from None
    offline = "works offline" if plotly == "inline" or source is not None else "loads plotly.js from its CDN"
    console.print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {offline})")


@app.command("serve")
def serve_cmd(
    listen: Annotated[
        str, typer.Option("--listen", help="HOST:PORT input packets arrive on.")
    ] = "127.0.0.1:47800",
    send: Annotated[str, typer.Option("--send", help="HOST:PORT output packets go to.")] = "127.0.0.1:47801",
    clock: Annotated[
        str, typer.Option("--clock", help="input (lockstep with the host) or internal (the server's clock).")
    ] = "input",
    rate_hz: Annotated[
        str,
        typer.Option(
            "--rate-hz",
            help="Cycle rate [Hz]; the core's dt = 1 / rate; auto (lockstep): learnt from the host's t_s.",
        ),
    ] = "100",
    time_tolerance_pct: Annotated[
        float,
        typer.Option(
            "--time-tolerance-pct",
            help="Lockstep: a t_s step more than this far off the sample time is a time fault [%].",
        ),
    ] = 1.0,
    watchdog_ms: Annotated[
        float,
        typer.Option(
            "--watchdog-ms", help="Internal clock: no valid input this long is an input fault [ms]."
        ),
    ] = 100.0,
    ramp_s: Annotated[
        float, typer.Option("--ramp-s", help="Soft stop, resume, start and fault ramps, 1 to 5 s.")
    ] = 3.0,
    start: Annotated[
        str,
        typer.Option(
            "--start", help="The drive's state at the start: baseline, rest, or ARM_DEG_S,CABIN_DEG."
        ),
    ] = "baseline",
    filter: Annotated[str | None, typer.Option("--filter", help=f"One of: {ACCEPTED}.")] = None,
    platform: Annotated[str | None, _platform_option()] = None,
    config: Annotated[Path | None, typer.Option("--config", help="TOML as for `coham cue --config`.")] = None,
    record: Annotated[
        Path | None,
        typer.Option("--record", help="Record every cycle (.csv, run format, provenance beside it)."),
    ] = None,
    record_flush_ms: Annotated[
        float, typer.Option("--record-flush-ms", help="Record flush interval [ms].")
    ] = 200.0,
    report_s: Annotated[
        float, typer.Option("--report-s", help="Counters on stderr every S seconds (0: only at exit).")
    ] = 10.0,
    realtime: Annotated[bool, typer.Option("--realtime", help="Try SCHED_FIFO and mlockall.")] = False,
) -> None:
    """Serve live cueing to a simulator host over UDP (wire format v1, docs/protocol.md): the
    Rust server coham-serve. The host's time stamps are checked (lockstep), a watchdog (internal
    clock) and a soft stop (the input's stop flag, a control packet, SIGUSR1; SIGUSR2 releases)
    ramp the centrifuge to its safe state; it starts from the drive's state. Prints a line with
    `listening` once bound; Ctrl-C stops it."""
    from coham.serve import binary

    try:
        exe = binary()
    except CohamError as e:
        raise _fail(e) from None
    args = [str(exe), "--listen", listen, "--send", send, "--clock", clock, "--rate-hz", rate_hz]
    args += ["--watchdog-ms", repr(watchdog_ms), "--record-flush-ms", repr(record_flush_ms)]
    args += ["--report-s", repr(report_s), "--time-tolerance-pct", repr(time_tolerance_pct)]
    args += ["--ramp-s", repr(ramp_s), "--start", start]
    for flag, value in (
        ("--filter", filter),
        ("--platform", platform),
        ("--config", config),
        ("--record", record),
    ):
        if value is not None:
            args += [flag, str(value)]
    if realtime:
        args.append("--realtime")
    sys.stdout.flush()
    os.execv(exe, args)  # the server takes over this process: signals reach it directly


@app.command("bridge")
def bridge_cmd(
    simulator: Annotated[str, typer.Argument(help="jsbsim (its SOCKET output) or xplane (DATA or RREF).")],
    listen: Annotated[
        str, typer.Option("--listen", help="HOST:PORT the simulator sends to.")
    ] = "127.0.0.1:5138",
    server: Annotated[
        str, typer.Option("--server", help="HOST:PORT of `coham serve --listen`.")
    ] = "127.0.0.1:47800",
    jsbsim_xml: Annotated[
        Path | None,
        typer.Option("--jsbsim-xml", help="Write the JSBSim output directive for --listen here, then run."),
    ] = None,
    xplane: Annotated[
        str | None,
        typer.Option(
            "--xplane",
            help="HOST:PORT of X-Plane (its port 49000): subscribe there with RREF (else only DATA/RREF "
            "it already sends to --listen is read).",
        ),
    ] = None,
    rref_hz: Annotated[int, typer.Option("--rref-hz", help="RREF subscription rate [Hz].")] = 100,
) -> None:
    """Forward a flight simulator's own UDP output to `coham serve` as wire-format input
    (mappings and their sign conventions: coham.serve.bridge; X-Plane: use `coham serve --clock
    internal`). Ctrl-C stops it."""
    from coham.io import write_text
    from coham.serve.bridge import jsbsim_bridge, jsbsim_output_xml, xplane_bridge

    def hostport(flag: str, v: str) -> tuple[str, int]:
        host, _, port = v.rpartition(":")
        if not host or not port.isdigit():
            raise InputError(f"{flag}: expected HOST:PORT, got {v!r}")
        return host, int(port)

    try:
        src, dst = hostport("--listen", listen), hostport("--server", server)
        if simulator not in ("jsbsim", "xplane"):
            raise InputError(f"simulator: expected jsbsim or xplane, got {simulator!r}")
        if jsbsim_xml is not None:
            write_text(jsbsim_output_xml(src[0], src[1], 100.0), jsbsim_xml)
            console.print(
                f"wrote {jsbsim_xml}: load it with FGFDMExec.set_output_directive or <output file=...>"
            )
        if simulator == "jsbsim":
            bridge = jsbsim_bridge(src, dst)
        else:
            xp = hostport("--xplane", xplane) if xplane is not None else None
            bridge = xplane_bridge(src, dst, xplane=xp, freq_hz=rref_hz)
    except (CohamError, OSError) as e:
        raise _fail(e if isinstance(e, CohamError) else CohamError(f"--listen {listen}: {e}")) from None
    console.print(f"bridging {simulator} on {listen} to {server}")
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    finally:
        bridge.stop()
        console.print(f"forwarded {bridge.forwarded} samples")


@app.command("sweep")
def sweep_cmd(
    spec: Annotated[Path, typer.Argument(help="The sweep's TOML ([sweep], [grid], [random]).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Results: a Parquet dataset (folder).")],
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="An existing Dask scheduler (tcp://HOST:PORT).")
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", min=1, help="Local cluster: worker processes (default: cores).")
    ] = None,
    batch_size: Annotated[
        int | None, typer.Option("--batch-size", min=1, help="Runs per task (default: about 1 s of work).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Extend OUTPUT: run only what is not in it.")
    ] = False,
) -> None:
    """Sweep filters, config fields, logs and flights on Dask; one row per run (and per onset)."""
    from coham.sweep import load, sweep

    try:
        sp = load(spec)
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        bar = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeRemainingColumn(),
            console=console,
            transient=True,
        )
        with bar:
            task = bar.add_task("sweep", total=None)

            def update(done: int, total: int, note: str) -> None:
                bar.update(task, completed=done, total=total, description=escape(note))

            r = sweep(sp, output, scheduler, workers, batch_size, resume, progress=update)
    except CohamError as e:
        raise _fail(e) from None
    console.print(
        f"{r['runs']} runs ({r['skipped']} already in {escape(str(output))}), {r['batches']} batches "
        f"of {r['batch_size']}, {r['seconds']:.1f} s"
    )


@app.command("sweep-pareto")
def sweep_pareto_cmd(
    results: Annotated[Path, typer.Argument(help="A sweep's results (`coham sweep -o`).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The figure (.png, .svg or .pdf).")],
    x: Annotated[str, typer.Option("--x", help="Measure on x (lower is better).")] = "max_abs_mismatch_deg",
    y: Annotated[str, typer.Option("--y", help="Measure on y (lower is better).")] = "peak_cabin_rate_deg_s",
    fmt: FormatOpt = "table",
) -> None:
    """The sweep's trade-off: every run, and the Pareto front per filter (printed too)."""
    import pandas as pd

    from coham.sweep import read_results
    from coham.sweep.pareto import pareto_figure, pareto_front

    try:
        fmt = _check_format(fmt, False)
        runs, _ = read_results(results)
        try:
            fig = pareto_figure(runs, x, y)
        except KeyError as e:
            raise InputError(str(e.args[0])) from None
        if output.suffix.lower() not in (".png", ".svg", ".pdf"):
            raise InputError(f"{output}: expected a .png, .svg or .pdf file")
        output.parent.mkdir(parents=True, exist_ok=True)
        tmp = output.with_name(f".{output.name}.tmp{output.suffix}")
        fig.savefig(tmp, dpi=130)
        tmp.replace(output)
    except CohamError as e:
        raise _fail(e) from None
    swept = [c for c in runs.columns if "." in c]
    if fmt == "json":
        from coham.metrics import json_safe

        fronts = [
            {k: (None if pd.isna(v) else v) for k, v in r.items()}
            for filt, d in runs.groupby("filter", sort=True)
            for r in pareto_front(d, x, y)[["filter", *swept, x, y]].to_dict("records")
        ]
        echo(json.dumps(json_safe(fronts), indent=2, allow_nan=False))
        return
    table = Table(title=f"Pareto front ({x} against {y})", title_justify="left")
    for col in ["filter", *swept, x, y]:
        table.add_column(escape(col))
    for filt, d in runs.groupby("filter", sort=True):
        for _, r in pareto_front(d, x, y).iterrows():
            # A swept field the filter does not read is NaN in its rows (coham.sweep.spec).
            table.add_row(str(filt), *(f"{r[c]:g}" if pd.notna(r[c]) else "-" for c in [*swept, x, y]))
    _emit(table, fmt)
    console.print(f"wrote {escape(str(output))}")


@app.command("sweep-report")
def sweep_report_cmd(
    results: Annotated[Path, typer.Argument(help="A sweep's results (`coham sweep -o`).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The HTML report to write.")],
    run_id: Annotated[
        list[str] | None,
        typer.Option("--run-id", help="A run to report (repeatable; default: the Pareto front)."),
    ] = None,
    best: Annotated[int, typer.Option("--best", min=1, help="At most this many front runs per filter.")] = 3,
    x: Annotated[str, typer.Option("--x", help="Front measure on x.")] = "max_abs_mismatch_deg",
    y: Annotated[str, typer.Option("--y", help="Front measure on y.")] = "peak_cabin_rate_deg_s",
) -> None:
    """`coham report` of chosen configurations of a sweep (cued again, with Rocket Man on the
    same input for reference; the run files go beside the report)."""
    from coham.sweep import read_results
    from coham.sweep.engine import redo
    from coham.sweep.pareto import pareto_front
    from coham.viz.html import report

    try:
        runs, _ = read_results(results)
        ids = list(run_id or [])
        if not ids:
            for _, d in runs.groupby("filter", sort=True):
                front = pareto_front(d, x, y)
                ids += front["run_id"].iloc[:: max(1, len(front) // best)].head(best).tolist()
        run_dir = output.with_name(output.stem + "_runs")
        with console.status(f"cueing {len(ids)} run(s) again"):
            paths = redo(results, ids, run_dir)
        with console.status("writing the report"):
            path = report(paths, output)
    except CohamError as e:
        raise _fail(e) from None
    console.print(
        f"wrote {escape(str(path))} ({len(ids)} sweep runs and their Rocket Man; "
        f"run files in {escape(str(run_dir))})"
    )


def _flight_log(df) -> dict[str, Any]:
    """The cueing input of a simulated flight (the cueing does not act back on the aircraft)."""
    return {"t_s": df["t_s"], "nz_g": df["nz_pilot_g"], "stick_pitch_lbf": df["stick_pitch_lbf"]}


def _cue_flight_summaries(df, platform: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """Cue a simulated flight again on another platform (the flight does not depend on it)."""
    from coham.cueing import cue
    from coham.metrics import summarize

    log = _flight_log(df)
    return (
        summarize(cue(log, filter="rocketman", platform=platform)),
        summarize(cue(log, filter="coham", platform=platform)),
    )


def _every_filter(
    log: Any,
    platform: str | None,
    out_dir: Path,
    input_path: Path | None,
    stem: str,
    *,
    config: Path | None = None,
    options: dict[str, Any] | None = None,
    conditioning: str | None = None,
    bound_on_log: bool = False,
) -> tuple[dict[str, Any], list[Path], list[tuple[str, Any, dict[str, Any] | None]]]:
    """Cue ``log`` with every filter of the registry (each with its own configuration by the
    one precedence: ``config``, ``platform``, ``conditioning``), solve the peak-rate bound, write
    each run with its provenance (``out_dir/STEM_<filter>.parquet``) and compare them with
    Rocket Man as the reference. The bound is on Rocket Man's run as it was cued, or with
    ``bound_on_log`` on the log read as ``coham bound`` reads it (conditioned unless
    ``conditioning`` is off). Returns the comparison, the paths written and the runs."""
    from coham.bound import solve_bound
    from coham.cueing import cue
    from coham.io import write_table
    from coham.metrics import json_safe
    from coham.metrics.comparison import compare_runs

    opts = {k: v for k, v in (options or {}).items() if v is not None}
    runs, paths = [], []
    for name in FILTERS:
        cfg, platform_name = _config(name, platform, config, conditioning)
        with console.status(f"cueing with {name} on {platform_name}"):
            out = cue(log, config=cfg, source=str(input_path or "log"), **opts)
        dt_s = float(out.t_s.iloc[1] - out.t_s.iloc[0])
        meta = provenance.make(
            name,
            platform_name,
            cfg.to_dict(),
            input_path,
            1.0 / dt_s,
            input_options=out.attrs.get("input_options"),
        )
        paths.append(write_table(out, out_dir / f"{stem}_{name}.parquet", meta))
        runs.append((name, out, meta))
    bcfg, platform_name = _config(
        "rocketman", platform, config, ("off" if conditioning == "off" else "on") if bound_on_log else "off"
    )
    with console.status(f"solving the peak-rate bound on {platform_name}"):
        brun = _bound_input(log, bcfg, opts, str(input_path or "log")) if bound_on_log else runs[0][1]
        path, info = solve_bound(
            brun, "peak-rate", tilt=bcfg.platform, caz=(bcfg.caz.g_sim_g, bcfg.caz.half_width_deg)
        )
    meta = provenance.make(
        info["filter"],
        platform_name,
        bcfg.to_dict(),
        input_path,
        None,
        bound=json_safe(info),
        input_options=brun.attrs.get("input_options"),
    )
    paths.append(write_table(path, out_dir / f"{stem}_{info['filter']}.parquet", meta))
    runs.append((info["filter"], path, meta))
    return compare_runs(runs, "rocketman"), paths, runs


def _cue_all(
    input: Path,
    out_dir: Path,
    platform: str | None,
    config: Path | None,
    resample: float | None,
    map_: list[str] | None,
    nz_units: str | None,
    gaps: str,
    nz_prefilter_hz: float | None,
    conditioning: str | None,
) -> None:
    """``coham cue LOG --filter all -o DIR``: every filter and the bound on the log, the
    comparison printed and written (DIR/comparison.json), one report of every run."""
    from coham.io import read_table, write_text
    from coham.logs import column_mapping
    from coham.metrics import json_safe
    from coham.viz.html import report

    try:
        if out_dir.suffix.lower() in (".csv", ".parquet"):
            raise InputError(
                f"-o {out_dir}: with --filter all, expected a directory (every run goes into it)"
            )
        if out_dir.exists() and not out_dir.is_dir():
            raise InputError(f"-o {out_dir}: with --filter all, expected a directory; this is a file")
        options = {
            "resample_hz": resample,
            "columns": column_mapping(map_, config),
            "nz_units": nz_units,
            "gaps": gaps,
            "nz_prefilter_hz": nz_prefilter_hz,
        }
        with console.status(f"reading {escape(str(input))}"):
            log = read_table(input)
        c, paths, runs = _every_filter(
            log,
            platform,
            out_dir,
            input,
            input.stem,
            config=config,
            options=options,
            conditioning=conditioning,
            bound_on_log=True,
        )
        comparison = write_text(
            json.dumps(json_safe(c), indent=2, allow_nan=False), out_dir / "comparison.json"
        )
        with console.status("writing the report"):
            html = report(paths, out_dir / "report.html")
    except CohamError as e:
        raise _fail(e) from None
    platform_name = _config(None, platform, config)[1]
    console.print(
        _runs_table(c, f"every filter and the bound on {platform_name} (value and ratio to Rocket Man)")
    )
    _print_differences(c)
    _print_input_lines(runs)
    for p in paths:
        console.print(f"wrote {escape(str(p))}", soft_wrap=True, highlight=False)
    console.print(f"wrote {escape(str(comparison))}", soft_wrap=True, highlight=False)
    console.print(f"report: {escape(str(html.resolve()))}", soft_wrap=True, highlight=False)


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
    COHAM on Desdemona's drive limits and, for the same flight, on the ideal platform (the
    paper's algorithms as written); then every filter and the acausal bound on Desdemona's
    limits. ``--log`` cues the shipped example log instead."""
    from coham.cueing import cue
    from coham.io import read_table, write_table, write_text
    from coham.metrics import json_safe, summarize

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
                    meta = provenance.make(name, p, default_config(p, name).to_dict(), example_log_path())
                    write_table(out, out_dir / f"{p}_{name}.csv", meta)
                    pair.append(summarize(out))
                runs[p] = (pair[0], pair[1])
            flight, source, stem = data, example_log_path(), "example"
        else:
            from coham.sim import load_scenario, simulate

            sc = load_scenario("canyon")
            bar, update = progress_runner("flying one canyon round")
            with bar:
                df, summary = simulate(sc, platform="desdemona", progress=update)
            meta = provenance.make(
                "simulate",
                "desdemona",
                default_config("desdemona").to_dict(),
                None,
                120.0,
                scenario=sc.name,
                seed=None,
                rounds=1,
                filters=["rocketman", "coham"],
            )
            path = write_table(df, out_dir / "canyon.parquet", meta)
            write_text(json.dumps(json_safe(summary), indent=2), out_dir / "canyon.json")
            console.print(
                f"flew {sc.name}: {df.t_s.iloc[-1]:.0f} s at {summary['realtime_factor']:.0f}x real time; "
                f"aircraft G peaks {', '.join(f'{g:.1f}' for g in summary['g_peaks_g'])}"
            )
            console.print(f"wrote {path} and {out_dir / 'canyon.json'}")
            runs["ideal"] = _cue_flight_summaries(df, "ideal")
            runs["desdemona"] = (summary[PREFIXES["rocketman"]], summary[PREFIXES["coham"]])
            flight, source, stem = _flight_log(df), path, "desdemona"
        console.print(_comparison(runs))
        console.print(_onset_comparison(runs))
        c, every, _ = _every_filter(flight, "desdemona", out_dir, source, stem)
        console.print(
            _runs_table(c, "every filter and the bound on desdemona (value and ratio to Rocket Man)")
        )
    except CohamError as e:
        raise _fail(e) from None
    if not log:
        from coham.viz.html import report

        # Every run the demo compared: the flight (Rocket Man and COHAM, with the aircraft's
        # columns), then the others of the same log (coham-smooth, predictive, the bound).
        others = [p for p in every if not p.stem.endswith(("_rocketman", "_coham"))]
        with console.status("writing the report"):
            html_path = report([path, *others], out_dir / "report.html")
        console.print(f"report: {html_path.resolve()}")


def main() -> None:
    """Console entry point."""
    run_app(app)


from coham.experiment.cli import app as _experiment_app  # noqa: E402

app.add_typer(_experiment_app, name="experiment")

from coham.corpus.cli import app as _corpus_app  # noqa: E402

app.add_typer(_corpus_app, name="corpus")
