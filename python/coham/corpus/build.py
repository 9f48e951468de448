"""The corpus of realistic logs: what a centrifuge facility records, generated deterministically.

Each log is a pilot's pitch stick and the aircraft's ``Nz`` as a flight recorder or a simulator
host writes them, with what such recordings carry and our own flights do not: sensor noise,
buffet at high G, stick noise and physiological tremor, quantisation, short dropouts (missing
rows), other sample rates and the export formats facilities use (semicolon CSV with decimal
commas, time in integer milliseconds, ``Nz`` in m/s^2, stick force in N). ``docs/corpus.md``
lists the logs, the physics of each ingredient and its source.

The manoeuvres are scripted as a commanded ``Nz`` (C1 raised-cosine transitions between
levels). The stick is the inverse of the default stick law for that command (2 lbf breakout,
30 lbf for +8 G aft; 4 lbf per G push), scaled by ``stick_scale`` (a stick law the cueing does
not know exactly), plus the pilot's low-frequency corrections; the aircraft's ``Nz`` is a
second-order response to the *stick's* command (``aircraft_wn_rad_s``, ``aircraft_damping``;
the F-16 with our Nz law measured ``t63`` about 0.45 s), so the stick leads ``Nz`` as in the
paper. The three JSBSim flights are flown with the F-16 and the pilot model (``coham.sim``) and
then given the same recorder effects.

Everything random is drawn from ``numpy.random.default_rng(seed)`` with the log's own seed, so
the corpus is the same, bit for bit, on every machine with the same numpy and scipy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coham.errors import InputError

#: Standard gravity [m/s^2].
G0_M_S2 = 9.80665
#: One pound-force [N].
LBF_N = 4.4482216152605

#: The default stick law's points (stick [lbf] -> incremental Nz [G]), as in the core.
STICK_LAW_LBF = (-17.0, -1.0, 2.0, 32.0)
STICK_LAW_NZ_G = (-4.0, 0.0, 0.0, 8.0)

#: A manoeuvre: ``(level_g, transition_s, hold_s)``: move the commanded Nz to ``level_g`` over
#: ``transition_s`` (raised cosine), then hold it for ``hold_s``.
Segment = tuple[float, float, float]


@dataclass(frozen=True)
class Recorder:
    """What the recording adds to the clean signals (all zero: a perfect recorder).

    ``nz_noise_g`` and ``stick_noise_lbf`` are white (per sample) standard deviations; buffet
    is band-limited noise (``buffet_band_hz``) whose RMS grows by ``buffet_g_per_g`` per G of Nz
    above ``buffet_onset_g``; tremor is band-limited (``tremor_band_hz``) with RMS
    ``tremor_lbf``; quantisation rounds to ``nz_step_g`` and ``stick_step_lbf``; ``dropouts``
    rows are removed in runs of ``dropout_samples`` (a recorder that misses samples).
    """

    nz_noise_g: float = 0.0
    buffet_onset_g: float = math.inf
    buffet_g_per_g: float = 0.0
    buffet_band_hz: tuple[float, float] = (8.0, 15.0)
    stick_noise_lbf: float = 0.0
    tremor_lbf: float = 0.0
    tremor_band_hz: tuple[float, float] = (8.0, 12.0)
    nz_step_g: float = 0.0
    stick_step_lbf: float = 0.0
    dropouts: int = 0
    dropout_samples: tuple[int, int] = (1, 4)


@dataclass(frozen=True)
class LogSpec:
    """One log of the corpus."""

    name: str
    doc: str
    rate_hz: float
    #: ``"script"`` (segments below) or a JSBSim scenario (``"jsbsim:canyon"``).
    source: str
    segments: tuple[Segment, ...] = ()
    recorder: Recorder = field(default_factory=Recorder)
    #: ``"plain"`` (t_s, nz_g, stick_pitch_lbf), ``"facility"`` (semicolon, decimal comma,
    #: Time [ms], Nz [m/s^2], Fstick [N]), ``"tab"`` (time [s], Nz [g], stick [lbf]) or
    #: ``"parquet"``.
    format: str = "plain"
    seed: int = 0
    aircraft_wn_rad_s: float = 4.0
    aircraft_damping: float = 0.8
    stick_scale: float = 1.0
    #: RMS of the pilot's corrections on the stick (0.2-1.5 Hz band) [lbf].
    stick_wander_lbf: float = 0.0
    #: Which manoeuvre family the log belongs to (for the tables).
    family: str = "pulls"
    #: A JSBSim flight's rounds of its scenario.
    rounds: int = 1

    @property
    def file_name(self) -> str:
        return f"{self.name}.{'parquet' if self.format == 'parquet' else 'csv'}"

    def read_options(self) -> dict[str, Any]:
        """The options :func:`coham.cue` needs to read the file as written."""
        return {"gaps": "bridge"} if self.recorder.dropouts else {}


def _pulls(peaks: Iterable[float], onset_s: float, hold_s: float, release_s: float, gap_s: float):
    out: list[Segment] = [(1.0, 0.5, 4.0)]
    for p in peaks:
        out += [(p, onset_s, hold_s), (1.0, release_s, gap_s)]
    return tuple(out)


def _rng_peaks(seed: int, lo: float, hi: float, n: int) -> list[float]:
    r = np.random.default_rng(seed)
    return [round(float(x), 2) for x in r.uniform(lo, hi, n)]


def _reversals(seed: int, n: int, hi: tuple[float, float], lo: tuple[float, float]) -> tuple[Segment, ...]:
    """A dogfight: pulls to ``hi`` G, unloads or push-overs to ``lo`` G, quick reversals."""
    r = np.random.default_rng(seed)
    out: list[Segment] = [(1.0, 0.5, 3.0)]
    for _ in range(n):
        out.append((round(float(r.uniform(*hi)), 2), float(r.uniform(0.6, 1.6)), float(r.uniform(1.0, 6.0))))
        out.append((round(float(r.uniform(*lo)), 2), float(r.uniform(0.4, 1.0)), float(r.uniform(0.3, 2.0))))
        if r.uniform() < 0.4:
            out.append((1.0, float(r.uniform(0.6, 1.2)), float(r.uniform(2.0, 8.0))))
    out.append((1.0, 1.0, 4.0))
    return tuple(out)


GENTLE_FACILITY = Recorder(nz_noise_g=0.025, stick_noise_lbf=0.3, nz_step_g=0.001, stick_step_lbf=0.01)
HARD_BUFFET = Recorder(
    nz_noise_g=0.02,
    buffet_onset_g=5.0,
    buffet_g_per_g=0.05,
    stick_noise_lbf=0.2,
    tremor_lbf=0.5,
)

#: The corpus: 26 logs, 2.5-4.5 minutes each.
CORPUS: tuple[LogSpec, ...] = (
    LogSpec(
        "gentle-50hz-facility",
        "Gentle pulls 1.5-3 G, 50 Hz facility export (semicolon CSV, decimal comma, ms, m/s^2, N), "
        "0.025 G sensor noise, 0.3 lbf stick noise.",
        50.0,
        "script",
        _pulls(_rng_peaks(11, 1.5, 3.0, 14), 1.4, 3.0, 1.5, 6.0),
        GENTLE_FACILITY,
        format="facility",
        seed=11,
        stick_wander_lbf=0.3,
        family="gentle",
    ),
    LogSpec(
        "gentle-60hz-facility-ms",
        "Gentle pulls 1.4-2.5 G at 60 Hz, time in integer ms (16/17 ms steps), 0.01 G noise.",
        60.0,
        "script",
        _pulls(_rng_peaks(12, 1.4, 2.5, 14), 1.6, 4.0, 1.6, 5.0),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        format="facility",
        seed=12,
        stick_wander_lbf=0.4,
        family="gentle",
    ),
    LogSpec(
        "gentle-100hz-tremor",
        "Gentle pulls 1.5-3 G at 100 Hz with 0.6 lbf of 8-12 Hz tremor and 0.02 G noise.",
        100.0,
        "script",
        _pulls(_rng_peaks(13, 1.5, 3.0, 14), 1.2, 3.0, 1.2, 6.0),
        Recorder(nz_noise_g=0.02, stick_noise_lbf=0.2, tremor_lbf=0.6),
        seed=13,
        family="gentle",
    ),
    LogSpec(
        "gentle-120hz-noisy-dropouts",
        "Gentle pulls 1.4-3 G at 120 Hz, the noisiest sensor (0.05 G), 12 dropouts of 1-6 rows.",
        120.0,
        "script",
        _pulls(_rng_peaks(14, 1.4, 3.0, 14), 1.5, 3.0, 1.5, 6.0),
        Recorder(nz_noise_g=0.05, stick_noise_lbf=0.4, dropouts=12, dropout_samples=(1, 6)),
        format="tab",
        seed=14,
        stick_wander_lbf=0.5,
        family="gentle",
    ),
    LogSpec(
        "gentle-200hz-quantised",
        "Gentle pulls 1.5-2.8 G at 200 Hz, quantised to 0.01 G and 0.1 lbf, 0.005 G noise.",
        200.0,
        "script",
        _pulls(_rng_peaks(15, 1.5, 2.8, 14), 1.3, 3.0, 1.3, 6.0),
        Recorder(nz_noise_g=0.005, nz_step_g=0.01, stick_step_lbf=0.1),
        format="parquet",
        seed=15,
        family="gentle",
    ),
    LogSpec(
        "hard-200hz-buffet",
        "Pulls 3-8 G at 200 Hz with buffet above 5 G (8-15 Hz), 0.5 lbf tremor, 0.02 G noise.",
        200.0,
        "script",
        _pulls(_rng_peaks(21, 3.0, 8.0, 14), 1.5, 3.0, 1.5, 6.0),
        HARD_BUFFET,
        seed=21,
        stick_wander_lbf=0.5,
        family="hard",
    ),
    LogSpec(
        "hard-100hz",
        "Pulls 3-9 G at 100 Hz, 0.01 G noise, 0.2 lbf stick noise.",
        100.0,
        "script",
        _pulls(_rng_peaks(22, 3.0, 9.0, 14), 1.6, 3.0, 1.6, 6.0),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        seed=22,
        family="hard",
    ),
    LogSpec(
        "hard-500hz-buffet",
        "Pulls 4-9 G at 500 Hz, buffet above 6 G, 0.03 G noise, 0.4 lbf tremor.",
        500.0,
        "script",
        _pulls(_rng_peaks(23, 4.0, 9.0, 12), 1.8, 3.0, 1.5, 6.0),
        replace(HARD_BUFFET, nz_noise_g=0.03, buffet_onset_g=6.0, tremor_lbf=0.4),
        format="parquet",
        seed=23,
        stick_wander_lbf=0.4,
        family="hard",
    ),
    LogSpec(
        "hard-1000hz",
        "Pulls 3-8 G at 1 kHz, 0.005 G noise, buffet above 5 G, 0.3 lbf tremor.",
        1000.0,
        "script",
        _pulls(_rng_peaks(24, 3.0, 8.0, 10), 1.5, 3.0, 1.5, 6.0),
        replace(HARD_BUFFET, nz_noise_g=0.005, tremor_lbf=0.3, buffet_g_per_g=0.03),
        format="parquet",
        seed=24,
        family="hard",
    ),
    LogSpec(
        "hard-50hz-facility",
        "Pulls 3-7 G in a 50 Hz facility export, 0.03 G noise, Nz quantised to 0.001 G.",
        50.0,
        "script",
        _pulls(_rng_peaks(25, 3.0, 7.0, 14), 1.5, 3.0, 1.5, 6.0),
        Recorder(nz_noise_g=0.03, stick_noise_lbf=0.3, nz_step_g=0.001),
        format="facility",
        seed=25,
        stick_wander_lbf=0.3,
        family="hard",
    ),
    LogSpec(
        "dogfight-100hz",
        "Dogfight reversals: pulls to 4-8 G, unloads and push-overs to -1..1 G, 100 Hz, 0.01 G noise.",
        100.0,
        "script",
        _reversals(31, 26, (4.0, 8.0), (-1.0, 1.0)),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2, tremor_lbf=0.3),
        seed=31,
        stick_wander_lbf=0.6,
        family="dogfight",
    ),
    LogSpec(
        "dogfight-200hz-buffet",
        "Dogfight reversals 5-9 G at 200 Hz with buffet above 5 G and 0.5 lbf tremor.",
        200.0,
        "script",
        _reversals(32, 26, (5.0, 9.0), (0.0, 1.5)),
        HARD_BUFFET,
        seed=32,
        stick_wander_lbf=0.6,
        family="dogfight",
    ),
    LogSpec(
        "dogfight-60hz-facility",
        "Dogfight reversals 3-7 G in a 60 Hz facility export (ms time), 0.02 G noise.",
        60.0,
        "script",
        _reversals(33, 26, (3.0, 7.0), (-0.5, 1.2)),
        Recorder(nz_noise_g=0.02, stick_noise_lbf=0.3),
        format="facility",
        seed=33,
        stick_wander_lbf=0.5,
        family="dogfight",
    ),
    LogSpec(
        "pushovers-120hz",
        "Push-overs to -2..0 G between pulls to 2-5 G, 120 Hz, 0.015 G noise.",
        120.0,
        "script",
        _reversals(34, 24, (2.0, 5.0), (-2.0, 0.0)),
        Recorder(nz_noise_g=0.015, stick_noise_lbf=0.2),
        format="tab",
        seed=34,
        family="dogfight",
    ),
    LogSpec(
        "sustained-9g-100hz",
        "Sustained 9 G plateaus (20 s), G-training style, 100 Hz, buffet above 7 G.",
        100.0,
        "script",
        (
            (1.0, 0.5, 10.0),
            (9.0, 4.0, 20.0),
            (1.0, 3.0, 25.0),
            (7.0, 3.0, 15.0),
            (9.0, 1.5, 20.0),
            (1.0, 3.0, 25.0),
            (9.0, 3.0, 25.0),
            (1.0, 3.0, 20.0),
        ),
        replace(HARD_BUFFET, buffet_onset_g=7.0),
        seed=41,
        stick_wander_lbf=0.5,
        family="sustained",
    ),
    LogSpec(
        "sustained-9g-1000hz",
        "Sustained 9 G (30 s) and 7 G (20 s) at 1 kHz, 0.01 G noise, 0.4 lbf tremor.",
        1000.0,
        "script",
        (
            (1.0, 0.5, 10.0),
            (9.0, 3.0, 30.0),
            (1.0, 3.0, 30.0),
            (7.0, 2.0, 20.0),
            (1.0, 2.0, 30.0),
            (9.0, 3.0, 30.0),
            (1.0, 3.0, 15.0),
        ),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2, tremor_lbf=0.4),
        format="parquet",
        seed=42,
        family="sustained",
    ),
    LogSpec(
        "rapid-onset-500hz",
        "Rapid-onset pulls (about 6 G/s) to 5-9 G at 500 Hz, 0.01 G noise.",
        500.0,
        "script",
        _pulls(_rng_peaks(43, 5.0, 9.0, 12), 1.0, 8.0, 1.2, 8.0),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        format="parquet",
        seed=43,
        family="sustained",
    ),
    LogSpec(
        "gradual-onset-100hz",
        "Gradual-onset runs (about 0.1 G/s) to 5 and 7 G and back, 100 Hz, 0.02 G noise.",
        100.0,
        "script",
        ((1.0, 0.5, 10.0), (5.0, 40.0, 5.0), (1.0, 10.0, 20.0), (7.0, 60.0, 5.0), (1.0, 10.0, 20.0)),
        Recorder(nz_noise_g=0.02, stick_noise_lbf=0.2),
        seed=44,
        stick_wander_lbf=0.4,
        family="sustained",
    ),
    LogSpec(
        "mixed-50hz",
        "Gentle and hard pulls mixed (1.5-7 G), 50 Hz, 0.02 G noise, 0.4 lbf tremor.",
        50.0,
        "script",
        _pulls(_rng_peaks(51, 1.5, 7.0, 16), 1.5, 2.5, 1.5, 5.0),
        Recorder(nz_noise_g=0.02, stick_noise_lbf=0.3, tremor_lbf=0.4),
        seed=51,
        stick_wander_lbf=0.4,
        family="mixed",
    ),
    LogSpec(
        "miscalibrated-stick-100hz",
        "Pulls 2-6 G at 100 Hz whose stick law is 25 % softer than the cueing's (stick x0.8).",
        100.0,
        "script",
        _pulls(_rng_peaks(52, 2.0, 6.0, 14), 1.5, 3.0, 1.5, 6.0),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        seed=52,
        stick_scale=0.8,
        family="mixed",
    ),
    LogSpec(
        "slow-aircraft-100hz",
        "Pulls 2-6 G at 100 Hz by a slower aircraft (Nz wn 2.5 rad/s, damping 0.9), 0.01 G noise.",
        100.0,
        "script",
        _pulls(_rng_peaks(53, 2.0, 6.0, 14), 1.5, 3.0, 1.5, 6.0),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        seed=53,
        aircraft_wn_rad_s=2.5,
        aircraft_damping=0.9,
        family="mixed",
    ),
    LogSpec(
        "dropouts-200hz",
        "Pulls 2-7 G at 200 Hz with 40 dropouts of 2-20 rows (10-100 ms), 0.01 G noise.",
        200.0,
        "script",
        _pulls(_rng_peaks(54, 2.0, 7.0, 14), 1.5, 3.0, 1.5, 6.0),
        Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2, dropouts=40, dropout_samples=(2, 20)),
        seed=54,
        family="mixed",
    ),
    LogSpec(
        "jsbsim-canyon",
        "The canyon round (seed 1) flown by the JSBSim F-16 and the pilot model, 120 Hz, "
        "recorded with 0.01 G noise and 0.2 lbf stick noise.",
        120.0,
        "jsbsim:canyon:1",
        recorder=Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        seed=61,
        family="jsbsim",
    ),
    LogSpec(
        "jsbsim-canyon-noisy",
        "The canyon round (seed 2), 120 Hz, recorded with 0.03 G noise, buffet above 5 G and 0.5 lbf tremor.",
        120.0,
        "jsbsim:canyon:2",
        recorder=HARD_BUFFET,
        format="facility",
        seed=62,
        family="jsbsim",
    ),
    LogSpec(
        "jsbsim-pulls",
        "The pulls scenario flown four times in a row by the JSBSim F-16, 120 Hz, 0.01 G noise.",
        120.0,
        "jsbsim:pulls",
        recorder=Recorder(nz_noise_g=0.01, stick_noise_lbf=0.2),
        seed=63,
        family="jsbsim",
        rounds=4,
    ),
    LogSpec(
        "jsbsim-dogfight",
        "The dogfight scenario (seed 1) flown by the JSBSim F-16, 120 Hz, 0.02 G noise, 0.3 lbf tremor.",
        120.0,
        "jsbsim:dogfight:1",
        recorder=Recorder(nz_noise_g=0.02, stick_noise_lbf=0.2, tremor_lbf=0.3),
        format="parquet",
        seed=64,
        family="jsbsim",
    ),
)

#: The logs by name.
BY_NAME: dict[str, LogSpec] = {s.name: s for s in CORPUS}


def commanded_nz_g(segments: Sequence[Segment], dt_s: float) -> np.ndarray:
    """The commanded Nz [G] of a script, sampled at ``dt_s``: each segment moves from the
    previous level to its own with a raised cosine over ``transition_s`` (C1: rate 0 at both
    ends), then holds."""
    level = segments[0][0]
    parts = []
    for target, transition_s, hold_s in segments:
        n_tr = max(int(round(transition_s / dt_s)), 1)
        x = (np.arange(1, n_tr + 1)) / n_tr
        parts.append(level + (target - level) * (0.5 - 0.5 * np.cos(np.pi * x)))
        parts.append(np.full(int(round(hold_s / dt_s)), float(target)))
        level = target
    return np.concatenate(parts)


def stick_for_nz_lbf(nz_cmd_g: np.ndarray) -> np.ndarray:
    """The stick [lbf] whose default-law command is ``nz_cmd_g`` (the law's inverse; inside the
    breakout the stick rests at 0)."""
    inc = np.asarray(nz_cmd_g, dtype=float) - 1.0
    return np.where(
        inc > 0, np.interp(inc, [0.0, 8.0], [2.0, 32.0]), np.where(inc < 0, -1.0 + 4.0 * inc, 0.0)
    )


def nz_for_stick_g(stick_lbf: np.ndarray) -> np.ndarray:
    """The default stick law: stick [lbf] -> commanded Nz [G]."""
    return 1.0 + np.interp(stick_lbf, STICK_LAW_LBF, STICK_LAW_NZ_G)


def band_noise(rng: np.random.Generator, n: int, rate_hz: float, band_hz: tuple[float, float]) -> np.ndarray:
    """Unit-RMS noise in ``band_hz`` (4th-order Butterworth band-pass of white noise; the band is
    clipped below the Nyquist frequency)."""
    from scipy import signal

    lo, hi = band_hz
    hi = min(hi, 0.45 * rate_hz)
    if lo >= hi:
        return np.zeros(n)
    sos = signal.butter(2, [lo, hi], btype="bandpass", fs=rate_hz, output="sos")
    x = signal.sosfilt(sos, rng.standard_normal(n + int(2 * rate_hz)))[int(2 * rate_hz) :]
    rms = float(np.sqrt(np.mean(x * x)))
    return x / rms if rms > 0 else x


def aircraft_response_g(nz_cmd_g: np.ndarray, dt_s: float, wn_rad_s: float, damping: float) -> np.ndarray:
    """Second-order response (zero-order-hold exact) of Nz to its command, started settled."""
    from scipy import signal

    num, den, _ = signal.cont2discrete(
        ([wn_rad_s * wn_rad_s], [1.0, 2.0 * damping * wn_rad_s, wn_rad_s * wn_rad_s]), dt_s, method="zoh"
    )
    num = np.squeeze(num)
    zi = signal.lfilter_zi(num, den) * nz_cmd_g[0]
    return signal.lfilter(num, den, nz_cmd_g, zi=zi)[0]


def scripted(spec: LogSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.random.Generator]:
    """The clean stick and Nz of a scripted log; returns ``(t_s, nz_g, stick_lbf, rng)``."""
    dt_s = 1.0 / spec.rate_hz
    rng = np.random.default_rng(spec.seed)
    plan = commanded_nz_g(spec.segments, dt_s)
    stick = stick_for_nz_lbf(plan)
    if spec.stick_wander_lbf > 0:
        stick = stick + spec.stick_wander_lbf * band_noise(rng, stick.size, spec.rate_hz, (0.2, 1.5))
    stick = stick * spec.stick_scale
    # The aircraft answers the stick through its own (true) law; stick_scale makes the cueing's
    # default law wrong by that factor.
    nz = aircraft_response_g(
        nz_for_stick_g(stick / spec.stick_scale), dt_s, spec.aircraft_wn_rad_s, spec.aircraft_damping
    )
    t = np.arange(nz.size) * dt_s
    return t, nz, stick, rng


def flown(spec: LogSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.random.Generator]:
    """A JSBSim flight (``jsbsim:SCENARIO[:SEED]``), flown at the spec's rate."""
    from coham.sim import fly, load_scenario

    parts = spec.source.split(":")
    scenario = parts[1]
    seed = int(parts[2]) if len(parts) > 2 else None
    df, _ = fly(
        load_scenario(scenario),
        rounds=spec.rounds,
        seed=seed,
        dt_s=1.0 / spec.rate_hz,
        columns=("t_s", "nz_pilot_g", "stick_pitch_lbf"),
    )
    return (
        df["t_s"].to_numpy(),
        df["nz_pilot_g"].to_numpy(),
        df["stick_pitch_lbf"].to_numpy(),
        np.random.default_rng(spec.seed),
    )


def record(
    t: np.ndarray, nz: np.ndarray, stick: np.ndarray, rng: np.random.Generator, rec: Recorder, rate_hz: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The recorder's effects on clean signals: noise, buffet, tremor, quantisation, dropouts."""
    n = t.size
    nz = nz + rec.nz_noise_g * rng.standard_normal(n)
    if rec.buffet_g_per_g > 0 and math.isfinite(rec.buffet_onset_g):
        amp = rec.buffet_g_per_g * np.clip(nz - rec.buffet_onset_g, 0.0, None)
        nz = nz + amp * band_noise(rng, n, rate_hz, rec.buffet_band_hz)
    stick = stick + rec.stick_noise_lbf * rng.standard_normal(n)
    if rec.tremor_lbf > 0:
        stick = stick + rec.tremor_lbf * band_noise(rng, n, rate_hz, rec.tremor_band_hz)
    if rec.nz_step_g > 0:
        nz = np.round(nz / rec.nz_step_g) * rec.nz_step_g
    if rec.stick_step_lbf > 0:
        stick = np.round(stick / rec.stick_step_lbf) * rec.stick_step_lbf
    if rec.dropouts:
        keep = np.ones(n, dtype=bool)
        lo, hi = rec.dropout_samples
        starts = rng.choice(np.arange(int(rate_hz), n - int(rate_hz)), size=rec.dropouts, replace=False)
        for s in starts:
            keep[s : s + int(rng.integers(lo, hi + 1))] = False
        t, nz, stick = t[keep], nz[keep], stick[keep]
    return t, nz, stick


def make_log(spec: LogSpec) -> pd.DataFrame:
    """The log of ``spec`` in canonical columns (``t_s``, ``nz_g``, ``stick_pitch_lbf``), as
    recorded (dropouts are missing rows)."""
    t, nz, stick, rng = flown(spec) if spec.source.startswith("jsbsim:") else scripted(spec)
    t, nz, stick = record(t, nz, stick, rng, spec.recorder, spec.rate_hz)
    return pd.DataFrame({"t_s": t, "nz_g": nz, "stick_pitch_lbf": stick})


def _export(df: pd.DataFrame, spec: LogSpec, path: Path) -> None:
    """Write ``df`` in the spec's format to ``path`` (via a temporary file, then rename)."""
    tmp = path.with_name(path.name + ".tmp")
    if spec.format == "parquet":
        df.to_parquet(tmp, index=False)
    elif spec.format == "facility":
        out = pd.DataFrame(
            {
                "Time [ms]": np.rint(df.t_s.to_numpy() * 1000.0).astype(np.int64),
                "Nz [m/s^2]": np.round(df.nz_g.to_numpy() * G0_M_S2, 3),
                "Fstick [N]": np.round(df.stick_pitch_lbf.to_numpy() * LBF_N, 3),
            }
        )
        out.to_csv(tmp, sep=";", decimal=",", index=False)
    elif spec.format == "tab":
        out = df.rename(columns={"t_s": "time [s]", "nz_g": "Nz [g]", "stick_pitch_lbf": "stick [lbf]"})
        out.to_csv(tmp, sep="\t", index=False, float_format="%.6f")
    elif spec.format == "plain":
        df.to_csv(tmp, index=False, float_format="%.6f")
    else:
        raise InputError(
            f"corpus log {spec.name}: format: expected plain, facility, tab or parquet, got {spec.format!r}"
        )
    tmp.replace(path)


def generate(
    out_dir: str | Path,
    names: Iterable[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write the corpus (or the logs ``names``) to ``out_dir``; returns the files written.

    A file already there whose manifest entry matches is kept (the corpus is deterministic), so
    a second call is cheap.
    """
    import json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = (
        [BY_NAME[n] if n in BY_NAME else _unknown(n) for n in names] if names is not None else list(CORPUS)
    )
    manifest_path = out / "corpus.json"
    try:
        manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    except (OSError, ValueError):
        manifest = {}
    written = []
    for spec in specs:
        path = out / spec.file_name
        key = _spec_key(spec)
        if not (path.exists() and manifest.get(spec.name, {}).get("key") == key):
            if progress:
                progress(spec.name)
            _export(make_log(spec), spec, path)
            manifest[spec.name] = {
                "key": key,
                "file": spec.file_name,
                "doc": spec.doc,
                "family": spec.family,
                "rate_hz": spec.rate_hz,
                "read_options": spec.read_options(),
            }
        written.append(path)
    tmp = manifest_path.with_name("corpus.json.tmp")
    tmp.write_text(json.dumps(manifest, indent=1, sort_keys=True))
    tmp.replace(manifest_path)
    return written


def _unknown(name: str) -> LogSpec:
    import difflib

    near = difflib.get_close_matches(name, BY_NAME, n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    raise InputError(f"corpus: no log named {name!r}{hint}; the logs are: {', '.join(BY_NAME)}")


def _spec_key(spec: LogSpec) -> str:
    """A digest of the spec and of the generator's own version, so a changed spec is rewritten."""
    import hashlib

    return hashlib.sha256(f"v1|{spec!r}".encode()).hexdigest()[:16]


def markdown_table() -> str:
    """The corpus as a markdown table (docs/corpus.md holds it; a test keeps them equal)."""
    lines = [
        "| log | rate [Hz] | family | format | what it holds |",
        "|---|---|---|---|---|",
    ]
    for s in CORPUS:
        lines.append(f"| `{s.name}` | {s.rate_hz:g} | {s.family} | {s.format} | {s.doc} |")
    return "\n".join(lines)
