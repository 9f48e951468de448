"""The filter registry (issue 23: one declaration per fact): every filter is declared once in the
core (``filter_set!``, ``coham._core.filters()``), and every place of the package that used to
keep a list of filters reads it. Each test here fails when a filter is added to the core and
that place does not pick it up."""

from __future__ import annotations

import re

import coham
import numpy as np
import pandas as pd
import pytest
from coham import _core, filters
from coham.cli import app
from coham.errors import ConfigError
from typer.testing import CliRunner

runner = CliRunner()


def test_the_registry_is_the_core_s_and_its_names_round_trip():
    entries = _core.filters()
    assert [e["id"] for e in entries] == list(range(len(entries)))
    assert tuple(e["name"] for e in entries) == filters.NAMES == tuple(_core.FILTERS)
    assert coham.config.FILTERS == filters.NAMES
    spellings = [s for f in filters.REGISTRY for s in (f.name, *f.aliases)]
    assert len(spellings) == len(set(spellings)), "a name or alias names two filters"
    for f in filters.REGISTRY:
        for s in (f.name, *f.aliases):
            assert filters.canonical(s) == f.name == _core.filter_name(s)
            assert filters.info(s) is f
            assert coham.default_config("desdemona", s).filter == f.name
            assert coham.default_config("desdemona").with_filter(s).filter == f.name
    for attr in ("label", "prefix"):
        values = [getattr(f, attr) for f in filters.REGISTRY]
        assert len(values) == len(set(values)), attr
    conditions = [c for f in filters.REGISTRY for c in f.conditions]
    assert len(conditions) == len(set(conditions)), "a condition names two filters"
    assert filters.known("bound-peak-rate") is None and filters.known("washout") is None
    # Today's entries (user-visible names: they must not change).
    assert filters.NAMES == ("rocketman", "coham", "coham-smooth", "predictive")
    assert filters.canonical("rm") == "rocketman"
    assert filters.PREFIXES == {
        "rocketman": "rm",
        "coham": "coham",
        "coham-smooth": "smooth",
        "predictive": "predictive",
    }
    # Every filter is a study condition (issue 24: a facility rates coham-smooth and predictive).
    assert filters.CONDITION_FILTER == {
        "rm": "rocketman",
        "coham": "coham",
        "smooth": "coham-smooth",
        "predictive": "predictive",
    }
    assert all(f.conditions for f in filters.REGISTRY)
    assert filters.info("coham-smooth").sections == ("coham_smooth",)
    assert filters.info("predictive").sections == ("predictive", "coham_smooth")


def test_an_unknown_filter_is_refused_listing_the_names_and_aliases():
    accepted = "rocketman (or rm), coham, coham-smooth, predictive"
    assert filters.ACCEPTED == accepted
    for f in filters.REGISTRY:
        assert f.name in filters.ACCEPTED and all(a in filters.ACCEPTED for a in f.aliases)
    for call in (
        lambda: coham.default_config("desdemona", "washout"),
        lambda: coham.default_config("desdemona").with_filter("washout"),
        lambda: filters.canonical("washout"),
    ):
        with pytest.raises(ConfigError, match=re.escape(f"expected one of {accepted}; got 'washout'")):
            call()
    with pytest.raises(ValueError, match=re.escape(accepted)):
        _core.output_columns("washout")
    with pytest.raises(ValueError, match=re.escape(accepted)):
        _core.validate_config({"filter": "washout"}, 0.01)
    r = runner.invoke(app, ["cue", "nope.csv", "-o", "x.csv", "--filter", "washout"])
    assert r.exit_code != 0


@pytest.mark.parametrize("command", [["cue"], ["serve"], ["simulate"]])
def test_the_cli_s_help_lists_every_filter_and_alias(command):
    r = runner.invoke(app, [*command, "--help"], env={"COLUMNS": "400"})
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    assert filters.ACCEPTED in text, text
    if command == ["simulate"]:
        assert all(f"{f.prefix}_" in text for f in filters.REGISTRY)


def test_every_filter_has_a_colour_and_the_registry_s_label():
    from coham.viz import style

    assert set(filters.NAMES) <= set(style.FILTER_COLOR), "give the new filter a colour in viz/style.py"
    colours = [style.color(f) for f in filters.NAMES]
    assert len(colours) == len(set(colours)), "two filters share a colour"
    for f in filters.REGISTRY:
        assert style.label(f.name) == f.label
    assert style.label("bound-peak-rate") == "bound (peak-rate)"
    assert style.CONDITION_FILTER == filters.CONDITION_FILTER


def test_the_run_format_the_figures_and_the_simulation_read_the_registry_s_prefixes():
    from coham import runs
    from coham.sim import loop
    from coham.viz import runs as viz_runs

    assert runs.PREFIXES == filters.PREFIXES
    assert loop.DEFAULT_FILTERS == filters.PAPER == ("rocketman", "coham")
    assert viz_runs.FILTERS == ("rm", "coham")
    assert set(viz_runs.LABEL) == set(viz_runs.FILTERS)
    # Every filter's prefix is recognised in a simulate-shaped table, and split back out.
    t = np.arange(5) * 0.01
    df = pd.DataFrame({"t_s": t, "nz_pilot_g": 1.0 + t})
    for f in filters.REGISTRY:
        df[f"{f.prefix}_theta_cabin_deg"] = float(f.id)
    got = runs.split(df, {"filter": "simulate"}, "sim")
    assert [r.filter for r in got] == list(filters.NAMES)
    assert [r.data["theta_cabin_deg"].iloc[0] for r in got] == [float(f.id) for f in filters.REGISTRY]
    with pytest.raises(Exception, match=re.escape(filters.ACCEPTED)):
        loop.simulate(None, filters=("washout",))  # type: ignore[arg-type]


def test_the_bound_takes_any_filter_s_run_out_of_a_simulation():
    from coham.bound import problem
    from coham.errors import InputError

    t = np.arange(5) * 0.01
    df = pd.DataFrame({"t_s": t, "nz_pilot_g": 1.0 + t})
    for f in filters.REGISTRY:
        df[f"{f.prefix}_theta_cabin_deg"] = float(f.id)
    for f in filters.REGISTRY:
        for key in {f.prefix, f.name, *f.aliases}:
            run = problem.run_from_simulation(df, key)
            assert run["theta_cabin_deg"].iloc[0] == float(f.id), key
    with pytest.raises(InputError, match="prefixes rm_, coham_, smooth_, predictive_"):
        problem.run_from_simulation(df, "nope")
    smooth_only = df[["t_s", "nz_pilot_g", "smooth_theta_cabin_deg"]]
    with pytest.raises(InputError, match="run_from_simulation first"):
        problem.run_data(smooth_only)  # a simulate run of coham-smooth alone is recognised too


def test_the_experiment_s_conditions_are_the_registry_s():
    from coham.experiment import runs as exp_runs
    from coham.experiment import scales
    from coham.experiment.schema import MIGRATIONS

    assert set(scales.STUDY_CONDITIONS) == set(filters.CONDITION_FILTER), (
        "each study condition names one filter of the registry, and each registry condition is one"
    )
    assert exp_runs.FILTER_OF == filters.CONDITION_FILTER
    sql = " ".join(s for _, s in MIGRATIONS)
    for c in filters.CONDITION_FILTER:
        assert f"'{c}'" in sql, f"the database's CHECK constraints do not allow condition {c}"


def test_paper_mode_and_guarantees_come_from_the_registry():
    from coham.corpus import cli as corpus_cli
    from coham.metrics.inputs import _paper

    for f in filters.REGISTRY:
        info = _core.conditioning_info(coham.default_config("desdemona", f.name).to_dict(), 0.01)
        assert info["active"] is (not f.paper), f.name  # conditioning.mode = "auto"
        assert _paper(f.name) is f.paper
    assert filters.GUARANTEED == ("coham-smooth", "predictive")
    assert set(corpus_cli.DEFAULT_FILTERS) == set(filters.NAMES) - {"rocketman"}


def test_reads_follows_the_registry_s_sections():
    own = {s for f in filters.REGISTRY for s in f.sections}
    schema_sections = {f["section"] for f in _core.config_schema() if f["section"]}
    assert own <= schema_sections
    for f in filters.REGISTRY:
        for s in schema_sections:
            assert filters.reads(f.name, f"{s}.x") is (s not in own or s in f.sections)
    assert filters.readers("coham_smooth.guard_margin_deg") == ("coham-smooth", "predictive")
    assert filters.readers("coham.lp2_damping") == ("coham",)
    assert filters.readers("caz.half_width_deg") == filters.NAMES


def test_the_guide_to_adding_a_filter_names_files_that_exist():
    from pathlib import Path

    root = Path(__file__).parents[1]
    text = (root / "docs" / "extending-filters.md").read_text()
    paths = set(re.findall(r"`((?:crates|python|tests|docs)/[\w./-]+)`", text))
    assert len(paths) >= 4, paths
    for p in paths:
        assert (root / p).exists(), p
