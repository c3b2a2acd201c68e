"""Shared fixtures of the Python tests (run by `make python-test`, part of `make test`)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "config" / "scenarios"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def scenarios() -> Path:
    return SCENARIOS


def find_cli() -> "Path | None":
    """The C++ CLI: $BACKSTEP_BUILD_DIR/src/backstep, else ./build/src/backstep, else `backstep` on PATH."""
    candidates = []
    if os.environ.get("BACKSTEP_BUILD_DIR"):
        candidates.append(Path(os.environ["BACKSTEP_BUILD_DIR"]) / "src" / "backstep")
    candidates.append(REPO / "build" / "src" / "backstep")
    on_path = shutil.which("backstep")
    if on_path:
        candidates.append(Path(on_path))
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    return None


@pytest.fixture(scope="session")
def cli() -> Path:
    path = find_cli()
    if path is None and os.environ.get("BACKSTEP_BUILD_DIR"):
        # Under `make python-test` the CLI is a prerequisite: its absence is a failure, not a skip.
        pytest.fail(f"the C++ CLI is not in BACKSTEP_BUILD_DIR={os.environ['BACKSTEP_BUILD_DIR']} (src/backstep)")
    if path is None:
        pytest.skip("the C++ CLI is not built: looked for $BACKSTEP_BUILD_DIR/src/backstep and build/src/backstep "
                    "(run `make build`, or set BACKSTEP_BUILD_DIR)")
    return path


def optional(module: str, extra: str):
    """Import an optional package (an extra of pyproject.toml) or skip the test, naming what to install.
    Under `make test` (BACKSTEP_TEST_STRICT=1, the make target installs them) a missing one fails instead."""
    if os.environ.get("BACKSTEP_TEST_STRICT") == "1":
        import importlib

        return importlib.import_module(module)
    return pytest.importorskip(module, reason=f"{module} is not installed (pip install 'backstep[{extra}]')")
