"""The committed lock matches pyproject.toml, and the environment under test is the locked one."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
import tomllib
from packaging.requirements import Requirement
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from lock_drift import canonical, installed, public, read_lock  # noqa: E402

LOCK = read_lock(ROOT / "requirements.lock")


def _requirements() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in project.get("optional-dependencies", {}).values():
        reqs += extra
    return [Requirement(r) for r in reqs]


@pytest.mark.parametrize("req", _requirements(), ids=str)
def test_every_dependency_is_locked_within_its_range(req):
    name = canonical(req.name)
    assert name in LOCK, f"{req.name} is in pyproject.toml but not in requirements.lock: run `make lock`"
    assert req.specifier.contains(Version(LOCK[name]), prereleases=True), (
        f"requirements.lock pins {req.name}=={LOCK[name]}, outside pyproject.toml's {req.specifier}: run `make lock`")


def test_lock_pins_torch_without_a_build_label():
    # so the CPU build here and a CUDA build elsewhere both satisfy it
    assert "+" not in LOCK["torch"]


@pytest.mark.skipif(os.environ.get("TIANGOU_LATEST") == "1", reason="make test-latest runs newer releases on purpose")
def test_environment_is_the_locked_one():
    have = installed()
    wrong = {n: (v, have[n]) for n, v in LOCK.items() if n in have and public(have[n]) != v}
    assert not wrong, f"installed versions differ from requirements.lock (lock, installed): {wrong}; run `make setup`"
