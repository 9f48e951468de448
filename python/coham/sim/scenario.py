"""Scenarios as TOML files: a sequence of phases, each a series of level-turn pulls or a random
engagement.

```toml
name = "pulls"
airspeed_kt = 400.0        # held by the autothrottle
altitude_ft = 3000.0       # held by the pilot
lead_in_s = 5.0            # 1 G before the first phase
[[phase]]
name = "pulls"
pulls_g = [3.0, 5.0, 7.0]  # aircraft Nz peak of each pull [G]
onset_s = 1.5              # raised-cosine ramp up [s]
hold_s = 3.0               # at the peak [s]
release_s = 1.5            # ramp down [s]
gap_s = 8.0                # wings level at 1 G after each pull [s]
```

Turn direction alternates pull by pull. With a seed, human variability is added per pull:
peak scatter (5 %), onset/release duration scatter (15 %), timing jitter (0.5 s) and stick
tremor; without one the profile is the nominal one.

A phase with ``kind = "random"`` is an engagement drawn from ranges instead (see
:class:`RandomPhase` and ``docs/scenarios.md``): pulls of random peak, onset, hold and release,
reversals (the turn flips after a quick unload), pulls released before their peak, push-overs
below 1 G wings level, and optionally one sustained high-G turn after a wings-level extension.
It is drawn from the run's seed or, without one, from the scenario's ``default_seed``, so a
scenario is reproducible either way.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from coham.errors import ConfigError
from coham.memory import check_memory

PHASE_FIELDS = ("name", "pulls_g", "onset_s", "hold_s", "release_s", "gap_s")
RANDOM_PHASE_FIELDS = (
    "name",
    "kind",
    "duration_s",
    "peak_g",
    "onset_s",
    "hold_s",
    "release_s",
    "gap_s",
    "p_reversal",
    "reversal_gap_s",
    "p_early_release",
    "early_release_frac",
    "p_push",
    "push_g",
    "push_hold_s",
    "sustained_g",
    "sustained_hold_s",
    "sustained_extend_s",
    "sustained_at",
    "sustained_push",
)
TOP_FIELDS = ("name", "description", "airspeed_kt", "altitude_ft", "lead_in_s", "default_seed", "phase")
#: The aircraft's Nz limits [G] (the flight control law's, :class:`coham.aircraft.fcs.FcsGains`).
NZ_MIN_G, NZ_MAX_G = -3.0, 9.0
#: Spawn key of the random phases' stream: independent of the pull phases' scatter stream.
_RANDOM_STREAM = (1,)
#: Longest accepted duration field (``lead_in_s``, a pull's ``hold_s``...) [s].
MAX_DURATION_S = 3600.0
#: Bytes per sample of a flight, an upper estimate: aircraft, pilot and every filter's columns
#: (a flight carries several times a cueing run's columns; see ``coham.io.BYTES_PER_SAMPLE``).
SIM_BYTES_PER_SAMPLE = 4096


@dataclass(frozen=True)
class Phase:
    """Level-turn pulls to the peaks ``pulls_g`` [G], each ramped up over ``onset_s``, held
    ``hold_s``, ramped down over ``release_s`` and followed by ``gap_s`` at 1 G [s]."""

    name: str
    pulls_g: tuple[float, ...]
    onset_s: float
    hold_s: float
    release_s: float
    gap_s: float

    def duration_s(self) -> float:
        """Nominal duration of the phase [s]."""
        return len(self.pulls_g) * (self.onset_s + self.hold_s + self.release_s + self.gap_s)


Range = tuple[float, float]


@dataclass(frozen=True)
class RandomPhase:
    """A random engagement of ``duration_s``; each ``(lo, hi)`` range is drawn uniformly.

    Attributes
    ----------
    name : str
        Phase name, logged in the run's ``phase`` column.
    duration_s : float
        Length of the phase [s]; manoeuvres that would not end inside it are not flown, the
        rest is wings level at 1 G.
    peak_g, onset_s, hold_s, release_s : tuple of float
        Peak aircraft Nz [G] of a pull and its raised-cosine ramp up, hold and ramp down [s].
    gap_s : tuple of float
        Wings level at 1 G before each manoeuvre that is not a reversal [s]; a new turn
        direction is drawn (either side, even odds).
    p_reversal : float
        Probability that a pull is followed by a reversal: the turn flips and the next pull
        starts after only ``reversal_gap_s`` at 1 G.
    reversal_gap_s : tuple of float
        The quick unload of a reversal [s].
    p_early_release : float
        Probability that a pull is released before its planned peak, after a fraction
        ``early_release_frac`` of its onset (no hold).
    early_release_frac : tuple of float
        Fraction of the onset flown before an early release (0-1).
    p_push : float
        Probability that a manoeuvre (not a reversal's re-pull) is a push-over: wings level
        to ``push_g`` and back to 1 G, with the pull's onset and release ranges.
    push_g : tuple of float
        Nz of a push-over [G], below 1 G.
    push_hold_s : tuple of float
        Hold at the push-over's Nz [s].
    sustained_g : float or None
        Nz of the one sustained pull of the phase [G]; ``None``: none.
    sustained_hold_s : tuple of float
        Its hold [s].
    sustained_extend_s : float
        Wings level at 1 G before it, at least [s] (to regain airspeed).
    sustained_at : tuple of float
        When it starts, as a fraction of ``duration_s``.
    sustained_push : bool
        Open the extension with a push-over (``push_g``, ``push_hold_s``), the unload a fighter
        regains speed with, unless the manoeuvre before was one; so the phase has at least one.
    """

    name: str
    duration_s: float
    peak_g: Range
    onset_s: Range
    hold_s: Range
    release_s: Range
    gap_s: Range
    p_reversal: float = 0.0
    reversal_gap_s: Range = (0.0, 0.0)
    p_early_release: float = 0.0
    early_release_frac: Range = (1.0, 1.0)
    p_push: float = 0.0
    push_g: Range = (1.0, 1.0)
    push_hold_s: Range = (0.0, 0.0)
    sustained_g: float | None = None
    sustained_hold_s: Range = (0.0, 0.0)
    sustained_extend_s: float = 0.0
    sustained_at: Range = (0.5, 0.5)
    sustained_push: bool = False

    def events(self, t0_s: float, rng: np.random.Generator, sign: float) -> tuple[list[tuple], float]:
        """Draw the phase's manoeuvres from ``t0_s``.

        Returns the events ``(t_start_s, onset_s, hold_s, release_s, peak_g, turn_sign, phase,
        onset_frac, turn_from_s)`` and the turn sign of the last pull. ``turn_sign`` is 0 for a
        push-over (wings level); it holds from ``turn_from_s``, the end of the manoeuvre before,
        so the pilot rolls towards the next turn while unloading (the roll of a reversal).
        """

        def u(r: Range) -> float:
            return float(rng.uniform(r[0], r[1]))

        end_s = t0_s + self.duration_s
        sustained_on_s = None
        if self.sustained_g is not None:
            sustained_on_s = t0_s + u(self.sustained_at) * self.duration_s
        events: list[tuple] = []
        t, last = t0_s, "none"  # last manoeuvre: "none", "pull" or "push"
        while True:
            reversal = last == "pull" and rng.random() < self.p_reversal
            if reversal:
                gap, kind, sgn = u(self.reversal_gap_s), "pull", -sign
            else:
                gap = u(self.gap_s)
                # No two push-overs in a row: the altitude lost in one is regained first.
                kind = "push" if rng.random() < self.p_push and last != "push" else "pull"
                sgn = 1.0 if rng.random() < 0.5 else -1.0
            onset, release = u(self.onset_s), u(self.release_s)
            if kind == "push":
                peak, hold, frac = u(self.push_g), u(self.push_hold_s), 1.0
            else:
                peak, hold, frac = u(self.peak_g), u(self.hold_s), 1.0
                if rng.random() < self.p_early_release:
                    hold, frac = 0.0, u(self.early_release_frac)
            start = t + gap
            stop = start + frac * onset + hold + release
            if sustained_on_s is not None and stop > sustained_on_s - self.sustained_extend_s:
                # The extension (wings level, to regain airspeed), then the sustained pull.
                if self.sustained_push and last != "push":
                    start = t + u(self.gap_s)
                    onset, hold, release = u(self.onset_s), u(self.push_hold_s), u(self.release_s)
                    events.append((start, onset, hold, release, u(self.push_g), 0.0, self.name, 1.0, t))
                    t = start + onset + hold + release
                sgn = 1.0 if rng.random() < 0.5 else -1.0
                onset, hold, release = u(self.onset_s), u(self.sustained_hold_s), u(self.release_s)
                events.append(
                    (sustained_on_s, onset, hold, release, self.sustained_g, sgn, self.name, 1.0, t)
                )
                t, last, sign = sustained_on_s + onset + hold + release, "pull", sgn
                sustained_on_s = None
                continue
            if stop > end_s:
                break
            if kind == "push":
                events.append((start, onset, hold, release, peak, 0.0, self.name, 1.0, t))
            else:
                events.append((start, onset, hold, release, peak, sgn, self.name, frac, t))
                sign = sgn
            t, last = stop, kind
        return events, sign


@dataclass(frozen=True)
class Scenario:
    """A scenario file: trim state, lead-in at 1 G, then its phases in order.

    ``default_seed`` draws the random phases when a run has no seed (0 unless the file sets it).
    """

    name: str
    description: str
    airspeed_kt: float
    altitude_ft: float
    lead_in_s: float
    phases: tuple[Phase | RandomPhase, ...]
    default_seed: int = 0

    def round_duration_s(self) -> float:
        return sum(p.duration_s() if isinstance(p, Phase) else p.duration_s for p in self.phases)

    def events(self, rounds: int = 1, seed: int | None = None) -> tuple[list[tuple], list[tuple], float]:
        """The manoeuvres :meth:`profile` samples, drawn from ``seed`` as it draws them.

        Returns the events ``(t_start_s, onset_s, hold_s, release_s, peak_g, turn_sign, phase,
        onset_frac, turn_from_s)`` in order (see :meth:`RandomPhase.events`), the random
        phases' spans ``(t0_s, t1_s, phase)`` and the end of the last round [s].
        """
        rng = np.random.default_rng(seed) if seed is not None else None
        rng_random = np.random.default_rng(
            np.random.SeedSequence(self.default_seed if seed is None else seed, spawn_key=_RANDOM_STREAM)
        )
        events = []  # (t0, onset, hold, release, peak, sign, phase, onset_frac, turn_from)
        spans = []  # (t0, t1, phase) of the random phases: named between manoeuvres too
        t, sign = self.lead_in_s, 1.0
        for _ in range(rounds):
            for ph in self.phases:
                if isinstance(ph, RandomPhase):
                    drawn, sign = ph.events(t, rng_random, sign)
                    events.extend(drawn)
                    spans.append((t, t + ph.duration_s, ph.name))
                    t += ph.duration_s
                    sign = -sign
                    continue
                for peak in ph.pulls_g:
                    onset, hold, release, gap = ph.onset_s, ph.hold_s, ph.release_s, ph.gap_s
                    if rng is not None:
                        peak = 1.0 + (peak - 1.0) * float(
                            np.clip(1 + 0.05 * rng.standard_normal(), 0.9, 1.08)
                        )
                        onset *= float(np.exp(0.15 * rng.standard_normal()))
                        release *= float(np.exp(0.15 * rng.standard_normal()))
                        gap = max(1.0, gap + 0.5 * rng.standard_normal())
                    events.append((t, onset, hold, release, peak, sign, ph.name, 1.0, t))
                    t += onset + hold + release + gap
                    sign = -sign
        return events, spans, t

    def profile(self, dt_s: float, rounds: int = 1, seed: int | None = None):
        """The target the pilot flies, sample by sample.

        Parameters
        ----------
        dt_s : float
            Sample interval [s].
        rounds : int
            Times the phases are flown in a row; random phases draw a new engagement each round.
        seed : int or None
            Random phases draw from an independent stream of ``seed`` or, when it is ``None``,
            of :attr:`default_seed` (so they are reproducible either way); pull phases get
            human variability only with a ``seed``.

        Returns
        -------
        time_s, nz_g, turn_sign, phase : numpy.ndarray
            Time [s], target aircraft Nz [G], turn sign (+1 right, -1 left, 0 wings level) and
            phase name.
        """
        # Gaps between pulls vary by a few seconds with a seed: a quarter more covers them.
        longest_s = self.lead_in_s + 1.25 * rounds * self.round_duration_s()
        check_memory(
            longest_s / dt_s,
            f"scenario {self.name}: {rounds} round(s), {longest_s:,.0f} s at {1 / dt_s:g} Hz",
            SIM_BYTES_PER_SAMPLE,
        )
        events, spans, t = self.events(rounds, seed)
        n = int(math.ceil(t / dt_s)) + 1
        time = np.arange(n) * dt_s
        nz = np.ones(n)
        turn = np.ones(n)
        phase = np.array(["lead_in"] * n, dtype=object)

        def index(t_s: float) -> int:
            """The first sample at or after ``t_s`` (``time >= t_s`` from there on)."""
            return int(np.searchsorted(time, t_s, side="left"))

        for t0, t1, name in spans:
            phase[index(t0) : index(t1)] = name
        for t0, onset, hold, release, peak, sgn, name, frac, turn_from in events:
            end = t0 + frac * onset + hold + release
            # The raised cosines are exactly 0 outside [t0, end] (cos(0) = 1 before, cos(pi) = -1
            # after), so only the window's samples (with a margin) change: the same doubles
            # as over the whole grid, in a fraction of the time.
            w = slice(max(0, index(t0) - 2), min(n, index(end) + 2))
            tw = time[w]
            # An early release (frac < 1) stops the ramp up at that fraction of the onset.
            up = 0.5 - 0.5 * np.cos(np.pi * np.clip((tw - t0) / onset, 0, frac))
            down = 0.5 + 0.5 * np.cos(np.pi * np.clip((tw - t0 - frac * onset - hold) / release, 0, 1))
            shape = up * down
            nz[w] += (peak - 1.0) * shape
            turn[index(turn_from) : index(end)] = sgn
            phase[index(t0) : index(end + 1e-9)] = name
        return time, nz, turn, phase


def _require(d: dict, key: str, kind, where: str):
    if key not in d:
        raise ConfigError(f"{where}: missing field `{key}`")
    v = d[key]
    if kind is float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"{where}: field `{key}` must be a finite number, got {v!r}")
        return float(v)
    if kind is str and not isinstance(v, str):
        raise ConfigError(f"{where}: field `{key}` must be a string, got {v!r}")
    return v


def _optional_number(d: dict, key: str, default: float, where: str, lo: float, hi: float) -> float:
    """An optional finite number field within ``[lo, hi]``; refused naming the field."""
    if key not in d:
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or not lo <= v <= hi:
        raise ConfigError(f"{where}: field `{key}` must be a number {lo:g}-{hi:g}, got {v!r}")
    return float(v)


def _range(d: dict, key: str, where: str, lo: float, hi: float, unit: str) -> Range:
    """A ``[min, max]`` field within ``lo``-``hi``."""
    if key not in d:
        raise ConfigError(f"{where}: missing field `{key}`")
    v = d[key]
    if (
        not isinstance(v, list)
        or len(v) != 2
        or any(isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x) for x in v)
    ):
        raise ConfigError(f"{where}: field `{key}` must be a range [min, max] of two numbers, got {v!r}")
    a, b = float(v[0]), float(v[1])
    if a > b:
        raise ConfigError(f"{where}: field `{key}` must have min <= max, got {v!r}")
    if a < lo or b > hi:
        raise ConfigError(f"{where}: field `{key}` must lie within {lo:g}-{hi:g}{unit}, got {v!r}")
    return a, b


def _probability(d: dict, key: str, where: str) -> float:
    if key not in d:
        return 0.0
    p = _require(d, key, float, where)
    if not 0.0 <= p <= 1.0:
        raise ConfigError(f"{where}: field `{key}` must be a probability 0-1, got {p}")
    return p


def _random_phase(p: dict, where: str, default_name: str) -> RandomPhase:
    unknown = set(p) - set(RANDOM_PHASE_FIELDS)
    if unknown:
        raise ConfigError(
            f'{where}: unknown field(s) {sorted(unknown)} for kind = "random"; '
            f"expected {', '.join(RANDOM_PHASE_FIELDS)}"
        )
    duration = _require(p, "duration_s", float, where)
    if not 0 < duration <= MAX_DURATION_S:
        raise ConfigError(
            f"{where}: `duration_s` must be positive and at most {MAX_DURATION_S:g} s, got {duration}"
        )
    inf = math.inf
    fields: dict = {
        "name": str(p.get("name", default_name)),
        "duration_s": duration,
        "peak_g": _range(p, "peak_g", where, 1.0, NZ_MAX_G, " G (the F-16's +9 G limit)"),
        "onset_s": _range(p, "onset_s", where, 0.05, inf, " s"),
        "hold_s": _range(p, "hold_s", where, 0.0, inf, " s"),
        "release_s": _range(p, "release_s", where, 0.05, inf, " s"),
        "gap_s": _range(p, "gap_s", where, 0.0, inf, " s"),
    }
    ranges = {  # the optional ranges: (lowest, highest, unit)
        "reversal_gap_s": (0.0, inf, " s"),
        "early_release_frac": (0.05, 1.0, ""),
        "push_g": (NZ_MIN_G, 1.0, " G (the F-16's -3 G limit, and below 1 G)"),
        "push_hold_s": (0.0, inf, " s"),
    }
    for key, (lo, hi, unit) in ranges.items():
        if key in p:
            fields[key] = _range(p, key, where, lo, hi, unit)
    if "push_g" in fields and fields["push_g"][1] >= 1.0:
        raise ConfigError(f"{where}: field `push_g` must stay below 1 G (a push-over), got {p['push_g']!r}")
    # Each optional manoeuvre: its probability, and the ranges it needs when that is not 0.
    for prob, needs in (
        ("p_reversal", ("reversal_gap_s",)),
        ("p_early_release", ("early_release_frac",)),
        ("p_push", ("push_g", "push_hold_s")),
    ):
        fields[prob] = _probability(p, prob, where)
        for key in needs:
            if fields[prob] > 0 and key not in p:
                raise ConfigError(f"{where}: missing field `{key}` (needed when `{prob}` > 0)")
    sustained = ("sustained_hold_s", "sustained_extend_s", "sustained_at", "sustained_push")
    if "sustained_g" not in p:
        given = [k for k in sustained if k in p]
        if given:
            raise ConfigError(f"{where}: field(s) {given} need `sustained_g`")
        return RandomPhase(**fields)
    g = _require(p, "sustained_g", float, where)
    if not 1.0 < g <= NZ_MAX_G:
        raise ConfigError(f"{where}: `sustained_g` must be 1-9 G (the F-16's +9 G limit), got {g}")
    for key in sustained[:3]:
        if key not in p:
            raise ConfigError(f"{where}: missing field `{key}` (needed with `sustained_g`)")
    extend = _require(p, "sustained_extend_s", float, where)
    if extend < 0:
        raise ConfigError(f"{where}: `sustained_extend_s` must be >= 0, got {extend}")
    hold = _range(p, "sustained_hold_s", where, 0.0, inf, " s")
    at = _range(p, "sustained_at", where, 0.0, 1.0, " (fractions of duration_s)")
    longest_s = fields["onset_s"][1] + hold[1] + fields["release_s"][1]
    if at[0] * duration < extend or at[1] * duration + longest_s > duration:
        raise ConfigError(
            f"{where}: `sustained_at` {list(at)} must leave `sustained_extend_s` ({extend:g} s) before "
            f"the sustained pull and its longest pull ({longest_s:g} s) inside `duration_s` ({duration:g} s)"
        )
    push = p.get("sustained_push", False)
    if not isinstance(push, bool):
        raise ConfigError(f"{where}: field `sustained_push` must be true or false, got {push!r}")
    if push:
        for key in ("push_g", "push_hold_s"):
            if key not in p:
                raise ConfigError(f"{where}: missing field `{key}` (needed with `sustained_push`)")
        f = fields
        longest_push_s = f["gap_s"][1] + f["onset_s"][1] + f["push_hold_s"][1] + f["release_s"][1]
        if longest_push_s > extend:
            raise ConfigError(
                f"{where}: `sustained_extend_s` ({extend:g} s) must hold the push-over of "
                f"`sustained_push` (up to {longest_push_s:g} s with its gap)"
            )
    return RandomPhase(
        **fields,
        sustained_g=g,
        sustained_hold_s=hold,
        sustained_extend_s=extend,
        sustained_at=at,
        sustained_push=push,
    )


def scenario_from_dict(d: dict, source: str = "scenario") -> Scenario:
    unknown = set(d) - set(TOP_FIELDS)
    if unknown:
        raise ConfigError(f"{source}: unknown field(s) {sorted(unknown)}; expected {', '.join(TOP_FIELDS)}")
    phases: list[Phase | RandomPhase] = []
    raw = d.get("phase")
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"{source}: expected at least one [[phase]]")
    for i, p in enumerate(raw):
        where = f"{source}: phase {i + 1}"
        kind = p.get("kind", "pulls")
        if kind == "random":
            phases.append(_random_phase(p, where, f"phase{i + 1}"))
            continue
        if kind != "pulls":
            raise ConfigError(
                f'{where}: field `kind` must be "pulls" (the default) or "random", got {kind!r}'
            )
        unknown = set(p) - set(PHASE_FIELDS) - {"kind"}
        if unknown:
            raise ConfigError(
                f"{where}: unknown field(s) {sorted(unknown)}; expected {', '.join(PHASE_FIELDS)}"
            )
        pulls = p.get("pulls_g")
        if not isinstance(pulls, list) or not pulls:
            raise ConfigError(f"{where}: `pulls_g` must be a non-empty list of G values")
        for g in pulls:
            if isinstance(g, bool) or not isinstance(g, int | float) or not 1.0 <= g <= 9.0:
                raise ConfigError(
                    f"{where}: `pulls_g` values must be 1-9 G (the F-16's +9 G limit), got {g!r}"
                )
        durations = {k: _require(p, k, float, where) for k in ("onset_s", "hold_s", "release_s", "gap_s")}
        for k, v in durations.items():
            if v < 0 or (k in ("onset_s", "release_s") and v <= 0):
                raise ConfigError(f"{where}: `{k}` must be positive, got {v}")
            if v > MAX_DURATION_S:
                raise ConfigError(f"{where}: `{k}` must be at most {MAX_DURATION_S:g} s, got {v:g}")
        phases.append(Phase(str(p.get("name", f"phase{i + 1}")), tuple(float(g) for g in pulls), **durations))
    default_seed = d.get("default_seed", 0)
    if isinstance(default_seed, bool) or not isinstance(default_seed, int) or default_seed < 0:
        raise ConfigError(
            f"{source}: field `default_seed` must be a non-negative integer, got {default_seed!r}"
        )
    sc = Scenario(
        name=_require(d, "name", str, source),
        description=str(d.get("description", "")),
        airspeed_kt=_require(d, "airspeed_kt", float, source),
        altitude_ft=_require(d, "altitude_ft", float, source),
        lead_in_s=_optional_number(d, "lead_in_s", 5.0, source, 0.0, MAX_DURATION_S),
        phases=tuple(phases),
        default_seed=default_seed,
    )
    if not 250 <= sc.airspeed_kt <= 600:
        raise ConfigError(
            f"{source}: `airspeed_kt` must be 250-600 kt for the F-16 model, got {sc.airspeed_kt}"
        )
    if not 1000 <= sc.altitude_ft <= 40000:
        raise ConfigError(f"{source}: `altitude_ft` must be 1000-40000 ft, got {sc.altitude_ft}")
    return sc


SHIPPED = ("canyon", "pulls", "onset", "dogfight")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name (canyon, pulls, onset, dogfight) or a TOML file of your own."""
    p = Path(name_or_path)
    if str(name_or_path) in SHIPPED:
        text = (resources.files("coham.scenarios") / f"{name_or_path}.toml").read_text()
        source = f"scenario {name_or_path}"
    elif p.suffix == ".toml":
        if not p.exists():
            raise ConfigError(f"{p}: no such scenario file")
        from coham.config import read_toml

        return scenario_from_dict(read_toml(p, "scenario file"), str(p))
    else:
        raise ConfigError(
            f"scenario: expected one of {', '.join(SHIPPED)} or a .toml file, got {name_or_path!r}"
        )
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source}: not valid TOML: {e}") from None
    return scenario_from_dict(doc, source)
