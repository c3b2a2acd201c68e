"""The repository's Markdown stands on its own: every relative link resolves to
a file inside the repository (and every #anchor to a heading of its page), and
nothing points at documents the repository does not hold."""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import unquote

import pytest

REPO = Path(__file__).resolve().parents[2]
SKIP_DIRS = {".git", "out", "node_modules", "__pycache__"}  # and every .venv* (make test-latest has one beside .venv)


def _markdown_files():
    for path in sorted(REPO.rglob("*.md")):
        parts = path.relative_to(REPO).parts
        if any(p in SKIP_DIRS or p.startswith(("build", ".venv")) for p in parts[:-1]):
            continue
        yield path


_FENCE = re.compile(r"^(```|~~~)")
_INLINE_CODE = re.compile(r"`[^`]*`")
_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_REF_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def _prose_lines(text: str):
    """(line number, line) outside fenced code blocks, inline code removed."""
    fenced = False
    for n, line in enumerate(text.splitlines(), 1):
        if _FENCE.match(line.strip()):
            fenced = not fenced
            continue
        if not fenced:
            yield n, _INLINE_CODE.sub("", line)


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]{1,2}(?=\S)|(?<=\S)[`*_]{1,2}", "", heading)  # emphasis and code marks
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)  # links keep their text
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


def _anchors(path: Path):
    seen = {}
    anchors = set()
    for _, line in _prose_lines(path.read_text(encoding="utf-8")):
        m = _HEADING.match(line)
        if m:
            slug = _slug(m.group(2))
            count = seen.get(slug, 0)
            anchors.add(slug if count == 0 else f"{slug}-{count}")
            seen[slug] = count + 1
    return anchors


def _links(path: Path):
    for n, line in _prose_lines(path.read_text(encoding="utf-8")):
        for m in _LINK.finditer(line):
            yield n, m.group(1)
        m = _REF_DEF.match(line)
        if m:
            yield n, m.group(1)


FILES = list(_markdown_files())


def test_the_markdown_files_are_found():
    names = {p.relative_to(REPO).as_posix() for p in FILES}
    assert {"README.md", "docs/theory.md", "config/README.md"} <= names, names


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.relative_to(REPO).as_posix())
def test_relative_links_resolve_inside_the_repository(path):
    problems = []
    for n, target in _links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto: ... (not followed: no network)
            continue
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / unquote(file_part)).resolve() if file_part else path
        if file_part:
            try:
                dest.relative_to(REPO)
            except ValueError:
                problems.append(f"line {n}: {target} leaves the repository")
                continue
            if not dest.exists():
                problems.append(f"line {n}: {target} does not exist")
                continue
        if anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            problems.append(f"line {n}: {target}: no heading with anchor #{anchor} in {dest.name}")
    assert not problems, f"{path.relative_to(REPO)}:\n" + "\n".join(problems)


# Documents the repository once pointed at but does not hold (spelt in pieces so
# that this file does not name them itself).
_OUTSIDE = re.compile(r"\.\./" + "shared" + r"\S*|\b(MATH|ARCHITECTURE|PERFORMANCE|STYLE)" + r"\.md\b")
_TEXT_SUFFIXES = {".md", ".hpp", ".cpp", ".h", ".py", ".pyi", ".yaml", ".yml", ".txt", ".cmake", ".mk",
                  ".sh", ".ipynb", ".rst", ".dox", ".html", ".toml", ".in"}


def _text_files():
    for path in sorted(REPO.rglob("*")):
        parts = path.relative_to(REPO).parts
        if any(p in SKIP_DIRS or p.startswith(("build", ".venv")) for p in parts[:-1]) or not path.is_file():
            continue
        if path.suffix in _TEXT_SUFFIXES or path.name in ("Makefile", "Doxyfile", "run"):
            yield path


TEXT_FILES = list(_text_files())


def test_the_text_files_are_found():
    names = {p.relative_to(REPO).as_posix() for p in TEXT_FILES}
    assert {"README.md", "include/backstep/types.hpp", "config/robot.yaml", "Makefile"} <= names


@pytest.mark.parametrize("path", TEXT_FILES, ids=lambda p: p.relative_to(REPO).as_posix())
def test_no_reference_to_documents_outside_the_repository(path):
    text = path.read_text(encoding="utf-8", errors="replace")
    outside = [f"line {n}: {m.group(0)}" for n, line in enumerate(text.splitlines(), 1)
               for m in _OUTSIDE.finditer(line)]
    assert not outside, (f"{path.relative_to(REPO)} names documents the repository does not hold "
                         f"(the theory is docs/theory.md):\n" + "\n".join(outside))
