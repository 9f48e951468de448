"""The experiment database, declared once: every table's columns with their type and check
(:data:`TABLES`), and every CSV file's columns (:data:`FILES`). From these declarations come

- the SQL: each migration's ``CREATE TABLE`` (:data:`MIGRATIONS`; ``PRAGMA user_version``
  holds the version);
- the storage layer's checks (:meth:`Column.check`: a value refused naming its field and the
  accepted values, before SQLite's CHECK would refuse it without saying why);
- the CSV import and export's column names, the keys that identify a row and the column an
  error is reported in (:mod:`coham.experiment.csvio`).

The scales' values and ranges are :mod:`coham.experiment.scales`' (the MISC score's 0-10 is
the range of :data:`~coham.experiment.scales.MISC`'s keys, and so on).

Plain SQL with CHECK, UNIQUE and FOREIGN KEY constraints; nothing SQLite-specific beyond the
version pragma, so the same statements suit another SQL server behind the storage layer.
Steps that SQL cannot express (normalising the subject codes of version 1) live beside the
migration in ``storage.py`` and run in the same transaction. The tables as coham 0.1 shipped
them are ``testdata/experiment/schema_shipped.sql``; a test keeps the declaration equal to them
(a table that changes needs a migration, not an edit here).
"""

from __future__ import annotations

import dataclasses
import re
import unicodedata
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from coham.experiment import scales
from coham.experiment.errors import ExperimentError

#: Characters dropped from subject codes and day labels: zero-width space, non-joiner, joiner,
#: word joiner and the byte-order mark (invisible, so "S1" and "S\u200b1" look the same).
ZERO_WIDTH = dict.fromkeys(map(ord, "\u200b\u200c\u200d\u2060\ufeff"))


def normalise_label(value: Any, field: str = "subject", max_len: int = 32) -> str:
    """A subject code or day label as stored: Unicode NFKC, zero-width characters dropped,
    outer whitespace stripped and inner runs made one space, upper-case.

    Codes are compared case-insensitively (``s1`` is ``S1``): one subject typed two ways must
    not become two subjects, and upper case is how the paper writes them. Control and format
    characters that remain are refused rather than kept invisibly.
    """
    text = unicodedata.normalize("NFKC", str(value)).translate(ZERO_WIDTH)
    text = unicodedata.normalize("NFKC", " ".join(text.split()).upper())
    bad = next((c for c in text if unicodedata.category(c)[0] == "C"), None)
    if bad is not None:
        raise ExperimentError(
            f"{field}: character U+{ord(bad):04X} ({unicodedata.name(bad, 'unnamed')}) is not allowed "
            f"in {value!r}",
            field,
        )
    if not 1 <= len(text) <= max_len:
        raise ExperimentError(f"{field}: expected 1-{max_len} characters, got {value!r}", field)
    return text


def check_sign(field: str, value: Any, allowed: tuple[int, ...]) -> int:
    """``+1``, ``-1`` or ``0`` as written in a trial list, one of ``allowed``."""
    text = str(value).strip()
    shown = " or ".join(f"{a:+d}" if a else "0" for a in allowed)
    try:
        v = int(text)
    except ValueError:
        raise ExperimentError(f"{field}: expected {shown}, got {value!r}", field) from None
    if v not in allowed or text.lstrip("+-") not in ("0", "1"):
        raise ExperimentError(f"{field}: expected {shown}, got {value!r}", field)
    return v


def _sql_value(v: Any) -> str:
    return f"'{v}'" if isinstance(v, str) else f"{v:g}"


# -- the kinds of column --------------------------------------------------------------------


@dataclass(frozen=True)
class Domain:
    """What a column holds: its SQL type, its SQL check and the check of a value given to the
    storage layer (which returns the value as stored)."""

    sql_type = "TEXT"

    def sql_check(self, name: str) -> str | None:
        return None

    def check(self, field: str, value: Any) -> Any:
        return value


@dataclass(frozen=True)
class Text(Domain):
    """Free text (a comment, notes, a file path)."""


@dataclass(frozen=True)
class Key(Domain):
    """The table's own row id (``INTEGER PRIMARY KEY``)."""

    sql_type = "INTEGER"


@dataclass(frozen=True)
class Ref(Domain):
    """The id of a row of ``table``."""

    table: str
    sql_type = "INTEGER"


@dataclass(frozen=True)
class Number(Domain):
    """A whole number without a check of its own (``session.aborted_after_round``)."""

    sql_type = "INTEGER"


@dataclass(frozen=True)
class Choice(Domain):
    """One of ``values`` (in their order in messages)."""

    values: tuple[str, ...]

    def sql_check(self, name: str) -> str | None:
        return f"{name} IN ({', '.join(map(_sql_value, self.values))})"

    def check(self, field: str, value: Any) -> Any:
        if value not in self.values:
            shown = ", ".join(str(a) for a in self.values)
            raise ExperimentError(f"{field}: expected one of {shown}; got {value!r}", field)
        return value


@dataclass(frozen=True)
class Signs(Domain):
    """A direction: some of ``+1``, ``0``, ``-1``."""

    values: tuple[int, ...]
    sql_type = "INTEGER"

    def sql_check(self, name: str) -> str | None:
        return f"{name} IN ({', '.join(map(str, sorted(self.values)))})"

    def check(self, field: str, value: Any) -> int:
        return check_sign(field, value, self.values)


@dataclass(frozen=True)
class Flag(Domain):
    """0 or 1."""

    sql_type = "INTEGER"

    def sql_check(self, name: str) -> str | None:
        return f"{name} IN (0, 1)"


@dataclass(frozen=True)
class Whole(Domain):
    """A whole number in ``[lo, hi]``. ``stored_hi``: whether the database's CHECK holds the
    upper bound too (the round number's was shipped with the lower bound only)."""

    lo: int
    hi: int
    stored_hi: bool = True
    sql_type = "INTEGER"

    def sql_check(self, name: str) -> str | None:
        return f"{name} BETWEEN {self.lo} AND {self.hi}" if self.stored_hi else f"{name} >= {self.lo}"

    def check(self, field: str, value: Any) -> int:
        what = f"{field}: expected an integer {self.lo}-{self.hi}, got {value!r}"
        try:
            v = int(value)
        except (TypeError, ValueError):
            raise ExperimentError(what, field) from None
        if str(value).strip() not in (str(v), f"{v}.0") or not self.lo <= v <= self.hi:
            raise ExperimentError(what, field)
        return v


@dataclass(frozen=True)
class Real(Domain):
    """A finite number in ``[lo, hi]`` [``unit``], described in messages as ``noun`` (and
    ``note``). ``stored_hi`` as for :class:`Whole`."""

    lo: float
    hi: float
    noun: str
    unit: str
    note: str = ""
    stored_hi: bool = True
    sql_type = "REAL"

    @property
    def what(self) -> str:
        return f"{self.noun} {self.lo:g}-{self.hi:g} [{self.unit}]{self.note}"

    def sql_check(self, name: str) -> str | None:
        if self.stored_hi:
            return f"{name} BETWEEN {self.lo:g} AND {self.hi:g}"
        return f"{name} >= {self.lo:g}"

    def check(self, field: str, value: Any) -> float:
        try:
            v = float(str(value).strip())
        except (TypeError, ValueError):
            raise ExperimentError(f"{field}: expected {self.what}, got {value!r}", field) from None
        if not self.lo <= v <= self.hi:  # also refuses NaN
            raise ExperimentError(f"{field}: expected {self.what}, got {value!r}", field)
        return v


@dataclass(frozen=True)
class Label(Domain):
    """A subject code or day label, normalised (:func:`normalise_label`), 1-``max_len``
    characters."""

    max_len: int

    def sql_check(self, name: str) -> str | None:
        return f"length({name}) BETWEEN 1 AND {self.max_len}"

    def check(self, field: str, value: Any) -> str:
        return normalise_label(value, field, self.max_len)


@dataclass(frozen=True)
class Name(Domain):
    """A lower-case name (a letter, then letters, digits, ``_.-``), 1-``max_len`` characters,
    with ``examples`` for the message."""

    max_len: int
    examples: str

    def sql_check(self, name: str) -> str | None:
        return f"length({name}) BETWEEN 1 AND {self.max_len}"

    def check(self, field: str, value: Any) -> str:
        v = str(value).strip().lower()
        if not re.fullmatch(rf"[a-z][a-z0-9_.-]{{0,{self.max_len - 1}}}", v):
            raise ExperimentError(
                f"{field}: expected a lower-case name (e.g. {self.examples}), got {value!r}", field
            )
        return v


# -- columns and tables ---------------------------------------------------------------------


@dataclass(frozen=True)
class Column:
    """One column: its name, what it holds, whether it may be NULL, its SQL default, whether
    it is UNIQUE, the field its errors name (default: the name) and its CSV header (default:
    the name)."""

    name: str
    domain: Domain
    null: bool = False
    default: str | None = None
    unique: bool = False
    field: str = ""
    csv: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "field", self.field or self.name)
        object.__setattr__(self, "csv", self.csv or self.name)

    def check(self, value: Any) -> Any:
        """The value as stored; refused with :class:`ExperimentError` naming :attr:`field`."""
        return self.domain.check(self.field, value)

    def sql(self) -> str:
        """The column's line of ``CREATE TABLE``."""
        name = f'"{self.name}"' if self.name in ("left", "right") else self.name
        parts = [self.domain.sql_type]
        if isinstance(self.domain, Key):
            parts.append("PRIMARY KEY")
        elif not self.null:
            parts.append("NOT NULL")
        if isinstance(self.domain, Ref):
            parts.append(f"REFERENCES {self.domain.table}(id)")
        if self.unique:
            parts.append("UNIQUE")
        if self.default is not None:
            parts.append(f"DEFAULT {self.default}")
        check = self.domain.sql_check(name)
        if check is not None:
            # A NULL passes an IN check by SQL's rules; a range check says so (as shipped).
            if self.null and not isinstance(self.domain, Choice):
                check = f"{name} IS NULL OR {check}"
            parts.append(f"CHECK ({check})")
        return f"{name:<11} {' '.join(parts)}"


@dataclass(frozen=True)
class Table:
    """A table: its columns, its table constraints (``UNIQUE (...)``, ``PRIMARY KEY (...)``,
    ``CHECK`` rules between columns) and the schema version that created it."""

    name: str
    columns: tuple[Column, ...]
    constraints: tuple[str, ...] = ()
    since: int = 1

    def __getitem__(self, name: str) -> Column:
        for c in self.columns:
            if c.name == name:
                return c
        raise KeyError(f"{self.name}.{name}")

    def __iter__(self) -> Iterator[Column]:
        return iter(self.columns)

    def create_sql(self) -> str:
        lines = [c.sql() for c in self.columns] + list(self.constraints)
        return f"CREATE TABLE {self.name} (\n    " + ",\n    ".join(lines) + "\n);"


def _score_range(scale: dict[int, str]) -> tuple[int, int]:
    return min(scale), max(scale)


COMPARISON = Choice(scales.COMPARISONS)
CONDITION = Choice(scales.STUDY_CONDITIONS)
AMS_BAND = Choice(scales.AMS_BANDS)


def _comparison(**kw: Any) -> Column:
    return Column("comparison", COMPARISON, **kw)


def _session_ref() -> Column:
    return Column("session_id", Ref("session"))


#: Every table of the database, in the order of creation.
TABLES: dict[str, Table] = {
    t.name: t
    for t in (
        Table(
            "subject",
            (
                Column("id", Key()),
                Column("code", Label(32), unique=True, field="subject", csv="subject"),
                Column("notes", Text(), default="''"),
            ),
        ),
        Table(
            "session",
            (
                Column("id", Key()),
                Column("subject_id", Ref("subject")),
                Column("day", Label(16)),
                Column("simulator", Choice(scales.SIMULATORS)),
                Column("aborted", Flag(), default="0"),
                Column("aborted_after_round", Number(), null=True),
            ),
            ("UNIQUE (subject_id, day, simulator)",),
        ),
        Table(
            "round",
            (
                Column("id", Key()),
                _session_ref(),
                Column("number", Whole(1, 99, stored_hi=False), field="round", csv="round"),
                Column("condition", Choice((*scales.STUDY_CONDITIONS, "dome"))),
                _comparison(null=True),
                Column("flown", Flag(), default="1"),
                Column("run_path", Text(), null=True, csv="run"),
            ),
            ("UNIQUE (session_id, number)",),
        ),
        Table(
            "misc",
            (
                Column("round_id", Ref("round")),
                Column("point", Choice(scales.MISC_POINTS)),
                Column("score", Whole(*_score_range(scales.MISC)), field="misc score"),
            ),
            ("PRIMARY KEY (round_id, point)",),
        ),
        Table(
            "aws",
            (
                _session_ref(),
                _comparison(),
                Column("condition", CONDITION),
                Column("metric", Choice(scales.AWS_METRICS)),
                Column("score", Whole(*_score_range(scales.AWS)), field="aws score"),
            ),
            ("PRIMARY KEY (session_id, comparison, condition, metric)",),
        ),
        Table(
            "pbws",
            (
                _session_ref(),
                _comparison(),
                Column("category", Choice(scales.PBWS_CATEGORIES)),
                Column("choice", Choice(scales.CHOICES)),
            ),
            ("PRIMARY KEY (session_id, comparison, category)",),
        ),
        Table(
            "alac",
            (
                _session_ref(),
                _comparison(),
                Column("condition", CONDITION),
                Column("score", Whole(*_score_range(scales.ALAC)), field="alac score"),
            ),
            ("PRIMARY KEY (session_id, comparison, condition)",),
        ),
        Table(
            "ams",
            (
                _session_ref(),
                _comparison(),
                Column("experienced", Choice(scales.AMS_EXPERIENCED)),
                *(Column(d, AMS_BAND, field=f"ams {d}") for d in scales.AMS_DIRECTIONS),
            ),
            ("PRIMARY KEY (session_id, comparison)",),
        ),
        Table(
            "preference",
            (
                _session_ref(),
                _comparison(),
                Column("choice", Choice(scales.PREFERENCES), field="preference"),
            ),
            ("PRIMARY KEY (session_id, comparison)",),
        ),
        Table(
            "comment",
            (Column("id", Key()), _session_ref(), _comparison(null=True), Column("text", Text())),
        ),
        # Tilt-detection trials (the experiment that sets the CAZ, coham.experiment.tilt). They
        # belong to a subject, not to a ratings session: a tilt session ("B1") is a block of
        # trials, and keeping it apart leaves the paper's tables untouched. A catch trial has
        # max_tilt_deg = 0 and tilt_rate_deg_s = 0 (both, never one alone); a response time is
        # given exactly when the subject responded; reported_direction is 0 exactly then not.
        Table(
            "tilt_trial",
            (
                Column("subject_id", Ref("subject")),
                Column("session", Label(16)),
                Column("trial", Whole(1, 9999)),
                Column("condition", Name(32, "static, yaw, centrifuge")),
                Column("axis", Choice(scales.TILT_AXES)),
                Column("g_level_g", Real(1.0, 15.0, "a G-level", "G")),
                Column("direction", Signs((1, -1))),
                Column("tilt_rate_deg_s", Real(0.0, 90.0, "a tilt rate", "deg/s", " (0: catch trial)")),
                Column("max_tilt_deg", Real(0.0, 90.0, "a maximum tilt", "deg", " (0: catch trial)")),
                Column(
                    "response_time_s",
                    Real(0.0, 3600.0, "a response time", "s", " when detected is 1", stored_hi=False),
                    null=True,
                ),
                Column("detected", Flag()),
                Column("reported_direction", Signs((1, 0, -1))),
            ),
            (
                "CHECK ((tilt_rate_deg_s = 0) = (max_tilt_deg = 0))",
                "CHECK ((detected = 1) = (response_time_s IS NOT NULL))",
                "CHECK ((detected = 1) = (reported_direction != 0))",
                "PRIMARY KEY (subject_id, session, trial)",
            ),
            since=3,
        ),
    )
}


#: The study conditions schema versions 1 to 3 accepted (their CHECK constraints list them).
CONDITIONS_V1: tuple[str, ...] = ("rm", "coham")
#: The tables whose CHECK lists the study conditions (rebuilt by migration 4).
CONDITION_TABLES: tuple[str, ...] = ("round", "aws", "alac")


def _with_conditions(table: Table, conditions: tuple[str, ...]) -> Table:
    """``table`` with its ``condition`` column accepting ``conditions`` (and ``dome`` where it
    does): the table as an older schema version declared it."""
    cols = []
    for c in table.columns:
        if c.name == "condition" and isinstance(c.domain, Choice):
            extra = tuple(v for v in c.domain.values if v not in scales.STUDY_CONDITIONS)
            c = dataclasses.replace(c, domain=Choice((*conditions, *extra)))
        cols.append(c)
    return dataclasses.replace(table, columns=tuple(cols))


def _created_in(version: int, conditions: tuple[str, ...] | None = None) -> str:
    tables = (t for t in TABLES.values() if t.since == version)
    if conditions is not None:
        tables = (_with_conditions(t, conditions) for t in tables)
    return "\n".join(t.create_sql() for t in tables)


def _rebuilt(names: tuple[str, ...]) -> str:
    """Migration 4: each table of ``names`` made again with its current declaration (SQLite
    cannot change a CHECK in place), its rows copied as they are. The old table is renamed
    aside under ``legacy_alter_table`` with the foreign keys off (:data:`REBUILDS`), so the
    other tables' references (``misc`` -> ``round``) keep the name and point at the new table;
    the storage layer checks every reference before the migration commits. (The only
    SQLite-specific statements besides the version pragma.)"""
    parts = ["PRAGMA legacy_alter_table = ON;"]
    for n in names:
        parts += [
            f"ALTER TABLE {n} RENAME TO {n}_v3;",
            TABLES[n].create_sql(),
            f"INSERT INTO {n} SELECT * FROM {n}_v3;",
            f"DROP TABLE {n}_v3;",
        ]
    parts.append("PRAGMA legacy_alter_table = OFF;")
    return "\n".join(parts)


MIGRATIONS: tuple[tuple[int, str], ...] = (
    (1, _created_in(1, CONDITIONS_V1)),
    (
        2,
        # A comment is identified by its session, comparison and text: the same words twice
        # in one place say nothing new, and an export re-imported must not double them.
        # Version 1 let a re-import double every comment; those exact copies are dropped.
        """
        DELETE FROM comment WHERE id NOT IN (
            SELECT MIN(id) FROM comment GROUP BY session_id, comparison, text
        );
        CREATE UNIQUE INDEX comment_identity ON comment (session_id, COALESCE(comparison, ''), text);
        """,
    ),
    (3, _created_in(3)),
    # Every filter of the registry a study condition (smooth, predictive besides rm and coham):
    # the tables whose CHECK lists the conditions are made again, every row kept.
    (4, _rebuilt(CONDITION_TABLES)),
)

#: The migrations that make referenced tables again (run with the foreign keys off, checked
#: before they commit: :meth:`coham.experiment.storage.Store.migrate`).
REBUILDS: frozenset[int] = frozenset({4})

#: The tables of schema version 1: a file with exactly these and no application id is a
#: coham database made before the id was set (it is then marked).
TABLES_V1 = frozenset(t.name for t in TABLES.values() if t.since == 1)

SCHEMA_VERSION = MIGRATIONS[-1][0]


# -- the CSV files ------------------------------------------------------------------------


@dataclass(frozen=True)
class File:
    """A CSV file of the import and export (``NAME.csv``): its columns, each a table's column
    under its CSV header, in the order of an export; the first ``keys`` of them identify a row;
    ``optional`` headers an import may lack."""

    name: str
    columns: tuple[Column, ...]
    keys: int
    optional: tuple[str, ...] = ()

    @property
    def headers(self) -> tuple[str, ...]:
        return tuple(c.csv for c in self.columns)

    def header_of(self, field_name: str | None) -> str | None:
        """The header of the column whose errors name ``field_name`` (None: none)."""
        return next((c.csv for c in self.columns if c.field == field_name), None)


_SUBJECT, _DAY = TABLES["subject"]["code"], TABLES["session"]["day"]


def _of(table: str, *names: str) -> tuple[Column, ...]:
    return tuple(TABLES[table][n] for n in names)


#: The CSV files, in import order (rounds before the ratings that refer to them). A comment is
#: identified by its text (with subject, day and comparison): the same words twice say nothing
#: new, and so an export re-imported cannot double the comments. ``run`` (the attached run
#: file) came with schema version 2, so an import may lack it.
FILES: dict[str, File] = {
    f.name: f
    for f in (
        File(
            "rounds",
            (
                _SUBJECT,
                _DAY,
                TABLES["session"]["simulator"],
                *_of("round", "number", "condition", "comparison", "flown", "run_path"),
            ),
            keys=4,
            optional=("run",),
        ),
        File("misc", (_SUBJECT, _DAY, TABLES["round"]["number"], *_of("misc", "point", "score")), keys=4),
        File("aws", (_SUBJECT, _DAY, *_of("aws", "comparison", "condition", "metric", "score")), keys=5),
        File("pbws", (_SUBJECT, _DAY, *_of("pbws", "comparison", "category", "choice")), keys=4),
        File("alac", (_SUBJECT, _DAY, *_of("alac", "comparison", "condition", "score")), keys=4),
        File(
            "ams", (_SUBJECT, _DAY, *_of("ams", "comparison", "experienced", *scales.AMS_DIRECTIONS)), keys=3
        ),
        File("preference", (_SUBJECT, _DAY, *_of("preference", "comparison", "choice")), keys=3),
        File("comments", (_SUBJECT, _DAY, *_of("comment", "comparison", "text")), keys=4),
        File(
            "tilt_trials",
            (_SUBJECT, *(c for c in TABLES["tilt_trial"] if c.name != "subject_id")),
            keys=3,
        ),
    )
}
