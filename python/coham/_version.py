"""The installed package's version, a leaf (the package, the provenance records and the
reports read it without importing the whole package)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("coham")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0.0.0"
