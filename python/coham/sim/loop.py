"""The closed loop, one step per 1/120 s:

``scenario G profile -> pilot (stick) -> Nz law (elevator, aileron) -> JSBSim F-16 -> Nz at the
pilot -> cueing (Rocket Man and COHAM, each through the centrifuge's limits)``.

Both filters are cued from the same flight (the cueing does not act back on the aircraft), so
the comparison is fair. Cueing uses the Nz at the pilot's head (``nz_pilot_g``, ~12 ft ahead of
the CG: what the pilot feels); the CG value is logged beside it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from coham import _core
from coham.adapters.jsbsim_f16 import F16, PROPERTIES, AircraftError
from coham.aircraft.fcs import NzLaw
from coham.aircraft.pilot import Pilot, PilotGains
from coham.config import CueConfig, default_config
from coham.metrics import g_peaks, summarize
from coham.runs import PREFIXES  # each filter's column prefix (rm_theta_cabin_deg, ...)
from coham.sim.scenario import Scenario

FLIGHT_COLUMNS = (
    "t_s",
    "nz_cg_g",
    "nz_pilot_g",
    "nz_target_g",
    "nz_command_g",
    "stick_pitch_lbf",
    "stick_roll_lbf",
    "throttle_norm",
    "elevator_norm",
    "aileron_norm",
    "airspeed_true_kt",
    "altitude_ft",
    "bank_deg",
    "pitch_deg",
    "alpha_deg",
    "lat_deg",
    "lon_deg",
)
#: The filters a simulation cues by default (the paper's two; the figures and report show them).
DEFAULT_FILTERS = ("rocketman", "coham")


def cue_columns(filter: str) -> tuple[str, ...]:
    """Cueing columns kept for a filter: those of ``coham cue`` without its input columns."""
    return tuple(_core.output_columns(filter)) + ("status_flags",)


ADAPTER_FIELDS = frozenset(f for f, _, _ in PROPERTIES)
ENVELOPE = {"altitude_ft": (300.0, 40000.0), "airspeed_true_kt": (150.0, 700.0)}


def simulate(
    scenario: Scenario,
    rounds: int = 1,
    seed: int | None = None,
    platform: str = "desdemona",
    config: CueConfig | None = None,
    dt_s: float = 1 / 120,
    progress: Callable[[int, int], None] | None = None,
    filters: tuple[str, ...] = DEFAULT_FILTERS,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Fly ``scenario`` and cue it with ``filters`` (Rocket Man and COHAM by default; any of
    rocketman, coham, coham-smooth, predictive, each under its :data:`PREFIXES` column prefix).
    Returns the run and its summary.

    The summary holds one entry per prefix (``rm``, ``coham``, ...: the ``coham summary``
    keys), ``g_peaks_g`` (the aircraft's Nz peaks above 2 G, in order) and ``realtime_factor``.
    The same seed gives the same run, sample for sample.
    """
    filters = tuple("rocketman" if f == "rm" else f for f in filters)
    unknown = [f for f in filters if f not in PREFIXES]
    if unknown or not filters or len(set(filters)) != len(filters):
        got = ", ".join(filters) or "none"
        raise AircraftError(f"filters: expected distinct names among {', '.join(PREFIXES)}, got {got}")
    sim_filters = tuple((PREFIXES[f], f) for f in filters)
    if rounds < 1:
        raise AircraftError(f"rounds: expected at least 1, got {rounds}")
    cfg = config or default_config(platform)
    t, nz_target, turn, phase = scenario.profile(dt_s, rounds, seed)
    n = t.size
    wall0 = time.perf_counter()
    ac = F16(dt_s)
    s = ac.trim(scenario.airspeed_kt, scenario.altitude_ft)
    law = NzLaw(cfg, dt_s)
    gains = PilotGains(tremor_lbf=0.3) if seed is not None else PilotGains()
    pilot = Pilot(cfg, dt_s, scenario.airspeed_kt, scenario.altitude_ft, ac.trim_throttle_norm, gains, seed)
    cues = {
        name: _core.Cueing(cfg.with_filter(flt).to_dict(), dt_s, s["nz_pilot_g"], 0.0)
        for name, flt in sim_filters
    }
    flight = {c: np.empty(n) for c in FLIGHT_COLUMNS}
    cued = {f"{name}_{c}": np.empty(n) for name, flt in sim_filters for c in cue_columns(flt)}
    # Set-up, not per step: the adapter's fields to log, and each filter's (output column,
    # destination array) pairs.
    state_columns = [(c, flight[c]) for c in FLIGHT_COLUMNS if c in ADAPTER_FIELDS]
    targets = {name: [(c, cued[f"{name}_{c}"]) for c in cue_columns(flt)] for name, flt in sim_filters}
    report_every = max(1, n // 200)
    for k in range(n):
        sp, sr, thr = pilot.step(float(nz_target[k]), float(turn[k]), s)
        el, ail, nz_cmd = law.step(sp, sr, s)
        ac.command(el, ail, thr)
        ac.step()
        s = ac.read()
        for key, (lo, hi) in ENVELOPE.items():
            if not lo <= s[key] <= hi:
                raise AircraftError(
                    f"{scenario.name}: at t = {t[k]:.2f} s the aircraft left its envelope: "
                    f"{key} = {s[key]:.0f} (expected {lo:.0f}-{hi:.0f})"
                )
        flight["t_s"][k] = t[k]
        flight["nz_target_g"][k] = nz_target[k]
        flight["nz_command_g"][k] = nz_cmd
        flight["stick_pitch_lbf"][k] = sp
        flight["stick_roll_lbf"][k] = sr
        flight["throttle_norm"][k] = thr
        flight["elevator_norm"][k] = el
        flight["aileron_norm"][k] = ail
        for c, column in state_columns:
            column[k] = s[c]
        for name, cue in cues.items():
            out = cue.step(s["nz_pilot_g"], sp)
            for c, column in targets[name]:
                column[k] = out[c]
        if progress is not None and k % report_every == 0:
            progress(k, n)
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(n, n)
    df = pd.DataFrame({**flight, "phase": phase.astype(str), **cued}, copy=False)
    for name, _ in sim_filters:
        df[f"{name}_status_flags"] = df[f"{name}_status_flags"].astype(np.uint32)
    summary: dict[str, Any] = {}
    for name, flt in sim_filters:
        view = df[["t_s"]].assign(**{c: df[f"{name}_{c}"] for c in cue_columns(flt)})
        summary[name] = summarize(view)
    summary["g_peaks_g"] = g_peaks(df["nz_cg_g"].to_numpy())
    summary["realtime_factor"] = float(t[-1] / wall) if wall > 0 else float("inf")
    summary["scenario"] = scenario.name
    summary["rounds"] = rounds
    summary["seed"] = seed
    summary["platform"] = platform
    return df, summary
