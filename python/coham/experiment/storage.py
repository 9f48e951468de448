"""Storage of experiment data: SQLite by default, behind a small layer that speaks plain SQL
through a DB-API connection, so another SQL server can be configured later.

Every public write runs in one transaction: it either happens whole or not at all, also when
the process dies mid-write (SQLite's journal). Constraints live in the schema (``schema.py``);
this layer adds the rules that span rows, such as the MISC abort rule.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from coham.errors import CohamError, ConfigError
from coham.experiment import scales
from coham.experiment.schema import MIGRATIONS, SCHEMA_VERSION


class ExperimentError(CohamError, ValueError):
    """A rating or record was refused; the message says which field and why."""


def _check(field: str, value: Any, allowed) -> None:
    if value not in allowed:
        shown = ", ".join(str(a) for a in allowed)
        raise ExperimentError(f"{field}: expected one of {shown}; got {value!r}")


def _score(field: str, value: Any, lo: int, hi: int) -> int:
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise ExperimentError(f"{field}: expected an integer {lo}-{hi}, got {value!r}") from None
    if str(value).strip() not in (str(v), f"{v}.0") or not lo <= v <= hi:
        raise ExperimentError(f"{field}: expected an integer {lo}-{hi}, got {value!r}")
    return v


class Store:
    """An experiment database. Open with :meth:`open`; use as a context manager to close it."""

    def __init__(self, conn: sqlite3.Connection, location: str) -> None:
        self.conn = conn
        self.location = location
        self.conn.row_factory = sqlite3.Row
        self.conn.execute("PRAGMA foreign_keys = ON")
        self._depth = 0

    # -- opening and migrations ------------------------------------------------------------

    @classmethod
    def open(cls, location: str | Path, create: bool = False) -> Store:
        """Open ``location``: a file path, ``sqlite:///path`` or ``:memory:``.

        ``create`` makes a new database (and applies the migrations); otherwise the file must
        exist, and its schema is migrated forward if it is older than this version.
        """
        loc = str(location)
        if "://" in loc:
            scheme, _, rest = loc.partition("://")
            if scheme != "sqlite":
                raise ConfigError(
                    f"database {loc!r}: only sqlite:///PATH is supported so far (got {scheme}://)"
                )
            loc = rest[1:] if rest.startswith("/") else rest
        if loc != ":memory:" and not create and not Path(loc).exists():
            raise ConfigError(f"database {loc}: no such file (create it with `coham experiment init {loc}`)")
        if loc != ":memory:":
            Path(loc).parent.mkdir(parents=True, exist_ok=True)
        store = cls(sqlite3.connect(loc, isolation_level=None), loc)
        store.migrate()
        return store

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
        """Apply the migrations this database lacks, each in its own transaction."""
        current = self.version
        if current > SCHEMA_VERSION:
            raise ConfigError(
                f"database {self.location}: schema version {current} is newer than "
                f"this coham ({SCHEMA_VERSION})"
            )
        for version, sql in MIGRATIONS:
            if version > current:
                with self.transaction():
                    for statement in sql.split(";"):
                        if statement.strip():
                            self.conn.execute(statement)
                    self.conn.execute(f"PRAGMA user_version = {int(version)}")
        return self.version

    @contextmanager
    def transaction(self) -> Iterator[None]:
        """All-or-nothing; nests (inner blocks join the outer transaction)."""
        if self._depth:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1
            return
        self.conn.execute("BEGIN IMMEDIATE")
        self._depth = 1
        try:
            yield
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        else:
            self.conn.execute("COMMIT")
        finally:
            self._depth = 0

    # -- subjects, sessions, rounds --------------------------------------------------------

    def _one(self, sql: str, args: tuple) -> sqlite3.Row | None:
        return self.conn.execute(sql, args).fetchone()

    def subject_id(self, code: str, create: bool = True) -> int:
        code = str(code).strip()
        if not code or len(code) > 32:
            raise ExperimentError(f"subject: expected a code of 1-32 characters, got {code!r}")
        row = self._one("SELECT id FROM subject WHERE code = ?", (code,))
        if row:
            return int(row["id"])
        if not create:
            raise ExperimentError(f"subject {code!r}: not in the database")
        return int(self.conn.execute("INSERT INTO subject (code) VALUES (?)", (code,)).lastrowid)

    def session_id(self, subject: str, day: str, simulator: str = "centrifuge", create: bool = True) -> int:
        _check("simulator", simulator, scales.SIMULATORS)
        day = str(day).strip()
        if not day or len(day) > 16:
            raise ExperimentError(f"day: expected a label of 1-16 characters (e.g. N4), got {day!r}")
        sid = self.subject_id(subject, create=create)
        row = self._one(
            "SELECT id FROM session WHERE subject_id = ? AND day = ? AND simulator = ?", (sid, day, simulator)
        )
        if row:
            return int(row["id"])
        if not create:
            raise ExperimentError(f"session {subject}/{day}/{simulator}: not in the database")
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
        _check("condition", condition, (*scales.CONDITIONS, "dome"))
        if comparison in ("", None):
            comparison = None
        else:
            _check("comparison", comparison, scales.COMPARISONS)
        number = _score("round", number, 1, 99)
        with self.transaction():
            sess = self.session_id(subject, day, simulator)
            s = self._session(sess)
            if flown and s["aborted"] and number > s["aborted_after_round"]:
                raise ExperimentError(
                    f"round {number} of {subject}/{day}: the session was aborted after round "
                    f"{s['aborted_after_round']} (MISC >= {scales.MISC_ABORT}); no further rounds"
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
            raise ExperimentError(f"round {number} of {subject}/{day}: not scheduled (add it first)")
        return row

    # -- ratings ---------------------------------------------------------------------------

    def record_misc(
        self, subject: str, day: str, number: int, point: str, score: Any, simulator: str = "centrifuge"
    ) -> bool:
        """Record a MISC rating (0-10) at point A or B of a round. Returns True if this rating
        aborts the session (MISC >= 5): further rounds of the session are then refused, while
        the round in progress may still get its remaining rating."""
        _check("point", point, scales.MISC_POINTS)
        v = _score("misc score", score, 0, 10)
        with self.transaction():
            rnd = self._round(subject, day, number, simulator)
            s = self._session(rnd["session_id"])
            if s["aborted"] and rnd["number"] > s["aborted_after_round"]:
                raise ExperimentError(
                    f"round {number} of {subject}/{day}: the session was aborted after round "
                    f"{s['aborted_after_round']}; no further ratings"
                )
            if not rnd["flown"]:
                raise ExperimentError(f"round {number} of {subject}/{day} was not flown: no MISC rating")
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

    def _comparison_session(self, subject: str, day: str, comparison: str) -> int:
        _check("comparison", comparison, scales.COMPARISONS)
        return self.session_id(subject, day, "centrifuge", create=False)

    def record_aws(
        self, subject: str, day: str, comparison: str, condition: str, metric: str, score: Any
    ) -> None:
        _check("condition", condition, scales.CONDITIONS)
        _check("metric", metric, scales.AWS_METRICS)
        v = _score("aws score", score, 0, 5)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison)
            self.conn.execute(
                "INSERT OR REPLACE INTO aws VALUES (?, ?, ?, ?, ?)", (sess, comparison, condition, metric, v)
            )

    def record_pbws(self, subject: str, day: str, comparison: str, category: str, choice: str) -> None:
        _check("category", category, scales.PBWS_CATEGORIES)
        _check("choice", choice, scales.CHOICES)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison)
            self.conn.execute(
                "INSERT OR REPLACE INTO pbws VALUES (?, ?, ?, ?)", (sess, comparison, category, choice)
            )

    def record_alac(self, subject: str, day: str, comparison: str, condition: str, score: Any) -> None:
        _check("condition", condition, scales.CONDITIONS)
        v = _score("alac score", score, 0, 5)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison)
            self.conn.execute(
                "INSERT OR REPLACE INTO alac VALUES (?, ?, ?, ?)", (sess, comparison, condition, v)
            )

    def record_ams(self, subject: str, day: str, comparison: str, experienced: str, **bands: str) -> None:
        _check("experienced", experienced, scales.AMS_EXPERIENCED)
        unknown = set(bands) - set(scales.AMS_DIRECTIONS)
        if unknown:
            raise ExperimentError(
                f"ams: unknown direction(s) {sorted(unknown)}; expected {scales.AMS_DIRECTIONS}"
            )
        values = []
        for d in scales.AMS_DIRECTIONS:
            b = bands.get(d, "none") or "none"
            _check(f"ams {d}", b, scales.AMS_BANDS)
            values.append(b)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison)
            self.conn.execute(
                "INSERT OR REPLACE INTO ams VALUES (?, ?, ?, ?, ?, ?, ?)",
                (sess, comparison, experienced, *values),
            )

    def record_preference(self, subject: str, day: str, comparison: str, choice: str) -> None:
        _check("preference", choice, scales.PREFERENCES)
        with self.transaction():
            sess = self._comparison_session(subject, day, comparison)
            self.conn.execute(
                "INSERT OR REPLACE INTO preference VALUES (?, ?, ?)", (sess, comparison, choice)
            )

    def add_comment(self, subject: str, day: str, text: str, comparison: str | None = None) -> None:
        if comparison:
            _check("comparison", comparison, scales.COMPARISONS)
        with self.transaction():
            sess = self.session_id(subject, day, "centrifuge", create=False)
            self.conn.execute(
                "INSERT INTO comment (session_id, comparison, text) VALUES (?, ?, ?)",
                (sess, comparison or None, text),
            )

    def attach_run(self, subject: str, day: str, number: int, path: str | Path) -> None:
        """Link a simulation or cueing output (``coham cue`` / ``coham simulate``) to a round."""
        with self.transaction():
            rnd = self._round(subject, day, number)
            self.conn.execute("UPDATE round SET run_path = ? WHERE id = ?", (str(path), rnd["id"]))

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
