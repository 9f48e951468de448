"""coham: motion cueing for centrifuge-based flight simulators.

Rocket Man and COHAM cueing (Mkhoyan et al., "Mitigating Coriolis Effects in Centrifuge
Simulators Through Allowing Small, Unperceived G-Vector Misalignments") on a real-time Rust core.
"""

from importlib.metadata import PackageNotFoundError, version

from coham.config import CueConfig, default_config, load_config
from coham.cueing import Cueing, cue, decode_flags
from coham.errors import CohamError, ConfigError, InputError
from coham.metrics import compare, summarize

try:
    __version__ = version("coham")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"

__all__ = [
    "CohamError",
    "ConfigError",
    "CueConfig",
    "Cueing",
    "InputError",
    "compare",
    "cue",
    "decode_flags",
    "default_config",
    "load_config",
    "summarize",
]
