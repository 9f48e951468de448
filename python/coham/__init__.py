"""coham: motion cueing for centrifuge-based flight simulators.

Rocket Man and COHAM cueing (Mkhoyan et al., "Mitigating Coriolis Effects in Centrifuge
Simulators Through Allowing Small, Unperceived G-Vector Misalignments") on a real-time Rust core.
"""

from coham import filters  # the filter registry, from the core
from coham._version import __version__ as __version__
from coham.config import CueConfig, default_config, load_config
from coham.cueing import OUTPUT_COLUMNS, Batch, Cueing, cue, cue_batch, decode_flags, output_columns
from coham.errors import CohamError, ConfigError, InputError, InputWarning
from coham.metrics import compare, summarize, summarize_runs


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
