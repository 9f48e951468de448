"""A command line that answers at once: `import coham` and `import coham.cli` load none of the
heavy libraries (each command imports what it needs when it runs), and cueing and summarising a
log do not load scipy at all; the few filters they used from scipy are run by the core, equal to
scipy's (`make bench-cli` measures the times: BENCHMARKS.md)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from coham import _core
from coham.metrics.inputs import butter4_highpass_sos
from coham.metrics.summary import band_limited_acc_deg_s2
from coham.perception.canal import cumulative_trapezoid
from scipy import integrate, signal

HEAVY = ("numpy", "pandas", "scipy", "pyarrow", "matplotlib", "plotly", "jsbsim", "dask")


def _loaded(code: str) -> set[str]:
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            f"{code}\nimport sys\nprint(sorted({{m.split('.')[0] for m in sys.modules}}))",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return set(eval(out.strip().splitlines()[-1]))  # noqa: S307 - our own subprocess's list


@pytest.mark.parametrize("code", ["import coham", "import coham.cli", "from coham.cli import app"])
def test_importing_the_package_or_the_command_line_loads_no_heavy_library(code):
    assert _loaded(code) & set(HEAVY) == set()


def test_cueing_and_summarising_do_not_load_scipy():
    loaded = _loaded(
        "import numpy as np, coham\n"
        "t = np.arange(0, 20, 0.01)\n"
        "log = {'t_s': t, 'nz_g': 1 + np.sin(t) ** 2, 'stick_pitch_lbf': 0 * t}\n"
        "out = coham.cue(log, filter='predictive')\n"
        "coham.summarize(out)"
    )
    assert "pandas" in loaded and "scipy" not in loaded


def test_the_lazy_names_are_the_modules_own():
    import coham
    import coham.cueing
    import coham.metrics

    assert coham.cue is coham.cueing.cue and coham.summarize is coham.metrics.summarize
    assert "cue" in dir(coham)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        coham.nope  # noqa: B018


@pytest.mark.parametrize("fs", [50.0, 100.0, 1000.0])
def test_the_noise_high_pass_is_scipys(fs):
    x = np.random.default_rng(int(fs)).normal(size=4000)
    want, _ = signal.sosfilt(
        signal.butter(4, 5.0, btype="highpass", fs=fs, output="sos"), x, zi=np.zeros((2, 2))
    )
    got, _ = _core.sosfilt(butter4_highpass_sos(5.0, fs), x, [[0.0, 0.0], [0.0, 0.0]])
    assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want))


def test_the_acceleration_filter_and_the_integral_are_scipys_bit_for_bit():
    rate = np.cumsum(np.random.default_rng(3).normal(size=(3, 5000)), axis=1)
    dt = 0.01
    a = np.exp(-2 * np.pi * 5.0 * dt)
    acc = np.diff(rate, prepend=0.0, axis=-1) / dt
    want = signal.filtfilt([1 - a], [1, -a], acc, padtype="constant", axis=-1)
    assert np.array_equal(band_limited_acc_deg_s2(rate, dt), want)
    y = rate[0]
    assert np.array_equal(cumulative_trapezoid(y, dt), integrate.cumulative_trapezoid(y, dx=dt, initial=0.0))


def test_sosfilt_names_a_bad_state():
    with pytest.raises(ValueError, match="zi has 1 sections, sos has 2"):
        _core.sosfilt(butter4_highpass_sos(5.0, 100.0), np.zeros(3), [[0.0, 0.0]])
