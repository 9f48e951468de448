"""The live server reads a TOML configuration as `coham cue` does: the same precedence (explicit
``--platform``/``--filter`` > the file's fields > the preset the file names > Desdemona), the same
resolved configuration. The precedence is implemented twice, once per language (Python's
``coham.config.run_config`` for every ``coham`` command, ``coham-serve``'s ``config::resolve`` in
Rust, both over the core's schema); this test checks the Rust one against the Python one over a
matrix of files and command lines, through ``coham-serve --print-config``."""

from __future__ import annotations

import json
import math
import subprocess

import pytest
from coham.config import run_config
from coham.errors import ConfigError
from coham.serve.process import binary

FILES = {
    "empty": "",
    "preset_and_filter": 'preset = "nastar"\nfilter = "rm"\n',
    "sections": (
        'preset = "envihab"\nfilter = "coham-smooth"\n[platform]\ntilt_acc_max_deg_s2 = 50\n'
        'yaw_jerk_max_deg_s3 = inf\ntilt_axis = "roll"\n[coham_smooth]\nnominal_margin_deg = 0.4\n'
        '[conditioning]\nmode = "on"\nnz_cutoff_hz = inf\n'
    ),
    "tables": (
        "[caz]\ng_sim_g = [1.0, 2.0, 3.0]\nhalf_width_deg = [5.0, 4.0, 3.5]\n"
        "[g_scale]\nnz_g = [1, 9]\ng_sim_g = [1.4, 3.2]\n"
        "[stick_law]\nstick_pitch_lbf = [-10.0, 2.0, 30.0]\nnz_incremental_g = [-3.0, 0.0, 7.0]\n"
    ),
    "columns_ignored": 'filter = "predictive"\n[columns]\nnz_g = "Nz"\n[predictive]\nknots = 20\n',
    # Presets and filters in any case, normalised to the canonical names (issue 24).
    "any_case": 'preset = "NASTAR"\nfilter = "COHAM-Smooth"\n',
}
COMMAND_LINES = [
    (None, None),
    ("desdemona", None),
    (None, "coham"),
    ("ideal", "rocketman"),
    ("Desdemona", "RM"),
]


def _serve(path, platform, filt) -> dict:
    cmd = [str(binary()), "--config", str(path), "--print-config"]
    cmd += ["--platform", platform] if platform else []
    cmd += ["--filter", filt] if filt else []
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _normal(d):
    """Numbers as floats, ``inf`` as the server writes it (JSON has no infinity)."""
    if isinstance(d, dict):
        return {k: _normal(v) for k, v in d.items()}
    if isinstance(d, list | tuple):
        return [_normal(v) for v in d]
    if isinstance(d, float) and math.isinf(d):
        return "inf" if d > 0 else "-inf"
    if isinstance(d, int | float) and not isinstance(d, bool):
        return float(d)
    return d


@pytest.mark.parametrize("name", sorted(FILES))
def test_the_server_resolves_a_file_as_coham_cue_does(tmp_path, name):
    path = tmp_path / f"{name}.toml"
    path.write_text(FILES[name])
    for platform, filt in COMMAND_LINES:
        cfg, preset = run_config(path, platform, filt)
        got = _serve(path, platform, filt)
        assert got["platform"] == preset, (name, platform, filt)
        assert _normal(got["config"]) == _normal(cfg.to_dict()), (name, platform, filt)


@pytest.mark.parametrize(
    "text",
    [
        "[platform]\nno_such_field_m = 1.0\n",
        "[platform]\narm_radius_m = 0.01\n",
        '[platform]\ntilt_axis = "yaw"\n',
        'preset = "centrifuge9000"\n',
        "[caz]\ng_sim_g = [1.0]\nhalf_width_deg = [5.0]\n",
    ],
)
def test_both_refuse_the_same_files(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError):
        run_config(path)
    done = subprocess.run(
        [str(binary()), "--config", str(path), "--print-config"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode != 0 and done.stderr.startswith("error:"), (text, done.stderr)


@pytest.mark.parametrize(
    ("text", "both_say"),
    [
        # A string in a number field: a wrong type naming the field, never "unknown field".
        ('[platform]\narm_radius_m = "4"\n', ["platform.arm_radius_m: wrong type: expected a number [m]"]),
        ("[platform]\ntilt_axis = 3\n", ["platform.tilt_axis: wrong type: expected one of pitch, roll"]),
        # Two lists of a table that differ in length: named, with both lengths.
        (
            "[caz]\ng_sim_g = [1.0, 3.0]\nhalf_width_deg = [5.0, 5.0, 4.0]\n",
            ["[caz]: g_sim_g and half_width_deg differ in length (g_sim_g has 2, half_width_deg has 3)"],
        ),
        (
            "[stick_law]\nstick_pitch_lbf = [-17.0, 32.0]\nnz_incremental_g = [-4.0]\n",
            ["[stick_law]: stick_pitch_lbf and nz_incremental_g differ in length"],
        ),
    ],
)
def test_both_name_the_field_and_what_it_takes(tmp_path, text, both_say):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as e:
        run_config(path)
    done = subprocess.run(
        [str(binary()), "--config", str(path), "--print-config"], capture_output=True, text=True, timeout=60
    )
    for said in both_say:
        assert said in str(e.value), str(e.value)
        assert said in done.stderr, done.stderr
    assert "unknown field" not in str(e.value) + done.stderr
