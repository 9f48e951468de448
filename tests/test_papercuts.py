"""The papercuts of issue 24 (item 6): what a user in a centrifuge facility tripped over, each
refused or accepted as they would expect, every message naming the column, row or field and
what was expected."""

from __future__ import annotations

import json
import sqlite3

import numpy as np
import pandas as pd
import pytest
from coham import filters
from coham.cli import app
from coham.config import default_config, merge, run_config
from coham.errors import ConfigError, InputError
from coham.io import check_log
from coham.logs import match_columns, normalize
from typer.testing import CliRunner

runner = CliRunner()


def _log(n: int = 400, dt: float = 0.01) -> pd.DataFrame:
    t = np.arange(n) * dt
    return pd.DataFrame(
        {"t_s": t, "nz_g": 1 + 2 * np.clip(np.sin(t), 0, None), "stick_pitch_lbf": 5 * np.sin(t)}
    )


# -- 1. units a facility log uses ---------------------------------------------------------


@pytest.mark.parametrize(
    ("headers", "scale"),
    [
        (("time [sec]", "nz [g]", "stick [lbf]"), (1, 1, 1)),
        (("time (secs)", "nz [g]", "stick [lbf]"), (1, 1, 1)),
        (("time [seconds]", "nz [-]", "stick [lbs]"), (1, 1, 1)),
        (("time [msec]", "load factor [1]", "stick force [lb]"), (1e-3, 1, 1)),
    ],
)
def test_facility_units_are_aliases(headers, scale):
    ref = _log()
    df = pd.DataFrame({h: ref[c].to_numpy() / s for h, c, s in zip(headers, ref.columns, scale, strict=True)})
    t, nz, stick, _ = check_log(df)
    np.testing.assert_allclose(t, ref["t_s"], rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(nz, ref["nz_g"])
    np.testing.assert_array_equal(stick, ref["stick_pitch_lbf"])


@pytest.mark.parametrize("header", ["time [-]", "time [1]"])
def test_dimensionless_time_is_refused_saying_why(header):
    df = _log().rename(columns={"t_s": header})
    with pytest.raises(
        InputError, match=r"unit '[-1]' says dimensionless, but t_s is a time; expected one of s, sec"
    ):
        check_log(df)
    df = _log().rename(columns={"stick_pitch_lbf": "stick [-]"})
    with pytest.raises(InputError, match=r"stick_pitch_lbf is a force; expected one of lbf, lb, lbs"):
        check_log(df)


# -- 2. presets and filters in any case ---------------------------------------------------


def test_presets_and_filters_in_any_case_are_normalised(tmp_path):
    assert default_config("NASTAR") == default_config("nastar")
    assert default_config("Desdemona", "COHAM-Smooth") == default_config("desdemona", "coham-smooth")
    assert filters.canonical("RM") == "rocketman"
    path = tmp_path / "c.toml"
    path.write_text('preset = "Desdemona"\nfilter = "Predictive"\n')
    cfg, preset = run_config(path)
    assert preset == "desdemona" and cfg.filter == "predictive"
    assert run_config(None, "ENVIHAB")[1] == "envihab"
    log = tmp_path / "log.csv"
    _log().to_csv(log, index=False)
    out = tmp_path / "run.csv"
    r = runner.invoke(app, ["cue", str(log), "-o", str(out), "--platform", "NASTAR", "--filter", "COHAM"])
    assert r.exit_code == 0, r.output
    meta = json.loads((tmp_path / "run.csv.json").read_text())
    assert meta["filter"] == "coham" and meta["platform"]["name"] == "nastar", meta["platform"]


# -- 3. "did you mean" ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "said"),
    [
        ({"platfrom": {}}, "unknown section [platfrom] (did you mean 'platform'?)"),
        (
            {"platform": {"arm_radius": 4.0}},
            "unknown field platform.arm_radius (did you mean 'arm_radius_m'?)",
        ),
        (
            {"coham": {"g_flor_g": 2.0}},
            "unknown field coham.g_flor_g (did you mean 'g_floor_g' or 'g_low_g'?)",
        ),
        ({"filter": "cohm"}, "got 'cohm' (did you mean 'coham'?)"),
    ],
)
def test_unknown_names_suggest_the_closest(overrides, said):
    with pytest.raises(ConfigError) as e:
        merge(default_config(), overrides)
    assert said in str(e.value)


def test_unknown_presets_filters_and_headers_suggest_the_closest(tmp_path):
    with pytest.raises(
        ConfigError,
        match=r"^platform: expected one of desdemona, .*; got 'desdemonaa' \(did you mean 'desdemona'\?\)$",
    ):
        default_config("desdemonaa")
    with pytest.raises(ConfigError, match=r"got 'predictve' \(did you mean 'predictive'\?\)"):
        filters.canonical("predictve")
    path = tmp_path / "c.toml"
    path.write_text('preset = "nastra"\n')
    with pytest.raises(
        ConfigError, match=r"c.toml: platform: expected one of .*; got 'nastra' \(did you mean 'nastar'\?\)"
    ):
        run_config(path)
    # A --map header given without the unit its header states: that header, in its own unit.
    headers = ["time [ms]", "Nz pilot [m/s^2]", "stick"]
    m = match_columns(headers, {"nz_g": "Nz pilot"})
    assert m["nz_g"].header == "Nz pilot [m/s^2]" and m["nz_g"].unit == "m/s^2"
    df = pd.DataFrame({"time [ms]": [0, 10, 20], "Nz pilot [m/s^2]": [9.80665] * 3, "stick": [0.0] * 3})
    np.testing.assert_allclose(normalize(df, {"nz_g": "Nz pilot"}).arrays["nz_g"], 1.0)
    with pytest.raises(
        InputError, match=r"nz_g='Nz pilt': no such column \(did you mean 'Nz pilot \[m/s\^2\]'\?\)"
    ):
        match_columns(headers, {"nz_g": "Nz pilt"})


# -- 4. a table whose lists differ in length ------------------------------------------------


@pytest.mark.parametrize(
    ("section", "values", "said"),
    [
        (
            "caz",
            {"g_sim_g": [1.0, 3.0], "half_width_deg": [5.0, 5.0, 4.0]},
            "[caz]: g_sim_g and half_width_deg differ in length (g_sim_g has 2, half_width_deg has 3)",
        ),
        (
            "g_scale",
            {"nz_g": [1.0, 5.0, 9.0]},
            "[g_scale]: nz_g and g_sim_g differ in length (nz_g has 3, g_sim_g has 2)",
        ),
        (
            "stick_law",
            {"nz_incremental_g": [0.0, 1.0]},
            "[stick_law]: stick_pitch_lbf and nz_incremental_g differ in length (stick_pitch_lbf has 4, "
            "nz_incremental_g has 2)",
        ),
    ],
)
def test_a_table_s_lists_of_different_lengths_are_named(section, values, said):
    with pytest.raises(ConfigError) as e:
        default_config().replace(**{section: values})
    assert said in str(e.value) and "between 2 and 16" not in str(e.value)


# -- 8. no internal error -------------------------------------------------------------------


@pytest.fixture
def run_file(tmp_path):
    log = tmp_path / "log.csv"
    _log(1200).to_csv(log, index=False)
    out = tmp_path / "run.csv"
    r = runner.invoke(app, ["cue", str(log), "-o", str(out)])
    assert r.exit_code == 0, r.output
    return out


def test_bad_inputs_end_in_a_clear_error_line(tmp_path, run_file):
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\x7fELF\x02\x01\x01\x00\x00\xd0\xff\xfe" * 8)
    nul = tmp_path / "nul.toml"
    nul.write_bytes(b"preset = 'nastar'\x00\n")
    db = tmp_path / "e.db"
    assert runner.invoke(app, ["experiment", "init", str(db)]).exit_code == 0
    log = str(tmp_path / "log.csv")
    power = ["experiment", "tilt-power", "--studies", "2", "--subjects", "2", "--trials", "4"]
    cases = [
        (["cue", log, "-o", str(tmp_path / "o.csv"), "--config", str(binary)], "not a TOML text file (byte"),
        (["cue", log, "-o", str(tmp_path / "o.csv"), "--config", str(nul)], "holds NUL bytes"),
        (["cue", log, "-o", str(tmp_path / "o.csv"), "--config", str(tmp_path)], "cannot read it"),
        (["bound", log, "-o", str(tmp_path / "b.csv"), "--config", str(binary)], "not a TOML text file"),
        (["sweep", str(binary), "-o", str(tmp_path / "sw")], "not a TOML text file"),
        (
            ["summary", str(run_file), "--onset-threshold-g", "inf"],
            "onset_threshold_g (--onset-threshold-g): expected a finite G level",
        ),
        (
            ["summary", str(run_file), "--onset-threshold-g", "nan"],
            "--onset-threshold-g): expected a finite G level",
        ),
        (
            ["summary", str(run_file), "--caz-deg", "nan"],
            "caz_deg (--caz-deg): expected a CAZ half-width above 0",
        ),
        ([*power, "--g-levels", "1,inf"], "--g-levels: expected G-levels from 1 to 15 [G], got inf"),
        ([*power, "--threshold-deg", "nan"], "--threshold-deg: expected a finite number, got nan"),
        (["experiment", "predicted-msi", str(db)], "predicted-msi: the database has no centrifuge rounds"),
    ]
    for args, said in cases:
        r = runner.invoke(app, args)
        assert r.exit_code == 2, (args, r.output)
        assert "internal error" not in r.output and "Traceback" not in r.output, (args, r.output)
        assert "error: " in r.output and said in r.output, (args, r.output)


# -- 9. a string in a number field ----------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "said"),
    [
        (
            {"platform": {"arm_radius_m": "4"}},
            "platform.arm_radius_m: wrong type: expected a number [m], got a string ('4')",
        ),
        ({"caz": {"g_sim_g": [1.0, "3"]}}, "caz.g_sim_g: wrong type: expected a list of numbers"),
        ({"platform": {"tilt_axis": 1}}, "platform.tilt_axis: wrong type: expected one of pitch, roll"),
        ({"coham": {"g_floor_g": True}}, "coham.g_floor_g: wrong type: expected a number [G], got a boolean"),
    ],
)
def test_a_value_of_the_wrong_type_names_the_field_and_the_type(overrides, said):
    with pytest.raises(ConfigError) as e:
        merge(default_config(), overrides)
    assert said in str(e.value) and "unknown" not in str(e.value)


def test_a_string_in_a_toml_number_field_is_a_wrong_type(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[platform]\narm_radius_m = "4"\n')
    with pytest.raises(
        ConfigError, match=r"c.toml: platform.arm_radius_m: wrong type: expected a number \[m\]"
    ):
        run_config(path)


# -- 10. a run file with a repeated header or a NaN -----------------------------------------


def _edit(run_file, tmp_path, name, edit):
    lines = run_file.read_text().splitlines()
    edit(lines)
    out = tmp_path / f"{name}.csv"
    out.write_text("\n".join(lines) + "\n")
    (tmp_path / f"{name}.csv.json").write_text((tmp_path / "run.csv.json").read_text())
    return out


def test_a_run_file_with_a_repeated_header_or_a_nan_is_refused_with_its_row(tmp_path, run_file):
    header = run_file.read_text().splitlines()[0].split(",")
    i = header.index("theta_cabin_deg")

    def dup(lines):
        h = lines[0].split(",")
        h[i + 1] = "theta_cabin_deg"
        lines[0] = ",".join(h)

    def cell(value):
        def edit(lines):
            row = lines[7].split(",")
            row[i] = value
            lines[7] = ",".join(row)

        return edit

    cases = [
        (
            _edit(run_file, tmp_path, "dup", dup),
            f"header: column 'theta_cabin_deg' appears twice (columns {i + 1} and {i + 2})",
        ),
        (
            _edit(run_file, tmp_path, "nan", cell("nan")),
            "column theta_cabin_deg row 7: expected a finite number, got NaN or an empty cell",
        ),
        (
            _edit(run_file, tmp_path, "empty", cell("")),
            "column theta_cabin_deg row 7: expected a finite number, got NaN or an empty cell",
        ),
        (
            _edit(run_file, tmp_path, "inf", cell("inf")),
            "column theta_cabin_deg row 7: expected a finite number, got inf",
        ),
        (
            _edit(run_file, tmp_path, "text", cell("x")),
            "column theta_cabin_deg row 7: expected a number, got 'x'",
        ),
    ]
    for path, said in cases:
        for args in (
            ["summary", str(path)],
            ["compare", str(run_file), str(path)],
            ["perceive", str(path), "-o", str(tmp_path / "p.csv")],
            ["report", str(path), "-o", str(tmp_path / "r.html")],
        ):
            r = runner.invoke(app, args)
            assert r.exit_code == 2, (args, r.output)
            assert f"{path}: {said}" in r.output, (args, r.output)
        assert not (tmp_path / "p.csv").exists() and not (tmp_path / "r.html").exists()


# -- 7. every filter a study condition --------------------------------------------------------


def test_every_filter_is_a_study_condition_and_a_version_3_database_migrates(tmp_path):
    from coham.experiment import Store, scales
    from coham.experiment.schema import MIGRATIONS, SCHEMA_VERSION
    from coham.experiment.storage import APPLICATION_ID

    assert set(scales.STUDY_CONDITIONS) == {"rm", "coham", "smooth", "predictive"}
    assert scales.CONDITIONS == ("rm", "coham")  # the paper's, which its tables compare
    assert all(f.conditions for f in filters.REGISTRY)
    db = tmp_path / "v3.db"
    con = sqlite3.connect(db)
    con.executescript(";".join(sql for v, sql in MIGRATIONS if v <= 3))
    con.executescript(
        f"PRAGMA user_version = 3; PRAGMA application_id = {APPLICATION_ID};"
        "INSERT INTO subject (code) VALUES ('S1');"
        "INSERT INTO session (subject_id, day, simulator) VALUES (1, 'N4', 'centrifuge');"
        "INSERT INTO round (session_id, number, condition, comparison) VALUES (1, 1, 'rm', 'R1');"
        "INSERT INTO round (session_id, number, condition, comparison) VALUES (1, 2, 'coham', 'R1');"
        "INSERT INTO misc (round_id, point, score) VALUES (1, 'A', 2), (2, 'B', 3);"
        "INSERT INTO aws (session_id, comparison, condition, metric, score) "
        "VALUES (1, 'R1', 'rm', 'sickness', 1);"
        "INSERT INTO alac (session_id, comparison, condition, score) VALUES (1, 'R1', 'coham', 4);"
    )
    with pytest.raises(sqlite3.IntegrityError):  # version 3 refuses the new conditions
        con.execute("INSERT INTO round (session_id, number, condition) VALUES (1, 3, 'smooth')")
    con.commit()
    con.close()
    before = {t: _rows(db, t) for t in ("subject", "session", "round", "misc", "aws", "alac")}
    with Store.open(db) as s:
        assert (s.found_version, s.version) == (3, SCHEMA_VERSION) == (3, 4)
        s.add_round("S1", "N5", 1, "smooth", "R1")
        s.add_round("S1", "N5", 2, "predictive", "R1")
        s.record_misc("S1", "N5", 1, "A", 1)
        s.record_aws("S1", "N5", "R1", "smooth", "dizziness", 2)
        s.record_alac("S1", "N5", "R1", "predictive", 1)
        assert s.comparison_order(s.session_id("S1", "N5"), "R1") == ["smooth", "predictive"]
        with pytest.raises(Exception, match="condition: expected one of rm, coham, smooth, predictive"):
            s.add_round("S1", "N5", 3, "washout")
    after = {t: _rows(db, t) for t in before}
    for t, rows in before.items():
        assert after[t][: len(rows)] == rows, t  # every earlier row kept as it was
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA foreign_key_check").fetchall() == []
    assert (
        "REFERENCES round(id)"
        in con.execute("SELECT sql FROM sqlite_master WHERE name = 'misc'").fetchone()[0]
    )
    assert not con.execute("SELECT name FROM sqlite_master WHERE name LIKE '%_v3'").fetchall()
    con.execute("PRAGMA foreign_keys = ON")
    with pytest.raises(sqlite3.IntegrityError):  # the reference still holds
        con.execute("INSERT INTO misc (round_id, point, score) VALUES (99, 'A', 1)")
    con.close()
    # The paper's tables stay the paper's; the MISC totals add the other conditions rated.
    from coham.experiment.tables import misc_tables

    with Store.open(db) as s:
        _, totals = misc_tables(s)
    assert list(totals) == ["rm", "coham", "smooth", "predictive"] and totals["smooth"]["all"] == 1


def _rows(db, table):
    con = sqlite3.connect(db)
    try:
        return con.execute(f"SELECT * FROM {table} ORDER BY rowid").fetchall()
    finally:
        con.close()
