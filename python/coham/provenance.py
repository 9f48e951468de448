"""How a run was made, stored with it: filter, platform, the full resolved config, the input file
and its content hash, sample rate, coham version and git revision, command line, UTC time; for
``coham cue`` also how the log was read (``input_options``: columns, units, time format, nz
units, CSV dialect, resampling, gaps, prefilter; :func:`coham.logs.prepare_log`).

In Parquet files it is key-value metadata under the key ``coham`` (a JSON object); beside a CSV
file it is a JSON sidecar ``OUT.csv.json``. :func:`coham.io.write_table` writes it,
:func:`coham.io.read_run` reads it back.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import subprocess
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any

#: Metadata key in Parquet files.
KEY = "coham"


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a file's content."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@lru_cache(maxsize=1)
def git_revision() -> str | None:
    """The git revision of the source tree coham runs from, if it is a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=2, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    rev = out.stdout.strip()
    return rev if out.returncode == 0 and len(rev) == 40 else None


def make(
    filter: str,
    platform: str | None,
    config: dict[str, Any] | None,
    input_path: str | Path | None = None,
    sample_rate_hz: float | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """The provenance record of a run (see the module docs); ``extra`` keys are added as given."""
    from coham._version import __version__

    meta: dict[str, Any] = {
        "filter": filter,
        "platform": {"name": platform, **((config or {}).get("platform") or {})},
        "config": config,
        "input": None,
        "sample_rate_hz": sample_rate_hz,
        "version": __version__,
        "git_revision": git_revision(),
        "command": " ".join(sys.argv),
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
    if input_path is not None:
        p = Path(input_path)
        meta["input"] = {"path": str(p), "sha256": sha256_file(p) if p.is_file() else None}
    meta.update(extra)
    return meta


def dumps(meta: dict[str, Any]) -> str:
    """Strict JSON (``inf`` and ``NaN`` written as strings, so any JSON reader takes it)."""

    def fix(x: Any) -> Any:
        if isinstance(x, float) and not (x == x and abs(x) != float("inf")):
            return str(x)
        if isinstance(x, dict):
            return {k: fix(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [fix(v) for v in x]
        return x

    return json.dumps(fix(meta), indent=1, allow_nan=False)


def loads(text: str | bytes) -> dict[str, Any]:
    """Inverse of :func:`dumps` (``"inf"`` strings stay strings; configs re-read them as floats)."""
    return json.loads(text)


def label(meta: dict[str, Any] | None, path: str | Path | None = None) -> str:
    """A short label for tables and legends: the filter, else the file's stem."""
    if meta and meta.get("filter"):
        return str(meta["filter"])
    return Path(path).stem if path is not None else "run"
