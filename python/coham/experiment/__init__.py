"""Experiment toolkit: the paper's rating scales (MISC, AWS, PBWS, ALAC, AMS, preference),
counterbalanced schedules, safe recording on SQLite, CSV import/export and the paper's tables.

Conditions are named by filter: ``rm`` (the paper's C1, Rocket Man) and ``coham`` (C2).
"""

from coham.experiment.schedule import make_schedule
from coham.experiment.storage import Store
from coham.experiment.tables import compute_tables

__all__ = ["Store", "compute_tables", "make_schedule"]
