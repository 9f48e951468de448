"""Scenarios as TOML files: a sequence of phases, each a series of level-turn pulls.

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
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from coham.errors import ConfigError

PHASE_FIELDS = ("name", "pulls_g", "onset_s", "hold_s", "release_s", "gap_s")
TOP_FIELDS = ("name", "description", "airspeed_kt", "altitude_ft", "lead_in_s", "phase")


@dataclass(frozen=True)
class Phase:
    name: str
    pulls_g: tuple[float, ...]
    onset_s: float
    hold_s: float
    release_s: float
    gap_s: float


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    airspeed_kt: float
    altitude_ft: float
    lead_in_s: float
    phases: tuple[Phase, ...]

    def round_duration_s(self) -> float:
        return sum(len(p.pulls_g) * (p.onset_s + p.hold_s + p.release_s + p.gap_s) for p in self.phases)

    def profile(self, dt_s: float, rounds: int = 1, seed: int | None = None):
        """Target aircraft Nz [G], turn sign (+1 right, -1 left) and phase name per sample."""
        rng = np.random.default_rng(seed) if seed is not None else None
        events = []  # (t0, onset, hold, release, peak, sign, phase)
        t, sign = self.lead_in_s, 1.0
        for _ in range(rounds):
            for ph in self.phases:
                for peak in ph.pulls_g:
                    onset, hold, release, gap = ph.onset_s, ph.hold_s, ph.release_s, ph.gap_s
                    if rng is not None:
                        peak = 1.0 + (peak - 1.0) * float(
                            np.clip(1 + 0.05 * rng.standard_normal(), 0.9, 1.08)
                        )
                        onset *= float(np.exp(0.15 * rng.standard_normal()))
                        release *= float(np.exp(0.15 * rng.standard_normal()))
                        gap = max(1.0, gap + 0.5 * rng.standard_normal())
                    events.append((t, onset, hold, release, peak, sign, ph.name))
                    t += onset + hold + release + gap
                    sign = -sign
        n = int(math.ceil(t / dt_s)) + 1
        time = np.arange(n) * dt_s
        nz = np.ones(n)
        turn = np.ones(n)
        phase = np.array(["lead_in"] * n, dtype=object)
        for t0, onset, hold, release, peak, sgn, name in events:
            up = 0.5 - 0.5 * np.cos(np.pi * np.clip((time - t0) / onset, 0, 1))
            down = 0.5 + 0.5 * np.cos(np.pi * np.clip((time - t0 - onset - hold) / release, 0, 1))
            shape = up * down
            nz += (peak - 1.0) * shape
            span = (time >= t0) & (time < t0 + onset + hold + release)
            turn[span] = sgn
            end = t0 + onset + hold + release
            phase[(time >= t0) & (time < end + 1e-9)] = name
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


def scenario_from_dict(d: dict, source: str = "scenario") -> Scenario:
    unknown = set(d) - set(TOP_FIELDS)
    if unknown:
        raise ConfigError(f"{source}: unknown field(s) {sorted(unknown)}; expected {', '.join(TOP_FIELDS)}")
    phases = []
    raw = d.get("phase")
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"{source}: expected at least one [[phase]]")
    for i, p in enumerate(raw):
        where = f"{source}: phase {i + 1}"
        unknown = set(p) - set(PHASE_FIELDS)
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
        phases.append(Phase(str(p.get("name", f"phase{i + 1}")), tuple(float(g) for g in pulls), **durations))
    sc = Scenario(
        name=_require(d, "name", str, source),
        description=str(d.get("description", "")),
        airspeed_kt=_require(d, "airspeed_kt", float, source),
        altitude_ft=_require(d, "altitude_ft", float, source),
        lead_in_s=float(d.get("lead_in_s", 5.0)),
        phases=tuple(phases),
    )
    if not 250 <= sc.airspeed_kt <= 600:
        raise ConfigError(
            f"{source}: `airspeed_kt` must be 250-600 kt for the F-16 model, got {sc.airspeed_kt}"
        )
    if not 1000 <= sc.altitude_ft <= 40000:
        raise ConfigError(f"{source}: `altitude_ft` must be 1000-40000 ft, got {sc.altitude_ft}")
    return sc


SHIPPED = ("canyon", "pulls", "onset")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name (canyon, pulls, onset) or a TOML file of your own."""
    p = Path(name_or_path)
    if str(name_or_path) in SHIPPED:
        text = (resources.files("coham.scenarios") / f"{name_or_path}.toml").read_text()
        source = f"scenario {name_or_path}"
    elif p.suffix == ".toml":
        if not p.exists():
            raise ConfigError(f"{p}: no such scenario file")
        text, source = p.read_text(), str(p)
    else:
        raise ConfigError(
            f"scenario: expected one of {', '.join(SHIPPED)} or a .toml file, got {name_or_path!r}"
        )
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source}: not valid TOML: {e}") from None
    return scenario_from_dict(doc, source)
