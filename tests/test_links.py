"""Every relative link of the README, BENCHMARKS.md and docs/ leads somewhere: the file exists
and, for a link into a Markdown page, the heading it names is there (GitHub's anchors: lower
case, punctuation dropped, spaces as hyphens). The README is short and links the reference
pages, so a page moved or a heading renamed must not leave a dead link."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "BENCHMARKS.md", *sorted((ROOT / "docs").glob("*.md"))]


def _anchor(heading: str) -> str:
    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def test_every_relative_link_resolves():
    dead = []
    for page in PAGES:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if re.match(r"^[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                dead.append(f"{page.name}: {target} (no such file)")
            elif anchor and dest.suffix == ".md":
                heads = {_anchor(h) for h in re.findall(r"^#{1,6} (.*)$", dest.read_text(), re.M)}
                if anchor not in heads:
                    dead.append(f"{page.name}: {target} (no such heading)")
    assert not dead, "\n".join(dead)


def test_the_readme_is_short_and_links_every_reference_page():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) < 260
    for page in ("guide", "method", "simulation", "live", "testing", "configuration", "extending", "claims"):
        assert f"](docs/{page}.md)" in readme, page
