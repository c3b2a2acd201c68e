"""`make help` lists every target of the makefiles, one line each (issue 32):
every target named in a .PHONY line of Makefile or mk/*.mk, and every one a
file's header documents as `#   make TARGET  description`, with that
description, so the list is the makefiles' own and cannot go stale."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MAKEFILES = [REPO / "Makefile", *sorted((REPO / "mk").glob("*.mk"))]

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="no make on this machine")


def _logical_lines(path: Path):
    """The file's lines with backslash continuations joined."""
    return re.sub(r"\\\n", " ", path.read_text(encoding="utf-8")).splitlines()


def _phony_targets():
    targets = []
    for path in MAKEFILES:
        for line in _logical_lines(path):
            m = re.match(r"^\.PHONY\s*:(.*)$", line)
            if m:
                targets += [(t, path.relative_to(REPO).as_posix()) for t in m.group(1).split()]
    return targets


def _header_targets():
    """(target, first line of its description) of every `#   make TARGET  ...` header line."""
    found = []
    for path in MAKEFILES:
        for line in path.read_text(encoding="utf-8").splitlines():
            if not line.startswith("#"):
                break
            m = re.match(r"^#   make ([A-Za-z0-9_.-]+)\s+(.*)$", line)
            if m:
                found.append((m.group(1), m.group(2).strip()))
    return found


@pytest.fixture(scope="module")
def help_lines():
    out = subprocess.run(["make", "-s", "--no-print-directory", "help"], cwd=REPO, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = {}
    for line in out.stdout.splitlines():
        m = re.match(r"^  make (\S+)\s+(.*)$", line)
        if m:
            assert m.group(1) not in lines, f"`make help` lists {m.group(1)} twice"
            lines[m.group(1)] = m.group(2)
    return lines


def test_the_makefiles_are_found():
    names = {p.relative_to(REPO).as_posix() for p in MAKEFILES}
    assert {"Makefile", "mk/help.mk", "mk/python.mk", "mk/reliability.mk"} <= names, names
    assert len(_phony_targets()) > 30


def test_every_phony_target_has_one_line(help_lines):
    missing = sorted({f"{t} ({f})" for t, f in _phony_targets() if t not in help_lines})
    assert not missing, "`make help` does not list: " + ", ".join(missing)
    empty = sorted(t for t, d in help_lines.items() if not d.strip() or d == "(no description)")
    assert not empty, "`make help` has no description for: " + ", ".join(empty)


def test_documented_targets_carry_their_header_line(help_lines):
    for target, first_line in _header_targets():
        assert target in help_lines, f"`make help` does not list {target}"
        assert help_lines[target].startswith(first_line), (target, help_lines[target], first_line)


def test_help_runs_nothing_else():
    out = subprocess.run(["make", "-n", "--no-print-directory", "help"], cwd=REPO, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    commands = [line for line in out.stdout.splitlines() if line.strip()]
    assert len(commands) == 1 and commands[0].startswith("awk "), commands
