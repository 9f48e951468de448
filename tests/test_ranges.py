"""The declared ranges (``crates/coham-core/src/ranges.rs``) as Python, the docs and the command
line state them: every range string a user reads is the declaration's own text, every field
is refused just outside its range with that text, and a run whose filter fell back says so.
(Both sides of every bound, with every output finite, are tested in the core:
``crates/coham-core/tests/ranges.rs``.)"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from coham import _core
from coham.config import SCHEMA, default_config, schema_table
from coham.errors import ConfigError
from typer.testing import CliRunner

from tests.conftest import ROOT

RANGES = {r["field"]: r for r in _core.config_ranges()}
NUMBERS = [f for f in SCHEMA if f["kind"] == "number"]


def test_every_number_field_states_its_declared_range():
    assert len(NUMBERS) >= 40
    for f in NUMBERS:
        dotted = f"{f['section']}.{f['name']}"
        assert f["range"] == RANGES[dotted]["text"] == f["bounds"]["text"], dotted
    for f in SCHEMA:
        if f["kind"] == "table":
            for key, name in (("x_bounds", f["x_name"]), ("y_bounds", f["y_name"])):
                assert f[key]["text"] == RANGES[f"{f['section']}.{name}"]["text"]
                assert f"; {name} {f[key]['text']}" in f["range"]


@pytest.mark.parametrize("field", [f"{f['section']}.{f['name']}" for f in NUMBERS])
def test_a_value_just_outside_is_refused_with_the_declared_text(field):
    r = RANGES[field]
    below = float(np.nextafter(r["min"], -math.inf)) if r["min_inclusive"] else r["min"]
    section, name = field.split(".")
    with pytest.raises(ConfigError) as e:
        default_config("desdemona", "coham").replace(**{section: {name: below}})
    msg = str(e.value)
    assert f"`{field}`" in msg and msg.endswith(f"(accepted: {r['text']})"), msg


def test_docs_table_and_schema_table_carry_the_declared_text():
    doc = (ROOT / "docs" / "configuration.md").read_text()
    rows = {m[0]: m[1] for m in re.findall(r"^\| `([^`]+)` \| [^|]* \| (.*?) \| ", doc, flags=re.M)}
    for name, _unit, rng, _doc in schema_table():
        if name in RANGES:
            assert rows[name].replace("\\|", "|") == rng == RANGES[name]["text"], name
    assert f"`dt_s` must lie in {RANGES['dt_s']['text']}." in doc


def test_the_readme_quotes_the_code():
    """The configuration reference's example error (docs/guide.md) is the core's message, word for
    word, and its sample-time range the declared one."""
    # The configuration's reference is in docs/guide.md (the README links it).
    readme = " ".join((ROOT / "docs" / "guide.md").read_text().split())
    with pytest.raises(ConfigError) as e:
        default_config().replace(platform={"arm_radius_m": 0.05})
    core_msg = str(e.value).removeprefix("config: ")
    assert f"`{core_msg}`" in readme.replace("``", "`"), core_msg
    assert f"The sample time must lie in {RANGES['dt_s']['text']}." in readme


def test_a_run_whose_filter_fell_back_says_so(tmp_path):
    """predictive with one solver iteration cannot converge: `coham cue` writes the run and warns,
    with the count and the bit; a run without fallback prints no warning."""
    from coham.cli import app

    log = ROOT / "python" / "coham" / "data" / "example_pulls.csv"
    cfg = tmp_path / "one_iteration.toml"
    cfg.write_text('filter = "predictive"\n[predictive]\nmax_iterations = 1\n')
    r = CliRunner().invoke(app, ["cue", str(log), "-o", str(tmp_path / "p.csv"), "--config", str(cfg)])
    assert r.exit_code == 0, r.output
    m = re.search(
        r"warning: predictive fell back on ([\d,]+) of ([\d,]+) samples \(status_flags bit 10", r.output
    )
    assert m, r.output
    assert 0 < int(m[1].replace(",", "")) <= int(m[2].replace(",", "")) == 9360
    r = CliRunner().invoke(app, ["cue", str(log), "-o", str(tmp_path / "c.csv"), "--filter", "coham-smooth"])
    assert r.exit_code == 0 and "fell back" not in r.output, r.output
