"""Runs of 10^7 rows without holding them (issue 21: `summary` of such a run peaked at 6.6 GB,
writing one as CSV took over 4.7 min): the native CSV writer prints what pandas' `%.10g` prints,
`coham cue` writes chunk by chunk with the same values and text, and `coham summary` reads only
the columns it needs. The time and memory at 10^7 rows are in BENCHMARKS.md."""

from __future__ import annotations

import math

import coham
import numpy as np
import pandas as pd
import pytest
from coham import _core
from coham.cli import app, summary_columns
from coham.cueing import cue_chunks
from coham.io import read_table, write_table
from typer.testing import CliRunner

from tests.test_serve import EXAMPLE

runner = CliRunner()


def test_the_native_writer_prints_what_printf_prints():
    rng = np.random.default_rng(21)
    # Every magnitude, signs, integers, values on ten-digit edges, and the special values.
    x = rng.standard_normal(60_000) * 10.0 ** rng.integers(-45, 60, 60_000)
    edges = [0.0, -0.0, 1.0, 0.1, 1e-5, 1e-4, 9.9999999995, 99999.999995, 1234567890.5, 2.5e-310, 1e308]
    x = np.concatenate([x, np.round(x[:5000]), edges, [math.inf, -math.inf, math.nan]])
    got = _core.format_csv([x], 1).decode().splitlines()
    want = ["" if math.isnan(v) else "%.10g" % v for v in x]  # noqa: UP031 (printf, as pandas)
    bad = [(v, g, w) for v, g, w in zip(x, got, want, strict=True) if g != w]
    assert not bad, bad[:5]
    flags = np.array([0, 1, 2**32 - 1], np.uint32)
    ints = np.array([-(2**62), 0, 7], np.int64)
    assert _core.format_csv([flags, ints, np.array([0.5, math.nan, 3.0])]) == (
        b"0,-4611686018427387904,0.5\n1,0,\n4294967295,7,3\n"
    )
    with pytest.raises(ValueError, match="column 1 has 2 rows"):
        _core.format_csv([np.zeros(3), np.zeros(2)])
    with pytest.raises(TypeError, match="column 0"):
        _core.format_csv([np.array(["a"])])


@pytest.mark.parametrize("filter", coham.filters.NAMES)  # every filter of the registry
def test_cue_in_chunks_is_cue_bit_for_bit(filter):
    log = pd.read_csv(EXAMPLE).iloc[:4000]
    ref = coham.cue(log, filter=filter)
    names, chunks, n, dt_s, _ = cue_chunks(log, filter=filter, chunk_rows=997)
    parts = list(chunks)
    assert names == list(ref.columns) and n == len(ref) and len(parts) == 5
    for k, name in enumerate(names):
        np.testing.assert_array_equal(
            np.concatenate([p[k] for p in parts]), ref[name].to_numpy(), err_msg=name
        )


def test_coham_cue_writes_the_text_pandas_would_and_summary_reads_it(tmp_path):
    # Three samples missing: bridged with NaN (empty fields), held and flagged by the core.
    log = pd.read_csv(EXAMPLE).iloc[:3000].drop(index=range(1000, 1003))
    src = tmp_path / "log.csv"
    log.to_csv(src, index=False)
    out = tmp_path / "out.csv"
    r = runner.invoke(app, ["cue", str(src), "-o", str(out), "--gaps", "bridge"])
    assert r.exit_code == 0, r.output
    ref = coham.cue(pd.read_csv(src), gaps="bridge")
    assert ref["nz_g"].isna().sum() == 3
    assert out.read_text() == ref.to_csv(index=False, float_format="%.10g"), "the text pandas writes"
    # write_table takes the native path for numeric frames, pandas for others: the same text.
    write_table(ref, tmp_path / "w.csv")
    assert (tmp_path / "w.csv").read_text() == out.read_text()
    mixed = ref.assign(label="x")
    write_table(mixed, tmp_path / "m.csv")
    assert (tmp_path / "m.csv").read_text() == mixed.to_csv(index=False, float_format="%.10g")
    # The summary reads only its columns, and gives what the whole frame gives.
    part = read_table(out, summary_columns)
    # The summary's 8 and the input report's 3 (nz_g, stick_pitch_lbf, cabin_acc_deg_s2).
    assert set(part.columns) < set(ref.columns) and len(part.columns) == 11
    whole = read_table(out)
    for c in part.columns:
        np.testing.assert_array_equal(part[c].to_numpy(float), whole[c].to_numpy(float), err_msg=c)
    s = runner.invoke(app, ["summary", str(out), "--json"])
    assert s.exit_code == 0, s.output
    assert (
        s.output.strip() == runner.invoke(app, ["summary", str(tmp_path / "w.csv"), "--json"]).output.strip()
    )
    import json

    assert json.loads(s.output)["fault_samples"] >= 3
