"""One assembly of a case (`bagwec.workflow.case`): stages once, origins, errors, and the
validation reference forced by the time-domain runs' own excitation."""

import math

import numpy as np
import pytest

from bagwec.workflow.case import CaseAssembly, assemble
from tests.conftest import REPO

CASE_M = REPO / "scenarios" / "case_M.toml"


@pytest.fixture(scope="module")
def case_m():
    return assemble(CASE_M)


def test_stages_are_computed_once_and_the_case_is_frozen(case_m):
    import dataclasses

    eq = case_m.equilibrium
    assert case_m.equilibrium is eq  # cached, not recomputed
    assert case_m.linear is case_m.linear and case_m.nonlinear is case_m.nonlinear
    with pytest.raises(dataclasses.FrozenInstanceError):
        case_m.hydro = "strip"


def test_the_shipped_reference_database_is_found_by_hash(case_m):
    record = case_m.database
    assert record.origin in ("reference", "cache")
    assert record.content_hash and record.content_hash[:12] in record.description
    assert record.dataset.attrs["content_hash"] == record.content_hash


def test_model_carries_its_own_excitation_table(case_m):
    """The table of the nonlinear model is the database's X mapped by [T | w_1]."""
    model = case_m.nonlinear
    x_basis = case_m.linear.coefficients.excitation  # (n_db, 2N)
    assert np.allclose(model.excitation.force, model.excitation_vector(x_basis), rtol=1e-12,
                       atol=1e-12 * np.abs(model.excitation.force).max())


def test_validation_reference_uses_the_time_domain_interpolation(case_m):
    """At frequencies between the database points (a JONSWAP realisation's), the linear
    reference is forced by the same X as the time-domain runs and the FMU: linear in the real
    and imaginary parts. The cubic spline of the frequency model differs there by up to
    ~1e-3 of |X|, which biased the graded power by +0.1 % (fails on the code before the fix,
    where the reference took the spline)."""
    from bagwec.validation.analysis import linear_transfer

    model = case_m.nonlinear
    omega_db = case_m.linear.coefficients.omega
    mid = 0.5 * (omega_db[10:30] + omega_db[11:31])
    transfer = linear_transfer(case_m.linear, mid)
    used = model.excitation_vector(transfer.excitation)
    table = model.excitation.at(mid)
    scale = np.abs(table).max(axis=0)
    assert np.all(np.abs(used - table) <= 1e-12 * scale)
    spline = model.excitation_vector(case_m.linear.coefficients.at(mid)[2])
    assert np.max(np.abs(spline - table)[:, 0] / scale[0]) > 1e-5  # the check can tell


def test_bad_inputs_name_the_field(tmp_path):
    with pytest.raises(ValueError, match="hydro = 'wamit'"):
        assemble(CASE_M, hydro="wamit")
    with pytest.raises(ValueError, match="no such file"):
        assemble(CASE_M, database=tmp_path / "missing.nc")
    with pytest.raises(ValueError, match="max_rel_error"):
        assemble(CASE_M, max_rel_error=0.0)
    with pytest.raises(ValueError, match="must be a bagwec.config.scenario.Scenario"):
        CaseAssembly(scenario=str(CASE_M))


def test_strip_case_has_no_database_but_a_model():
    case = assemble(CASE_M, hydro="strip")
    assert case.database is None and case.linear is None and case.radiation_fit is None
    model = case.nonlinear
    assert model.excitation is not None and model.n_r == 0
    omega = 2 * math.pi / 1.4
    assert abs(model.excitation.at([omega])[0, 0]) > 0


def test_deflated_case_refuses_a_nonlinear_model():
    case = assemble(REPO / "scenarios" / "deflated.toml")
    with pytest.raises(ValueError, match="deflated bag"):
        case.nonlinear
