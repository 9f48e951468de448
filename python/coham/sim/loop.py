"""The closed loop, one step per 1/120 s:

``scenario G profile -> pilot (stick) -> Nz law (elevator, aileron) -> JSBSim F-16 -> Nz at the
pilot -> cueing (Rocket Man and COHAM, each through the centrifuge's limits)``.

The cueing does not act back on the aircraft, so the flight is flown first
(:func:`coham.sim.flight.fly`) and each filter then cues the whole log at once, in the core
(``_core.cue_columns``, the batch of ``coham cue``). Both filters are cued from the same
flight, so the comparison is fair. Cueing uses the Nz at the pilot's head (``nz_pilot_g``,
~12 ft ahead of the CG: what the pilot feels); the CG value is logged beside it.

The batch cueing starts trimmed where the streaming loop before it did: on the trimmed
aircraft (its Nz at the pilot, the stick free; ``fly``'s ``trim_nz_pilot_g``), so its columns
are the streaming loop's, bit for bit (``tests/test_fly.py`` checks every filter, also with a
stick law without a breakout).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from coham import _core
from coham.adapters.jsbsim_f16 import AircraftError
from coham.config import CueConfig, default_config
from coham.filters import ACCEPTED, PAPER, PREFIXES, known  # PREFIXES: rm_theta_cabin_deg, ...
from coham.metrics import g_peaks, summarize
from coham.sim.flight import ADAPTER_FIELDS, ENVELOPE, FLIGHT_COLUMNS, fly
from coham.sim.scenario import Scenario

__all__ = [
    "ADAPTER_FIELDS",
    "DEFAULT_FILTERS",
    "ENVELOPE",
    "FLIGHT_COLUMNS",
    "cue_columns",
    "cue_flight",
    "simulate",
]

#: The filters a simulation cues by default (the paper's two, the registry's ``paper``: Rocket
#: Man and COHAM; the figures and report show them).
DEFAULT_FILTERS: tuple[str, ...] = PAPER


def cue_columns(filter: str) -> tuple[str, ...]:
    """Cueing columns kept for a filter: those of ``coham cue`` without its input columns."""
    return tuple(_core.output_columns(filter)) + ("status_flags",)


def cue_flight(
    flight: pd.DataFrame,
    config: CueConfig,
    dt_s: float,
    filters: tuple[tuple[str, str], ...],
    trim_nz_pilot_g: float | None = None,
) -> dict[str, np.ndarray]:
    """Each ``(prefix, filter)``'s cueing columns over the whole flight (``nz_pilot_g`` and
    ``stick_pitch_lbf``) under ``prefix_``, trimmed where a cueing streaming beside the flight
    starts: on the trimmed aircraft's Nz at the pilot with the stick free (``trim_nz_pilot_g``;
    without it, on the flight's first sample)."""
    trim = None if trim_nz_pilot_g is None else (float(trim_nz_pilot_g), 0.0)
    nz = np.ascontiguousarray(flight["nz_pilot_g"].to_numpy(dtype=float))
    stick = np.ascontiguousarray(flight["stick_pitch_lbf"].to_numpy(dtype=float))
    cued: dict[str, np.ndarray] = {}
    for name, flt in filters:
        out = _core.cue_columns(config.with_filter(flt).to_dict(), dt_s, nz, stick, trim)
        for c in cue_columns(flt):
            cued[f"{name}_{c}"] = out[c]
        cued[f"{name}_status_flags"] = np.asarray(cued[f"{name}_status_flags"], dtype=np.uint32)
    return cued


def simulate(
    scenario: Scenario,
    rounds: int = 1,
    seed: int | None = None,
    platform: str = "desdemona",
    config: CueConfig | None = None,
    dt_s: float = 1 / 120,
    progress: Callable[[int, int], None] | None = None,
    filters: tuple[str, ...] = DEFAULT_FILTERS,
    engine: str = "jsbsim",
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Fly ``scenario`` and cue it with ``filters`` (Rocket Man and COHAM by default; any
    filters of :data:`coham.filters.REGISTRY`, by name or alias, each under its column prefix,
    :data:`coham.filters.PREFIXES`).
    Returns the run and its summary.

    ``engine``: ``"jsbsim"`` flies the pilot and the Nz law inside JSBSim, ``"python"`` the
    reference loop; both give the same flight (:func:`coham.sim.flight.fly`).

    The summary holds one entry per prefix (``rm``, ``coham``, ...: the ``coham summary``
    keys), ``g_peaks_g`` (the aircraft's Nz peaks above 2 G, in order) and ``realtime_factor``
    (flown time over the wall time of flying and cueing). The same seed gives the same run,
    sample for sample.
    """
    from coham.config import canonical_platform

    platform = canonical_platform(platform)  # any case (NASTAR), recorded as its canonical name
    names = tuple(known(f) or f for f in filters)  # the core resolves aliases (rm)
    unknown = [f for f in names if f not in PREFIXES]
    if unknown or not names or len(set(names)) != len(names):
        got = ", ".join(filters) or "none"
        raise AircraftError(f"filters: expected distinct names among {ACCEPTED}, got {got}")
    filters = names
    sim_filters = tuple((PREFIXES[f], f) for f in filters)
    if rounds < 1:
        raise AircraftError(f"rounds: expected at least 1, got {rounds}")
    cfg = config or default_config(platform)
    flight, info = fly(scenario, rounds, seed, platform, cfg, dt_s, progress, engine)
    wall0 = time.perf_counter()
    cued = cue_flight(flight, cfg, dt_s, sim_filters, info["trim_nz_pilot_g"])
    df = pd.DataFrame({**{c: flight[c] for c in flight.columns}, **cued}, copy=False)
    wall = info["wall_s"] + time.perf_counter() - wall0
    summary: dict[str, Any] = {}
    for name, flt in sim_filters:
        view = df[["t_s"]].assign(**{c: df[f"{name}_{c}"] for c in cue_columns(flt)})
        summary[name] = summarize(view)
    summary["g_peaks_g"] = g_peaks(df["nz_cg_g"].to_numpy())
    flown_s = float(df["t_s"].iloc[-1])
    summary["realtime_factor"] = float(flown_s / wall) if wall > 0 else float("inf")
    summary["scenario"] = scenario.name
    summary["rounds"] = rounds
    summary["seed"] = seed
    summary["platform"] = platform
    return df, summary
