"""The PyPI versions are the lock's (requirements/lock.txt): every pip install of the makefiles
goes through it, it satisfies pyproject.toml's ranges, and the environment running the tests
holds exactly its versions, so a figure that differs is never an unnoticed new release."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import re
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[2]


def _pydeps():
    spec = importlib.util.spec_from_file_location("pydeps", ROOT / "tools" / "pydeps.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


pydeps = _pydeps()


def test_installed_versions_are_the_lock():
    if os.environ.get("BACKSTEP_TEST_LATEST") == "1":
        pytest.skip("make test-latest installs the newest versions on purpose (out/test-latest/drift.txt)")
    have = {pydeps.normalise(d.metadata["Name"]): d.version for d in importlib.metadata.distributions()}
    drift = pydeps.drift_lines(have, pydeps.read_lock())
    assert not drift, ("this environment is not requirements/lock.txt's (figures measured with the lock may "
                       "differ here; `make python` installs the lock's versions):\n  " + "\n  ".join(drift))


def test_the_lock_satisfies_every_range_and_hold():
    pins = pydeps.read_lock()
    ranges = [r for group in pydeps.groups().values() for r in group]
    ranges += [line for line in (ROOT / "requirements" / "hold.txt").read_text().splitlines()
               if line.strip() and not line.startswith("#")]
    stale = []
    for text in ranges:
        req = Requirement(text)
        pin = pins.get(pydeps.normalise(req.name))
        if pin is None or not req.specifier.contains(pin, prereleases=True):
            stale.append(f"{text}: the lock has {pin}")
    assert not stale, "requirements/lock.txt is older than the ranges (run `make lock`):\n  " + "\n  ".join(stale)


def test_every_pip_install_of_the_makefiles_takes_the_lock():
    loose = []
    for mk in [ROOT / "Makefile", *sorted((ROOT / "mk").glob("*.mk"))]:
        for n, line in enumerate(mk.read_text().splitlines(), 1):
            if line.lstrip().startswith("#") or not re.search(r"\bpip(3)? install\b|\$\(PIP\) install", line):
                continue
            own_package = "--no-deps" in line  # the backstep package itself: nothing resolved
            if "$(PIP_LOCK)" not in line and "-c requirements/lock.txt" not in line and not own_package:
                loose.append(f"{mk.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not loose, "pip installs that bypass the lock:\n  " + "\n  ".join(loose)


def test_drift_names_each_package_that_moved():
    pins = {"numpy": "2.4.6", "mujoco": "4.0.1"}
    have = {"numpy": "2.4.6", "mujoco": "4.2.0", "extra-thing": "1.0", "pip": "23.2.1"}
    assert pydeps.drift_lines(have, pins) == ["extra-thing 1.0: not in the lock", "mujoco 4.2.0: the lock has 4.0.1"]
