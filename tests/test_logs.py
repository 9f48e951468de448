"""Real facility logs: headers, units, time formats, CSV dialects, nz units, gaps, prefilter."""

from __future__ import annotations

import warnings

import coham
import numpy as np
import pandas as pd
import pytest
from coham.errors import InputError, InputWarning
from coham.io import check_log, read_table, sniff_csv
from coham.logs import LBF_N, UNIFORM_RTOL, off_steps, prepare_log, step_tolerance_s, uniform_dt_s

N = 300
T = np.arange(N) * 0.01
NZ = 1.0 + 0.5 * np.sin(T)
STICK = 3.0 * np.cos(T)


def frame(t=T, nz=NZ, stick=STICK, names=("t_s", "nz_g", "stick_pitch_lbf")) -> pd.DataFrame:
    return pd.DataFrame(dict(zip(names, (t, nz, stick), strict=True)))


def checked(df, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # none of these logs may warn
        return prepare_log(df, source="f.csv", **kw)


# --- headers -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "names",
    [
        ("Time", " NZ ", "Stick"),
        ("t (s)", "n_z [G]", "stick force [lbf]"),
        ("TIME [s]", "Load Factor", "FStick (lbf)"),
        ("'t'", '"nz"', "Stick-Force"),
        ("T_S", "Nz_G", "stick_pitch_lbf [lbf]"),
    ],
)
def test_headers_match_case_spaces_quotes_aliases_and_unit_suffixes(names):
    p = checked(frame(names=names))
    np.testing.assert_array_equal(p.t_s, T)
    np.testing.assert_array_equal(p.nz_g, NZ)
    np.testing.assert_array_equal(p.stick_pitch_lbf, STICK)
    assert p.options["columns"] == dict(zip(("t_s", "nz_g", "stick_pitch_lbf"), names, strict=True))


def test_two_headers_for_one_column_are_refused_naming_both():
    df = frame().assign(time=T)
    with pytest.raises(InputError, match=r"columns 't_s' and 'time' both match t_s; .*--map t_s="):
        checked(df)


def test_mapping_names_any_header_with_or_without_unit():
    df = frame(names=("stamp", "Nz pilot", "Fx"))
    p = checked(df, columns={"t_s": "stamp", "nz_g": "Nz pilot", "stick_pitch_lbf": "Fx"})
    np.testing.assert_array_equal(p.nz_g, NZ)
    df = frame(t=np.arange(N) * 10, nz=NZ * 9.80665, names=("stamp", "Nz pilot", "stick"))
    p = checked(df, columns={"t_s": "stamp [ms]", "nz_g": "Nz pilot [m/s^2]"})
    assert p.t_s[1] == 0.01 and p.t_s[-1] == pytest.approx(2.99, rel=1e-15)
    np.testing.assert_allclose(p.nz_g, NZ, rtol=1e-15)
    assert p.options["units"] == {"t_s": "ms", "nz_g": "m/s^2", "stick_pitch_lbf": "lbf"}
    assert p.options["mapping"] == {"t_s": "stamp [ms]", "nz_g": "Nz pilot [m/s^2]"}


def test_mapping_refuses_unknown_columns_and_headers():
    with pytest.raises(
        InputError, match=r"unknown column\(s\) 'nz'; expected one of t_s, nz_g, stick_pitch_lbf"
    ):
        checked(frame(), columns={"nz": "nz_g"})
    with pytest.raises(InputError, match=r"nz_g='Nz pilot': no such column \(columns: 't_s', 'nz_g'"):
        checked(frame(), columns={"nz_g": "Nz pilot"})
    df = frame(names=("t", "Nz", "stick")).assign(NZ=2.0)
    np.testing.assert_array_equal(checked(df, columns={"nz_g": "NZ"}).nz_g, 2.0)
    with pytest.raises(InputError, match=r"nz_g='nz': more than one column matches it apart from case"):
        checked(df, columns={"nz_g": "nz"})
    with pytest.raises(InputError, match="t_s and nz_g both name 'nz_g'"):
        checked(frame(), columns={"t_s": "nz_g", "nz_g": "nz_g"})


def test_missing_column_names_the_aliases_and_map():
    with pytest.raises(
        InputError, match=r"missing column\(s\) stick_pitch_lbf; .*fstick.*--map stick_pitch_lbf="
    ):
        checked(frame(names=("t", "nz", "Fx")))


# --- units ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "unit,scale", [("s", 1.0), ("ms", 1e3), ("us", 1e6), ("µs", 1e6), ("ns", 1e9), ("min", 1 / 60)]
)
def test_time_units(unit, scale):
    p = checked(frame(t=T * scale, names=(f"time [{unit}]", "nz", "stick")))
    np.testing.assert_allclose(p.t_s, T, rtol=1e-12, atol=1e-15)
    assert p.dt_s == pytest.approx(0.01, rel=1e-12)


@pytest.mark.parametrize("unit", ["g", "G", "m/s^2", "m/s2", "m/s²"])
def test_nz_units(unit):
    scale = 1.0 if unit.lower() == "g" else 9.80665
    p = checked(frame(nz=NZ * scale, names=("t", f"Nz [{unit}]", "stick")))
    np.testing.assert_allclose(p.nz_g, NZ, rtol=1e-15)


def test_stick_units_exact():
    force = np.full(N, 44.482216152605)  # 10 lbf in N; 4.4482216152605 daN
    p = checked(frame(stick=force, names=("t", "nz", "Fstick [N]")))
    assert p.stick_pitch_lbf[0] == pytest.approx(10.0, rel=1e-15)
    p = checked(frame(stick=force / 10, names=("t", "nz", "stick [daN]")))
    assert p.stick_pitch_lbf[0] == pytest.approx(10.0, rel=1e-15)
    assert LBF_N == 4.4482216152605


def test_unknown_unit_is_refused_naming_column_and_units():
    with pytest.raises(
        InputError,
        match=r"column stick_pitch_lbf \('stick \[kp\]'\): unknown unit 'kp'; .*lbf, lb, lbs, n, dan",
    ):
        checked(frame(names=("t", "nz", "stick [kp]")))
    with pytest.raises(InputError, match=r"'t_s \[ms\]' names two units \(s in its name, ms in brackets\)"):
        checked(frame(names=("t_s [ms]", "nz", "stick")))


# --- time formats --------------------------------------------------------------------------


def test_integer_time_needs_a_unit():
    ms = np.arange(N) * 10
    with pytest.raises(
        InputError,
        match=r"column t_s \('t'\) holds integers stepping by 10 with no unit.*--map t_s=\"t \[ms\]\"",
    ):
        checked(frame(t=ms, names=("t", "nz", "stick")))
    with pytest.raises(InputError, match="integers stepping by 10"):
        checked(frame(t=ms))  # even named t_s: integer milliseconds are the usual mistake
    p = checked(frame(t=ms, names=("t [ms]", "nz", "stick")))
    assert p.t_s[1] == 0.01 and p.dt_s == pytest.approx(0.01, rel=1e-12)
    with pytest.raises(InputError, match=r"median step is 10 s, outside the cueing's range \[1e-05, 1\] s"):
        checked(frame(t=ms.astype(float)))


def test_datetime_timedelta_and_iso_time_are_seconds_from_the_first_sample(tmp_path):
    start = pd.Timestamp("2024-05-01T12:00:00", tz="UTC")
    stamps = start + pd.to_timedelta(np.arange(N) * 10, unit="ms")
    for t, fmt in ((stamps, "datetime"), (stamps - start + pd.Timedelta(5, "s"), "timedelta")):
        p = checked(frame(t=t))
        assert p.options["time_format"] == fmt
        assert p.t_s[0] == 0.0 and p.t_s[1] == 0.01 and p.t_s[-1] == pytest.approx(2.99, rel=1e-15)
    frame(t=stamps).to_parquet(tmp_path / "log.parquet")
    p = checked(read_table(tmp_path / "log.parquet"))
    assert p.options["time_format"] == "datetime" and p.t_s[-1] == pytest.approx(2.99, rel=1e-15)
    frame(t=stamps.strftime("%Y-%m-%dT%H:%M:%S.%f")).to_csv(tmp_path / "iso.csv", index=False)
    p = checked(read_table(tmp_path / "iso.csv"))
    assert p.options["time_format"] == "iso-8601" and p.t_s[1] == 0.01
    bad = pd.Series(stamps.strftime("%Y-%m-%dT%H:%M:%S.%f")).where(np.arange(N) != 7, "soon")
    with pytest.raises(
        InputError,
        match=r"column t_s row 8: expected a number, an ISO-8601 date-time or a duration, got 'soon'",
    ):
        checked(frame(t=bad))
    mixed = pd.Series(stamps.strftime("%Y-%m-%dT%H:%M:%S.%f")).where(np.arange(N) != 9, "00:00:01")
    with pytest.raises(
        InputError, match=r"row 10: expected an ISO-8601 date-time like most rows, got '00:00:01'"
    ):
        checked(frame(t=mixed))


# --- CSV dialects --------------------------------------------------------------------------


def lines(sep: str, decimal: str = ".", header=("t_s", "nz_g", "stick_pitch_lbf"), pad: str = ""):
    rows = [sep.join(header)]
    for a, b, c in zip(T, NZ, STICK, strict=True):
        rows.append((sep + pad).join(repr(float(x)).replace(".", decimal) for x in (a, b, c)))
    return rows


@pytest.mark.parametrize(
    "name,text,encoding,sep,decimal",
    [
        ("comma", "\n".join(lines(",")), "utf-8", ",", "."),
        ("tab", "\n".join(lines("\t")), "utf-8", "\t", "."),
        ("semicolon", "\n".join(lines(";")), "utf-8", ";", "."),
        ("decimal-comma", "\n".join(lines(";", ",")), "utf-8", ";", ","),
        ("bom-crlf", "\r\n".join(lines(",")) + "\r\n", "utf-8-sig", ",", "."),
        (
            "quoted",
            "\n".join(lines(",", header=('"time [s]"', '"Nz [g]"', '"stick [lbf]"'))),
            "utf-8",
            ",",
            ".",
        ),
        ("spaces", "\n".join(lines(",", header=("t", " nz", " stick"), pad="  ")), "utf-8", ",", "."),
        (
            "semicolon-spaces",
            "\n".join(lines(";", ",", header=("t", " nz ", " stick"), pad=" ")),
            "utf-8",
            ";",
            ",",
        ),
    ],
)
def test_csv_dialects(tmp_path, name, text, encoding, sep, decimal):
    path = tmp_path / f"{name}.csv"
    path.write_bytes(text.encode(encoding))
    d = sniff_csv(path)
    assert (d["sep"], d["decimal"], d["encoding"]) == (sep, decimal, "utf-8-sig")
    t, nz, stick, dt_s = check_log(read_table(path), str(path))
    np.testing.assert_array_equal(t, T)
    np.testing.assert_array_equal(nz, NZ)
    np.testing.assert_array_equal(stick, STICK)


def test_latin1_csv_with_a_micro_sign(tmp_path):
    path = tmp_path / "latin1.csv"
    rows = ["Time [µs];Nz;Stick"] + [
        f"{i * 10_000};{float(z)!r};{float(s)!r}".replace(".", ",")
        for i, z, s in zip(range(N), NZ, STICK, strict=True)
    ]
    path.write_bytes("\n".join(rows).encode("latin-1"))
    assert sniff_csv(path) == {"sep": ";", "decimal": ",", "encoding": "latin-1"}
    t, nz, stick, dt_s = check_log(read_table(path), str(path))
    np.testing.assert_allclose(t, T, rtol=1e-15)
    np.testing.assert_array_equal(nz, NZ)
    np.testing.assert_array_equal(nz, NZ)
    np.testing.assert_array_equal(stick, STICK)


# --- nz units ------------------------------------------------------------------------------


@pytest.mark.parametrize("level", [6.5, 9.0])
def test_sustained_high_g_goes_through_with_a_warning(level):
    nz = np.full(N, level) + 0.1 * np.sin(T)
    with pytest.warns(
        InputWarning, match=r"column nz_g: median [0-9.]+ reads as a sustained [0-9.]+ G.*--nz-units"
    ):
        out = coham.cue(frame(nz=nz), filter="rocketman")
    np.testing.assert_array_equal(out.nz_g, nz)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = coham.cue(frame(nz=nz), filter="rocketman", nz_units="g")
    np.testing.assert_array_equal(out.nz_g, nz)
    assert out.attrs["input_options"]["nz_units"] == "g"
    p = checked(frame(nz=nz * 9.80665), nz_units="m/s2")
    np.testing.assert_allclose(p.nz_g, nz, rtol=1e-15)


def test_nz_that_cannot_be_g_is_refused_and_units_must_agree():
    nz = (1.0 + 4.0 * (T > 2.5)) * 9.80665  # level flight, then a 5 G pull: in m/s^2
    with pytest.raises(
        InputError, match=r"nz_g looks like m/s\^2, not G \(median 9\.81, 99th percentile 49:"
    ):
        checked(frame(nz=nz))
    np.testing.assert_allclose(checked(frame(nz=nz), nz_units="m/s2").nz_g, nz / 9.80665, rtol=1e-15)
    with pytest.raises(
        InputError, match=r"column nz_g \('Nz \[g\]'\) states g, but nz units m/s2 were given"
    ):
        checked(frame(names=("t", "Nz [g]", "stick")), nz_units="m/s2")
    with pytest.raises(InputError, match="nz units: expected one of g, m/s2, got 'furlong'"):
        checked(frame(), nz_units="furlong")


# --- uniform sampling and gaps -------------------------------------------------------------


def test_uniformity_is_judged_on_the_median_and_names_the_first_bad_row():
    t = T + (np.arange(N) >= 100) * 0.005  # one long step into row 101
    with pytest.raises(
        InputError,
        match=r"f\.csv: column t_s row 101 \(t_s = 1\.005\): .* the step to this row is 0\.015 s "
        r"against a median step of 0\.01 s; resample",
    ):
        checked(frame(t=t))
    t = T.copy()
    t[250:] += 0.003  # the first bad step is at row 251, far from the mean's idea
    with pytest.raises(InputError, match=r"row 251 \(t_s = 2\.503\): .* is 0\.013 s"):
        checked(frame(t=t))


def test_the_uniform_time_rule():
    # 0.1 % of the median step, a step exactly at it still uniform; NaN never uniform.
    assert UNIFORM_RTOL == 1e-3 and step_tolerance_s(1.0) == 1e-3 and step_tolerance_s(0.01) == 1e-5
    steps = np.array([1.0, 1.0009, 0.9991, 1.0011, 0.9989, np.nan])
    np.testing.assert_array_equal(off_steps(steps, 1.0, step_tolerance_s(1.0)), [0, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(off_steps(np.array([1.5, 0.5, 1.5001]), 1.0, 0.5), [0, 0, 1])
    # Time stamps of a coarse resolution: one unit of it, where that is more (integer ms at 60 Hz).
    assert step_tolerance_s(1 / 60, 1e-3) == 1e-3 * (1 + 1e-9)
    assert step_tolerance_s(1.0, 1e-4) == 1e-3
    assert uniform_dt_s(np.array([0.0, 1.0, 2.0009, 3.0])) == 1.0


NON_UNIFORM = (
    r"column t_s row 101 \(t_s = 1\.005\): samples must be uniform, but the step to this row is "
    r"0\.015 s against a median step of 0\.01 s; resample the log \(CLI: --resample HZ; "
    r"Python: resample_hz=HZ\)$"
)


@pytest.mark.parametrize("reader", ["log", "uniform_dt_s", "bound", "perception", "perception metrics"])
def test_every_reader_refuses_a_non_uniform_time_with_one_message(reader):
    from coham.bound.problem import run_data
    from coham.perception import metrics, perceive_motion
    from coham.perception.head import HEAD_COLUMNS

    t = T + (np.arange(N) >= 100) * 0.005  # one long step into row 101
    run = coham.cue(frame()).assign(t_s=t)
    readers = {
        "log": ("f.csv", lambda: checked(frame(t=t))),
        "uniform_dt_s": ("run.csv", lambda: uniform_dt_s(t, "run.csv")),
        "bound": ("bound", lambda: run_data(run)),
        "perception": (
            "perception",
            lambda: perceive_motion(run[["t_s"]].assign(**dict.fromkeys(HEAD_COLUMNS, 0.0))),
        ),
        "perception metrics": ("perception", lambda: metrics(pd.DataFrame({"t_s": t, "above_threshold": 0}))),
    }
    source, read = readers[reader]
    with pytest.raises(InputError, match=f"^{source}: {NON_UNIFORM}"):
        read()


def gappy(missing: slice) -> pd.DataFrame:
    keep = np.ones(N, dtype=bool)
    keep[missing] = False
    return frame(t=T[keep], nz=NZ[keep], stick=STICK[keep])


def test_gaps_are_refused_by_default_and_bridged_on_request():
    with pytest.raises(
        InputError,
        match=r"row 101 \(t_s = 1\.03\): .* 0\.04 s against a median step of 0\.01 s "
        r"\(3 missing sample\(s\): --gaps bridge",
    ):
        checked(gappy(slice(100, 103)))
    out = coham.cue(gappy(slice(100, 103)), gaps="bridge")
    assert len(out) == N
    np.testing.assert_allclose(out.t_s, T, rtol=0, atol=1e-12)
    flags = out.status_flags.to_numpy()
    bit0 = (flags & 1).astype(bool)
    # Found in the core (cue.rs, `screen`): a NaN sample fails `is_valid`, so it is replaced by
    # the last valid one and flagged input_fault; the bridged samples are held and flagged, only they.
    np.testing.assert_array_equal(np.flatnonzero(bit0), [100, 101, 102])
    assert np.isnan(out.nz_g[100:103]).all() and np.isfinite(out.nz_g.drop(index=[100, 101, 102])).all()
    assert np.isfinite(out.theta_cabin_deg).all()
    assert out.attrs["input_options"]["bridged_samples"] == 3
    assert out.attrs["input_options"]["gaps"] == "bridge"


def test_a_bridged_gap_beyond_fault_hold_ramps_to_safe():
    out = coham.cue(gappy(slice(100, 170)), gaps="bridge")  # 0.7 s > fault_hold_s 0.5 s
    flags = out.status_flags.to_numpy()
    np.testing.assert_array_equal(np.flatnonzero(flags & 1), np.arange(100, 170))
    np.testing.assert_array_equal(np.flatnonzero(flags & 2), np.arange(150, 170))  # 50 held (0.5 s)
    assert flags[170] & 3 == 0


def test_bridge_still_refuses_steps_that_are_not_whole_multiples():
    t = T.copy()
    t[100:] += 0.015  # a step of 2.5 samples
    with pytest.raises(
        InputError, match=r"row 101 .* is 0\.025 s against a median step of 0\.01 s; resample"
    ):
        checked(frame(t=t), gaps="bridge")
    with pytest.raises(InputError, match="gaps: expected one of refuse, bridge, got 'fill'"):
        checked(frame(), gaps="fill")


# --- prefilter -----------------------------------------------------------------------------


def test_nz_prefilter_is_causal_settled_and_off_by_default():
    step = 1.0 + 2.0 * (T >= 1.0)
    plain = coham.cue(frame(nz=step), filter="rocketman")
    assert "nz_raw_g" not in plain and np.array_equal(plain.nz_g, step)
    assert plain.attrs["input_options"]["nz_prefilter_hz"] is None
    out = coham.cue(frame(nz=step), filter="rocketman", nz_prefilter_hz=2.0)
    nz = out.nz_g.to_numpy()
    np.testing.assert_array_equal(out.nz_raw_g, step)
    np.testing.assert_allclose(nz[:100], 1.0, rtol=0, atol=1e-12)  # settled, causal: no pre-echo
    assert 1.0 < nz[110] < 2.0 and nz[-1] == pytest.approx(3.0, abs=0.01)
    assert out.attrs["input_options"]["nz_prefilter_hz"] == 2.0
    with pytest.raises(InputError, match=r"below half the sample rate \(50 Hz\), got 60"):
        coham.cue(frame(), nz_prefilter_hz=60.0)
