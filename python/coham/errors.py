"""Exceptions. Each says what was expected, what was received, and where (column, row, field)."""

from __future__ import annotations

from collections.abc import Iterable


class CohamError(Exception):
    """Base class of coham's own errors."""


class ConfigError(CohamError, ValueError):
    """A configuration field is missing, unknown or out of range; the message names the field."""


class InputError(CohamError, ValueError):
    """An input log is unusable; the message names the column and row."""


class OutputError(CohamError, OSError):
    """A result could not be written; the message names the file and why (nothing earlier at
    that path is lost: results go to a temporary file first)."""


class InputWarning(UserWarning):
    """An input log is usable but may not mean what it seems (e.g. nz that could be m/s^2)."""


def did_you_mean(name: object, candidates: Iterable[str], n: int = 2) -> str:
    """``" (did you mean 'x'?)"`` naming the candidates closest to ``name`` (difflib's, compared
    ignoring case), or ``""`` when none is close: the hint every "unknown name" error adds."""
    import difflib

    cands = list(dict.fromkeys(candidates))
    folded = {c.casefold(): c for c in cands}
    near = difflib.get_close_matches(str(name).casefold(), list(folded), n=n, cutoff=0.6)
    if not near:
        return ""
    return f" (did you mean {' or '.join(repr(folded[c]) for c in near)}?)"
