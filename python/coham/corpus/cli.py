"""``coham corpus``: make the corpus of realistic logs, and score every filter over it or over a
folder of your own logs."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from coham.cli_common import console, progress_runner
from coham.cli_common import fail as _fail
from coham.errors import CohamError, InputError
from coham.filters import GUARANTEED, NAMES  # GUARANTEED: the filters the guarantees are stated for

app = typer.Typer(
    help="The corpus of realistic logs (docs/corpus.md): make it, score the filters over it or "
    "over a folder of your own logs.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

DEFAULT_DIR = Path("out/corpus")
#: The filters scored by default: every filter of the registry (Rocket Man, the reference, is
#: always run).
DEFAULT_FILTERS = tuple(f for f in NAMES if f != "rocketman")


@app.command("make")
def make_cmd(
    folder: Annotated[Path, typer.Argument(help="Where to write the logs.")] = DEFAULT_DIR,
    log: Annotated[
        list[str] | None, typer.Option("--log", help="Only this log (repeatable; default: all).")
    ] = None,
) -> None:
    """Write the corpus (26 logs, deterministic; the JSBSim flights need coham[sim]). Logs already
    there and unchanged are kept."""
    from coham.corpus.build import BY_NAME, generate

    try:
        names = log or list(BY_NAME)
        with console.status("making the corpus") as status:
            files = generate(folder, names, progress=lambda n: status.update(f"making {n}"))
    except CohamError as e:
        raise _fail(e) from None
    console.print(f"{len(files)} logs in {escape(str(folder))} (docs/corpus.md)", soft_wrap=True)


def _pct(x: float | None) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.1f}"


def _num(x: Any, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}f}"


def verdicts(row: dict[str, Any]) -> dict[str, bool]:
    """The guarantees of one row (a filter on a log): CAZ kept where the arm can be followed,
    every drive limit, at the acceleration limit on at most 2 % of samples, all finite."""
    from coham.corpus.score import CAZ_TOL_DEG

    return {
        "caz": row["caz_excess_followable_deg"] <= CAZ_TOL_DEG,
        "limits": row["limit_violations"] == 0,
        "chatter": row["at_acc_limit_share"] <= 0.02,
        "finite": row["non_finite"] == 0,
    }


def table_of(df: Any, bound: bool) -> Table:
    """The per-log, per-filter score table."""
    t = Table(title="every filter on every log (Desdemona's limits unless --platform)", title_justify="left")
    for col, just in (
        ("log", "left"),
        ("filter", "left"),
        ("max |mismatch| [deg]", "right"),
        ("beyond CAZ where followable [deg]", "right"),
        ("at acc limit [%]", "right"),
        ("onset peak rate ÷ RM", "right"),
        *((("gap closed, rate", "right"), ("gap closed, |Ω·θ̇|", "right")) if bound else ()),
        ("guarantees", "left"),
    ):
        t.add_column(escape(col), justify=just, overflow="fold")
    for r in df.to_dict("records"):
        if r["filter"] == "bound":
            v = ""
        elif r["filter"] in GUARANTEED:
            bad = [k for k, ok in verdicts(r).items() if not ok]
            v = "kept" if not bad else "NOT: " + ", ".join(bad)
        else:
            v = ""
        t.add_row(
            escape(r["log"]),
            escape(r["filter"]),
            _num(r.get("max_abs_mismatch_deg")),
            _num(r.get("caz_excess_followable_deg"), 3),
            _pct(r.get("at_acc_limit_share")),
            _num(r.get("onset_peak_rate_ratio")),
            *((_num(r.get("gap_closed_rate")), _num(r.get("gap_closed_coriolis"))) if bound else ()),
            v,
        )
    return t


@app.command("score")
def score_cmd(
    folder: Annotated[
        Path, typer.Argument(help="A folder of logs (.csv, .parquet): the corpus, or your own.")
    ] = DEFAULT_DIR,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write the scores (.csv or .parquet).")
    ] = None,
    filter: Annotated[
        list[str] | None,
        typer.Option(
            "--filter", help=f"A filter to score (repeatable; default {', '.join(DEFAULT_FILTERS)})."
        ),
    ] = None,
    platform: Annotated[str, typer.Option("--platform", help="Platform preset.")] = "desdemona",
    config: Annotated[
        Path | None, typer.Option("--config", help="TOML overriding the preset's fields for every filter.")
    ] = None,
    bound: Annotated[
        bool, typer.Option("--bound", help="Also solve the bound per log: the gap each filter closes.")
    ] = False,
    conditioning: Annotated[
        str,
        typer.Option(
            "--conditioning",
            help="on (default: every filter and the bound on the same conditioned input), auto or off.",
        ),
    ] = "on",
    gaps: Annotated[
        str, typer.Option("--gaps", help="For your own logs: refuse, or bridge missing samples.")
    ] = "refuse",
    nz_units: Annotated[
        str | None,
        typer.Option("--nz-units", help="For your own logs: g or m/s2 for a nz column without unit."),
    ] = None,
) -> None:
    """Score filters over a folder of logs: the guarantees (CAZ kept where Rocket Man can follow
    the arm, drive limits, no chatter, finite) and with --bound the per-onset gap closed towards
    the acausal optimum. Exit status 1 when a guarantee of coham-smooth or predictive fails."""
    import pandas as pd

    from coham.config import canonical_platform, load_config
    from coham.corpus.score import find_logs, score_log

    try:
        platform = canonical_platform(platform, "--platform")  # any case: NASTAR is nastar
        if conditioning not in ("on", "auto", "off"):
            raise InputError(f"--conditioning: expected on, auto or off, got {conditioning!r}")
        overrides: dict[str, Any] = {"conditioning": {"mode": conditioning}}
        if config is not None:
            d = load_config(config, platform=platform).to_dict()
            d.pop("filter", None)
            overrides = {**d, "conditioning": {**d["conditioning"], "mode": conditioning}}
        options = {"gaps": gaps, **({"nz_units": nz_units} if nz_units else {})}
        logs = find_logs(folder, options)
        filters = list(filter or DEFAULT_FILTERS)
        rows: list[dict[str, Any]] = []
        bar, update = progress_runner("scoring")
        with bar:
            for i, log in enumerate(logs):
                update(i, len(logs))
                rows += score_log(log, filters, platform, overrides, bound)
            update(len(logs), len(logs))
        df = pd.DataFrame(rows)
        if output is not None:
            from coham.io import write_table

            write_table(df, output)
    except CohamError as e:
        raise _fail(e) from None
    console.print(table_of(df, bound))
    failed = [
        f"{r['log']} / {r['filter']}"
        for r in df.to_dict("records")
        if r["filter"] in GUARANTEED and not all(verdicts(r).values())
    ]
    if failed:
        console.print(f"guarantees not kept: {', '.join(failed)}", soft_wrap=True)
        raise typer.Exit(1)
    console.print(
        f"guarantees kept by {', '.join(f for f in filters if f in GUARANTEED) or 'no guaranteed filter'} "
        f"on {len(logs)} logs" + (f"; scores: {escape(str(output))}" if output else ""),
        soft_wrap=True,
    )
