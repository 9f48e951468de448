"""Counterbalanced schedules like the paper's (Table "Training and evaluation schedule").

Subject ``i`` gets the conditions rotated by ``i`` (a Latin-square rotation). The database stores the
conditions that exist as filters (``rm``, ``coham``); a schedule can name any: with two
conditions, odd subjects fly C12121 and even ones C21212 on the training days, and on the
evaluation day comparison R1 in the rotated order and R2 in the reverse order (C12, C21 or
C21, C12). The first day has one centrifuge round of the first condition (familiarisation).
Each day starts with Dome rounds (5 on the first day, 1 after), as in the paper.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from coham.experiment import scales
from coham.experiment.storage import ExperimentError


@dataclass(frozen=True)
class ScheduledRound:
    """One round: ``simulator`` is "dome" or "centrifuge"; ``comparison`` R1/R2 or None."""

    subject: str
    day: str
    simulator: str
    number: int
    condition: str
    comparison: str | None = None


def _codes(conds: list[str]) -> str:
    """The paper's notation C12121 when the conditions are rm/coham, else C[a,b,...]."""
    if all(c in scales.PAPER_LABEL for c in conds):
        return "C" + "".join(scales.PAPER_LABEL[c][1:] for c in conds)
    return "C[" + ",".join(conds) + "]"


def make_schedule(
    subjects: int | list[str] = 3,
    conditions: tuple[str, ...] = scales.PAPER_CONDITIONS,
    training_days: int = 2,
    training_rounds: int = 5,
    first_day_dome_rounds: int = 5,
    dome_rounds: int = 1,
) -> list[ScheduledRound]:
    """The whole schedule, day by day: N1 familiarisation, ``training_days`` training days,
    then the evaluation day with comparisons R1 and R2."""
    names = [f"S{i + 1}" for i in range(subjects)] if isinstance(subjects, int) else list(subjects)
    if not names:
        raise ExperimentError("subjects: expected at least one subject")
    if len(set(names)) != len(names):
        raise ExperimentError(f"subjects: names must be unique, got {names}")
    if len(conditions) < 2 or len(set(conditions)) != len(conditions):
        raise ExperimentError(
            f"conditions: expected at least two distinct conditions, got {list(conditions)}"
        )
    for c in conditions:
        if not re.fullmatch(r"[a-z][a-z0-9_]{0,31}", c):
            raise ExperimentError(f"conditions: expected lower-case names (e.g. rm, coham), got {c!r}")
    k = len(conditions)
    out: list[ScheduledRound] = []
    days = ["N1"] + [f"N{d + 2}" for d in range(training_days)] + [f"N{training_days + 2}"]
    for i, s in enumerate(names):
        order = [conditions[(i + j) % k] for j in range(k)]
        for d, day in enumerate(days):
            n_dome = first_day_dome_rounds if d == 0 else dome_rounds
            out += [ScheduledRound(s, day, "dome", r + 1, "dome") for r in range(n_dome)]
            if d == 0:
                conds, comps = [conditions[0]], [None]
            elif d < len(days) - 1:
                conds = [order[r % k] for r in range(training_rounds)]
                comps = [None] * training_rounds
            else:
                conds = order + order[::-1]
                comps = ["R1"] * k + ["R2"] * k
            out += [ScheduledRound(s, day, "centrifuge", r + 1, c, comps[r]) for r, c in enumerate(conds)]
    return out


def schedule_table(schedule: list[ScheduledRound]) -> dict[str, dict[str, str]]:
    """Day -> subject -> the paper's notation, e.g. ``D(x1) | C12121`` or ``D(x1) | C12,C21``."""
    table: dict[str, dict[str, str]] = {}
    for r in schedule:
        table.setdefault(r.day, {}).setdefault(r.subject, "")
    for day, subjects in table.items():
        for s in subjects:
            rounds = [r for r in schedule if r.day == day and r.subject == s]
            dome = sum(r.simulator == "dome" for r in rounds)
            cent = [r for r in rounds if r.simulator == "centrifuge"]
            if any(r.comparison for r in cent):
                text = ",".join(
                    _codes([r.condition for r in cent if r.comparison == comp]) for comp in scales.COMPARISONS
                )
            else:
                text = _codes([r.condition for r in cent])
            subjects[s] = f"D(x{dome}) | {text}"
    return table
