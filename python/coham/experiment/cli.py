"""``coham experiment``: record, import, export and tabulate centrifuge experiment ratings.

Every command ends a failure the way the main CLI does: ``error: ...`` on stderr, exit status
2, no traceback (:func:`_guarded`), also for SQLite and file-system errors.
"""

from __future__ import annotations

import functools
import json
import sqlite3
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from coham.cli_common import console, echo
from coham.cli_common import err_console as err
from coham.cli_common import fail as _fail
from coham.errors import CohamError
from coham.experiment.storage import Conflict, ExperimentError, SaveError, Store

app = typer.Typer(
    help="Experiment ratings: MISC, AWS, PBWS, ALAC, AMS, preference.",
    no_args_is_help=True,
    rich_markup_mode=None,  # plain help: units in brackets are not markup
)

DbArg = Annotated[Path, typer.Argument(help="Experiment database (SQLite file).")]


def _guarded(command: Callable[..., None]) -> Callable[..., None]:
    """Run ``command`` so that coham's, SQLite's and the file system's errors end it with
    ``error: ...`` and exit status 2 rather than a traceback (scripts test the status, people
    read the message)."""

    @functools.wraps(command)
    def run(*args, **kwargs) -> None:
        try:
            command(*args, **kwargs)
        except CohamError as e:
            raise _fail(e) from None
        except sqlite3.Error as e:
            raise _fail(ExperimentError(f"database: {e}")) from None
        except OSError as e:
            raise _fail(ExperimentError(f"{e.filename or 'file'}: {e.strerror or e}")) from None

    return run


def paper_dataset() -> Path:
    """Folder of the shipped paper dataset (CSV)."""
    return Path(str(resources.files("coham.experiment") / "data" / "paper"))


def _open(db: Path | None, dataset: str | None) -> Store:
    from coham.experiment.csvio import import_files
    from coham.experiment.storage import Store

    if dataset is not None:
        if dataset != "paper":
            raise ExperimentError(f"dataset: expected 'paper', got {dataset!r}")
        store = Store.open(":memory:", create=True)
        import_files(store, [paper_dataset()])
        return store
    if db is None:
        raise ExperimentError("give a database file or --dataset paper")
    return Store.open(db)


def _write_tables(tabs, fmt: str, output: Path | None) -> None:
    """Tables as markdown, CSV or LaTeX (``terminal`` with an output file: markdown), to
    ``output`` (atomically) or stdout."""
    from coham.experiment.tables import RENDERERS
    from coham.io import write_text

    render = RENDERERS["markdown" if fmt == "terminal" else fmt]
    text = "\n".join(render(t) for t in tabs)
    if output is not None:
        write_text(text, output)
        console.print(f"wrote {output}")
    else:
        echo(text)


@app.command()
@_guarded
def init(db: DbArg) -> None:
    """Create a database (or bring an existing one to the current schema). A file that is not
    a coham database is refused, never written into."""
    from coham.experiment.storage import Store

    existed = db.exists()
    with Store.open(db, create=True) as s:
        if not existed:
            console.print(f"created {db} (schema version {s.version})")
        elif s.found_version != s.version:
            console.print(f"migrated {db} from schema version {s.found_version} to {s.version}")
        else:
            console.print(f"{db} is up to date (schema version {s.version})")


@app.command()
@_guarded
def schedule(
    subjects: Annotated[int, typer.Option("--subjects", "-n", help="Number of subjects (S1..Sn).")] = 3,
    conditions: Annotated[str, typer.Option("--conditions", help="Comma-separated, in order.")] = "rm,coham",
    training_days: Annotated[int, typer.Option(help="Training days after N1.")] = 2,
    db: Annotated[
        Path | None, typer.Option("--db", help="Also write the centrifuge rounds to this database.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print every round as JSON.")] = False,
) -> None:
    """Counterbalanced schedule like the paper's (C12121 / C21212 training, swapped R1/R2)."""
    from coham.experiment.schedule import make_schedule, schedule_table
    from coham.experiment.storage import Store

    rounds = make_schedule(subjects, tuple(c.strip() for c in conditions.split(",")), training_days)
    if db is not None:
        with Store.open(db) as s, s.transaction():
            for r in rounds:
                if r.simulator == "centrifuge":
                    s.add_round(r.subject, r.day, r.number, r.condition, r.comparison)
    if as_json:
        echo(json.dumps([r.__dict__ for r in rounds], indent=1))
        return
    from rich.table import Table

    tab = schedule_table(rounds)
    names = sorted({r.subject for r in rounds}, key=lambda s: (len(s), s))
    t = Table(title="Training and evaluation schedule (D = dome, C1 = rm, C2 = coham)", title_justify="left")
    t.add_column("day")
    for n in names:
        t.add_column(n)
    for day, per in tab.items():
        t.add_row(day, *(escape(per[n]) for n in names))
    console.print(t)
    if db is not None:
        console.print(f"wrote the centrifuge rounds to {db}")


@app.command("import")
@_guarded
def import_cmd(
    db: DbArg,
    files: Annotated[
        list[Path], typer.Argument(help="CSV files named by kind (rounds.csv, misc.csv, ...) or folders.")
    ],
    replace: Annotated[
        bool, typer.Option("--replace", help="Overwrite rows already stored (each is reported).")
    ] = False,
) -> None:
    """Import CSV files in one transaction: all rows or none. A key twice in the files, or one
    already stored (without --replace), refuses the whole import."""
    from coham.experiment.csvio import import_files
    from coham.experiment.storage import Store

    with Store.open(db) as s:
        result = import_files(s, files, replace=replace)
    for line in result.replaced:
        console.print(escape(line), highlight=False, soft_wrap=True)
    text = ", ".join(f"{n} {k}" for k, n in result.counts.items()) or "nothing"
    same = ", ".join(f"{n} {k}" for k, n in result.unchanged.items())
    console.print(f"imported {text}" + (f" ({same} already stored as they are)" if same else ""))


@app.command()
@_guarded
def export(db: DbArg, folder: Annotated[Path, typer.Argument(help="Folder for the CSV files.")]) -> None:
    """Export every kind to FOLDER/KIND.csv (the import format). A damaged database is refused
    whole rather than exported in part."""
    from coham.experiment.csvio import export_dir
    from coham.experiment.storage import Store

    with Store.open(db) as s:
        paths = export_dir(s, folder)
    console.print(f"wrote {len(paths)} files to {folder}")


@app.command()
@_guarded
def tables(
    db: Annotated[Path | None, typer.Argument(help="Experiment database.")] = None,
    dataset: Annotated[str | None, typer.Option("--dataset", help="'paper': the paper's own data.")] = None,
    fmt: Annotated[str, typer.Option("--format", help="terminal, markdown, csv or latex.")] = "terminal",
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Write to a file instead.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the totals as JSON.")] = False,
) -> None:
    """The paper's tables: MISC, MISC totals, AWS, PBWS, ALAC, AMS, overall preference."""
    from coham.experiment.tables import RENDERERS, compute_tables, to_rich

    if fmt not in ("terminal", *RENDERERS):
        raise ExperimentError(f"--format: expected terminal, markdown, csv or latex; got {fmt!r}")
    with _open(db, dataset) as s:
        tabs, totals = compute_tables(s)
    if as_json:
        echo(json.dumps(totals, indent=2))
        return
    if fmt == "terminal" and output is None:
        for t in tabs:
            console.print(to_rich(t))
        return
    _write_tables(tabs, fmt, output)


@app.command()
@_guarded
def attach(
    db: DbArg,
    run: Annotated[Path, typer.Argument(help="`coham cue` or `coham simulate` output for the round.")],
    subject: Annotated[str, typer.Option(help="Subject code.")],
    day: Annotated[str, typer.Option(help="Day label, e.g. N4.")],
    round_: Annotated[int, typer.Option("--round", help="Round number.")],
) -> None:
    """Link a run file to a round, for the objective measures. The run must be a cueing run
    of the round's condition (rm: filter rocketman, coham: filter coham)."""
    from coham.experiment.storage import Store

    if not run.exists():
        raise ExperimentError(f"{run}: no such file")
    with Store.open(db) as s:
        note = s.attach_run(subject, day, round_, run.resolve())
    if note:
        err.print(f"[yellow]warning:[/] {escape(note)}", highlight=False)
    console.print(f"attached {run} to {subject}/{day} round {round_}")


@app.command()
@_guarded
def objective(db: DbArg) -> None:
    """G-peaks above 2 G per subject and day, cabin rotation and rate per condition (JSON)."""
    from coham.experiment.objective import objective_measures
    from coham.experiment.storage import Store

    with Store.open(db) as s:
        echo(json.dumps(objective_measures(s), indent=2))


@app.command("predicted-msi")
@_guarded
def predicted_msi(
    db: Annotated[Path | None, typer.Argument(help="Experiment database.")] = None,
    dataset: Annotated[str | None, typer.Option("--dataset", help="'paper': the paper's own data.")] = None,
    scenario: Annotated[
        str, typer.Option("--scenario", help="The round flown (a shipped scenario).")
    ] = "canyon",
    platform: Annotated[str, typer.Option("--platform", help="Platform preset.")] = "desdemona",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """The sickness model's predicted MSI beside the measured MISC, round by round, each
    session's rounds in its own order of conditions (coham.experiment.predicted)."""
    from rich.table import Table

    from coham.config import canonical_platform
    from coham.experiment.predicted import predicted_vs_measured
    from coham.metrics import json_safe

    platform = canonical_platform(platform, "--platform")  # any case: NASTAR is nastar
    with _open(db, dataset) as s, console.status(f"flying {scenario} and predicting every session"):
        r = predicted_vs_measured(s, scenario, platform)
    if as_json:
        echo(json.dumps(json_safe(r), indent=2))
        return
    t = Table(title=f"Predicted MSI (SVC IN1, our {scenario} round on {platform}) against measured MISC")
    for col in ("condition", "rated rounds", "mean predicted MSI [%]", "mean MISC"):
        t.add_column(escape(col), justify="right")
    for c, v in r["by_condition"].items():
        t.add_row(c, str(v["rounds"]), f"{v['mean_predicted_msi_pct']:.2f}", f"{v['mean_misc']:.2f}")
    console.print(t)
    rho = r["spearman_rho"]
    n = sum(v["rounds"] for v in r["by_condition"].values())
    console.print(
        f"Spearman rank correlation over {n} rated rounds: "
        + (f"{rho:.2f} (p = {r['spearman_p']:.2g})" if rho is not None else "n/a")
    )
    console.print(escape(r["note"]))


class Unsaved(ExperimentError):
    """An answer the database would not take even after retries; the message shows it."""


def _commit(label: str, answer: str, save: Callable[[], object]) -> None:
    """Save one answer now. If the database cannot take it (:class:`SaveError`: locked by
    another writer for too long, full, read-only), say so showing the answer, and offer to try
    again; declining ends the session with the answer in the message, never lost silently.
    Refusals of the answer itself (:class:`ExperimentError`) pass to the caller to re-ask."""

    while True:
        try:
            save()
            return
        except SaveError as e:
            err.print(
                f"  [bold red]not saved:[/] {escape(label)} = {escape(answer)!r}: {escape(str(e))}",
                highlight=False,
            )
            try:
                again = typer.confirm("  try saving it again?", default=True)
            except typer.Abort:
                again = False
            if not again:
                raise Unsaved(
                    f"NOT SAVED: {label} = {answer!r} ({e}); enter it again with `coham experiment record`"
                ) from None


def _settle(label: str, answer: str, save: Callable[..., object]) -> None:
    """Save one answer without overwriting anything: ``save(only_new=True)``. If another
    session or an import stored this answer meanwhile with another value (:class:`Conflict`),
    show both and ask which to keep; replacing the stored one is said. Nothing is written
    without the operator seeing it."""

    try:
        _commit(label, answer, lambda: save(only_new=True))
    except Conflict as c:
        err.print(
            f"  [bold yellow]{escape(label)}: stored meanwhile (by another session or an import) as "
            f"{escape(c.stored)}; you entered {escape(c.given)}[/]",
            highlight=False,
        )
        while True:
            try:
                keep = typer.prompt(f"  keep the stored {c.stored} or yours {c.given}? [stored/mine]").strip()
            except typer.Abort:
                keep = "stored"
            if keep in ("stored", "mine"):
                break
            err.print("  [red]expected stored or mine[/] — try again", highlight=False)
        if keep == "mine":
            _commit(label, answer, lambda: save(only_new=False))
            err.print(f"  replaced {escape(label)}: {escape(c.stored)} -> {escape(c.given)}", highlight=False)
        else:
            err.print(f"  kept {escape(label)} = {escape(c.stored)}", highlight=False)


def _ask(label: str, save, allowed: str, still_missing: Callable[[], bool] | None = None) -> str | None:
    """Prompt until ``save(answer, only_new=...)`` accepts it; the store validates and commits
    each entry, never over an answer stored meanwhile (:func:`_settle`). ``still_missing`` is
    asked first: an answer another session or an import stored since is not asked again."""
    if still_missing is not None and not still_missing():
        console.print(f"  {escape(label)}: stored meanwhile by another session or an import, not asked")
        return None
    while True:
        answer = typer.prompt(f"{label} [{allowed}]").strip()
        try:
            _settle(label, answer, lambda only_new, a=answer: save(a, only_new=only_new))
            return answer
        except Unsaved:
            raise
        except ExperimentError as e:
            err.print(f"  [red]{escape(str(e))}[/] — try again", highlight=False)


def _missing(store: Store, table: str, sess: int, comp: str, **keys: str) -> bool:
    where = " AND ".join(f"{k} = ?" for k in keys)
    sql = f"SELECT 1 FROM {table} WHERE session_id = ? AND comparison = ?" + (
        f" AND {where}" if where else ""
    )
    return not store.query(sql, (sess, comp, *keys.values()))


def _questionnaire(store: Store, subject: str, day: str, sess: int, comp: str) -> None:
    """The evaluation questionnaire of one comparison; asks only what is not recorded yet
    (looked up again before each question: another session may be answering too)."""
    from coham.experiment import scales

    order = store.comparison_order(sess, comp)
    console.print(f"comparison {comp}: first = {order[0]}, second = {order[1]}")

    def missing(table: str, **keys: str) -> Callable[[], bool]:
        return lambda: _missing(store, table, sess, comp, **keys)

    for cond in dict.fromkeys(order) or scales.PAPER_CONDITIONS:
        for m in scales.AWS_METRICS:
            if _missing(store, "aws", sess, comp, condition=cond, metric=m):
                _ask(
                    f"{comp} AWS {m} with {cond}",
                    lambda a, only_new, c=cond, m=m: store.record_aws(
                        subject, day, comp, c, m, a, only_new=only_new
                    ),
                    "0-5",
                    missing("aws", condition=cond, metric=m),
                )
    for cat in scales.PBWS_CATEGORIES:
        if _missing(store, "pbws", sess, comp, category=cat):
            _ask(
                f"{comp} PBWS {cat}: preferred",
                lambda a, only_new, c=cat: store.record_pbws(subject, day, comp, c, a, only_new=only_new),
                "first/second/neither",
                missing("pbws", category=cat),
            )
    for cond in dict.fromkeys(order) or scales.PAPER_CONDITIONS:
        if _missing(store, "alac", sess, comp, condition=cond):
            _ask(
                f"{comp} ALAC with {cond}",
                lambda a, only_new, c=cond: store.record_alac(subject, day, comp, c, a, only_new=only_new),
                "0-5",
                missing("alac", condition=cond),
            )
    if _missing(store, "ams", sess, comp):
        while True:
            exp = typer.prompt(f"{comp} AMS body tilt experienced with [none/first/second/both]").strip()
            bands = {}
            if exp != "none":
                for d in scales.AMS_DIRECTIONS:
                    bands[d] = typer.prompt(f"{comp} AMS {d} [none/0-5/5-10/>10]", default="none").strip()
            shown = " ".join([exp, *(f"{d}={b}" for d, b in bands.items())])
            try:
                _settle(
                    f"{comp} AMS",
                    shown,
                    lambda only_new, e=exp, b=bands: store.record_ams(
                        subject, day, comp, e, only_new=only_new, **b
                    ),
                )
                break
            except Unsaved:
                raise
            except ExperimentError as e:
                err.print(f"  [red]{escape(str(e))}[/] — try again", highlight=False)
    if _missing(store, "preference", sess, comp):
        _ask(
            f"{comp} overall preference",
            lambda a, only_new: store.record_preference(subject, day, comp, a, only_new=only_new),
            "first/second/none",
            missing("preference"),
        )


@app.command()
@_guarded
def record(
    db: DbArg,
    subject: Annotated[str, typer.Option(help="Subject code.")],
    day: Annotated[str, typer.Option(help="Day label, e.g. N4.")],
) -> None:
    """Enter ratings during a session, validated one by one and saved at once. Asks only for
    what is missing, so it can be resumed. A MISC of 5 or more aborts the session. Another
    process writing (an import) makes a save wait; an answer that cannot be saved is shown."""
    from coham.experiment.storage import Store

    with Store.open(db) as store:
        sess = store.session_id(subject, day, create=False)
        try:
            _record(store, subject, day, sess)
        except typer.Abort:
            raise ExperimentError(
                f"input ended before {subject}/{day} was complete; every answer given so far is "
                "saved, run record again to go on"
            ) from None


def _record(store: Store, subject: str, day: str, sess: int) -> None:
    """The MISC ratings of every flown round, then the questionnaire of each comparison. Each
    answer is looked up again before it is asked and saved only where it is still missing, so
    a second session or an import on the same subject and day loses nothing (a different value
    stored meanwhile is shown beside the new one, and the operator chooses)."""
    from coham.experiment import scales

    rounds = store.query("SELECT * FROM round WHERE session_id = ? ORDER BY number", (sess,))

    def missing(round_id: int, point: str) -> bool:
        return not store.query("SELECT 1 FROM misc WHERE round_id = ? AND point = ?", (round_id, point))

    for r in rounds:
        flown = store.query("SELECT flown FROM round WHERE id = ?", (r["id"],))
        if not (flown and flown[0]["flown"]):
            continue  # not flown, or no longer (an abort stored meanwhile)
        cond = scales.PAPER_LABEL.get(r["condition"], r["condition"])
        label = f"{subject}/{day} round {r['number']} ({cond})"
        for point in scales.MISC_POINTS:
            if missing(r["id"], point):
                _ask(
                    f"{label}: MISC at {point}",
                    lambda a, only_new, n=r["number"], p=point: store.record_misc(
                        subject, day, n, p, a, only_new=only_new
                    ),
                    "0-10",
                    lambda rid=r["id"], p=point: missing(rid, p),
                )
        s = store.query("SELECT aborted, aborted_after_round FROM session WHERE id = ?", (sess,))[0]
        if s["aborted"]:
            console.print(
                f"[bold]session aborted after round {s['aborted_after_round']} "
                f"(MISC >= {scales.MISC_ABORT}): no further rounds[/]"
            )
            return
    for comp in sorted({r["comparison"] for r in rounds if r["comparison"]}):
        _questionnaire(store, subject, day, sess, comp)
    console.print(f"recorded {subject}/{day}")


# -- tilt detection: the CAZ from data ---------------------------------------------------


def _numbers(text: str, option: str, kind: type = float) -> list:
    """A comma-separated list of numbers, refused naming the option and the item."""
    out = []
    for item in (x.strip() for x in text.split(",")):
        try:
            out.append(kind(item))
        except ValueError:
            what = "integers" if kind is int else "numbers"
            raise ExperimentError(
                f"{option}: expected comma-separated {what}, got {item!r} in {text!r}"
            ) from None
    return out


def _progress(label: str, total: int):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    bar = Progress(
        TextColumn(label),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=err,
        transient=True,
    )
    task = bar.add_task(label, total=total)
    return bar, task


@app.command("tilt-protocol")
@_guarded
def tilt_protocol(
    output: Annotated[Path, typer.Option("-o", "--output", help="Folder for tilt_trials.csv and commands/.")],
    subjects: Annotated[int, typer.Option("--subjects", "-n", help="Number of subjects (S1..Sn).")] = 6,
    g_levels: Annotated[str, typer.Option("--g-levels", help="G-levels [G], comma-separated.")] = "1,1.4",
    axes: Annotated[str, typer.Option("--axes", help="pitch and/or roll, comma-separated.")] = "pitch,roll",
    rates: Annotated[str, typer.Option("--rates", help="Tilt rates [deg/s], comma-separated.")] = "0.4",
    max_tilt_deg: Annotated[float, typer.Option("--max-tilt-deg", help="Maximum tilt [deg].")] = 20.0,
    repeats: Annotated[int, typer.Option("--repeats", help="Repeats of each axis x direction x rate.")] = 3,
    catch_frac: Annotated[float, typer.Option("--catch-frac", help="Share of catch trials per block.")] = 0.1,
    yaw_rate_deg_s: Annotated[
        float, typer.Option("--yaw-rate-deg-s", help="Add a 1 G block with the cabin yawing [deg/s].")
    ] = 0.0,
    platform: Annotated[str, typer.Option("--platform", help="Platform preset (limits).")] = "desdemona",
    rate_hz: Annotated[float, typer.Option("--rate-hz", help="Command sample rate [Hz].")] = 20.0,
    settle_s: Annotated[float, typer.Option("--settle-s", help="Settling at the G-level [s].")] = 30.0,
    hold_s: Annotated[float, typer.Option("--hold-s", help="Hold at the maximum tilt [s].")] = 5.0,
    fmt: Annotated[str, typer.Option("--format", help="Command files: parquet or csv.")] = "parquet",
    seed: Annotated[int, typer.Option("--seed", help="Seed of the trial order.")] = 0,
) -> None:
    """Randomised, counterbalanced tilt-detection trials and each trial's platform motion."""
    from coham.config import canonical_platform
    from coham.errors import ConfigError
    from coham.experiment.tilt_protocol import make_trials, write_protocol

    try:
        platform = canonical_platform(platform, "--platform")  # any case: NASTAR is nastar
    except ConfigError as e:
        raise ExperimentError(str(e)) from None
    if fmt not in ("parquet", "csv"):
        raise ExperimentError(f"--format: expected parquet or csv, got {fmt!r}")
    if not 1 <= rate_hz <= 1000:
        raise ExperimentError(f"--rate-hz: expected 1-1000 [Hz], got {rate_hz:g}")
    if settle_s < 0 or hold_s < 0:
        raise ExperimentError("--settle-s and --hold-s: expected 0 or more [s]")
    trials = make_trials(
        subjects,
        _numbers(g_levels, "--g-levels"),
        [a.strip() for a in axes.split(",")],
        _numbers(rates, "--rates"),
        max_tilt_deg,
        repeats,
        catch_frac,
        seed,
        yaw_rate_deg_s,
    )
    bar, task = _progress("command files", len(trials))
    with bar:
        paths = write_protocol(
            trials,
            output,
            platform,
            rate_hz,
            settle_s,
            hold_s,
            yaw_rate_deg_s=yaw_rate_deg_s,
            suffix=f".{fmt}",
            progress=lambda: bar.advance(task),
        )
    n_catch = sum(t.catch for t in trials)
    console.print(
        f"wrote {paths[0]} ({len(trials)} trials, {n_catch} catch) and {len(paths) - 1} command files "
        f"in {output / 'commands'}"
    )


@app.command()
@_guarded
def thresholds(
    db: DbArg,
    method: Annotated[str, typer.Option("--method", help="median, psychometric or all.")] = "all",
    function: Annotated[str, typer.Option("--function", help="Psychometric F: gauss or weibull.")] = "gauss",
    direction_errors: Annotated[
        str, typer.Option("--direction-errors", help="In the fit: detected or censored.")
    ] = "detected",
    n_boot: Annotated[int, typer.Option("--boot", help="Bootstrap resamples over subjects.")] = 2000,
    seed: Annotated[int, typer.Option("--seed", help="Bootstrap seed.")] = 0,
    level: Annotated[float, typer.Option("--ci", help="Confidence level of the intervals.")] = 0.95,
    as_json: Annotated[bool, typer.Option("--json", help="Print thresholds and subjects as JSON.")] = False,
    fmt: Annotated[str, typer.Option("--format", help="terminal, markdown, csv or latex.")] = "terminal",
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Write the tables to a file.")] = None,
    per_subject: Annotated[bool, typer.Option("--per-subject", help="Also the per-subject table.")] = False,
    figure: Annotated[Path | None, typer.Option("--figure", help="Write a figure (PNG).")] = None,
    caz_table: Annotated[
        Path | None, typer.Option("--caz-table", help="Write a [caz] TOML table for the filters.")
    ] = None,
    margin_deg: Annotated[
        float | None, typer.Option("--margin-deg", help="CAZ: threshold less M [deg].")
    ] = None,
    margin_frac: Annotated[
        float | None, typer.Option("--margin-frac", help="CAZ: threshold times (1 - F).")
    ] = None,
    axis: Annotated[
        str,
        typer.Option(
            "--axis",
            help="CAZ: pitch or roll (that axis's thresholds only) or min (the minimum over both; "
            "the default, as before this option).",
        ),
    ] = "min",
) -> None:
    """Tilt-detection thresholds per subject and population (axis, condition, G-level), by the
    median angle at detection and by a psychometric ML fit with bootstrap CIs over subjects;
    optionally a figure and the CAZ table they imply (default margin: lower CI bound)."""
    from coham.experiment import tilt, tilt_report
    from coham.experiment.storage import Store
    from coham.experiment.tables import RENDERERS, to_rich

    methods = {"all": tilt.METHODS, "median": ("median", "median-correct"), "psychometric": ("psychometric",)}
    if method not in methods:
        raise ExperimentError(f"--method: expected median, psychometric or all; got {method!r}")
    if function not in tilt.FUNCTIONS:
        raise ExperimentError(f"--function: expected gauss or weibull, got {function!r}")
    if direction_errors not in ("detected", "censored"):
        raise ExperimentError(f"--direction-errors: expected detected or censored, got {direction_errors!r}")
    if not 0 <= n_boot <= 100_000:
        raise ExperimentError(f"--boot: expected 0-100000 resamples, got {n_boot}")
    if not 0.5 <= level < 1:
        raise ExperimentError(f"--ci: expected a level in [0.5, 1), got {level:g}")
    if fmt not in ("terminal", *RENDERERS):
        raise ExperimentError(f"--format: expected terminal, markdown, csv or latex; got {fmt!r}")
    if axis not in tilt_report.AXES:
        raise ExperimentError(f"--axis: expected one of {', '.join(tilt_report.AXES)}, got {axis!r}")
    if axis != "min" and caz_table is None:
        raise ExperimentError("--axis: only with --caz-table")
    with Store.open(db) as s:
        df = tilt.trials_frame(s)
    result = tilt.analyse(df, methods[method], function, direction_errors, n_boot, seed, level)
    flagged = {}
    for t in result["subjects"]:
        if t.get("at_bounds") or t.get("converged") is False:
            flagged[t["subject"]] = ", ".join(t.get("at_bounds") or []) or "did not converge"
    for subject, what in flagged.items():
        err.print(
            f"[yellow]warning:[/] subject {escape(subject)}: the psychometric fit ends on a bound ({what}); "
            "check the subject's trials (--per-subject, --json)",
            highlight=False,
        )
    if caz_table is not None:
        text = tilt_report.caz_toml(result, str(db), None, margin_deg, margin_frac, axis)
        tilt_report.write_caz_table(caz_table, text)
        err.print(f"wrote {caz_table}", highlight=False)
    elif margin_deg is not None or margin_frac is not None:
        raise ExperimentError("--margin-deg/--margin-frac: only with --caz-table")
    if figure is not None:
        tilt_report.figure(df, result, figure)
        err.print(f"wrote {figure}", highlight=False)
    if as_json:
        echo(json.dumps(result, indent=1, allow_nan=False))
        return
    tabs = [tilt_report.threshold_table(result)] + (
        [tilt_report.subject_table(result)] if per_subject else []
    )
    if fmt == "terminal" and output is None:
        for t in tabs:
            console.print(to_rich(t))
        for fa in result["false_alarms"]:
            console.print(
                f"catch trials {fa['condition']} {fa['g_level_g']:g} G: "
                f"{fa['n_false_alarms']} false alarm(s) "
                f"in {fa['n_catch']} ({fa['false_alarm_rate']:.0%})",
                highlight=False,
            )
        return
    _write_tables(tabs, fmt, output)


@app.command("tilt-power")
@_guarded
def tilt_power(
    subjects: Annotated[
        str, typer.Option("--subjects", help="Subject counts, comma-separated.")
    ] = "4,6,8,12,16",
    trials: Annotated[str, typer.Option("--trials", help="Trials per subject and G-level.")] = "10,20",
    studies: Annotated[int, typer.Option("--studies", help="Simulated studies per point.")] = 100,
    threshold_deg: Annotated[
        float, typer.Option("--threshold-deg", help="Mean threshold at 1 G [deg].")
    ] = 5.0,
    g_effect: Annotated[float, typer.Option("--g-effect-deg-per-g", help="G effect [deg/G].")] = -2.0,
    sd_between: Annotated[float, typer.Option("--sd-between-deg", help="Between-subject SD [deg].")] = 1.0,
    slope_sd: Annotated[
        float, typer.Option("--slope-sd-deg-per-g", help="Between-subject SD of the G effect [deg/G].")
    ] = 1.0,
    spread_deg: Annotated[float, typer.Option("--spread-deg", help="Trial-to-trial SD [deg].")] = 1.5,
    lapse: Annotated[float, typer.Option("--lapse", help="Lapse rate (no response).")] = 0.02,
    false_alarm: Annotated[float, typer.Option("--false-alarm", help="False-alarm rate per trial.")] = 0.03,
    g_levels: Annotated[str, typer.Option("--g-levels", help="G-levels [G], comma-separated.")] = "1,1.4",
    alpha: Annotated[float, typer.Option("--alpha", help="Significance level (two-sided).")] = 0.05,
    target: Annotated[float, typer.Option("--target", help="Target power.")] = 0.8,
    method: Annotated[str, typer.Option("--method", help="psychometric or median.")] = "psychometric",
    seed: Annotated[int, typer.Option("--seed", help="Seed of the simulation.")] = 0,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
    figure: Annotated[
        Path | None, typer.Option("--figure", help="Write power against subjects (PNG).")
    ] = None,
) -> None:
    """Simulate tilt-detection studies: the power to detect a G effect on the threshold, per
    number of subjects and trials (paired t-test of the subjects' slopes against G)."""
    from coham.experiment.tilt_power import Assumptions, power_curve, power_figure

    if method not in ("psychometric", "median"):
        raise ExperimentError(f"--method: expected psychometric or median, got {method!r}")
    a = Assumptions(
        threshold_deg,
        g_effect,
        sd_between,
        slope_sd,
        spread_deg,
        lapse,
        false_alarm,
        tuple(_numbers(g_levels, "--g-levels")),
    )
    ns, ts = _numbers(subjects, "--subjects", int), _numbers(trials, "--trials", int)
    bar, task = _progress("simulated studies", len(ns) * len(ts) * max(studies, 1))
    with bar:
        result = power_curve(
            ns,
            ts,
            a,
            studies,
            alpha,
            target,
            method,
            seed,
            lambda d, n: bar.update(task, completed=d, total=n),
        )
    if figure is not None:
        power_figure(result, figure)
        err.print(f"wrote {figure}", highlight=False)
    if as_json:
        echo(json.dumps(result, indent=1, allow_nan=False))
        return
    from rich.table import Table

    t = Table(
        title=f"Power to detect a G effect of {g_effect:g} deg/G (alpha {alpha:g})", title_justify="left"
    )
    for c in ("subjects", "trials per G-level", "power", "95% CI"):
        t.add_column(c, justify="right")
    for r in result["power"]:
        t.add_row(
            str(r["n_subjects"]),
            str(r["trials_per_g_level"]),
            f"{r['power']:.2f}",
            f"{r['ci_low']:.2f}-{r['ci_high']:.2f}",
        )
    console.print(t)
    for k, n in result["required_subjects"].items():
        console.print(
            f"{k} trials per G-level: "
            + (
                f"{n} subjects reach {target:.0%} power"
                if n
                else f"none of {subjects} reach {target:.0%} power"
            ),
            highlight=False,
        )
