"""Experiment toolkit: the paper's tables and totals, schedules, safe storage, CSV, CLI."""

from __future__ import annotations

import json
import sqlite3

import coham
import numpy as np
import pandas as pd
import pytest
from coham.cli import app
from coham.errors import InputError
from coham.experiment import Store, compute_tables, make_schedule
from coham.experiment.cli import paper_dataset
from coham.experiment.csvio import export_dir, import_files
from coham.experiment.schedule import schedule_table
from coham.experiment.schema import SCHEMA_VERSION
from coham.experiment.storage import ExperimentError
from coham.experiment.tables import RENDERERS
from typer.testing import CliRunner

runner = CliRunner()


@pytest.fixture()
def paper() -> Store:
    s = Store.open(":memory:", create=True)
    import_files(s, [paper_dataset()])
    return s


def test_paper_totals_are_those_stated_in_its_text(paper):
    _, t = compute_tables(paper)
    # MISC: "totals of 72 and 62 for RM and COHAM"; N4 "17 and 16"; "R1: 6 for RM, 8 for COHAM;
    # R2: 11 for RM, 8 for COHAM".
    assert t["misc"]["rm"]["all"] == 72 and t["misc"]["coham"]["all"] == 62
    assert t["misc"]["rm"]["N4"] == 17 and t["misc"]["coham"]["N4"] == 16
    assert (t["misc"]["rm"]["R1"], t["misc"]["coham"]["R1"]) == (6, 8)
    assert (t["misc"]["rm"]["R2"], t["misc"]["coham"]["R2"]) == (11, 8)
    # AWS: "added score 10 relative to 12", "13 relative to 16", "29 in total for R2 versus 22".
    assert t["aws"] == {"R1": {"rm": 10, "coham": 12}, "R2": {"rm": 16, "coham": 13}}
    assert sum(t["aws"]["R1"].values()) == 22 and sum(t["aws"]["R2"].values()) == 29
    # PBWS: "RM preferred in 9 out of 12" in R1, "COHAM preferred in 7 out of 12" in R2.
    assert t["pbws"]["R1"] == {"rm": 9, "coham": 2, "neither": 1}
    assert t["pbws"]["R2"] == {"rm": 4, "coham": 7, "neither": 1}
    # ALAC: "C1 (total score 8) but especially C2 (total score 12)".
    assert t["alac"] == {"R1": {"rm": 4, "coham": 5}, "R2": {"rm": 4, "coham": 7}}
    assert t["alac"]["R1"]["rm"] + t["alac"]["R2"]["rm"] == 8
    assert t["alac"]["R1"]["coham"] + t["alac"]["R2"]["coham"] == 12
    # Overall preference: all RM in R1; S1 and S3 switched to COHAM in R2.
    assert t["preference"]["R1"]["rm"] == 3 and t["preference"]["R2"]["coham"] == 2


def test_best_columns_follow_lower_is_better(paper):
    tabs, _ = compute_tables(paper)
    aws = next(t for t in tabs if t.name == "aws")
    s3_sickness = aws.rows[2]  # sickness group: S1, S2, S3
    assert aws.rows[0][0] == "sickness" and s3_sickness[1] == "S3"
    assert s3_sickness[2:] == ["1", "2", "3", "2", "C1", "C2"]  # as the paper's table
    assert aws.footer[0][-2:] == ["C1", "C2"]
    ams = next(t for t in tabs if t.name == "ams")
    assert ["S3", "R1", "C2", "-", "5-10 deg", "-", "-"] in ams.rows


def test_schedule_reproduces_the_papers_table():
    tab = schedule_table(make_schedule(3))
    assert tab["N1"] == {"S1": "D(x5) | C1", "S2": "D(x5) | C1", "S3": "D(x5) | C1"}
    assert tab["N2"] == {"S1": "D(x1) | C12121", "S2": "D(x1) | C21212", "S3": "D(x1) | C12121"}
    assert tab["N3"] == tab["N2"]
    assert tab["N4"] == {"S1": "D(x1) | C12,C21", "S2": "D(x1) | C21,C12", "S3": "D(x1) | C12,C21"}


@pytest.mark.parametrize("n,conds", [(4, ("rm", "coham")), (6, ("rm", "coham", "lazy"))])
def test_schedule_is_counterbalanced(n, conds):
    rounds = make_schedule(n, conds)
    evals = [r for r in rounds if r.comparison]
    for s in {r.subject for r in rounds}:
        r1 = [r.condition for r in evals if r.subject == s and r.comparison == "R1"]
        r2 = [r.condition for r in evals if r.subject == s and r.comparison == "R2"]
        assert r2 == r1[::-1] and sorted(r1) == sorted(conds)
    firsts = [next(r.condition for r in evals if r.subject == s) for s in sorted({r.subject for r in rounds})]
    assert {firsts.count(c) for c in conds} == {n // len(conds)}, "each condition leads equally often"
    with pytest.raises(ExperimentError, match="conditions"):
        make_schedule(3, ("rm",))


def test_misc_abort_rule(tmp_path):
    s = Store.open(tmp_path / "e.db", create=True)
    for i, c in enumerate(["rm", "coham", "rm"]):
        s.add_round("S9", "N2", i + 1, c)
    assert s.record_misc("S9", "N2", 1, "A", 2) is False
    assert s.record_misc("S9", "N2", 2, "A", 6) is True  # aborts
    s.record_misc("S9", "N2", 2, "B", 5)  # the round in progress may still be rated
    with pytest.raises(ExperimentError, match="aborted after round 2"):
        s.record_misc("S9", "N2", 3, "A", 1)
    with pytest.raises(ExperimentError, match="aborted after round 2"):
        s.add_round("S9", "N2", 4, "coham")
    assert s.query("SELECT flown FROM round WHERE number = 3")[0]["flown"] == 0


@pytest.mark.parametrize(
    "call,needle",
    [
        (lambda s: s.record_misc("S1", "N4", 1, "A", 11), "misc score"),
        (lambda s: s.record_misc("S1", "N4", 1, "C", 1), "point"),
        (lambda s: s.record_misc("S1", "N4", 1, "A", "2.5"), "misc score"),
        (lambda s: s.record_aws("S1", "N4", "R1", "rm", "sickness", 6), "aws score"),
        (lambda s: s.record_aws("S1", "N4", "R3", "rm", "sickness", 1), "comparison"),
        (lambda s: s.record_pbws("S1", "N4", "R1", "comfort", "C1"), "choice"),
        (lambda s: s.record_ams("S1", "N4", "R1", "both", forward="3-4"), "ams forward"),
        (lambda s: s.record_misc("S7", "N4", 1, "A", 1), "S7"),
    ],
)
def test_ratings_are_validated_naming_the_field(paper, call, needle):
    with pytest.raises(ExperimentError, match=needle):
        call(paper)


def test_schema_constraints_hold_below_the_api(paper):
    with pytest.raises(sqlite3.IntegrityError):
        paper.conn.execute("INSERT INTO misc (round_id, point, score) VALUES (1, 'A', 42)")
    assert paper.version == SCHEMA_VERSION == 4


def test_import_is_all_or_nothing(tmp_path):
    db = tmp_path / "e.db"
    s = Store.open(db, create=True)
    import_files(s, [paper_dataset() / "rounds.csv"])
    before = s.query("SELECT COUNT(*) n FROM misc")[0]["n"]
    bad = tmp_path / "misc.csv"
    lines = (paper_dataset() / "misc.csv").read_text().splitlines()
    lines[30] = lines[30].rsplit(",", 1)[0] + ",12"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        InputError,
        match=r"misc.csv: line 31, column 5 \(score\): misc score: expected an integer 0-10, got '12'",
    ):
        import_files(s, [bad])
    assert s.query("SELECT COUNT(*) n FROM misc")[0]["n"] == before == 0
    missing = tmp_path / "aws.csv"
    missing.write_text("subject,day,comparison,condition,score\n")
    with pytest.raises(InputError, match="line 1: missing column"):
        import_files(s, [missing])


def test_export_import_round_trip(paper, tmp_path):
    export_dir(paper, tmp_path / "out")
    again = Store.open(tmp_path / "again.db", create=True)
    import_files(again, [tmp_path / "out"])
    assert compute_tables(again)[1] == compute_tables(paper)[1]
    for f in (tmp_path / "out").glob("*.csv"):
        assert f.read_text() == (tmp_path / "out" / f.name).read_text()


def test_newer_schema_is_refused(tmp_path):
    db = tmp_path / "e.db"
    Store.open(db, create=True).close()
    con = sqlite3.connect(db)
    con.execute("PRAGMA user_version = 99")
    con.commit()
    con.close()
    with pytest.raises(coham.ConfigError, match="newer"):
        Store.open(db)


def test_cli_tables_json_and_formats(tmp_path):
    r = runner.invoke(app, ["experiment", "tables", "--dataset", "paper", "--json"])
    assert r.exit_code == 0, r.output
    t = json.loads(r.output)
    assert t["misc"]["rm"]["all"] == 72 and t["pbws"]["R2"]["coham"] == 7
    for fmt, needle in (("latex", r"\toprule"), ("markdown", "| metric |"), ("csv", "table,")):
        r = runner.invoke(app, ["experiment", "tables", "--dataset", "paper", "--format", fmt])
        assert r.exit_code == 0 and needle in r.output, fmt
    out = tmp_path / "t.tex"
    assert (
        runner.invoke(
            app, ["experiment", "tables", "--dataset", "paper", "--format", "latex", "-o", str(out)]
        ).exit_code
        == 0
    )
    assert out.read_text().count(r"\begin{tabular}") == 7
    r = runner.invoke(app, ["experiment", "tables", "--dataset", "paper"])
    assert r.exit_code == 0 and "Accumulated Well-being" in r.output
    assert (
        runner.invoke(app, ["experiment", "tables", "--format", "xls", "--dataset", "paper"]).exit_code == 2
    )


def test_cli_init_schedule_record_export(tmp_path):
    db = tmp_path / "e.db"
    assert runner.invoke(app, ["experiment", "init", str(db)]).exit_code == 0
    r = runner.invoke(app, ["experiment", "schedule", "-n", "2", "--db", str(db)])
    assert r.exit_code == 0 and "C21212" in r.output
    # S2 on N2 (C21212): round 1 fine; in round 2 a wrong entry is re-asked, then MISC 6 aborts.
    r = runner.invoke(
        app, ["experiment", "record", str(db), "--subject", "S2", "--day", "N2"], input="1\n2\n12\n6\n4\n"
    )
    assert r.exit_code == 0, r.output
    assert "expected an integer 0-10" in r.output and "aborted after round 2" in r.output
    with Store.open(db) as s:
        rows = s.query(
            "SELECT r.number, m.point, m.score FROM misc m JOIN round r ON r.id = m.round_id "
            "JOIN session x ON x.id = r.session_id JOIN subject j ON j.id = x.subject_id "
            "WHERE j.code = 'S2' ORDER BY 1, 2"
        )
    assert [(r["number"], r["point"], r["score"]) for r in rows] == [
        (1, "A", 1),
        (1, "B", 2),
        (2, "A", 6),
        (2, "B", 4),
    ]
    # Evaluation day: MISC for 4 rounds, then the questionnaire of R1 and R2.
    q = ["1"] * 8
    for _ in ("R1", "R2"):
        q += (
            ["1"] * 6
            + ["first", "second", "neither", "first"]
            + ["0", "2"]
            + ["second", "0-5", "none", "none", "none"]
        )
        q += ["first"]
    r = runner.invoke(
        app, ["experiment", "record", str(db), "--subject", "S1", "--day", "N4"], input="\n".join(q) + "\n"
    )
    assert r.exit_code == 0, r.output
    with Store.open(db) as s:
        _, t = compute_tables(s)
    assert t["alac"]["R1"] == {"rm": 0, "coham": 2}
    assert runner.invoke(app, ["experiment", "export", str(db), str(tmp_path / "x")]).exit_code == 0
    assert "S1,N4,R1,both" not in (tmp_path / "x" / "ams.csv").read_text()
    assert pd.read_csv(tmp_path / "x" / "ams.csv").shape[0] == 2


def test_cli_errors(tmp_path):
    r = runner.invoke(app, ["experiment", "import", str(tmp_path / "none.db"), str(paper_dataset())])
    assert r.exit_code == 2 and "no such file" in r.output
    r = runner.invoke(app, ["experiment", "tables"])
    assert r.exit_code == 2 and "--dataset paper" in r.output


def test_objective_measures_from_attached_runs(tmp_path, paper):
    t = np.arange(0, 30, 0.01)
    nz = 1 + 4 * np.exp(-(((t - 15) / 2) ** 2))
    log = pd.DataFrame({"t_s": t, "nz_g": nz, "stick_pitch_lbf": np.clip(3.5 * (nz - 1), 0, None)})
    for i, cond in ((1, "rm"), (2, "coham")):
        out = coham.cue(log, filter={"rm": "rocketman", "coham": "coham"}[cond])
        path = tmp_path / f"{cond}.csv"
        out.to_csv(path, index=False)
        paper.attach_run("S1", "N4", i, path)
    from coham.experiment.objective import objective_measures

    m = objective_measures(paper)
    assert m["rounds_with_runs"] == 2
    g = m["g_peaks"]["S1"]["N4"]
    assert g["n"] == 2 * int(np.sum(nz > 2)) and g["max"] == pytest.approx(5.0, abs=1e-3)
    assert m["cabin"]["coham"]["rate_deg_s"]["median"] <= m["cabin"]["rm"]["rate_deg_s"]["p75"]
    assert set(RENDERERS) == {"markdown", "csv", "latex"}
