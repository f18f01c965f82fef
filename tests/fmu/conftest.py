"""Shared FMUs of the tests of tests/fmu beyond test_export.py: case M with the strip
hydrodynamics (no BEM, 35 states; generated and compiled in ~10 s per FMI version at -O1)."""

import shutil

import pytest

from tests.conftest import scenario_path

#: A regular wave far too big for the device: the float is submerged after ~1.1 s.
LIMIT_WAVE = {"wave_amplitude": 0.6, "wave_period": 2.5, "ramp_time": 2.0}


@pytest.fixture(scope="session")
def strip_fmus(tmp_path_factory):
    """{2: path, 3: path}: the FMI 2.0 and 3.0 FMUs of case M, strip hydrodynamics."""
    pytest.importorskip("fmpy")
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import export_case

    case = assemble(scenario_path("M"), hydro="strip")
    folder = tmp_path_factory.mktemp("strip_fmus")
    return {v: str(export_case(case, folder / f"case_M_strip_fmi{v}.fmu", fmi_version=v,
                               optimisation="-O1").path) for v in (2, 3)}
