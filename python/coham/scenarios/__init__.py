"""Shipped scenarios (TOML). See :mod:`coham.sim.scenario` for the format."""
