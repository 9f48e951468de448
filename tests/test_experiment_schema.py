"""The experiment tables declared once (``coham.experiment.schema``): the SQL made from the
declaration is the SQL coham shipped, a database made by that SQL opens and migrates, the
storage checks and the SQL CHECKs agree, and the CSV files' columns come from it."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path

import pytest
from coham.experiment import Store, scales
from coham.experiment.csvio import KEYS, KINDS, OPTIONAL, import_files
from coham.experiment.errors import ExperimentError
from coham.experiment.schema import (
    FILES,
    MIGRATIONS,
    SCHEMA_VERSION,
    TABLES,
    Choice,
    Label,
    Real,
    Signs,
    Whole,
)

SHIPPED = Path(__file__).resolve().parents[1] / "testdata" / "experiment" / "schema_shipped.sql"


def _norm(sql: str) -> str:
    return re.sub(r"\s+", " ", sql).strip()


def _shipped_migrations() -> dict[int, str]:
    parts = re.split(r"^-- migration (\d+)$", SHIPPED.read_text(), flags=re.M)
    return {int(v): sql for v, sql in zip(parts[1::2], parts[2::2], strict=True)}


def _creates(sql: str) -> dict[str, str]:
    return {m[1]: _norm(m[0]) for m in re.finditer(r"CREATE TABLE (\w+) \(.*?\n\);", sql, re.S)}


def test_the_declared_tables_are_the_shipped_ones():
    shipped = _shipped_migrations()
    assert sorted(shipped) == [v for v, _ in MIGRATIONS]
    for version, sql in MIGRATIONS:
        assert _creates(sql) == _creates(shipped[version]), f"migration {version}"
        assert _norm(re.sub(r"CREATE TABLE .*?\n\);", "", sql, flags=re.S)) == _norm(
            re.sub(r"CREATE TABLE .*?\n\);", "", shipped[version], flags=re.S)
        ), f"migration {version}: the statements besides CREATE TABLE"
    assert set(TABLES) == set().union(*(_creates(sql) for sql in shipped.values()))


def test_a_database_made_by_the_shipped_sql_opens_and_migrates(tmp_path):
    db = tmp_path / "v1.sqlite"
    con = sqlite3.connect(db)
    con.executescript(_shipped_migrations()[1] + ";PRAGMA user_version = 1;")
    con.execute("INSERT INTO subject (code) VALUES ('s1')")
    con.execute("INSERT INTO session (subject_id, day, simulator) VALUES (1, 'n1', 'centrifuge')")
    con.commit()
    con.close()
    with Store.open(db) as s:
        assert (s.found_version, s.version) == (1, SCHEMA_VERSION)
        assert s.query("SELECT code FROM subject") == [{"code": "S1"}]  # migration 2 normalised it
        s.add_round("S1", "N1", 1, "rm", "R1")
        s.record_misc("S1", "N1", 1, "A", 3)
        s.record_tilt_trial("S1", "B1", 1, **TRIAL)
        assert s.query("SELECT score FROM misc") == [{"score": 3}]


TRIAL = {
    "condition": "static",
    "axis": "pitch",
    "g_level_g": "1",
    "direction": "+1",
    "tilt_rate_deg_s": "1.5",
    "max_tilt_deg": "20",
    "response_time_s": "4.2",
    "detected": "1",
    "reported_direction": "+1",
}


def _probes(domain) -> list:
    """Values at and just beyond the domain's bounds, and some that are no value of it."""
    if isinstance(domain, Choice):
        return [*domain.values, "x", "", domain.values[0].upper() + "?"]
    if isinstance(domain, Signs):
        return [-1, 0, 1, 2, -2]
    if isinstance(domain, Whole):
        return [domain.lo - 1, domain.lo, domain.hi, domain.hi + 1]
    if isinstance(domain, Real):
        return [domain.lo - 0.5, domain.lo, domain.hi, domain.hi + 0.5]
    if isinstance(domain, Label):
        return ["", "A", "A" * domain.max_len, "A" * (domain.max_len + 1)]
    return []


COLUMNS = [(t.name, c) for t in TABLES.values() for c in t if _probes(c.domain)]


@pytest.mark.parametrize(("table", "column"), COLUMNS, ids=[f"{t}.{c.name}" for t, c in COLUMNS])
def test_the_storage_check_and_the_sql_check_agree(table, column):
    con = sqlite3.connect(":memory:")
    for value in _probes(column.domain):
        sql_ok = bool(con.execute(f"SELECT {column.domain.sql_check('?')}", (value,)).fetchone()[0])
        try:
            column.check(value)
            ok = True
        except ExperimentError as e:
            ok = False
            assert str(e).startswith(f"{column.field}: expected") and e.field == column.field
        stored_hi = getattr(column.domain, "stored_hi", True)
        if isinstance(column.domain, Signs):
            ok = value in column.domain.values  # which signs a row may have depends on `detected`
        if stored_hi or not (isinstance(value, int | float) and value > column.domain.hi):
            assert ok == sql_ok, f"{table}.{column.name} = {value!r}: check {ok}, SQL {sql_ok}"
        else:  # the database was shipped with the lower bound only: the API refuses, SQL takes it
            assert sql_ok and not ok


def test_the_scales_give_the_ranges_and_values():
    assert (TABLES["misc"]["score"].domain.lo, TABLES["misc"]["score"].domain.hi) == (0, 10)
    assert (TABLES["aws"]["score"].domain.lo, TABLES["aws"]["score"].domain.hi) == (min(scales.AWS), 5)
    assert TABLES["alac"]["score"].domain.hi == max(scales.ALAC)
    assert TABLES["ams"]["left"].domain.values == scales.AMS_BANDS
    with pytest.raises(ExperimentError, match=r"^misc score: expected an integer 0-10, got '11'$"):
        TABLES["misc"]["score"].check("11")
    with pytest.raises(ExperimentError, match=r"^g_level_g: expected a G-level 1-15 \[G\], got '16'$"):
        TABLES["tilt_trial"]["g_level_g"].check("16")


def test_the_csv_files_come_from_the_declaration():
    assert KINDS["rounds"] == (
        "subject",
        "day",
        "simulator",
        "round",
        "condition",
        "comparison",
        "flown",
        "run",
    )
    assert KEYS["misc"] == ("subject", "day", "round", "point") and OPTIONAL == {"rounds": ("run",)}
    assert KINDS["tilt_trials"][:3] == KEYS["tilt_trials"] == ("subject", "session", "trial")
    assert (
        FILES["misc"].header_of("misc score") == "score"
        and FILES["preference"].header_of("preference") == "choice"
    )
    paper = Path(__file__).resolve().parents[1] / "python" / "coham" / "experiment" / "data" / "paper"
    for f in sorted(paper.glob("*.csv")):  # files written before the declaration read as they did
        header = tuple(f.read_text().splitlines()[0].split(","))
        assert header == tuple(c for c in KINDS[f.stem] if c in header) and set(KINDS[f.stem]) - set(
            header
        ) <= set(OPTIONAL.get(f.stem, ()))
    with Store.open(":memory:", create=True) as s:
        assert import_files(s, [paper]).counts["misc"] > 0
