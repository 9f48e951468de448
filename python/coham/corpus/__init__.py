"""The corpus of realistic logs (:mod:`coham.corpus.generate`) and the score of every filter over
it, or over a folder of your own logs (:mod:`coham.corpus.score`). ``docs/corpus.md``."""

from coham.corpus.generate import BY_NAME, CORPUS, LogSpec, Recorder, generate, make_log

__all__ = ["BY_NAME", "CORPUS", "LogSpec", "Recorder", "generate", "make_log"]
