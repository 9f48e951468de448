"""The perception models' parameters are a config section, `[perception]`, declared once in the
core like every other: set from TOML, Python or C, checked against their ranges, recorded in a
run's provenance and used by `coham perceive` (issue 25, item 5)."""

from __future__ import annotations

import coham
import numpy as np
import pytest
from coham import _core
from coham.cli import app, example_log_path
from coham.io import read_run
from typer.testing import CliRunner


def test_the_section_holds_the_models_published_values():
    p = coham.default_config().perception
    assert (p.canal_tau_roll_s, p.canal_tau_pitch_s, p.canal_tau_yaw_s) == tuple(_core.CANAL_TAU_LONG_S)
    assert (p.observer_tau_canal_s, p.observer_k_f, p.observer_k_a) == (5.7, 2.0, -2.0)
    assert (p.svc_k_wc, p.svc_tau_i_s, p.svc_p_pct) == (10.0, 720.0, 85.0)


def test_a_value_outside_its_range_is_refused_by_name():
    with pytest.raises(coham.ConfigError, match=r"perception\.observer_k_a.*below 1"):
        coham.default_config().replace(perception={"observer_k_a": 1.0})


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("perc")
    toml = d / "p.toml"
    toml.write_text("[perception]\nsvc_k_wc = 2.0\ncanal_threshold_yaw_deg_s = 5.0\n")
    out = d / "run.parquet"
    r = CliRunner().invoke(app, ["cue", str(example_log_path()), "-o", str(out), "--config", str(toml)])
    assert r.exit_code == 0, r.output
    return d, out


def test_a_run_records_its_section_and_perceive_uses_it(run):
    d, out = run
    _, meta = read_run(out)
    assert meta["config"]["perception"]["svc_k_wc"] == 2.0
    runner = CliRunner()
    assert runner.invoke(app, ["perceive", str(out), "-o", str(d / "as_cued.parquet")]).exit_code == 0
    default = d / "default.toml"
    default.write_text("[perception]\nsvc_k_wc = 10.0\ncanal_threshold_yaw_deg_s = 1.5\n")
    r = runner.invoke(app, ["perceive", str(out), "-o", str(d / "default.parquet"), "--config", str(default)])
    assert r.exit_code == 0, r.output
    a, ameta = read_run(d / "as_cued.parquet")
    b, bmeta = read_run(d / "default.parquet")
    assert ameta["perception"]["parameters"]["svc_k_wc"] == 2.0
    assert bmeta["perception"]["parameters"]["svc_k_wc"] == 10.0
    # The conflict gain changes the MSI; a higher yaw threshold flags fewer samples.
    assert not np.allclose(a["msi_pct"], b["msi_pct"])
    assert a["above_threshold"].sum() <= b["above_threshold"].sum()


def test_perceive_refuses_a_bad_section(run, tmp_path):
    _, out = run
    bad = tmp_path / "bad.toml"
    bad.write_text("[perception]\nsvc_tau_i_s = 0.0\n")
    r = CliRunner().invoke(
        app, ["perceive", str(out), "-o", str(tmp_path / "x.parquet"), "--config", str(bad)]
    )
    assert r.exit_code != 0 and "perception.svc_tau_i_s" in r.output


def test_a_sweep_over_the_perception_section_is_refused(tmp_path):
    from coham.errors import ConfigError
    from coham.sweep import load

    from tests.test_sweep import spec_file

    with pytest.raises(ConfigError, match=r"perception.svc_k_wc: no cueing output depends on \[perception\]"):
        load(spec_file(tmp_path, '"perception.svc_k_wc" = [1.0, 10.0]'))
