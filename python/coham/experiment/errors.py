"""The experiment's refusal, a leaf: the storage, the run checks and the CSV import all raise
it, and none of them has to import another for it."""

from __future__ import annotations

from coham.errors import CohamError


class ExperimentError(CohamError, ValueError):
    """A rating or record was refused; the message says which field and why.

    ``field`` names the field (``subject``, ``misc score``, ...) when there is one, so that a
    CSV import can name the column.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field
