"""Write docs/configuration.md from the core's schema: `python tools/gen_config_doc.py`."""

from __future__ import annotations

from pathlib import Path

from coham.config import config_reference
from coham.io import write_text

if __name__ == "__main__":
    path = Path(__file__).parents[1] / "docs" / "configuration.md"
    write_text(config_reference(), path)
    print(f"wrote {path}")
