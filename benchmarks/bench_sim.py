"""Speed of the flight and of the closed loop on one canyon round (seed 1), at 120 Hz, measured in
the same run on the same trimmed model, best of ``--repeat`` (the cases interleaved):

- (a) bare JSBSim: the patched F-16 with the FBW override, trimmed, ``fdm.run()`` in a loop for
  as many steps as the round (no pilot, no law, no log);
- (b) ``fly(engine="jsbsim")``: pilot and Nz law inside JSBSim, the whole call (profile, model
  load, trim, flight, log);
- (b') the same, logging only the cueing's inputs (``columns=CUE_INPUTS``: what a sweep's
  flights keep; the envelope's two columns are read too);
- (c) ``fly(engine="python")``: the reference loop;
- (d) ``simulate()``: (b), then Rocket Man and COHAM cued over the log.

Floor: (b) at >= 0.8x the speed of (a). ``--alternatives`` also measures what the design chose
against (per step, on the same model): the log read by Python property reads vs JSBSim's CSV
``<output>``, the inputs written by Python vs looked up in a JSBSim ``<table>`` on the frame.
Run: ``make bench-sim``.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from datetime import date
from pathlib import Path

import jsbsim
import numpy as np
import pandas as pd
from coham.adapters.jsbsim_f16 import F16, PROPERTIES
from coham.aircraft import jsbsim_system
from coham.sim import fly, load_scenario, simulate
from coham.sim.flight import CUE_INPUTS, FLIGHT_COLUMNS, _stepper

FLOOR = 0.8
SEED = 1


def bare_s(sc, steps: int, dt_s: float) -> float:
    """(a): the trimmed F-16 stepped ``steps`` times, commands held."""
    ac = F16(dt_s)
    ac.trim(sc.airspeed_kt, sc.altitude_ft)
    ac.command(ac.trim_elevator_norm, 0.0, ac.trim_throttle_norm)
    run = ac.fdm.run
    t0 = time.perf_counter()
    for _ in range(steps):
        run()
    return time.perf_counter() - t0


def timed(f) -> float:
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def logged_properties() -> list[str]:
    """As many properties as the JSBSim engine reads per step (its log), all of the bare model:
    the aircraft's, the three commands and, for the pilot's two stick forces, p and q."""
    adapter = {f: p for f, p, _ in PROPERTIES}
    state = [adapter[c] for c in FLIGHT_COLUMNS if c in adapter]
    commands = [jsbsim_system.OUTPUTS[c] for c in ("throttle_norm", "elevator_norm", "aileron_norm")]
    return state + commands + [adapter["p_rad_s"], adapter["q_rad_s"]]


def alternatives(sc, steps: int, dt_s: float, repeat: int) -> None:
    """Per-step costs of the log and input paths, on the bare trimmed model."""
    props = logged_properties()

    def with_model(system_xml=None, output_xml=None):
        ac = F16(dt_s, system_xml=system_xml)
        if output_xml is not None:
            path = Path(ac._out.name) / "output.xml"
            path.write_text(output_xml)
            ac.fdm.set_output_directive(str(path))
        ac.trim(sc.airspeed_kt, sc.altitude_ft)
        ac.command(ac.trim_elevator_norm, 0.0, ac.trim_throttle_norm)
        return ac

    def reads():  # the JSBSim engine's own loop (generated straight-line reads)
        ac = with_model()
        getters = [ac.node(p).get_double_value for p in props]
        buf: list[float] = []
        steps_fn = _stepper(0, len(getters))
        t0 = time.perf_counter()
        steps_fn(ac.fdm.run, buf.append, *getters, steps)
        np.fromiter(buf, dtype=float, count=len(buf))
        return time.perf_counter() - t0

    def csv_output():
        with tempfile.TemporaryDirectory() as d:
            csv = Path(d) / "log.csv"
            rows = "".join(f"  <property>{p}</property>\n" for p in props)
            out = f'<output name="{csv}" type="CSV" rate="{1 / dt_s:g}">\n{rows}</output>\n'
            ac = with_model(output_xml=out)
            run = ac.fdm.run
            t0 = time.perf_counter()
            for _ in range(steps):
                run()
            pd.read_csv(csv)
            return time.perf_counter() - t0

    def input_writes():
        ac = with_model()
        nodes = [ac.node(p).set_double_value for p in ("fcs/throttle-cmd-norm",) * 3]
        values = np.full(steps, ac.trim_throttle_norm).tolist()
        a, b, c = nodes
        run = ac.fdm.run
        t0 = time.perf_counter()
        for x in values:
            a(x)
            b(x)
            c(x)
            run()
        return time.perf_counter() - t0

    def frame_table():
        # One input as a JSBSim table on a frame counter, over a round's rows (three inputs
        # would be three such tables); JSBSim searches the rows linearly from the first.
        rows = "\n".join(f"{k} {v!r}" for k, v in enumerate(np.linspace(0.0, 1.0, steps).tolist()))
        xml = (
            '<?xml version="1.0"?>\n<system name="table">\n'
            '  <property value="0">coham/frame</property>\n'
            '  <channel name="t">\n'
            '    <fcs_function name="coham/frame"><function><sum><p>coham/frame</p><v>1</v></sum>'
            "</function></fcs_function>\n"
            '    <fcs_function name="coham/target"><function><table><independentVar>coham/frame'
            f"</independentVar><tableData>\n{rows}\n</tableData></table></function></fcs_function>\n"
            "  </channel>\n</system>\n"
        )
        ac = with_model(system_xml=xml)
        run = ac.fdm.run
        t0 = time.perf_counter()
        for _ in range(steps):
            run()
        return time.perf_counter() - t0

    cases = {
        "bare": lambda: bare_s(sc, steps, dt_s),
        f"log: {len(props)} Python reads/step": reads,
        f"log: JSBSim CSV output of {len(props)} properties, read by pandas": csv_output,
        "inputs: 3 Python writes/step": input_writes,
        "inputs: 1 JSBSim table on the frame": frame_table,
    }
    best = {k: np.inf for k in cases}
    for _ in range(repeat):
        for k, f in cases.items():
            best[k] = min(best[k], f())
    base = best["bare"] / steps * 1e6
    print(f"\nalternatives ({steps:,} steps, best of {repeat}): us/step, and over bare")
    for k, v in best.items():
        us = v / steps * 1e6
        print(f"| {k} | {us:.2f} | {us - base:+.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenario", default="canyon")
    ap.add_argument("--alternatives", action="store_true", help="also time the log/input alternatives")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    dt_s = 1 / 120
    flight, _ = fly(sc, seed=SEED)  # warm: the derived model cache, imports
    steps, flown = len(flight), float(flight.t_s.iloc[-1])
    cases = {
        "(a) bare JSBSim fdm.run()": lambda: bare_s(sc, steps, dt_s),
        '(b) fly(engine="jsbsim")': lambda: timed(lambda: fly(sc, seed=SEED)),
        "(b') fly(columns=CUE_INPUTS), a sweep's flight": lambda: timed(
            lambda: fly(sc, seed=SEED, columns=CUE_INPUTS)
        ),
        '(c) fly(engine="python")': lambda: timed(lambda: fly(sc, seed=SEED, engine="python")),
        "(d) simulate() (fly + cue rm, coham)": lambda: timed(lambda: simulate(sc, seed=SEED)),
    }
    best = {k: np.inf for k in cases}
    for _ in range(args.repeat):
        for k, f in cases.items():
            best[k] = min(best[k], f())
    bare = best["(a) bare JSBSim fdm.run()"]
    for k, v in best.items():
        print(f"| {k} | {v:.3f} | {v / steps * 1e6:.2f} | {flown / v:.0f}x | {bare / v:.2f} |")
    print(
        f"({args.scenario} seed {SEED}, {flown:.0f} s flown, {steps:,} steps at 120 Hz: wall [s] best of "
        f"{args.repeat}, us/step, real-time factor, speed relative to (a))"
    )
    for case in ('(b) fly(engine="jsbsim")', "(b') fly(columns=CUE_INPUTS), a sweep's flight"):
        ratio = bare / best[case]
        verdict = "meets" if ratio >= FLOOR else "BELOW"
        print(f"{case.split()[0]}/(a) speed: {ratio:.2f} ({verdict} the {FLOOR}x floor)")
    if args.alternatives:
        alternatives(sc, steps, dt_s, args.repeat)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python "
        f"{platform.python_version()}, jsbsim {jsbsim.__version__}; date {date.today().isoformat()}"
    )


if __name__ == "__main__":
    main()
