"""coham: motion cueing for centrifuge-based flight simulators.

Rocket Man and COHAM cueing (Mkhoyan et al., "Mitigating Coriolis Effects in Centrifuge
Simulators Through Allowing Small, Unperceived G-Vector Misalignments") on a real-time Rust core.
"""

from typing import TYPE_CHECKING

from coham._version import __version__ as __version__

# The package's names are loaded on first use (PEP 562): `import coham` and the command line's
# start stay fast (numpy, pandas and scipy load only when a name that needs them is used).
_LAZY = {
    "filters": ("coham.filters", None),
    "CueConfig": ("coham.config", "CueConfig"),
    "default_config": ("coham.config", "default_config"),
    "load_config": ("coham.config", "load_config"),
    "OUTPUT_COLUMNS": ("coham.cueing", "OUTPUT_COLUMNS"),
    "Batch": ("coham.cueing", "Batch"),
    "Cueing": ("coham.cueing", "Cueing"),
    "cue": ("coham.cueing", "cue"),
    "cue_batch": ("coham.cueing", "cue_batch"),
    "decode_flags": ("coham.cueing", "decode_flags"),
    "output_columns": ("coham.cueing", "output_columns"),
    "CohamError": ("coham.errors", "CohamError"),
    "ConfigError": ("coham.errors", "ConfigError"),
    "InputError": ("coham.errors", "InputError"),
    "InputWarning": ("coham.errors", "InputWarning"),
    "compare": ("coham.metrics", "compare"),
    "summarize": ("coham.metrics", "summarize"),
    "summarize_runs": ("coham.metrics", "summarize_runs"),
}

if TYPE_CHECKING:  # for type checkers and readers: what the lazy names are
    from coham import filters as filters
    from coham.config import CueConfig, default_config, load_config
    from coham.cueing import OUTPUT_COLUMNS, Batch, Cueing, cue, cue_batch, decode_flags, output_columns
    from coham.errors import CohamError, ConfigError, InputError, InputWarning
    from coham.metrics import compare, summarize, summarize_runs


def __getattr__(name: str):
    """Load a package name on first use (see ``_LAZY``)."""
    import importlib

    if name not in _LAZY:
        raise AttributeError(f"module 'coham' has no attribute {name!r}")
    module, attr = _LAZY[name]
    value = importlib.import_module(module)
    if attr is not None:
        value = getattr(value, attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


def figures(run, out_dir, progress=None):
    """Write the paper's figures of a ``coham simulate`` run as PNG and SVG into ``out_dir``.

    See :mod:`coham.viz.figures`; matplotlib is imported on first use.
    """
    from coham.viz.figures import figures as _figures

    return _figures(run, out_dir, progress)


def report(run, output, title=None):
    """Write the self-contained interactive HTML report of a ``coham simulate`` run.

    See :mod:`coham.viz.html`; plotly is imported on first use.
    """
    from coham.viz.html import report as _report

    return _report(run, output, title)


__all__ = [
    "OUTPUT_COLUMNS",
    "Batch",
    "CohamError",
    "ConfigError",
    "CueConfig",
    "Cueing",
    "InputError",
    "InputWarning",
    "compare",
    "cue",
    "cue_batch",
    "decode_flags",
    "default_config",
    "figures",
    "filters",
    "load_config",
    "output_columns",
    "report",
    "summarize",
    "summarize_runs",
]
