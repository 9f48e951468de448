"""Experiment toolkit: the paper's rating scales (MISC, AWS, PBWS, ALAC, AMS, preference),
counterbalanced schedules, safe recording on SQLite, CSV import/export and the paper's tables.

Conditions are named by filter: ``rm`` (the paper's C1, Rocket Man) and ``coham`` (C2).
"""

from typing import TYPE_CHECKING

__all__ = ["Store", "compute_tables", "make_schedule"]
_WHERE = {"Store": "storage", "compute_tables": "tables", "make_schedule": "schedule"}

if TYPE_CHECKING:
    from coham.experiment.schedule import make_schedule
    from coham.experiment.storage import Store
    from coham.experiment.tables import compute_tables


def __getattr__(name: str):
    """The package's names, loaded on first use (the command line's start stays fast)."""
    if name not in _WHERE:
        raise AttributeError(f"module 'coham.experiment' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"coham.experiment.{_WHERE[name]}"), name)
