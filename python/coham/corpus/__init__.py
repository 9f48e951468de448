"""The corpus of realistic logs (:mod:`coham.corpus.generate`) and the score of every filter over
it, or over a folder of your own logs (:mod:`coham.corpus.score`). ``docs/corpus.md``."""

from typing import TYPE_CHECKING

__all__ = ["BY_NAME", "CORPUS", "LogSpec", "Recorder", "generate", "make_log"]

if TYPE_CHECKING:
    from coham.corpus.generate import BY_NAME, CORPUS, LogSpec, Recorder, generate, make_log


def __getattr__(name: str):
    """The names of :mod:`coham.corpus.generate`, loaded on first use (the command line's
    start does not import pandas and scipy for them)."""
    if name not in __all__:
        raise AttributeError(f"module 'coham.corpus' has no attribute {name!r}")
    from coham.corpus import generate

    return getattr(generate, name)
