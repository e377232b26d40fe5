"""Shared fixtures: the repository root (the bundled vehicles, strategies,
cycles and measured data) and the `emsc` command the package is compared with."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def emsc_bin() -> Path:
    """The CLI built from the same tree (EMSC_BIN, or `cargo build`'s debug binary)."""
    given = os.environ.get("EMSC_BIN")
    if given:
        return Path(given)
    subprocess.run(["cargo", "build", "--locked", "--bin", "emsc"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "emsc"


@pytest.fixture(autouse=True)
def _in_root(monkeypatch):
    # Paths as the README gives them: relative to the repository.
    monkeypatch.chdir(ROOT)
