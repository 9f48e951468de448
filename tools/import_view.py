"""The import view of the Rust core: which module uses which, and whether any arrow runs back up.

Reads every file under `crates/coham-core/src`, finds each `crate::...` path (in `use` lines and in
code, `use crate::{a, b::c}` groups included), resolves names the crate root re-exports
(`crate::CueConfig` is `config`'s) and draws one arrow per pair of top-level modules (the
filters' submodules count as `filters`, `lib.rs` is left out: it only declares and re-exports).
Then it orders the modules into layers (a module's layer is one above the highest it uses) and
lists every cycle: in a core whose files depend downward only there are none.

    python tools/import_view.py            # the layers, arrows and cycles
    python tools/import_view.py --check    # exit 1 if there is a cycle (tests/test_imports.py)
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "crates" / "coham-core" / "src"

_USE_GROUP = re.compile(r"crate::\{([^}]*)\}", re.S)
_PATH = re.compile(r"crate::([a-z_][a-z0-9_]*|[A-Z][A-Za-z0-9_]*)")
_REEXPORT = re.compile(r"pub use (\w+)::(?:\{([^}]*)\}|(\w+));")


def _module_of(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    return rel.parts[0]


def _strip_comments(text: str) -> str:
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def _reexports(lib: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for m in _REEXPORT.finditer(lib):
        names = m.group(2) or m.group(3) or ""
        for name in names.split(","):
            name = name.strip()
            if name:
                out[name] = m.group(1)
    return out


def graph() -> dict[str, set[str]]:
    """Module -> the set of modules it uses (top level, self-uses left out)."""
    lib = (SRC / "lib.rs").read_text()
    reexported = _reexports(lib)
    modules = {_module_of(p) for p in SRC.rglob("*.rs")} - {"lib"}
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for path in sorted(SRC.rglob("*.rs")):
        here = _module_of(path)
        if here == "lib":
            continue
        text = _strip_comments(path.read_text())
        targets: list[str] = []
        for group in _USE_GROUP.finditer(text):
            targets += [t.strip().split("::")[0] for t in group.group(1).split(",")]
        targets += [m.group(1) for m in _PATH.finditer(text)]
        for t in targets:
            target = reexported.get(t, t)
            if target in modules and target != here:
                edges[here].add(target)
            elif t and t[0].isupper() and t not in reexported and t not in {"Self"}:
                # A crate-root item defined in lib.rs itself (constants such as RAD_PER_DEG).
                continue
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def layers(edges: dict[str, set[str]]) -> dict[str, int]:
    """Each module's layer: 0 for a leaf, else one above the highest module it uses (modules in a
    cycle share the layer of the cycle)."""
    comp_of: dict[str, str] = {}
    for comp in cycles(edges):
        for m in comp:
            comp_of[m] = comp[0]
    layer: dict[str, int] = {}

    def depth(v: str, seen: frozenset[str]) -> int:
        if v in layer:
            return layer[v]
        below = [
            depth(w, seen | {v}) for w in edges[v] if w not in seen and comp_of.get(w, w) != comp_of.get(v, v)
        ]
        layer[v] = 1 + max(below) if below else 0
        return layer[v]

    for v in edges:
        depth(v, frozenset())
    return layer


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if any cycle")
    args = parser.parse_args()
    edges = graph()
    found = cycles(edges)
    lay = layers(edges)
    n_arrows = sum(len(v) for v in edges.values())
    if not args.check:
        for depth in range(max(lay.values()) + 1):
            for m in sorted(k for k, v in lay.items() if v == depth):
                uses = ", ".join(sorted(edges[m])) or "-"
                print(f"layer {depth:2d}  {m:13s} uses {uses}")
    inside = sum(1 for a, bs in edges.items() for b in bs if any(a in c and b in c for c in found))
    print(f"{len(edges)} modules, {n_arrows} arrows, {inside} of them inside a cycle")
    for c in found:
        print("cycle: " + " <-> ".join(c))
    return 1 if (args.check and found) else 0


if __name__ == "__main__":
    sys.exit(main())
