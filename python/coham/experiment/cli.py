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

from coham.cli_common import console
from coham.cli_common import err_console as err
from coham.cli_common import fail as _fail
from coham.errors import CohamError
from coham.experiment import scales
from coham.experiment.csvio import export_dir, import_files
from coham.experiment.objective import objective_measures
from coham.experiment.schedule import make_schedule, schedule_table
from coham.experiment.storage import ExperimentError, SaveError, Store
from coham.experiment.tables import RENDERERS, compute_tables, to_rich
from coham.io import write_text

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
    if dataset is not None:
        if dataset != "paper":
            raise ExperimentError(f"dataset: expected 'paper', got {dataset!r}")
        store = Store.open(":memory:", create=True)
        import_files(store, [paper_dataset()])
        return store
    if db is None:
        raise ExperimentError("give a database file or --dataset paper")
    return Store.open(db)


@app.command()
@_guarded
def init(db: DbArg) -> None:
    """Create a database (or bring an existing one to the current schema). A file that is not
    a coham database is refused, never written into."""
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
    rounds = make_schedule(subjects, tuple(c.strip() for c in conditions.split(",")), training_days)
    if db is not None:
        with Store.open(db) as s, s.transaction():
            for r in rounds:
                if r.simulator == "centrifuge":
                    s.add_round(r.subject, r.day, r.number, r.condition, r.comparison)
    if as_json:
        typer.echo(json.dumps([r.__dict__ for r in rounds], indent=1))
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
    if fmt not in ("terminal", *RENDERERS):
        raise ExperimentError(f"--format: expected terminal, markdown, csv or latex; got {fmt!r}")
    with _open(db, dataset) as s:
        tabs, totals = compute_tables(s)
    if as_json:
        typer.echo(json.dumps(totals, indent=2))
        return
    if fmt == "terminal" and output is None:
        for t in tabs:
            console.print(to_rich(t))
        return
    render = RENDERERS["markdown" if fmt == "terminal" else fmt]
    text = "\n".join(render(t) for t in tabs)
    if output is not None:
        write_text(text, output)
        console.print(f"wrote {output}")
    else:
        typer.echo(text)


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
    with Store.open(db) as s:
        typer.echo(json.dumps(objective_measures(s), indent=2))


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


def _ask(label: str, save, allowed: str) -> str:
    """Prompt until ``save(answer)`` accepts it; the store validates and commits each entry."""
    while True:
        answer = typer.prompt(f"{label} [{allowed}]").strip()
        try:
            _commit(label, answer, lambda a=answer: save(a))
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
    """The evaluation questionnaire of one comparison; asks only what is not recorded yet."""
    order = store.comparison_order(sess, comp)
    console.print(f"comparison {comp}: first = {order[0]}, second = {order[1]}")
    for cond in scales.CONDITIONS:
        for m in scales.AWS_METRICS:
            if _missing(store, "aws", sess, comp, condition=cond, metric=m):
                _ask(
                    f"{comp} AWS {m} with {cond}",
                    lambda a, c=cond, m=m: store.record_aws(subject, day, comp, c, m, a),
                    "0-5",
                )
    for cat in scales.PBWS_CATEGORIES:
        if _missing(store, "pbws", sess, comp, category=cat):
            _ask(
                f"{comp} PBWS {cat}: preferred",
                lambda a, c=cat: store.record_pbws(subject, day, comp, c, a),
                "first/second/neither",
            )
    for cond in scales.CONDITIONS:
        if _missing(store, "alac", sess, comp, condition=cond):
            _ask(
                f"{comp} ALAC with {cond}",
                lambda a, c=cond: store.record_alac(subject, day, comp, c, a),
                "0-5",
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
                _commit(
                    f"{comp} AMS", shown, lambda e=exp, b=bands: store.record_ams(subject, day, comp, e, **b)
                )
                break
            except Unsaved:
                raise
            except ExperimentError as e:
                err.print(f"  [red]{escape(str(e))}[/] — try again", highlight=False)
    if _missing(store, "preference", sess, comp):
        _ask(
            f"{comp} overall preference",
            lambda a: store.record_preference(subject, day, comp, a),
            "first/second/none",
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
    """The MISC ratings of every flown round, then the questionnaire of each comparison."""
    rounds = store.query("SELECT * FROM round WHERE session_id = ? ORDER BY number", (sess,))
    rated = store.query(
        "SELECT m.round_id, m.point FROM misc m JOIN round r ON r.id = m.round_id WHERE r.session_id = ?",
        (sess,),
    )
    have = {(r["round_id"], r["point"]) for r in rated}
    for r in rounds:
        if not r["flown"]:
            continue
        cond = scales.PAPER_LABEL.get(r["condition"], r["condition"])
        label = f"{subject}/{day} round {r['number']} ({cond})"
        for point in scales.MISC_POINTS:
            if (r["id"], point) not in have:
                _ask(
                    f"{label}: MISC at {point}",
                    lambda a, n=r["number"], p=point: store.record_misc(subject, day, n, p, a),
                    "0-10",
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
