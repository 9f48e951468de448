"""`coham experiment record` never overwrites what another session or an import stored while it
was open (issue 21: 4 of 6 trials lost, both sessions printing "recorded"): it asks only what is
still missing, inserts only what is missing, and on a different value shows both and asks."""

from __future__ import annotations

import subprocess
import sys

import pytest
import typer
from coham.cli import app
from coham.experiment import Store
from coham.experiment.storage import Conflict
from typer.testing import CliRunner

from tests.test_experiment_safety import _misc

runner = CliRunner()
CLI = [sys.executable, "-c", "from coham.cli import main; main()"]


@pytest.fixture()
def scheduled(tmp_path):
    db = tmp_path / "x.db"
    assert runner.invoke(app, ["experiment", "init", str(db)]).exit_code == 0
    assert runner.invoke(app, ["experiment", "schedule", "-n", "2", "--db", str(db)]).exit_code == 0
    return db


def others_while_the_first_question_waits(monkeypatch, *actions) -> list[str]:
    """Run ``actions`` (other processes) when the session's first question is on screen, then
    answer as the input says; returns every prompt shown."""
    real, shown = typer.prompt, []

    def prompt(text: str, *args, **kwargs):
        if not shown:
            for act in actions:
                act()
        shown.append(text)
        return real(text, *args, **kwargs)

    monkeypatch.setattr("typer.prompt", prompt)
    return shown


def import_round_1_fours(db, tmp_path) -> None:
    f = tmp_path / "misc.csv"
    f.write_text("subject,day,round,point,score\nS1,N2,1,A,4\nS1,N2,1,B,4\n")
    r = subprocess.run(
        [*CLI, "experiment", "import", str(db), str(f)], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stdout + r.stderr


def second_session_answers_rounds_2_and_3(db) -> None:
    r = subprocess.run(
        [*CLI, "experiment", "record", str(db), "--subject", "S1", "--day", "N2"],
        input="2\n2\n2\n2\n",  # its input ends after rounds 2 and 3: what it answered is saved
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert "round 1 (C1): MISC" not in r.stdout, "the import's answers are not asked again"
    assert "every answer given so far is saved" in r.stdout + r.stderr, r.stdout + r.stderr


def test_two_record_sessions_and_an_import_on_one_subject_and_day_lose_no_answer(
    scheduled, tmp_path, monkeypatch
):
    shown = others_while_the_first_question_waits(
        monkeypatch,
        lambda: import_round_1_fours(scheduled, tmp_path),
        lambda: second_session_answers_rounds_2_and_3(scheduled),
    )
    # This session: 1 for round 1 A (stored meanwhile as 4: keep the stored one), then 3s.
    r = runner.invoke(
        app,
        ["experiment", "record", str(scheduled), "--subject", "S1", "--day", "N2"],
        input="1\nstored\n3\n3\n3\n3\n",
    )
    assert r.exit_code == 0, r.output
    said = " ".join(r.output.split())  # the console may wrap long lines
    assert "stored meanwhile (by another session or an import) as 4; you entered 1" in said, r.output
    assert "kept S1/N2 round 1 (C1): MISC at A = 4" in said
    # Asked: round 1 A (on screen when the others wrote), the choice, rounds 4 and 5 only.
    misc_prompts = [p for p in shown if "MISC" in p]
    assert [p.split(":")[0].split("round ")[1] for p in misc_prompts] == [
        "1 (C1)",
        "4 (C2)",
        "4 (C2)",
        "5 (C1)",
        "5 (C1)",
    ]
    assert _misc(scheduled, "S1", "N2") == [
        (1, "A", 4),
        (1, "B", 4),  # the import's
        (2, "A", 2),
        (2, "B", 2),
        (3, "A", 2),
        (3, "B", 2),  # the second session's
        (4, "A", 3),
        (4, "B", 3),
        (5, "A", 3),
        (5, "B", 3),  # this session's
    ]


def test_a_conflict_can_be_settled_for_the_new_answer_and_says_so(scheduled, tmp_path, monkeypatch):
    others_while_the_first_question_waits(monkeypatch, lambda: import_round_1_fours(scheduled, tmp_path))
    r = runner.invoke(
        app,
        ["experiment", "record", str(scheduled), "--subject", "S1", "--day", "N2"],
        input="1\nwhat\nmine\n" + "0\n" * 8,
    )
    assert r.exit_code == 0, r.output
    said = " ".join(r.output.split())
    assert "expected stored or mine" in said and "replaced S1/N2 round 1 (C1): MISC at A: 4 -> 1" in said
    assert _misc(scheduled, "S1", "N2")[:2] == [(1, "A", 1), (1, "B", 4)], "B was the import's: not asked"


def test_only_new_inserts_what_is_missing_and_refuses_a_different_value(scheduled):
    with Store.open(scheduled) as a, Store.open(scheduled) as b:
        a.record_misc("S1", "N2", 1, "A", 4)
        assert b.record_misc("S1", "N2", 1, "A", 4, only_new=True) is False, "the same: nothing to do"
        with pytest.raises(Conflict) as e:
            b.record_misc("S1", "N2", 1, "A", 7, only_new=True)
        assert (e.value.stored, e.value.given) == ("4", "7") and "round 1 MISC at A" in str(e.value)
        a.record_ams("S1", "N4", "R1", "first", forward="0-5")
        with pytest.raises(Conflict) as e:
            b.record_ams("S1", "N4", "R1", "both", only_new=True, forward="0-5")
        assert e.value.stored == "first 0-5 none none none" and e.value.given.startswith("both")
        for record, args in (
            (b.record_aws, ("S1", "N4", "R1", "rm", "sickness")),
            (b.record_alac, ("S1", "N4", "R1", "coham")),
        ):
            record(*args, 2)
            with pytest.raises(Conflict):
                record(*args, 3, only_new=True)
        b.record_pbws("S1", "N4", "R1", "comfort", "first")
        with pytest.raises(Conflict):
            a.record_pbws("S1", "N4", "R1", "comfort", "second", only_new=True)
        b.record_preference("S1", "N4", "R1", "second", only_new=True)
        with pytest.raises(Conflict):
            a.record_preference("S1", "N4", "R1", "first", only_new=True)
    assert _misc(scheduled, "S1", "N2") == [(1, "A", 4)]
