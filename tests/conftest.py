"""Shared fixtures: paths of the repository's scenario files."""

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SCENARIO_DIR = REPO_ROOT / "scenarios"
CASE_FILES = sorted(p for p in SCENARIO_DIR.glob("*.toml") if p.name != "device.toml")


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    """The folder holding device.toml and the case files."""
    return SCENARIO_DIR


@pytest.fixture(scope="session")
def reference_device():
    """The reference device of scenarios/device.toml."""
    from bagwec.config.scenario import load_device

    return load_device(SCENARIO_DIR / "device.toml")


@pytest.fixture(params=[p.name for p in CASE_FILES])
def case_file(request) -> Path:
    """Each case file of scenarios/ in turn."""
    return SCENARIO_DIR / request.param
