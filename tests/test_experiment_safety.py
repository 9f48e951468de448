"""Experiment database under faults: concurrent writers, repeated and malformed imports,
files that are not coham databases, subject codes typed differently, runs of the wrong kind.
"""

from __future__ import annotations

import multiprocessing as mp
import shutil
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import coham
import pytest
from coham import provenance
from coham.cli import app
from coham.errors import ConfigError, InputError
from coham.experiment import Store
from coham.experiment import storage as storage_mod
from coham.experiment.cli import paper_dataset
from coham.experiment.csvio import KINDS, export_dir, import_files
from coham.experiment.schema import MIGRATIONS, SCHEMA_VERSION
from coham.experiment.storage import APPLICATION_ID, ExperimentError, SaveError, normalise_label
from coham.io import write_table
from typer.testing import CliRunner

runner = CliRunner()
PAPER = paper_dataset()

# -- helpers ------------------------------------------------------------------------------

#: Holds the write lock of a database (BEGIN IMMEDIATE) until a line arrives on stdin or the
#: given seconds pass; prints "locked" once it holds it.
LOCK_HOLDER = """
import select, sqlite3, sys
c = sqlite3.connect(sys.argv[1], isolation_level=None, timeout=10)
c.execute("BEGIN IMMEDIATE")
print("locked", flush=True)
select.select([sys.stdin], [], [], float(sys.argv[2]))
c.execute("COMMIT")
"""


class LockHolder:
    """Another process holding the write lock, as a long import would."""

    def __init__(self, db: Path, seconds: float) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-c", LOCK_HOLDER, str(db), str(seconds)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stdout.readline().strip() == "locked"

    def release(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.write("go\n")
            self.proc.stdin.flush()
        self.proc.wait(10)


def dump(db: str | Path) -> dict[str, list[tuple]]:
    """Every table's rows by natural keys (subject code, day, ...; no row ids), sorted, plus
    the file's marks: what "the same database" means for a round trip."""
    con = sqlite3.connect(db)
    j = "JOIN session s ON s.id = x.session_id JOIN subject j ON j.id = s.subject_id"
    out = {
        "marks": [tuple(con.execute(f"PRAGMA {p}").fetchone() for p in ("user_version", "application_id"))],
        "subject": con.execute("SELECT code, notes FROM subject").fetchall(),
        "session": con.execute(
            "SELECT j.code, x.day, x.simulator, x.aborted, x.aborted_after_round FROM session x "
            "JOIN subject j ON j.id = x.subject_id"
        ).fetchall(),
        "round": con.execute(
            "SELECT j.code, s.day, s.simulator, x.number, x.condition, x.comparison, x.flown, x.run_path "
            f"FROM round x {j}"
        ).fetchall(),
        "misc": con.execute(
            "SELECT j.code, s.day, r.number, m.point, m.score FROM misc m JOIN round r ON "
            "r.id = m.round_id JOIN session s ON s.id = r.session_id JOIN subject j ON j.id = s.subject_id"
        ).fetchall(),
        "comment": con.execute(f"SELECT j.code, s.day, x.comparison, x.text FROM comment x {j}").fetchall(),
    }
    for t in ("aws", "pbws", "alac", "ams", "preference"):
        cols = [r[1] for r in con.execute(f"PRAGMA table_info({t})") if r[1] != "session_id"]
        sel = ", ".join(f'x."{c}"' for c in cols)
        out[t] = con.execute(f"SELECT j.code, s.day, {sel} FROM {t} x {j}").fetchall()
    con.close()
    return {k: sorted(v, key=repr) for k, v in out.items()}


def paper_db(path: Path) -> Path:
    with Store.open(path, create=True) as s:
        import_files(s, [PAPER])
    return path


def write_kind(folder: Path, kind: str, text: str | bytes) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{kind}.csv"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def split_by_subject(folder: Path, subjects: set[str]) -> Path:
    """The paper's files with only the rows of ``subjects``."""
    for f in PAPER.glob("*.csv"):
        lines = f.read_text().splitlines()
        keep = [lines[0]] + [ln for ln in lines[1:] if ln.split(",")[0] in subjects]
        write_kind(folder, f.stem, "\n".join(keep) + "\n")
    return folder


# -- 1. concurrency -----------------------------------------------------------------------


def test_database_is_wal_with_busy_timeout_and_application_id(tmp_path):
    with Store.open(tmp_path / "e.db", create=True) as s:
        assert s.conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert s.conn.execute("PRAGMA busy_timeout").fetchone()[0] == int(storage_mod.BUSY_TIMEOUT_S * 1000)
        assert s.conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID == 0x434F484D
        assert s.version == SCHEMA_VERSION


def _import_in_child(db: str, folder: str, start, results) -> None:
    start.wait()
    try:
        with Store.open(db) as s:
            import_files(s, [folder])
        results.put((folder, "ok"))
    except Exception as e:  # reported to the parent, which asserts on it
        results.put((folder, f"{type(e).__name__}: {e}"))


def _import_concurrently(db: Path, folders: list[Path]) -> dict[str, str]:
    """Two processes import at once while a third holds the write lock, so both must wait."""
    ctx = mp.get_context("fork")
    start, results = ctx.Barrier(len(folders) + 1), ctx.Queue()
    holder = LockHolder(db, 10)
    procs = [ctx.Process(target=_import_in_child, args=(str(db), str(f), start, results)) for f in folders]
    for p in procs:
        p.start()
    start.wait()
    time.sleep(0.3)  # both are now waiting for the lock
    holder.release()
    out = dict(results.get(timeout=30) for _ in procs)
    for p in procs:
        p.join(10)
    return out


def test_two_processes_importing_at_once_both_succeed(tmp_path):
    db = tmp_path / "e.db"
    Store.open(db, create=True).close()
    a = split_by_subject(tmp_path / "a", {"S1"})
    b = split_by_subject(tmp_path / "b", {"S2", "S3"})
    assert _import_concurrently(db, [a, b]) == {str(a): "ok", str(b): "ok"}
    assert dump(db) == dump(paper_db(tmp_path / "whole.db"))


def test_the_same_import_twice_at_once_is_taken_once(tmp_path):
    db = tmp_path / "e.db"
    Store.open(db, create=True).close()
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(PAPER, a)
    shutil.copytree(PAPER, b)
    got = sorted(_import_concurrently(db, [a, b]).values())
    assert got[0].startswith("InputError") and "already in the database" in got[0]
    assert got[1] == "ok"
    assert dump(db) == dump(paper_db(tmp_path / "whole.db"))


@pytest.fixture()
def scheduled(tmp_path) -> Path:
    db = tmp_path / "e.db"
    assert runner.invoke(app, ["experiment", "init", str(db)]).exit_code == 0
    assert runner.invoke(app, ["experiment", "schedule", "-n", "2", "--db", str(db)]).exit_code == 0
    return db


def _misc(db: Path, subject: str, day: str) -> list[tuple]:
    with Store.open(db) as s:
        rows = s.query(
            "SELECT r.number, m.point, m.score FROM misc m JOIN round r ON r.id = m.round_id JOIN session x "
            "ON x.id = r.session_id JOIN subject j ON j.id = x.subject_id WHERE j.code = ? AND x.day = ? "
            "ORDER BY 1, 2",
            (subject, day),
        )
    return [(r["number"], r["point"], r["score"]) for r in rows]


def test_record_during_a_held_write_lock_waits_and_saves(scheduled):
    holder = LockHolder(scheduled, 1.0)  # gives the lock back by itself after a second
    t0 = time.monotonic()
    r = runner.invoke(
        app, ["experiment", "record", str(scheduled), "--subject", "S2", "--day", "N2"], input="1\n2\n6\n4\n"
    )
    waited = time.monotonic() - t0
    holder.release()
    assert r.exit_code == 0, r.output
    assert waited > 0.5, "the first answer waited for the other writer"
    assert _misc(scheduled, "S2", "N2") == [(1, "A", 1), (1, "B", 2), (2, "A", 6), (2, "B", 4)]


def test_an_answer_that_cannot_be_saved_is_shown_and_kept_until_saved(scheduled, monkeypatch):
    monkeypatch.setattr(storage_mod, "BUSY_TIMEOUT_S", 0.1)
    monkeypatch.setattr(storage_mod, "BUSY_ATTEMPTS", 2)
    holder = LockHolder(scheduled, 20)
    # Declined retry: the command ends with status 2, naming the answer that was not saved.
    args = ["experiment", "record", str(scheduled), "--subject", "S2", "--day", "N2"]
    r = runner.invoke(app, args, input="3\nn\n")
    assert r.exit_code == 2, r.output
    assert "not saved:" in r.output and "S2/N2 round 1 (C2): MISC at A = '3'" in r.output
    assert "error: NOT SAVED: S2/N2 round 1 (C2): MISC at A = '3'" in r.output
    assert "still locked by another writer" in r.output and "Traceback" not in r.output
    assert _misc(scheduled, "S2", "N2") == []
    holder.release()
    # Accepted retry once the other writer is done: the same answer is saved, not re-asked.
    confirms = []

    def confirm(text: str, default: bool = True) -> bool:
        confirms.append(text)
        holder.release()
        return True

    monkeypatch.setattr("typer.confirm", confirm)
    holder = LockHolder(scheduled, 20)
    r = runner.invoke(app, args, input="3\n2\n6\n4\n")
    holder.release()
    assert r.exit_code == 0, r.output
    assert len(confirms) == 1 and r.output.count("not saved:") == 1
    assert _misc(scheduled, "S2", "N2") == [(1, "A", 3), (1, "B", 2), (2, "A", 6), (2, "B", 4)]


def test_a_write_never_granted_is_refused_whole(tmp_path, monkeypatch):
    db = paper_db(tmp_path / "e.db")
    before = dump(db)
    holder = LockHolder(db, 20)
    try:
        with Store.open(db, busy_timeout_s=0.1, attempts=2) as s:
            with pytest.raises(
                SaveError, match=r"e.db: still locked by another writer .*nothing was written"
            ):
                s.record_misc("S1", "N2", 1, "A", 4)
    finally:
        holder.release()
    assert dump(db) == before


# -- 2. import rules ------------------------------------------------------------------------


def test_a_key_twice_in_one_file_is_refused_naming_both_lines(tmp_path):
    db = tmp_path / "e.db"
    with Store.open(db, create=True) as s:
        import_files(s, [PAPER / "rounds.csv"])
        before = dump(db)
        f = write_kind(
            tmp_path / "in", "misc", "subject,day,round,point,score\nS1,N2,1,A,1\nS1,N2,1,B,2\ns1 ,N2,1,A,3\n"
        )
        with pytest.raises(
            InputError,
            match=r"in/misc.csv: line 4, column 4 \(point\): misc S1/N2 round 1 A again \(first at line 2\)",
        ):
            import_files(s, [f])
    assert dump(db) == before


def test_a_key_in_two_files_of_one_import_is_refused(tmp_path):
    with Store.open(tmp_path / "e.db", create=True) as s:
        import_files(s, [PAPER / "rounds.csv"])
        a = write_kind(tmp_path / "a", "alac", "subject,day,comparison,condition,score\nS1,N4,R1,rm,1\n")
        b = write_kind(tmp_path / "b", "alac", "subject,day,comparison,condition,score\nS1,N4,R1,rm,2\n")
        with pytest.raises(
            InputError, match=r"b/alac.csv: line 2, .*again \(first at .*a/alac.csv: line 2\)"
        ):
            import_files(s, [a, b])


def test_reimport_is_refused_unless_replace_which_reports_each_row(tmp_path):
    db = paper_db(tmp_path / "e.db")
    before = dump(db)
    with Store.open(db) as s:
        with pytest.raises(
            InputError,
            match=r"paper/misc.csv: line 2, column 4 \(point\): misc S1/N2 round 1 A is already in the "
            r"database \(and 160 more row\(s\)\); nothing was imported \(pass --replace",
        ):
            import_files(s, [PAPER])
    assert dump(db) == before
    f = write_kind(tmp_path / "in", "misc", "subject,day,round,point,score\nS1,N2,1,A,4\nS1,N2,1,B,2\n")
    r = runner.invoke(app, ["experiment", "import", str(db), str(f)])
    assert r.exit_code == 2 and "already in the database (and 1 more row(s))" in r.output
    r = runner.invoke(app, ["experiment", "import", str(db), str(f), "--replace"])
    assert r.exit_code == 0, r.output
    assert "replaced misc S1/N2 round 1 A: score 1 -> score 4" in r.output
    assert "replaced misc S1/N2 round 1 B: score 2 -> score 2" in r.output
    assert "imported 2 misc" in r.output
    after = dump(db)
    assert ("S1", "N2", 1, "A", 4) in after["misc"] and len(after["misc"]) == len(before["misc"])


def test_identical_rounds_are_kept_but_changed_ones_need_replace(tmp_path):
    db = paper_db(tmp_path / "e.db")
    with Store.open(db) as s:
        assert import_files(s, [PAPER / "rounds.csv"]).unchanged == {"rounds": 42}
        f = write_kind(
            tmp_path / "in",
            "rounds",
            "subject,day,simulator,round,condition,comparison,flown\nS1,N2,centrifuge,1,coham,,1\n",
        )
        with pytest.raises(InputError, match="rounds S1/N2 round 1 is already in the database"):
            import_files(s, [f])


# -- 3. round trip --------------------------------------------------------------------------


def test_export_then_import_into_a_fresh_database_is_identical(tmp_path):
    db = paper_db(tmp_path / "e.db")
    with Store.open(db) as s:
        s.add_comment("S1", "N4", 'said "too fast", then\n"fine"; twice', "R1")
        s.add_comment("S1", "N4", "Ünïcode, ok", "R2")
        s.attach_run("S1", "N4", 1, "runs/s1_n4_rm.parquet", check=False)
        export_dir(s, tmp_path / "out")
    fresh = tmp_path / "fresh.db"
    assert runner.invoke(app, ["experiment", "init", str(fresh)]).exit_code == 0
    r = runner.invoke(app, ["experiment", "import", str(fresh), str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    assert dump(fresh) == dump(db)
    assert len(dump(fresh)["comment"]) == 3
    with Store.open(fresh) as s:
        export_dir(s, tmp_path / "again")
    for kind in KINDS:
        assert (tmp_path / "again" / f"{kind}.csv").read_bytes() == (
            tmp_path / "out" / f"{kind}.csv"
        ).read_bytes()
    # The export imported once more: refused whole; with --replace, comments stay single.
    r = runner.invoke(app, ["experiment", "import", str(fresh), str(tmp_path / "out")])
    assert r.exit_code == 2 and "already in the database" in r.output
    r = runner.invoke(app, ["experiment", "import", str(fresh), str(tmp_path / "out"), "--replace"])
    assert r.exit_code == 0, r.output
    assert dump(fresh) == dump(db)


def test_the_same_comment_twice_is_refused(paper_mem):
    with pytest.raises(ExperimentError, match="already recorded"):
        paper_mem.add_comment("s2", "n4", paper_mem.query("SELECT text FROM comment")[0]["text"] + "  ")


@pytest.fixture()
def paper_mem() -> Store:
    s = Store.open(":memory:", create=True)
    import_files(s, [PAPER])
    return s


# -- 4. files that are not coham databases ----------------------------------------------------


def _foreign(p: Path) -> None:
    con = sqlite3.connect(p)
    con.execute("CREATE TABLE contacts (name TEXT)")
    con.commit()
    con.close()


def _other_app(p: Path) -> None:
    paper_db(p)
    con = sqlite3.connect(p)
    con.execute("PRAGMA application_id = 1234")
    con.close()


def _corrupt(p: Path) -> None:
    paper_db(p)
    con = sqlite3.connect(p)
    page = con.execute("SELECT rootpage FROM sqlite_master WHERE name = 'round'").fetchone()[0]
    size = con.execute("PRAGMA page_size").fetchone()[0]
    con.close()
    with p.open("r+b") as f:  # the page header of the rounds' table: its type and cell count
        f.seek((page - 1) * size)
        f.write(b"\xff" * 16)


def _truncated(p: Path) -> None:
    paper_db(p)
    with p.open("r+b") as f:
        f.truncate(3 * 4096 + 100)


def _truncated_to_pages(p: Path) -> None:
    paper_db(p)
    with p.open("r+b") as f:
        f.truncate(4 * 4096)


BAD_FILES = {
    "empty": (lambda p: p.write_bytes(b""), "empty file"),
    "text": (lambda p: p.write_text("subject,day\nS1,N4\n"), "not an SQLite database"),
    "short": (lambda p: p.write_bytes(b"SQLite format 3\x00\x10\x00"), "truncated"),
    "foreign": (_foreign, r"another application's SQLite file \(tables: contacts\)"),
    "other_app": (_other_app, r"application id 0x000004D2 is not coham's \(0x434F484D\)"),
    "corrupt": (_corrupt, "damaged"),
    "truncated": (_truncated, "truncated"),
    "truncated_to_pages": (_truncated_to_pages, "truncated"),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_files_that_are_not_intact_coham_databases_are_refused_untouched(tmp_path, case):
    make, needle = BAD_FILES[case]
    p = tmp_path / f"{case}.db"
    make(p)
    before = p.read_bytes()
    for create in (False, True):
        with pytest.raises(ConfigError, match=rf"database .*{case}.db: .*{needle}"):
            Store.open(p, create=create)
    for cmd in (["init", str(p)], ["export", str(p), str(tmp_path / "out")], ["import", str(p), str(PAPER)]):
        r = runner.invoke(app, ["experiment", *cmd])
        assert r.exit_code == 2 and r.output.startswith("error: database ") and "Traceback" not in r.output, (
            cmd
        )
    assert p.read_bytes() == before, "nothing was written into the file"
    assert not (tmp_path / "out").exists(), "nothing was exported"


def test_corruption_is_found_although_the_tables_still_read(tmp_path):
    """The finding: a broken page exported partially with exit status 0."""
    p = tmp_path / "c.db"
    _corrupt(p)
    con = sqlite3.connect(p)
    assert con.execute("SELECT COUNT(*) FROM misc").fetchone()[0] == 76  # other tables read fine
    con.close()
    r = runner.invoke(app, ["experiment", "export", str(p), str(tmp_path / "out")])
    assert r.exit_code == 2 and "damaged" in r.output


def test_truncation_is_found_by_quick_check_while_a_wal_file_exists(tmp_path):
    """The size check is skipped while a WAL file exists (a writer may be mid-checkpoint):
    ``quick_check`` must find the damage instead."""
    p = tmp_path / "t.db"
    _truncated_to_pages(p)
    p.with_name(p.name + "-wal").write_bytes(b"")
    with pytest.raises(ConfigError, match=r"t.db: damaged or not an SQLite database \(database disk image"):
        Store.open(p)


def test_an_sqlite_file_without_tables_is_initialised_only_by_init(tmp_path):
    p = tmp_path / "blank.db"
    con = sqlite3.connect(p)
    con.execute("CREATE TABLE t (x)")
    con.execute("DROP TABLE t")
    con.commit()
    con.close()
    with pytest.raises(ConfigError, match="without tables"):
        Store.open(p)
    assert runner.invoke(app, ["experiment", "init", str(p)]).exit_code == 0
    with Store.open(p) as s:
        assert s.version == SCHEMA_VERSION


def _v1_database(p: Path, codes: list[str], comments: int = 2) -> None:
    """A database as coham made it before the application id: schema 1, rollback journal."""
    con = sqlite3.connect(p, isolation_level=None)
    con.executescript(MIGRATIONS[0][1] + ";PRAGMA user_version = 1;")
    for i, code in enumerate(codes, 1):
        con.execute("INSERT INTO subject (id, code) VALUES (?, ?)", (i, code))
        con.execute(
            "INSERT INTO session (id, subject_id, day, simulator) VALUES (?, ?, 'n4', 'centrifuge')", (i, i)
        )
        for _ in range(comments):  # version 1 doubled comments on a re-import
            con.execute("INSERT INTO comment (session_id, comparison, text) VALUES (?, NULL, 'same')", (i,))
    con.close()


def test_a_version_1_database_is_marked_and_migrated(tmp_path):
    p = tmp_path / "v1.db"
    _v1_database(p, [" s1 ", "S\u200b2", "Ｓ３"])
    r = runner.invoke(app, ["experiment", "init", str(p)])
    assert r.exit_code == 0 and "migrated" in r.output and "from schema version 1 to 4" in r.output
    d = dump(p)
    assert d["marks"] == [((SCHEMA_VERSION,), (APPLICATION_ID,))]
    assert d["subject"] == [("S1", ""), ("S2", ""), ("S3", "")]
    assert {s[1] for s in d["session"]} == {"N4"}
    assert d["comment"] == [
        ("S1", "N4", None, "same"),
        ("S2", "N4", None, "same"),
        ("S3", "N4", None, "same"),
    ]


def test_a_version_1_database_with_codes_differing_in_case_is_refused_unchanged(tmp_path):
    p = tmp_path / "v1.db"
    _v1_database(p, ["S1", "s1"])
    before = p.read_bytes()
    with pytest.raises(ConfigError, match=r"subjects 'S1' and 's1' are both 'S1'.*UPDATE subject SET code"):
        Store.open(p)
    assert p.read_bytes() == before


# -- 5. CSV dialects ----------------------------------------------------------------------------


def _paper_misc() -> str:
    return (PAPER / "misc.csv").read_text()


@pytest.mark.parametrize(
    "variant",
    [
        lambda t: "\ufeff" + t,  # byte-order mark (Excel's "CSV UTF-8")
        lambda t: t.replace("\n", "\r\n"),  # CRLF
        lambda t: t.replace(",", ";"),  # European spreadsheets
        lambda t: t.replace(",", "\t"),  # tab-separated
        lambda t: "\ufeff" + t.replace(",", ";").replace("\n", "\r\n"),
        lambda t: t.replace("\n", "\n\n"),  # blank lines
    ],
    ids=["bom", "crlf", "semicolon", "tab", "bom-semicolon-crlf", "blank-lines"],
)
def test_csv_dialects_import_the_same_rows(tmp_path, variant):
    f = write_kind(tmp_path / "in", "misc", variant(_paper_misc()).encode())
    db = tmp_path / "e.db"
    with Store.open(db, create=True) as s:
        import_files(s, [PAPER / "rounds.csv"])
        assert import_files(s, [f]).counts == {"misc": 76}
    assert dump(db)["misc"] == dump(paper_db(tmp_path / "p.db"))["misc"]


HEADER = "subject,day,comparison,text\n"


@pytest.mark.parametrize(
    "text,needle",
    [
        (
            HEADER + 'S2,N4,,"runs on\nS2,N4,R1,next\nS2,N4,R2,third\n',
            r"line 2, character 8: this quote is never closed",
        ),
        (HEADER + 'S2,N4,,"closed"then text\n', r"line 2, character 16: expected ',' or the end of the line"),
        (HEADER + "S2,N4,,a,b\n", r"line 2, column 5: 5 fields, but the header has 4"),
        (HEADER + "S2,N4\n", r"line 2, column 3: 2 fields, but the header has 4"),
        ("subject,day,comparison,txt\n", r"line 1, column 4: unknown column 'txt'"),
        ("subject,day,day,text\n", r"line 1, column 3: column 'day' again \(first in column 2\)"),
        ("", r"line 1: empty file"),
        (HEADER.encode() + b"S2,N4,,caf\xe9\n", r"line 2, byte 11: not UTF-8 \(byte 0xe9\)"),
        (
            "\ufeffsubject,day,comparison,text\n".encode("utf-16"),
            r"line 1, byte 1: UTF-16 text; save the file as UTF-8",
        ),
        (HEADER + "S\x072,N4,,x\n", r"line 2, column 1 \(subject\): subject: character U\+0007"),
        (HEADER + "S2,N4,R3,x\n", r"line 2, column 3 \(comparison\): comparison: expected one of R1, R2"),
        (HEADER + "S9,N4,,x\n", r"line 2, column 1 \(subject\): subject 'S9': not in the database"),
    ],
    ids=[
        "unclosed-quote",
        "after-quote",
        "too-many-fields",
        "too-few-fields",
        "unknown-column",
        "column-twice",
        "empty",
        "latin-1",
        "utf-16",
        "control-char",
        "bad-value",
        "unknown-subject",
    ],
)
def test_malformed_csv_is_refused_naming_file_line_and_column(tmp_path, paper_mem, text, needle):
    f = write_kind(tmp_path / "in", "comments", text)
    before = paper_mem.query("SELECT COUNT(*) n FROM comment")[0]["n"]
    with pytest.raises(InputError, match=rf"in/comments.csv: {needle}"):
        import_files(paper_mem, [f])
    assert paper_mem.query("SELECT COUNT(*) n FROM comment")[0]["n"] == before


def test_quoted_values_keep_separators_quotes_and_line_breaks(tmp_path, paper_mem):
    f = write_kind(
        tmp_path / "in", "comments", HEADER + 'S2,N4,R1,"a, ""b""\r\nc"\r\nS3,N4,,plain "quote"\r\n'
    )
    assert import_files(paper_mem, [f]).counts == {"comments": 2}
    texts = {r["text"] for r in paper_mem.query("SELECT text FROM comment")}
    assert {'a, "b"\r\nc', 'plain "quote"'} <= texts


# -- 6. subject codes -------------------------------------------------------------------------


@pytest.mark.parametrize("typed", ["S1", "s1", " S1 ", "S\u200b1", "\ufeffS1", "Ｓ１", "S\u200d1\u200c"])
def test_subject_codes_are_one_subject_however_typed(paper_mem, typed):
    assert normalise_label(typed) == "S1"
    assert paper_mem.subject_id(typed, create=False) == paper_mem.subject_id("S1", create=False)
    paper_mem.record_misc(typed, "n2", 1, "A", 3)
    assert paper_mem.query("SELECT COUNT(*) n FROM subject")[0]["n"] == 3


def test_subject_codes_with_hidden_characters_or_none_left_are_refused(paper_mem):
    with pytest.raises(ExperimentError, match=r"subject: character U\+0007"):
        paper_mem.subject_id("S\x071")
    with pytest.raises(ExperimentError, match="subject: expected 1-32 characters"):
        paper_mem.subject_id("\u200b \u200b")
    assert normalise_label("Pilot  a") == "PILOT A"


def test_import_of_a_code_typed_differently_finds_the_subject(tmp_path, paper_mem):
    f = write_kind(tmp_path / "in", "comments", HEADER + "s\u200b3 ,n4,R2,new remark\n")
    import_files(paper_mem, [f])
    assert paper_mem.query("SELECT COUNT(*) n FROM subject")[0]["n"] == 3
    assert paper_mem.comment_id("S3", "N4", "new remark", "R2") is not None


# -- 7. attach --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """Real cueing runs as `coham cue` writes them (with provenance), and a raw input log."""
    import numpy as np
    import pandas as pd

    d = tmp_path_factory.mktemp("runs")
    t = np.arange(0, 20, 0.01)
    log = pd.DataFrame({"t_s": t, "nz_g": 1 + 3 * np.exp(-(((t - 10) / 2) ** 2)), "stick_pitch_lbf": 0.0})
    log.to_csv(d / "log.csv", index=False)
    out = {"log": d / "log.csv"}
    for name in ("rocketman", "coham"):
        run = coham.cue(log, filter=name)
        write_table(
            run, d / f"{name}.parquet", provenance.make(name, "desdemona", None, d / "log.csv", 100.0)
        )
        run.to_csv(d / f"{name}_bare.csv", index=False)  # no provenance sidecar
        out[name], out[f"{name}_bare"] = d / f"{name}.parquet", d / f"{name}_bare.csv"
    sim = pd.read_parquet(out["coham"]).rename(columns=lambda c: f"coham_{c}" if "cabin" in c else c)
    write_table(sim, d / "sim.parquet", provenance.make("simulate", "desdemona", None, filters=["coham"]))
    out["sim_coham"] = d / "sim.parquet"
    return out


def _attach(db: Path, run: Path, number: int):
    return runner.invoke(
        app,
        ["experiment", "attach", str(db), str(run), "--subject", "S1", "--day", "N4", "--round", str(number)],
    )


def test_attach_refuses_a_run_of_the_other_condition_or_not_a_run(tmp_path, runs):
    db = paper_db(tmp_path / "e.db")  # S1/N4: round 1 rm, round 2 coham
    for run, number, needle in [
        (
            runs["rocketman"],
            2,
            r"a run of filter 'rocketman', not 'coham', but the round's condition is coham",
        ),
        (runs["coham"], 1, r"a run of filter 'coham', not 'rocketman', but the round's condition is rm"),
        (runs["sim_coham"], 1, "a simulation cued with coham, not with rocketman"),
        (runs["log"], 1, "not a cueing run: it has no coham provenance and lacks the column"),
        (tmp_path / "none.parquet", 1, "no such file"),
    ]:
        r = _attach(db, run, number)
        assert (
            r.exit_code == 2 and r.output.startswith("error: ") and needle in r.output.replace("\n", " ")
        ), r.output
    assert all(row[-1] is None for row in dump(db)["round"])


def test_attach_takes_runs_of_the_rounds_condition(tmp_path, runs):
    db = paper_db(tmp_path / "e.db")
    assert _attach(db, runs["rocketman"], 1).exit_code == 0
    assert _attach(db, runs["sim_coham"], 2).exit_code == 0
    r = _attach(db, runs["coham_bare"], 3)
    assert r.exit_code == 0 and "warning:" in r.output and "no provenance" in r.output
    attached = {row[3]: row[-1] for row in dump(db)["round"] if row[:2] == ("S1", "N4")}
    assert attached == {
        1: str(runs["rocketman"]),
        2: str(runs["sim_coham"]),
        3: str(runs["coham_bare"]),
        4: None,
    }
    r = runner.invoke(app, ["experiment", "objective", str(db)])
    assert r.exit_code == 0 and '"rounds_with_runs": 3' in r.output


# -- 8. no tracebacks -------------------------------------------------------------------------


def test_failures_print_error_and_exit_2(tmp_path, scheduled):
    folder = tmp_path / "folder.db"
    folder.mkdir()
    bad = write_kind(tmp_path / "bad", "misc", b"subject,day,round,point,score\nS1,N2,1,A,\xff\n")
    cases = [
        ["record", str(scheduled), "--subject", "S7", "--day", "N2"],
        ["record", str(tmp_path / "none.db"), "--subject", "S1", "--day", "N2"],
        ["import", str(scheduled), str(bad)],
        ["import", str(scheduled), str(tmp_path / "nothing.csv")],
        ["init", str(folder)],
        ["export", str(scheduled), str(scheduled)],  # the folder is a file
        ["tables", str(folder)],
    ]
    for args in cases:
        r = runner.invoke(app, ["experiment", *args])
        assert r.exit_code == 2 and r.output.startswith("error: ") and "Traceback" not in r.output, (
            args,
            r.output,
        )
        assert r.exception is None or isinstance(r.exception, SystemExit), args
    # Input ending mid-session: the answers given are kept, and the status says it did not finish.
    r = runner.invoke(
        app, ["experiment", "record", str(scheduled), "--subject", "S1", "--day", "N2"], input="1\n"
    )
    assert r.exit_code == 2 and "error: input ended before S1/N2 was complete" in r.output
    assert _misc(scheduled, "S1", "N2") == [(1, "A", 1)]
