"""Closed-loop simulation: scenario -> pilot -> F-16 flight control law -> JSBSim F-16 ->
cueing (Rocket Man and COHAM on the same flight) -> centrifuge within its limits."""

from coham.sim.loop import simulate
from coham.sim.scenario import Scenario, load_scenario

__all__ = ["Scenario", "load_scenario", "simulate"]
