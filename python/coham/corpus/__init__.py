"""The corpus of realistic logs (:mod:`coham.corpus.build`) and the score of every filter over
it, or over a folder of your own logs (:mod:`coham.corpus.score`). ``docs/corpus.md``."""

from typing import TYPE_CHECKING

__all__ = ["BY_NAME", "CORPUS", "LogSpec", "Recorder", "generate", "make_log"]

if TYPE_CHECKING:
    from coham.corpus.build import BY_NAME, CORPUS, LogSpec, Recorder, generate, make_log


def __getattr__(name: str):
    """The names of :mod:`coham.corpus.build`, loaded on first use (so that the command line's
    start does not import numpy and pandas for them)."""
    if name not in __all__:
        raise AttributeError(f"module 'coham.corpus' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module("coham.corpus.build"), name)
