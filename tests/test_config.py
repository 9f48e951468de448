"""Configuration: defaults from the core, TOML files, errors that name the field."""

from __future__ import annotations

import math

import coham
import pytest
from coham.config import default_config, load_config, run_config, validate
from coham.errors import ConfigError


def test_defaults_are_the_papers():
    cfg = default_config()
    assert cfg.filter == "coham"
    assert cfg.caz.half_width_deg == (5.0, 5.0)
    assert (cfg.coham.g_floor_g, cfg.coham.g_low_g) == (1.8, 1.4)
    assert (cfg.coham.lp2_damping, cfg.coham.lp2_natural_freq_rad_s) == (1.0, 1.0)
    assert cfg.g_scale.nz_g == (1.0, 9.0) and cfg.g_scale.g_sim_g == (1.4, 3.0)
    assert cfg.stick_law.stick_pitch_lbf == (-17.0, -1.0, 2.0, 32.0)
    assert cfg.platform.arm_radius_m == 4.0 and cfg.platform.tilt_axis == "pitch"
    assert math.isinf(default_config("ideal").platform.tilt_acc_max_deg_s2)


def test_round_trip_through_the_core():
    cfg = default_config("desdemona", "rocketman")
    assert validate(cfg) == cfg


def test_toml_overrides(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(
        'preset = "ideal"\nfilter = "rocketman"\n[caz]\nhalf_width_deg = [3.5, 3.5]\n'
        "[g_scale]\nnz_g = [1.0, 5.0, 9.0]\ng_sim_g = [1.4, 2.5, 3.0]\n"
    )
    cfg = load_config(p)
    assert cfg.filter == "rocketman" and cfg.caz.half_width_deg == (3.5, 3.5)
    assert cfg.g_scale.nz_g == (1.0, 5.0, 9.0)
    assert math.isinf(cfg.platform.yaw_acc_max_deg_s2)
    assert load_config(p, filter="coham", platform="desdemona").platform.yaw_acc_max_deg_s2 == 45.0


def test_run_config_is_the_one_precedence(tmp_path):
    """Preset defaults < the file's sections < options; --platform/--filter choose over the
    file's preset/filter; the platform's name comes back with it."""
    assert run_config() == (default_config("desdemona", "coham"), "desdemona")
    assert run_config(platform="ideal", filter="rm") == (default_config("ideal", "rocketman"), "ideal")
    p = tmp_path / "c.toml"
    p.write_text('preset = "nastar"\nfilter = "coham-smooth"\n[platform]\ntilt_acc_max_deg_s2 = 50.0\n')
    cfg, name = run_config(p)
    assert (cfg.filter, name, cfg.platform.arm_radius_m, cfg.platform.tilt_acc_max_deg_s2) == (
        "coham-smooth",
        "nastar",
        7.6,
        50.0,
    )
    assert cfg == load_config(p)
    cfg, name = run_config(p, "ideal", "rm", {"--conditioning": {"conditioning": {"mode": "off"}}})
    assert (cfg.filter, name, cfg.platform.tilt_acc_max_deg_s2, cfg.conditioning.mode) == (
        "rocketman",
        "ideal",
        50.0,
        "off",
    )
    assert cfg == load_config(p, "ideal", "rm").replace(conditioning={"mode": "off"})
    refused = r"^--conditioning: config field `conditioning\.mode`: expected one of"
    with pytest.raises(ConfigError, match=refused):
        run_config(p, options={"--conditioning": {"conditioning": {"mode": "sometimes"}}})
    with pytest.raises(ConfigError, match=r"^platform: expected one of .*; got 'moon'$"):
        run_config(platform="moon")
    with pytest.raises(ConfigError, match=r"c\.toml: platform: expected one of"):
        p.write_text('preset = "moon"\n')
        run_config(p)


@pytest.mark.parametrize(
    "body,needle",
    [
        ("[caz]\nhalf_width_deg = [-1.0, 5.0]\n", "caz.half_width_deg"),
        ("[caz]\nhalf_width_deg = [5.0, 5.0, 5.0]\n", "caz"),
        ("[coham]\ncaz_dg = 4.0\n", "caz_dg"),
        ("[coham_smooth]\nsoft_clamp_width_norm = 2.0\n", "coham_smooth.soft_clamp_width_norm"),
        ("[platfrom]\narm_radius_m = 4.0\n", "platfrom"),
        ('[platform]\narm_radius_m = "four"\n', "platform.arm_radius_m"),
        ('[platform]\ntilt_axis = "yaw"\n', "tilt_axis"),
        ("[g_scale]\nnz_g = [1.0, 1.0]\ng_sim_g = [1.4, 3.0]\n", "g_scale"),
        ("[coham]\ng_floor_g = 1.0\n", "g_floor_g"),
        ('preset = "hexapod"\n', "platform"),
        ("caz_deg = 4\n", "caz_deg"),
        ('filter = "washout"\n', "filter"),
        ("[coham\n", "not valid TOML"),
    ],
)
def test_bad_config_names_the_field(tmp_path, body, needle):
    p = tmp_path / "bad.toml"
    p.write_text(body)
    with pytest.raises(ConfigError, match=needle) as e:
        load_config(p)
    assert str(p) in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_dict_override_names_the_field(pull_log):
    with pytest.raises(ConfigError, match="lp2_damping"):
        coham.cue(pull_log, config={"coham": {"lp2_damping": 0.0}})
    with pytest.raises(ConfigError, match="filter"):
        coham.cue(pull_log, filter="washout")
    with pytest.raises(ConfigError, match=r"unknown section \[platfrom\]"):
        coham.cue(pull_log, config={"platfrom": {"arm_radius_m": 4.0}})
    with pytest.raises(ConfigError, match="caz_dg"):
        coham.cue(pull_log, config={"coham": {"caz_dg": 4.0}})


def test_columns_table_is_read_apart_from_the_cueing_config(tmp_path):
    from coham.config import columns_of

    p = tmp_path / "c.toml"
    p.write_text('[caz]\nhalf_width_deg = [3.0, 3.0]\n[columns]\nnz_g = "Nz pilot"\nt_s = "time [ms]"\n')
    assert load_config(p).caz.half_width_deg == (3.0, 3.0), "[columns] does not reach the core's schema"
    assert columns_of(p) == {"nz_g": "Nz pilot", "t_s": "time [ms]"}
    p.write_text('[columns]\nnz = "Nz pilot"\n')
    for f in (load_config, columns_of):
        with pytest.raises(
            ConfigError, match=r"\[columns\]: unknown column\(s\) 'nz'; expected one of t_s, nz_g"
        ):
            f(p)
    p.write_text("[columns]\nnz_g = 3\n")
    with pytest.raises(ConfigError, match=r"\[columns\] must map input columns to header names"):
        columns_of(p)


def test_a_config_is_converted_once_and_handed_out_as_copies():
    cfg = default_config("ideal", "coham-smooth")
    assert default_config("ideal", "coham-smooth") is cfg, "the core's defaults are read once"
    d = cfg.core_dict()
    assert cfg.core_dict() is d and d == cfg.to_dict()
    copy = cfg.to_dict()
    copy["caz"]["half_width_deg"][0] = 99.0
    copy["filter"] = "rocketman"
    assert cfg.to_dict() == d and d["caz"]["half_width_deg"][0] == 5.0 and d["filter"] == "coham-smooth"
    other = cfg.replace(caz={"half_width_deg": [4.0, 4.0]})
    assert other.core_dict()["caz"]["half_width_deg"] == [4.0, 4.0] and other != cfg
    assert cfg.with_filter("rm").core_dict()["filter"] == "rocketman"


def _count_crossings(monkeypatch) -> dict[str, int]:
    """Counts of the configuration's crossings into the core (validation, defaults, cueing)."""
    from coham import _core
    from coham.config import _defaults

    _defaults.cache_clear()
    counts = dict.fromkeys(("validate_config", "default_config", "cue_columns", "Cueing"), 0)
    for name in counts:
        real = getattr(_core, name)

        def counted(*args, _real=real, _name=name, **kwargs):
            counts[_name] += 1
            return _real(*args, **kwargs)

        monkeypatch.setattr(_core, name, counted)
    return counts


def test_one_run_validates_its_config_once(monkeypatch, tmp_path, pull_log):
    """coham.cue and `coham cue`: the configuration is validated once and crosses into the
    core as one dict (the core's own check of that dict aside)."""
    from coham.cli import app
    from typer.testing import CliRunner

    counts = _count_crossings(monkeypatch)
    coham.cue(pull_log, config={"caz": {"half_width_deg": [4.0, 4.0]}})
    assert counts == {"validate_config": 1, "default_config": 1, "cue_columns": 1, "Cueing": 0}
    cfg = default_config()
    counts.update(dict.fromkeys(counts, 0))
    coham.cue(pull_log, config=cfg)
    coham.cue(pull_log)
    assert counts == {"validate_config": 0, "default_config": 0, "cue_columns": 2, "Cueing": 0}

    log = tmp_path / "log.csv"
    pull_log.to_csv(log, index=False)
    toml = tmp_path / "c.toml"
    toml.write_text('preset = "nastar"\n[platform]\ntilt_acc_max_deg_s2 = 50.0\n[coham]\ng_floor_g = 1.9\n')
    for out in ("o.csv", "o.parquet"):  # streamed (Cueing) and whole (cue_columns)
        counts.update(dict.fromkeys(counts, 0))
        args = ["cue", str(log), "-o", str(tmp_path / out), "--config", str(toml), "--conditioning", "on"]
        r = CliRunner().invoke(app, args)
        assert r.exit_code == 0, r.output
        assert counts["validate_config"] == 1 and counts["cue_columns"] + counts["Cueing"] == 1, counts


def test_run_config_validated_once_is_the_layers_validated_one_by_one(tmp_path):
    from coham.config import merge

    p = tmp_path / "c.toml"
    p.write_text(
        'preset = "nastar"\nfilter = "coham-smooth"\n[platform]\ntilt_acc_max_deg_s2 = 50.0\n'
        "[caz]\ng_sim_g = [1.0, 2.0, 3.0]\nhalf_width_deg = [5.0, 4.0, 3.0]\n[coham]\ng_floor_g = 1.9\n"
    )
    options = {"--conditioning": {"conditioning": {"mode": "on"}}, "--x": {"coham": {"g_floor_g": 2.0}}}
    cfg, _ = run_config(p, options=options)
    layered = merge(merge(load_config(p), options["--conditioning"], "--conditioning"), options["--x"], "--x")
    assert cfg == layered and cfg.core_dict() == layered.to_dict()
    # A refusal names its layer: the file's field, else the option.
    p.write_text("[coham]\ng_floor_g = -1.0\n")
    with pytest.raises(ConfigError, match=r"c\.toml: config field `coham\.g_floor_g`"):
        run_config(p, options={"--conditioning": {"conditioning": {"mode": "bogus"}}})
    p.write_text("[coham]\ng_floor_g = 1.9\n")
    with pytest.raises(ConfigError, match=r"^--conditioning: config field `conditioning\.mode`"):
        run_config(p, options={"--conditioning": {"conditioning": {"mode": "bogus"}}})
    with pytest.raises(ConfigError, match=r"^--x: unknown section \[nope\]"):
        run_config(p, options={"--x": {"nope": {}}})
