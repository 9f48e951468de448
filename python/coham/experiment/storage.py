"""Storage of experiment data: SQLite by default, behind a small layer that speaks plain SQL
through a DB-API connection, so another SQL server can be configured later.

Every public write runs in one transaction: it either happens whole or not at all, also when
the process dies mid-write (SQLite's journal). Constraints live in the schema (``schema.py``);
this layer adds the rules that span rows, such as the MISC abort rule.

Several processes may use one database at once (an import while ``record`` runs): the file is
in WAL mode, so readers never wait, and a writer waits for another writer (a busy timeout per
attempt, :data:`BUSY_ATTEMPTS` attempts) instead of failing; if the lock never comes, the
write is refused whole with :class:`SaveError`, which says that nothing was written.

A coham database is marked with :data:`APPLICATION_ID`; on open, a file that is empty, not
SQLite, damaged (``PRAGMA quick_check``) or another application's is refused before anything
is written into it.
"""

from __future__ import annotations

import sqlite3
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from coham.errors import ConfigError
from coham.experiment import scales
from coham.experiment.errors import ExperimentError
from coham.experiment.runs import check_run
from coham.experiment.schema import (
    MIGRATIONS,
    REBUILDS,
    SCHEMA_VERSION,
    TABLES,
    TABLES_V1,
    Column,
    check_sign,
)
from coham.experiment.schema import normalise_label as normalise_label

#: ``PRAGMA application_id`` of a coham experiment database: ASCII "COHM" (0x434F484D).
APPLICATION_ID = 0x434F484D
#: How long one attempt at a write waits for another writer's lock, in seconds.
BUSY_TIMEOUT_S = 5.0
#: Attempts at taking the write lock before a write is refused (so at most about
#: ``BUSY_ATTEMPTS * BUSY_TIMEOUT_S`` seconds of waiting).
BUSY_ATTEMPTS = 3
#: The first 16 bytes of every SQLite 3 database file.
SQLITE_MAGIC = b"SQLite format 3\x00"


class SaveError(ExperimentError):
    """The database could not take a write (locked by another writer for too long, read-only,
    full, damaged); the transaction was rolled back, so nothing of it was written."""


class Conflict(ExperimentError):
    """``only_new``: the answer is stored already, with another value (by another ``record``
    session or an import since this one looked); nothing was written. ``stored`` and ``given``
    show both, as the operator should see them."""

    def __init__(self, what: str, stored: str, given: str) -> None:
        super().__init__(f"{what}: already stored as {stored}, not {given}; nothing was written")
        self.what, self.stored, self.given = what, stored, given


#: The declared columns whose checks the writes below apply (``schema.TABLES``).
SUBJECT, DAY, SIMULATOR = TABLES["subject"]["code"], TABLES["session"]["day"], TABLES["session"]["simulator"]
ROUND, TRIAL = TABLES["round"], TABLES["tilt_trial"]


def check_tilt_trial(
    trial: Any,
    condition: Any,
    axis: Any,
    g_level_g: Any,
    direction: Any,
    tilt_rate_deg_s: Any,
    max_tilt_deg: Any,
    response_time_s: Any,
    detected: Any,
    reported_direction: Any,
) -> tuple:
    """The values of one tilt trial as stored, checked field by field and together.

    A **catch trial** (no tilt) has ``tilt_rate_deg_s`` 0 and ``max_tilt_deg`` 0, both: one of
    them 0 alone is refused as ambiguous. ``direction`` is +1 or -1 also then (the protocol
    draws it; the analysis ignores it). A response (``detected`` 1) has a response time and a
    reported direction +1/-1; no response has neither (empty time, direction 0), so a trial
    list not yet run (responses empty) is refused rather than read as "not detected".
    """
    n = TRIAL["trial"].check(trial)
    cond = TRIAL["condition"].check(condition)
    ax = TRIAL["axis"].check(str(axis).strip().lower())
    g = TRIAL["g_level_g"].check(g_level_g)
    d = TRIAL["direction"].check(direction)
    rate = TRIAL["tilt_rate_deg_s"].check(tilt_rate_deg_s)
    top = TRIAL["max_tilt_deg"].check(max_tilt_deg)
    if (rate == 0) != (top == 0):
        zero, other = (
            ("tilt_rate_deg_s", "max_tilt_deg") if rate == 0 else ("max_tilt_deg", "tilt_rate_deg_s")
        )
        raise ExperimentError(
            f"max_tilt_deg: a catch trial has tilt_rate_deg_s 0 and max_tilt_deg 0; got {zero} 0 "
            f"but {other} {rate if other == 'tilt_rate_deg_s' else top:g}",
            "max_tilt_deg",
        )
    text = str(detected).strip()
    if text not in ("0", "1"):
        raise ExperimentError(
            f"detected: expected 0 or 1 (a trial list not yet run has it empty), got {detected!r}",
            "detected",
        )
    det = int(text)
    rt_text = "" if response_time_s is None else str(response_time_s).strip()
    if det:
        rt = TRIAL["response_time_s"].check(rt_text)
    elif rt_text:
        raise ExperimentError(
            f"response_time_s: expected it empty when detected is 0, got {response_time_s!r}",
            "response_time_s",
        )
    else:
        rt = None
    rep = check_sign("reported_direction", reported_direction, (1, -1) if det else (0,))
    return (n, cond, ax, g, d, rate, top, rt, det, rep)


def _is_busy(e: sqlite3.Error) -> bool:
    msg = str(e).lower()
    return "locked" in msg or "busy" in msg


def _check_file(path: Path) -> bool:
    """Refuse what cannot be an intact SQLite database before SQLite opens it (SQLite would
    take a zero-length or missing file for a new database and write tables into it).

    Returns whether the file exists. Damage inside the pages is left to ``quick_check``.
    """
    if not path.exists():
        return False
    if path.is_dir():
        raise ConfigError(f"database {path}: is a folder, expected an SQLite file")
    size = path.stat().st_size
    if size == 0:
        raise ConfigError(
            f"database {path}: empty file (0 bytes), not a coham database; coham does not write "
            f"into it (remove it, then `coham experiment init {path}`)"
        )
    with path.open("rb") as f:
        head = f.read(100)
    if not head.startswith(SQLITE_MAGIC):
        raise ConfigError(f"database {path}: not an SQLite database (no SQLite header)")
    if len(head) < 100:
        raise ConfigError(f"database {path}: truncated ({size} bytes, less than the 100-byte header)")
    page = int.from_bytes(head[16:18], "big")
    page = 65536 if page == 1 else page
    if page < 512 or page & (page - 1):
        raise ConfigError(f"database {path}: damaged header (page size {page})")
    # A hot journal or a WAL file means a writer may be between steps (or a crash is to be
    # recovered): the size may then be short legitimately, and quick_check judges instead.
    busy = any(path.with_name(path.name + s).exists() for s in ("-wal", "-journal"))
    pages = int.from_bytes(head[28:32], "big")
    if not busy and size % page:
        raise ConfigError(
            f"database {path}: truncated or damaged ({size} bytes, not a whole number of {page}-byte pages)"
        )
    if not busy and head[24:28] == head[92:96] and size < pages * page:
        raise ConfigError(f"database {path}: truncated ({size} bytes; its header says {pages * page})")
    return True


class Store:
    """An experiment database. Open with :meth:`open`; use as a context manager to close it."""

    def __init__(self, conn: sqlite3.Connection, location: str, attempts: int = BUSY_ATTEMPTS) -> None:
        self.conn = conn
        self.location = location
        self.attempts = max(1, attempts)
        #: The schema version found on opening, before any migration.
        self.found_version = 0
        self.conn.row_factory = sqlite3.Row
        self.conn.execute("PRAGMA foreign_keys = ON")
        self._depth = 0

    # -- opening and migrations ------------------------------------------------------------

    @classmethod
    def open(
        cls,
        location: str | Path,
        create: bool = False,
        busy_timeout_s: float | None = None,
        attempts: int | None = None,
    ) -> Store:
        """Open ``location``: a file path, ``sqlite:///path`` or ``:memory:``.

        ``create`` makes a new database (and applies the migrations); otherwise the file must
        exist, and its schema is migrated forward if it is older than this version. A file
        that is not a coham database (empty, not SQLite, damaged, another application's) is
        refused with :class:`ConfigError` in either case, before anything is written.
        ``busy_timeout_s`` and ``attempts`` bound the wait for another writer (defaults
        :data:`BUSY_TIMEOUT_S`, :data:`BUSY_ATTEMPTS`).
        """
        loc = str(location)
        if "://" in loc:
            scheme, _, rest = loc.partition("://")
            if scheme != "sqlite":
                raise ConfigError(
                    f"database {loc!r}: only sqlite:///PATH is supported so far (got {scheme}://)"
                )
            loc = rest[1:] if rest.startswith("/") else rest
        memory = loc == ":memory:"
        if not memory:
            existed = _check_file(Path(loc))
            if not create and not existed:
                raise ConfigError(
                    f"database {loc}: no such file (create it with `coham experiment init {loc}`)"
                )
            Path(loc).parent.mkdir(parents=True, exist_ok=True)
        timeout = BUSY_TIMEOUT_S if busy_timeout_s is None else busy_timeout_s
        try:
            conn = sqlite3.connect(loc, isolation_level=None, timeout=timeout)
        except sqlite3.Error as e:
            raise ConfigError(f"database {loc}: cannot be opened: {e}") from None
        store = cls(conn, loc, BUSY_ATTEMPTS if attempts is None else attempts)
        try:
            if not memory:
                store._verify()
                store._identify(create)
            store.migrate()
            if not memory:
                store._use_wal()  # after migrating: a refused migration leaves the file as it was
        except BaseException:
            conn.close()
            raise
        return store

    def _verify(self) -> None:
        """Refuse a damaged file (``PRAGMA quick_check``): reading on would give partial data,
        such as an export that silently lacks the rows of a broken page."""
        try:
            problems = [r[0] for r in self.conn.execute("PRAGMA quick_check(5)").fetchall()]
        except sqlite3.DatabaseError as e:
            raise ConfigError(f"database {self.location}: damaged or not an SQLite database ({e})") from None
        if problems != ["ok"]:
            raise ConfigError(
                f"database {self.location}: damaged ({'; '.join(problems)}); restore it from a "
                "backup or an export"
            )

    def _identify(self, create: bool) -> None:
        """Refuse another application's SQLite file; accept coham's (marked with
        :data:`APPLICATION_ID`, or a version-1 coham database, which migrate then marks) and,
        with ``create``, an SQLite file without any table."""
        app = int(self.conn.execute("PRAGMA application_id").fetchone()[0])
        if app == APPLICATION_ID:
            return
        if app != 0:
            raise ConfigError(
                f"database {self.location}: application id 0x{app & 0xFFFFFFFF:08X} is not coham's "
                f"(0x{APPLICATION_ID:08X}); another application's file, coham does not write into it"
            )
        tables = {
            r[0]
            for r in self.conn.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
            )
        }
        if not tables:
            if not create:
                raise ConfigError(
                    f"database {self.location}: an SQLite file without tables, not a coham database "
                    f"(create one with `coham experiment init {self.location}`)"
                )
            return
        if tables != TABLES_V1 or self.version != 1:
            shown = ", ".join(sorted(tables)[:6]) + (", ..." if len(tables) > 6 else "")
            raise ConfigError(
                f"database {self.location}: another application's SQLite file (tables: {shown}); "
                "coham does not write into it"
            )

    def _use_wal(self) -> None:
        """WAL journal mode (kept in the file): readers never wait for a writer, and a writer
        waits only for another writer. File systems without shared memory keep their mode."""
        for attempt in range(self.attempts):
            try:
                self.conn.execute("PRAGMA journal_mode = WAL").fetchone()
                return
            except sqlite3.OperationalError as e:
                if not _is_busy(e) or attempt == self.attempts - 1:
                    raise SaveError(f"database {self.location}: could not switch to WAL mode: {e}") from None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.conn.close()

    @property
    def version(self) -> int:
        return int(self.conn.execute("PRAGMA user_version").fetchone()[0])

    def migrate(self) -> int:
        """Apply the migrations this database lacks, each in its own transaction, and mark the
        file with :data:`APPLICATION_ID` (in the same transaction)."""
        current = self.found_version = self.version
        if current > SCHEMA_VERSION:
            raise ConfigError(
                f"database {self.location}: schema version {current} is newer than "
                f"this coham ({SCHEMA_VERSION})"
            )
        for version, sql in MIGRATIONS:
            if version > self.version:
                # A migration that makes a referenced table again runs with the foreign keys
                # off (SQLite can switch them only outside a transaction) and checks them all
                # before it commits.
                rebuilds = version in REBUILDS
                if rebuilds:
                    self.conn.execute("PRAGMA foreign_keys = OFF")
                try:
                    with self.transaction():
                        if self.version >= version:  # another process migrated meanwhile
                            continue
                        step = _PYTHON_STEPS.get(version)
                        if step is not None:
                            step(self)
                        for statement in sql.split(";"):
                            if statement.strip():
                                self.conn.execute(statement)
                        if rebuilds and self.conn.execute("PRAGMA foreign_key_check").fetchone():
                            raise ConfigError(
                                f"database {self.location}: migration {version} would break a "
                                "reference between tables; nothing was changed"
                            )
                        self.conn.execute(f"PRAGMA user_version = {int(version)}")
                        self.conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                finally:
                    if rebuilds:
                        self.conn.execute("PRAGMA foreign_keys = ON")
        if int(self.conn.execute("PRAGMA application_id").fetchone()[0]) != APPLICATION_ID:
            with self.transaction():
                self.conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        return self.version

    def _begin(self) -> None:
        """``BEGIN IMMEDIATE``: take the write lock now, waiting for another writer (each
        attempt waits the busy timeout); refused with :class:`SaveError` when it never comes."""
        waited = time.monotonic()
        for attempt in range(1, self.attempts + 1):
            try:
                self.conn.execute("BEGIN IMMEDIATE")
                return
            except sqlite3.OperationalError as e:
                if not _is_busy(e):
                    raise SaveError(f"database {self.location}: cannot write: {e}") from None
                if attempt == self.attempts:
                    raise SaveError(
                        f"database {self.location}: still locked by another writer after "
                        f"{time.monotonic() - waited:.1f} s ({self.attempts} attempts); nothing was written"
                    ) from None
                time.sleep(0.05 * attempt)

    def _commit(self) -> None:
        """``COMMIT``, retried while busy (in rollback-journal mode a commit waits for
        readers); on failure the transaction is rolled back and :class:`SaveError` says so."""
        for attempt in range(1, self.attempts + 1):
            try:
                self.conn.execute("COMMIT")
                return
            except sqlite3.OperationalError as e:
                if not _is_busy(e) or attempt == self.attempts:
                    self._rollback()
                    raise SaveError(
                        f"database {self.location}: could not commit ({e}); nothing was written"
                    ) from None
                time.sleep(0.05 * attempt)

    def _rollback(self) -> None:
        if self.conn.in_transaction:
            self.conn.execute("ROLLBACK")

    @contextmanager
    def transaction(self) -> Iterator[None]:
        """All-or-nothing; nests (inner blocks join the outer transaction). SQLite errors inside
        become :class:`SaveError` (cannot write) or :class:`ExperimentError` (a constraint)."""
        if self._depth:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1
            return
        self._begin()
        self._depth = 1
        try:
            yield
        except sqlite3.IntegrityError as e:
            self._rollback()
            raise ExperimentError(f"database {self.location}: refused by the schema: {e}") from None
        except sqlite3.Error as e:
            self._rollback()
            raise SaveError(f"database {self.location}: could not write ({e}); nothing was written") from None
        except BaseException:
            self._rollback()
            raise
        else:
            self._commit()
        finally:
            self._depth = 0

    @contextmanager
    def snapshot(self) -> Iterator[None]:
        """One read transaction: every query inside sees the same state of the database, also
        while another process writes (an export is then one consistent snapshot)."""
        if self._depth or self.conn.in_transaction:
            yield
            return
        self.conn.execute("BEGIN")
        try:
            yield
        finally:
            self._rollback()

    # -- subjects, sessions, rounds --------------------------------------------------------

    def _one(self, sql: str, args: tuple) -> sqlite3.Row | None:
        return self.conn.execute(sql, args).fetchone()

    def subject_id(self, code: str, create: bool = True) -> int:
        code = SUBJECT.check(code)
        row = self._one("SELECT id FROM subject WHERE code = ?", (code,))
        if row:
            return int(row["id"])
        if not create:
            raise ExperimentError(f"subject {code!r}: not in the database", "subject")
        return int(self.conn.execute("INSERT INTO subject (code) VALUES (?)", (code,)).lastrowid)

    def session_id(self, subject: str, day: str, simulator: str = "centrifuge", create: bool = True) -> int:
        SIMULATOR.check(simulator)
        day = DAY.check(day)
        sid = self.subject_id(subject, create=create)
        row = self._one(
            "SELECT id FROM session WHERE subject_id = ? AND day = ? AND simulator = ?", (sid, day, simulator)
        )
        if row:
            return int(row["id"])
        if not create:
            raise ExperimentError(
                f"session {SUBJECT.check(subject)}/{day}/{simulator}: not in the database", "day"
            )
        return int(
            self.conn.execute(
                "INSERT INTO session (subject_id, day, simulator) VALUES (?, ?, ?)", (sid, day, simulator)
            ).lastrowid
        )

    def _session(self, session_id: int) -> sqlite3.Row:
        return self._one("SELECT * FROM session WHERE id = ?", (session_id,))

    def add_round(
        self,
        subject: str,
        day: str,
        number: int,
        condition: str,
        comparison: str | None = None,
        flown: bool = True,
        simulator: str = "centrifuge",
    ) -> int:
        """Add (or update) a scheduled round. Refused after an abort unless ``flown`` is False."""
        ROUND["condition"].check(condition)
        if comparison in ("", None):
            comparison = None
        else:
            ROUND["comparison"].check(comparison)
        number = ROUND["number"].check(number)
        with self.transaction():
            sess = self.session_id(subject, day, simulator)
            s = self._session(sess)
            if flown and s["aborted"] and number > s["aborted_after_round"]:
                raise ExperimentError(
                    f"round {number} of {subject}/{day}: the session was aborted after round "
                    f"{s['aborted_after_round']} (MISC >= {scales.MISC_ABORT}); no further rounds",
                    "round",
                )
            self.conn.execute(
                "INSERT INTO round (session_id, number, condition, comparison, flown) VALUES (?, ?, ?, ?, ?) "
                "ON CONFLICT (session_id, number) DO UPDATE SET condition = excluded.condition, "
                "comparison = excluded.comparison, flown = excluded.flown",
                (sess, number, condition, comparison, int(bool(flown))),
            )
            return int(
                self._one("SELECT id FROM round WHERE session_id = ? AND number = ?", (sess, number))["id"]
            )

    def _round(self, subject: str, day: str, number: int, simulator: str = "centrifuge") -> sqlite3.Row:
        sess = self.session_id(subject, day, simulator, create=False)
        row = self._one("SELECT * FROM round WHERE session_id = ? AND number = ?", (sess, int(number)))
        if row is None:
            raise ExperimentError(f"round {number} of {subject}/{day}: not scheduled (add it first)", "round")
        return row

    # -- ratings ---------------------------------------------------------------------------

    def _stored_differs(self, table: str, keys: dict[str, Any], values: dict[str, Any], what: str) -> bool:
        """Inside a write transaction (so no other writer comes between): is a row with these
        ``keys`` stored? The same ``values``: True (nothing to write). Other values:
        :class:`Conflict`. None: False (insert it)."""
        where = " AND ".join(f'"{k}" = ?' for k in keys)
        cols = ", ".join(f'"{c}"' for c in values)
        row = self._one(f"SELECT {cols} FROM {table} WHERE {where}", tuple(keys.values()))
        if row is None:
            return False
        stored = {c: row[c] for c in values}
        if stored == values:
            return True
        show = lambda d: " ".join(str(v) for v in d.values())  # noqa: E731
        raise Conflict(what, show(stored), show(values))

    def record_misc(
        self,
        subject: str,
        day: str,
        number: int,
        point: str,
        score: Any,
        simulator: str = "centrifuge",
        only_new: bool = False,
    ) -> bool:
        """Record a MISC rating (0-10) at point A or B of a round. Returns True if this rating
        aborts the session (MISC >= 5): further rounds of the session are then refused, while
        the round in progress may still get its remaining rating. ``only_new``: a rating stored
        meanwhile is never replaced (the same value: nothing to do; another: :class:`Conflict`)."""
        misc = TABLES["misc"]
        misc["point"].check(point)
        v = misc["score"].check(score)
        with self.transaction():
            rnd = self._round(subject, day, number, simulator)
            s = self._session(rnd["session_id"])
            if s["aborted"] and rnd["number"] > s["aborted_after_round"]:
                raise ExperimentError(
                    f"round {number} of {subject}/{day}: the session was aborted after round "
                    f"{s['aborted_after_round']}; no further ratings",
                    "round",
                )
            if not rnd["flown"]:
                raise ExperimentError(
                    f"round {number} of {subject}/{day} was not flown: no MISC rating", "round"
                )
            what = f"{subject}/{day} round {rnd['number']} MISC at {point}"
            if only_new and self._stored_differs(
                "misc", {"round_id": rnd["id"], "point": point}, {"score": v}, what
            ):
                return v >= scales.MISC_ABORT
            self.conn.execute(
                "INSERT INTO misc (round_id, point, score) VALUES (?, ?, ?) "
                "ON CONFLICT (round_id, point) DO UPDATE SET score = excluded.score",
                (rnd["id"], point, v),
            )
            aborts = v >= scales.MISC_ABORT
            if aborts and not s["aborted"]:
                self.conn.execute(
                    "UPDATE session SET aborted = 1, aborted_after_round = ? WHERE id = ?",
                    (rnd["number"], s["id"]),
                )
                self.conn.execute(
                    "UPDATE round SET flown = 0 WHERE session_id = ? AND number > ?", (s["id"], rnd["number"])
                )
            return aborts

    def _comparison_session(self, subject: str, day: str, comparison: str, table: str) -> int:
        TABLES[table]["comparison"].check(comparison)
        return self.session_id(subject, day, "centrifuge", create=False)

    def record_aws(
        self,
        subject: str,
        day: str,
        comparison: str,
        condition: str,
        metric: str,
        score: Any,
        only_new: bool = False,
    ) -> None:
        aws = TABLES["aws"]
        aws["condition"].check(condition)
        aws["metric"].check(metric)
        v = aws["score"].check(score)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison, "aws")
            keys = {"session_id": sess, "comparison": comparison, "condition": condition, "metric": metric}
            what = f"{subject}/{day} {comparison} AWS {metric} with {condition}"
            if only_new and self._stored_differs("aws", keys, {"score": v}, what):
                return
            self.conn.execute(
                "INSERT OR REPLACE INTO aws VALUES (?, ?, ?, ?, ?)", (sess, comparison, condition, metric, v)
            )

    def record_pbws(
        self, subject: str, day: str, comparison: str, category: str, choice: str, only_new: bool = False
    ) -> None:
        TABLES["pbws"]["category"].check(category)
        TABLES["pbws"]["choice"].check(choice)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison, "pbws")
            keys = {"session_id": sess, "comparison": comparison, "category": category}
            what = f"{subject}/{day} {comparison} PBWS {category}"
            if only_new and self._stored_differs("pbws", keys, {"choice": choice}, what):
                return
            self.conn.execute(
                "INSERT OR REPLACE INTO pbws VALUES (?, ?, ?, ?)", (sess, comparison, category, choice)
            )

    def record_alac(
        self, subject: str, day: str, comparison: str, condition: str, score: Any, only_new: bool = False
    ) -> None:
        TABLES["alac"]["condition"].check(condition)
        v = TABLES["alac"]["score"].check(score)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison, "alac")
            keys = {"session_id": sess, "comparison": comparison, "condition": condition}
            what = f"{subject}/{day} {comparison} ALAC with {condition}"
            if only_new and self._stored_differs("alac", keys, {"score": v}, what):
                return
            self.conn.execute(
                "INSERT OR REPLACE INTO alac VALUES (?, ?, ?, ?)", (sess, comparison, condition, v)
            )

    def record_ams(
        self, subject: str, day: str, comparison: str, experienced: str, only_new: bool = False, **bands: str
    ) -> None:
        ams = TABLES["ams"]
        ams["experienced"].check(experienced)
        unknown = set(bands) - set(scales.AMS_DIRECTIONS)
        if unknown:
            raise ExperimentError(
                f"ams: unknown direction(s) {sorted(unknown)}; expected {scales.AMS_DIRECTIONS}"
            )
        values = []
        for d in scales.AMS_DIRECTIONS:
            b = bands.get(d, "none") or "none"
            values.append(ams[d].check(b))
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison, "ams")
            given = dict(zip(("experienced", *scales.AMS_DIRECTIONS), (experienced, *values), strict=True))
            what = f"{subject}/{day} {comparison} AMS"
            if only_new and self._stored_differs(
                "ams", {"session_id": sess, "comparison": comparison}, given, what
            ):
                return
            self.conn.execute(
                "INSERT OR REPLACE INTO ams VALUES (?, ?, ?, ?, ?, ?, ?)",
                (sess, comparison, experienced, *values),
            )

    def record_preference(
        self, subject: str, day: str, comparison: str, choice: str, only_new: bool = False
    ) -> None:
        TABLES["preference"]["choice"].check(choice)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison, "preference")
            what = f"{subject}/{day} {comparison} overall preference"
            if only_new and self._stored_differs(
                "preference", {"session_id": sess, "comparison": comparison}, {"choice": choice}, what
            ):
                return
            self.conn.execute(
                "INSERT OR REPLACE INTO preference VALUES (?, ?, ?)", (sess, comparison, choice)
            )

    def comment_id(self, subject: str, day: str, text: str, comparison: str | None = None) -> int | None:
        """The id of the comment with this identity (session, comparison, text), if recorded."""
        sess = self.session_id(subject, day, "centrifuge", create=False)
        row = self._one(
            "SELECT id FROM comment WHERE session_id = ? AND COALESCE(comparison, '') = ? AND text = ?",
            (sess, comparison or "", str(text).strip()),
        )
        return None if row is None else int(row["id"])

    def add_comment(self, subject: str, day: str, text: str, comparison: str | None = None) -> None:
        """Add a comment. A comment is identified by session, comparison and text (outer spaces
        stripped): the same comment twice is refused, so a re-import cannot double it."""
        if comparison:
            TABLES["comment"]["comparison"].check(comparison)
        text = str(text).strip()
        if not text:
            raise ExperimentError("comment: expected some text, got an empty comment", "text")
        with self.transaction():
            if self.comment_id(subject, day, text, comparison) is not None:
                raise ExperimentError(
                    f"comment of {SUBJECT.check(subject)}/{DAY.check(day)}"
                    f"{' ' + comparison if comparison else ''}: already recorded ({text[:40]!r})",
                    "text",
                )
            sess = self.session_id(subject, day, "centrifuge", create=False)
            self.conn.execute(
                "INSERT INTO comment (session_id, comparison, text) VALUES (?, ?, ?)",
                (sess, comparison or None, text),
            )

    def record_tilt_trial(self, subject: str, session: str, trial: Any, **fields: Any) -> None:
        """Record (or overwrite) one tilt-detection trial; ``fields`` are the columns of
        ``tilt_trials.csv`` after subject, session and trial (see :func:`check_tilt_trial`)."""
        values = check_tilt_trial(trial, **fields)
        session = TRIAL["session"].check(session)
        with self.transaction():
            sid = self.subject_id(subject)
            self.conn.execute(
                "INSERT OR REPLACE INTO tilt_trial (subject_id, session, trial, condition, axis, "
                "g_level_g, direction, tilt_rate_deg_s, max_tilt_deg, response_time_s, detected, "
                "reported_direction) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (sid, session, *values),
            )

    def attach_run(self, subject: str, day: str, number: int, path: str | Path, check: bool = True) -> str:
        """Link a simulation or cueing output (``coham cue`` / ``coham simulate``) to a round.

        With ``check`` the file must be a cueing run of the round's condition (see
        :func:`coham.experiment.runs.check_run`, whose note is returned); without, the path is
        stored as given (an import restores what was attached before).
        """
        note = ""
        with self.transaction():
            rnd = self._round(subject, day, number)
            if check:
                note = check_run(Path(path), rnd["condition"])
            self.conn.execute("UPDATE round SET run_path = ? WHERE id = ?", (str(path), rnd["id"]))
        return note

    # -- reading ---------------------------------------------------------------------------

    def query(self, sql: str, args: tuple = ()) -> list[dict[str, Any]]:
        return [dict(r) for r in self.conn.execute(sql, args).fetchall()]

    def comparison_order(self, session_id: int, comparison: str) -> list[str]:
        """Conditions of a comparison in the order flown: [first, second]."""
        rows = self.conn.execute(
            "SELECT condition FROM round WHERE session_id = ? AND comparison = ? ORDER BY number",
            (session_id, comparison),
        ).fetchall()
        return [r["condition"] for r in rows]


def _normalise_stored_labels(store: Store) -> None:
    """Migration 2: bring the subject codes and day labels of a version-1 database to
    :func:`normalise_label`. Two that become the same (``s1`` and ``S1``) are refused: they
    may be one subject or two, which only a person can tell."""
    conn, loc = store.conn, store.location

    def clash(what: str, a: str, b: str, new: str, fix: str) -> ConfigError:
        return ConfigError(
            f"database {loc}: {what} {a!r} and {b!r} are both {new!r} under coham's rules (case, "
            f"spaces and zero-width characters do not count); rename one first, e.g. "
            f'sqlite3 {loc} "{fix}"'
        )

    def norm(value: str, column: Column) -> str:
        try:
            return column.check(value)
        except ExperimentError as e:
            raise ConfigError(f"database {loc}: stored {e}; correct it first") from None

    codes: dict[str, tuple[int, str]] = {}
    for r in conn.execute("SELECT id, code FROM subject ORDER BY id").fetchall():
        new = norm(r["code"], SUBJECT)
        if new in codes:
            fix = f"UPDATE subject SET code = '{new}-2' WHERE id = {r['id']}"
            raise clash("subjects", codes[new][1], r["code"], new, fix)
        codes[new] = (r["id"], r["code"])
    days: dict[tuple[int, str, str], str] = {}
    for r in conn.execute("SELECT id, subject_id, day, simulator FROM session ORDER BY id").fetchall():
        key = (r["subject_id"], norm(r["day"], DAY), r["simulator"])
        if key in days:
            fix = f"UPDATE session SET day = '{key[1]}B' WHERE id = {r['id']}"
            raise clash("days", days[key], r["day"], key[1], fix)
        days[key] = r["day"]
        if key[1] != r["day"]:
            conn.execute("UPDATE session SET day = ? WHERE id = ?", (key[1], r["id"]))
    for new, (sid, old) in codes.items():
        if new != old:
            conn.execute("UPDATE subject SET code = ? WHERE id = ?", (new, sid))


#: Migration steps in Python, run in the migration's transaction before its SQL.
_PYTHON_STEPS = {2: _normalise_stored_labels}
