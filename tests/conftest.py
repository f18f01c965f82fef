"""Paths and shared fixtures of the test suite (pytest's rootdir conftest).

The test tree mirrors the package: ``tests/<subpackage>/test_<module>.py`` tests
``bagwec.<subpackage>.<module>``; every folder is a package, so test modules import the
paths and helpers below as ``from tests.conftest import DATA, reference_database``.

Tiers (markers registered in pyproject.toml, targets in the Makefile):

- unit, ``make test-unit``: ``-m "not slow and not integration"``, under a minute;
- default, ``make test-fast``: ``-m "not slow"``, unit plus ``integration`` (an FMU build,
  a BEM solve, a scenario or script run end to end, or more than about 2 s of simulation);
- slow, ``make test-slow``: ``-m slow``, more than about 20 s each.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from bagwec.hydro.bem import reference_dir

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"  # test-only data: float_alone.nc
SCENARIOS = REPO / "scenarios"
REFERENCE_DIR = reference_dir()  # the committed BEM databases hydro_<case>.nc (package data)
CASE_FILES = sorted(p for p in SCENARIOS.glob("*.toml") if p.name != "device.toml")
#: Cases with a committed reference BEM database.
REFERENCE_CASES = ("U", "M", "L", "M1", "M2", "M3", "deflated")


def scenario_path(case: str) -> Path:
    """Scenario file of a reference case: ``case_<case>.toml``, or ``deflated.toml``."""
    return SCENARIOS / ("deflated.toml" if case == "deflated" else f"case_{case}.toml")


def load_case(case: str):
    """The `bagwec.config.scenario.Scenario` of a reference case."""
    from bagwec.config.scenario import load_scenario

    return load_scenario(scenario_path(case))


def solve_equilibrium(case: str):
    """The mean static equilibrium of a reference case (`bagwec.statics.trajectory.solve_case`)."""
    from bagwec.statics.trajectory import solve_case

    scenario = load_case(case)
    return solve_case(scenario.device, scenario.case)


def reference_path(case: str) -> Path:
    """Path of the committed BEM database of a case; fails the test if it is missing."""
    path = REFERENCE_DIR / f"hydro_{case}.nc"
    if not path.exists():
        pytest.fail(f"no committed BEM database {path.name} "
                    "(regenerate with scripts/make_reference_databases.py)")
    return path


def reference_database(case: str, convention: str = "paper"):
    """The committed BEM database of a case, loaded (`bagwec.hydro.bem.load_database`)."""
    from bagwec.hydro.bem import load_database

    return load_database(reference_path(case), convention=convention)


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    """The folder holding device.toml and the case files."""
    return SCENARIOS


@pytest.fixture(scope="session")
def reference_device():
    """The reference device of scenarios/device.toml."""
    from bagwec.config.scenario import load_device

    return load_device(SCENARIOS / "device.toml")


@pytest.fixture(params=[p.name for p in CASE_FILES])
def case_file(request) -> Path:
    """Each case file of scenarios/ in turn."""
    return SCENARIOS / request.param
