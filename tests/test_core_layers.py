"""The Rust core's files depend downward only: no import cycle between its modules.

`tools/import_view.py` reads every `crate::...` path in crates/coham-core/src and orders the
modules into layers; a cycle would mean a block reaching up to what is built from it (a filter
reading the whole configuration, a leaf calling the batch runner).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("import_view", ROOT / "tools" / "import_view.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["import_view"] = module
    spec.loader.exec_module(module)
    return module


def test_the_core_has_no_import_cycle():
    tool = _tool()
    edges = tool.graph()
    assert tool.cycles(edges) == [], tool.cycles(edges)


def test_the_leaves_import_nothing_above_them():
    tool = _tool()
    edges = tool.graph()
    for leaf in ("error", "flags", "holly", "kinematics", "lookup", "timecheck"):
        assert edges[leaf] == set(), (leaf, edges[leaf])
    # The table and the ranges know only the error type; the schema only those three.
    assert edges["table"] == {"error"}
    assert edges["ranges"] == {"error"}
    assert edges["schema"] == {"error", "ranges", "table"}
    # A filter is built from its own section and a context, never from the whole config.
    assert "config" not in edges["filters"]
    assert "cue" not in edges["filters"] and "batch" not in edges["table"]


def test_the_tool_finds_a_cycle():
    tool = _tool()
    assert tool.cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
