"""Exceptions. Each says what was expected, what was received, and where (column, row, field)."""

from __future__ import annotations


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
