"""The README and docs/*.md: every relative link and image resolves, every #anchor exists, the pages are linked.

Anchors follow GitHub's rule for headings (lowercase, punctuation dropped, spaces to ``-``, a repeated heading
gets ``-1``, ``-2``, ...). Links inside fenced code blocks and inline code are not links and are skipped.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_FENCE = re.compile(r"^\s*(```|~~~)")
_CODE_SPAN = re.compile(r"`[^`]*`")


def _prose_lines(text: str) -> list[str]:
    """The lines outside fenced code blocks."""
    lines, fenced = [], False
    for line in text.splitlines():
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            lines.append(line)
    return lines


def slug(heading: str) -> str:
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text only
    text = text.strip().lower().replace("`", "")
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """Every heading anchor of a markdown file."""
    seen: dict[str, int] = {}
    result = set()
    for line in _prose_lines(path.read_text()):
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        base = slug(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        result.add(base if n == 0 else f"{base}-{n}")
    return result


def links(path: Path) -> list[str]:
    """The targets of every link and image of a markdown file, outside code."""
    return [
        m.group(1) for line in _prose_lines(path.read_text()) for m in _LINK.finditer(_CODE_SPAN.sub("", line))
    ]


def broken_links(path: Path) -> list[str]:
    """Relative links of ``path`` whose file or #anchor does not exist, each with the reason."""
    broken = []
    for target in links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        file_part, _, anchor = target.partition("#")
        resolved = (path.parent / file_part).resolve() if file_part else path
        if not resolved.exists():
            broken.append(f"{target}: no file {resolved}")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{target}: no heading with anchor #{anchor} in {resolved.name}")
    return broken


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_and_image_resolves(page):
    assert broken_links(page) == []


def test_the_checker_finds_broken_links(tmp_path):
    (tmp_path / "other.md").write_text("# Other page\n\n## A section, with `code`\n")
    (tmp_path / "fig.png").write_bytes(b"")
    page = tmp_path / "page.md"
    page.write_text(
        "# Title\n\n[ok](other.md#a-section-with-code) ![ok](fig.png) [ok](#title) [ext](https://example.org/x)\n"
        "[gone](missing.md) ![gone](missing.png) [bad anchor](other.md#nope) [bad self](#nowhere)\n"
        "```\n[in code](not-a-link.md)\n```\n`[inline](not-a-link.md)`\n"
    )
    assert [b.split(":")[0] for b in broken_links(page)] == [
        "missing.md",
        "missing.png",
        "other.md#nope",
        "#nowhere",
    ]


def test_slugs_follow_github():
    assert slug("Deep agents (Stable-Baselines3)") == "deep-agents-stable-baselines3"
    assert slug("Status: targets at a glance") == "status-targets-at-a-glance"
    assert slug("Rendering, headless") == "rendering-headless"
    assert slug("Observation scale, v0 beside v1") == "observation-scale-v0-beside-v1"


def test_every_docs_page_is_in_the_readme_contents_and_links_back():
    readme = set(links(ROOT / "README.md"))
    for page in PAGES[1:]:
        assert f"docs/{page.name}" in readme, f"{page.name} is not linked from the README"
        assert "../README.md" in {t.partition("#")[0] for t in links(page)}, f"{page.name} has no link back"
        assert page.read_text().startswith("# "), f"{page.name} does not start with its title"
