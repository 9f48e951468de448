"""Adapters to flight-dynamics engines. One unit-conversion table per adapter, at the boundary."""
