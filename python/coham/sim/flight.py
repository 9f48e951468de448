"""Flying a scenario: ``target G profile -> pilot (stick) -> Nz law (elevator, aileron) ->
JSBSim F-16``, one step per ``dt_s``, every step logged. Nothing here cues: the cueing does not
act back on the aircraft, so :func:`coham.sim.simulate` cues the whole log afterwards.

Two engines fly the same equations:

- ``"jsbsim"`` (default): the pilot and the law run inside JSBSim's frame, as the ``<system>``
  generated per flight by :mod:`coham.aircraft.jsbsim_system` (into the aircraft's temporary
  systems folder). Per step, Python writes the inputs that changed (the target Nz on its ramps,
  the tremor's normal draw), calls ``run()`` and appends the logged properties to a flat
  buffer, in a loop generated for the column set (no per-column loop, no dict).
- ``"python"``: the reference, :class:`~coham.aircraft.pilot.Pilot` and
  :class:`~coham.aircraft.fcs.NzLaw` stepped in Python between ``run()`` calls.

Both give the same flight, double for double (``tests/test_fly.py``). The envelope
(:data:`ENVELOPE`) is checked on the logged columns, chunk by chunk, with the same message as
the Python loop (the first time it was left).

Measured on the project VM (``benchmarks/bench_sim.py --alternatives``, per step of a canyon
round over bare ``fdm.run()`` at ~10-11 us): reading the 14 logged properties from Python
costs +1.1 us; JSBSim's CSV ``<output>`` of the same properties +9.8 us (it prints each with 18
digits through an ``ostream`` and flushes every line); a property write ~0.1 us; one input as
a JSBSim ``<table>`` on the frame number +10.9 us (its rows are searched linearly from the
first).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from coham.adapters.jsbsim_f16 import F16, PROPERTIES, AircraftError
from coham.aircraft import jsbsim_system
from coham.aircraft.fcs import FcsGains, NzLaw
from coham.aircraft.pilot import Pilot, PilotGains
from coham.config import CueConfig, default_config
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
ADAPTER_FIELDS = frozenset(f for f, _, _ in PROPERTIES)
ENVELOPE = {"altitude_ft": (300.0, 40000.0), "airspeed_true_kt": (150.0, 700.0)}
ENGINES = ("jsbsim", "python")
#: The flight's columns the cueing reads (what a sweep keeps of its flights).
CUE_INPUTS = ("t_s", "nz_pilot_g", "stick_pitch_lbf")
#: Progress reports per flight (the flight runs in as many chunks).
PROGRESS_STEPS = 100


def pilot_gains(seed: int | None) -> PilotGains:
    """The pilot of a flight: with a seed, the human variability's stick tremor too."""
    return PilotGains(tremor_lbf=0.3) if seed is not None else PilotGains()


def _envelope_error(scenario: str, t_s: float, key: str, value: float) -> AircraftError:
    lo, hi = ENVELOPE[key]
    return AircraftError(
        f"{scenario}: at t = {t_s:.2f} s the aircraft left its envelope: "
        f"{key} = {value:.0f} (expected {lo:.0f}-{hi:.0f})"
    )


def check_envelope(scenario: str, t_s: np.ndarray, columns: dict[str, np.ndarray]) -> None:
    """Raise the Python loop's error at the first sample outside :data:`ENVELOPE` (of the keys
    left there, the first in the table's order)."""
    outside = {key: ~((lo <= columns[key]) & (columns[key] <= hi)) for key, (lo, hi) in ENVELOPE.items()}
    first = np.logical_or.reduce(list(outside.values()))
    if first.any():
        k = int(np.argmax(first))
        key = next(key for key in ENVELOPE if outside[key][k])
        raise _envelope_error(scenario, float(t_s[k]), key, float(columns[key][k]))


def fly(
    scenario: Scenario,
    rounds: int = 1,
    seed: int | None = None,
    platform: str = "desdemona",
    config: CueConfig | None = None,
    dt_s: float = 1 / 120,
    progress: Callable[[int, int], None] | None = None,
    engine: str = "jsbsim",
    columns: tuple[str, ...] = FLIGHT_COLUMNS,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Fly ``scenario`` (``rounds`` times in a row) with the pilot model and the Nz law on the
    stick law of ``config`` (or the platform's defaults).

    Returns the flight (:data:`FLIGHT_COLUMNS` and ``phase``, one row per step) and
    ``{"engine", "steps", "wall_s", "realtime_factor", "trim_nz_pilot_g"}`` (wall time from
    loading the model to the assembled log; flown time over it; the trimmed aircraft's Nz at
    the pilot, where a cueing streaming beside the flight starts). The same seed gives the
    same flight, sample for sample, and both engines give the same one. ``progress(k, n)`` is
    called between chunks.
    ``columns`` (a subset of :data:`FLIGHT_COLUMNS`, in its order) keeps only those: the
    JSBSim engine then reads only them and the envelope's columns each step (a sweep's flights
    need ``t_s``, ``nz_pilot_g`` and ``stick_pitch_lbf``: :data:`CUE_INPUTS`).
    """
    unknown = [c for c in columns if c not in FLIGHT_COLUMNS]
    if unknown or not columns:
        raise AircraftError(
            f"columns: expected some of {', '.join(FLIGHT_COLUMNS)}, got {', '.join(unknown) or 'none'}"
        )
    columns = tuple(c for c in FLIGHT_COLUMNS if c in columns)
    if engine not in ENGINES:
        raise AircraftError(f"engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    if rounds < 1:
        raise AircraftError(f"rounds: expected at least 1, got {rounds}")
    cfg = config or default_config(platform)
    t, nz_target, turn, phase = scenario.profile(dt_s, rounds, seed)
    wall0 = time.perf_counter()
    fly_engine = _fly_jsbsim if engine == "jsbsim" else _fly_python
    logged, trim_nz_pilot_g = fly_engine(scenario, cfg, dt_s, t, nz_target, turn, seed, progress, columns)
    # phase: the object array of names becomes the same string column as .astype(str), ~3x faster.
    df = pd.DataFrame({**{c: logged[c] for c in columns}, "phase": phase}, copy=False)
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(t.size, t.size)
    info = {
        "engine": engine,
        "steps": int(t.size),
        "wall_s": wall,
        "realtime_factor": float(t[-1] / wall) if wall > 0 else math.inf,
        "trim_nz_pilot_g": trim_nz_pilot_g,
    }
    return df, info


def _fly_python(
    scenario: Scenario,
    cfg: CueConfig,
    dt_s: float,
    t: np.ndarray,
    nz_target: np.ndarray,
    turn: np.ndarray,
    seed: int | None,
    progress: Callable[[int, int], None] | None,
    columns: tuple[str, ...] = FLIGHT_COLUMNS,
) -> tuple[dict[str, np.ndarray], float]:
    """The reference: ``Pilot.step -> NzLaw.step -> command -> run() -> read`` per step (it
    logs every column; :func:`fly` keeps ``columns``)."""
    n = t.size
    ac = F16(dt_s)
    s = ac.trim(scenario.airspeed_kt, scenario.altitude_ft)
    trim_nz_pilot_g = float(s["nz_pilot_g"])
    law = NzLaw(cfg, dt_s)
    pilot = Pilot(
        cfg, dt_s, scenario.airspeed_kt, scenario.altitude_ft, ac.trim_throttle_norm, pilot_gains(seed), seed
    )
    flight = {c: np.empty(n) for c in FLIGHT_COLUMNS}
    state_columns = [(c, flight[c]) for c in FLIGHT_COLUMNS if c in ADAPTER_FIELDS]
    report_every = max(1, n // PROGRESS_STEPS)
    for k in range(n):
        sp, sr, thr = pilot.step(float(nz_target[k]), float(turn[k]), s)
        el, ail, nz_cmd = law.step(sp, sr, s)
        ac.command(el, ail, thr)
        ac.step()
        s = ac.read()
        for key, (lo, hi) in ENVELOPE.items():
            if not lo <= s[key] <= hi:
                raise _envelope_error(scenario.name, float(t[k]), key, s[key])
        flight["nz_command_g"][k] = nz_cmd
        flight["stick_pitch_lbf"][k] = sp
        flight["stick_roll_lbf"][k] = sr
        flight["throttle_norm"][k] = thr
        flight["elevator_norm"][k] = el
        flight["aileron_norm"][k] = ail
        for c, column in state_columns:
            column[k] = s[c]
        if progress is not None and k % report_every == 0:
            progress(k, n)
    flight["t_s"][:] = t
    flight["nz_target_g"][:] = nz_target
    return flight, trim_nz_pilot_g


@functools.cache
def _stepper(n_inputs: int, n_reads: int) -> Callable[..., bool]:
    """``steps(run, append, set_0.., get_0.., rows)``: for each row (``n_inputs`` values, or
    a count of steps when there are none) write each input, ``run()``, append each read; False
    where ``run()`` is.

    Generated for the counts, so that a step is straight-line calls on local names: a loop over
    the getters (``for g in getters: append(g())``) costs several times the ~0.05 us of a read
    (measured, ``benchmarks/bench_sim.py``)."""
    sets = [f"set_{i}" for i in range(n_inputs)]
    gets = [f"get_{j}" for j in range(n_reads)]
    xs = [f"x_{i}" for i in range(n_inputs)]
    src = (
        f"def steps(run, append, {', '.join(sets + gets + ['rows'])}):\n"
        + (f"    for {', '.join(xs)}, in rows:\n" if xs else "    for _ in range(rows):\n")
        + "".join(f"        {s}({x})\n" for s, x in zip(sets, xs, strict=True))
        + "        if not run():\n            return False\n"
        + "".join(f"        append({g}())\n" for g in gets)
        + "    return True\n"
    )
    namespace: dict[str, Any] = {}
    exec(compile(src, f"<coham.sim.flight steps {n_inputs}x{n_reads}>", "exec"), namespace)  # noqa: S102
    return namespace["steps"]


def _changes(x: np.ndarray) -> np.ndarray:
    """Where ``x`` differs from the sample before (the first sample counts as a change)."""
    changed = np.empty(x.size, dtype=bool)
    changed[:1] = True
    np.not_equal(x[1:], x[:-1], out=changed[1:])
    return changed


def _fly_jsbsim(
    scenario: Scenario,
    cfg: CueConfig,
    dt_s: float,
    t: np.ndarray,
    nz_target: np.ndarray,
    turn: np.ndarray,
    seed: int | None,
    progress: Callable[[int, int], None] | None,
    columns: tuple[str, ...] = FLIGHT_COLUMNS,
) -> tuple[dict[str, np.ndarray], float]:
    """The pilot and the law inside JSBSim (:mod:`coham.aircraft.jsbsim_system`).

    Inputs are written when they change: the turn sign at its ~2 changes per pull, the target
    Nz on the ramps (a fifth of a canyon round; it holds on plateaus and between pulls), the
    tremor's normal draw every step (as ``Pilot``, one ``default_rng(seed)`` draw per step)."""
    n = t.size
    gains = pilot_gains(seed)
    tremor = seed is not None and gains.tremor_lbf > 0
    xml = jsbsim_system.system_xml(cfg, dt_s, gains, FcsGains(), tremor=tremor)
    ac = F16(dt_s, system_xml=xml)
    s = ac.trim(scenario.airspeed_kt, scenario.altitude_ft)
    trim_nz_pilot_g = float(s["nz_pilot_g"])
    pilot = Pilot(cfg, dt_s, scenario.airspeed_kt, scenario.altitude_ft, ac.trim_throttle_norm, gains)
    jsbsim_system.engage(ac.node, pilot, ac.trim_throttle_norm, s)
    set_nz = ac.node(jsbsim_system.INPUTS["nz_target_g"]).set_double_value
    set_turn = ac.node(jsbsim_system.INPUTS["turn_sign"]).set_double_value
    nz_list, turn_list = nz_target.tolist(), turn.tolist()
    normal = np.random.default_rng(seed).standard_normal(n).tolist() if tremor else None
    set_normal = ac.node(jsbsim_system.INPUTS["tremor_normal"]).set_double_value
    adapter = {f: (prop, scale) for f, prop, scale in PROPERTIES}
    logged = [
        (c, *adapter[c]) if c in adapter else (c, jsbsim_system.OUTPUTS[c], 1.0)
        for c in FLIGHT_COLUMNS
        if (c in columns or c in ENVELOPE or (c == "stick_pitch_lbf" and "nz_command_g" in columns))
        and (c in adapter or c in jsbsim_system.OUTPUTS)
    ]
    m = len(logged)
    getters = [ac.node(prop).get_double_value for _, prop, _ in logged]
    envelope = [(i, ENVELOPE[c]) for i, (c, _, _) in enumerate(logged) if c in ENVELOPE]
    if any(logged[i][2] != 1.0 for i, _ in envelope):
        raise AircraftError("the envelope is checked on unscaled columns")  # the adapter's units
    # Segments: cut where the turn sign changes, where the target starts or stops changing,
    # and at the progress chunks; inputs that hold are not written again.
    nz_changes, turn_changes = _changes(nz_target), _changes(turn)
    chunk = max(1, n // PROGRESS_STEPS)
    cuts = np.union1d(
        np.flatnonzero(_changes(nz_changes) | turn_changes),
        np.arange(0, n + 1, chunk),
    ).tolist()
    cuts = sorted(set(cuts) | {n})
    # The reads go to a list (list.append is ~4x cheaper than array.append), turned into an
    # array per chunk (np.fromiter), where the envelope is checked.
    buf: list[float] = []
    run, append = ac.fdm.run, buf.append
    blocks: list[np.ndarray] = []
    done = 0  # steps logged in blocks
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if turn_changes[a]:
            set_turn(turn_list[a])
        inputs: list[list[float]] = []
        setters = []
        if nz_changes[a]:
            inputs.append(nz_list[a:b])
            setters.append(set_nz)
        elif a == 0:
            set_nz(nz_list[0])
        if normal is not None:
            inputs.append(normal[a:b])
            setters.append(set_normal)
        steps = _stepper(len(setters), m)
        rows = zip(*inputs, strict=True) if inputs else b - a
        if not steps(run, append, *setters, *getters, rows):
            # Left the envelope before JSBSim stopped? Then say that, as the Python loop would.
            part = np.fromiter(buf, dtype=float, count=len(buf) - len(buf) % m).reshape(-1, m)
            check_envelope(scenario.name, t[done:], {logged[i][0]: part[:, i] for i, _ in envelope})
            raise AircraftError("jsbsim stopped (run() returned false)")
        if b % chunk == 0 or b == n:  # a chunk done: its envelope, then progress
            block = np.fromiter(buf, dtype=float, count=len(buf)).reshape(-1, m)
            buf.clear()
            blocks.append(block)
            outside = [not (lo <= block[:, i].min() and block[:, i].max() <= hi) for i, (lo, hi) in envelope]
            if any(outside):
                check_envelope(scenario.name, t[done:b], {logged[i][0]: block[:, i] for i, _ in envelope})
            done = b
            if progress is not None and b < n:
                progress(b, n)
    log = np.concatenate(blocks).T.copy()  # one contiguous row per column
    flight = dict(zip((c for c, _, _ in logged), log, strict=True))
    for c, _, scale in logged:
        if scale != 1.0:
            flight[c] *= scale  # the adapter's unit table, as F16.read applies it
    flight["t_s"] = t
    flight["nz_target_g"] = nz_target
    if "nz_command_g" in columns:
        flight["nz_command_g"] = NzLaw(cfg, dt_s).nz_command_array_g(flight["stick_pitch_lbf"])
    return flight, trim_nz_pilot_g
