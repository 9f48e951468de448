"""The canonical input columns of a log, declared once. A leaf: :mod:`coham.logs` reads logs
into these columns and :mod:`coham.config` checks a TOML file's ``[columns]`` table against
them, and neither has to import the other for it."""

from __future__ import annotations

from collections.abc import Iterable

from coham.errors import CohamError, InputError

INPUT_COLUMNS: tuple[str, ...] = ("t_s", "nz_g", "stick_pitch_lbf")


def check_names(columns: Iterable[str], where: str, error: type[CohamError] = InputError) -> None:
    """Refuse names that are not canonical columns (a mapping's keys), naming them."""
    unknown = [c for c in columns if c not in INPUT_COLUMNS]
    if unknown:
        raise error(
            f"{where}: unknown column(s) {', '.join(map(repr, unknown))}; expected one of "
            f"{', '.join(INPUT_COLUMNS)}"
        )
