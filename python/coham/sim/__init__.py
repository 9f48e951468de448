"""Closed-loop simulation: scenario -> pilot -> F-16 flight control law -> JSBSim F-16 (flown
first: :func:`fly`) -> cueing (Rocket Man and COHAM on the same flight, each over the whole
log) -> centrifuge within its limits."""

from coham.sim.flight import fly
from coham.sim.loop import simulate
from coham.sim.scenario import Scenario, load_scenario

__all__ = ["Scenario", "fly", "load_scenario", "simulate"]
