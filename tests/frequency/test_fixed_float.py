"""The fixed-float configuration of the linear model (bagwec.frequency.fixed_float).

Independent checks: the clamped model's static heave stiffness of the cylinder against a
central finite difference of the NONLINEAR statics (cylinder moved by +-dz through the
line, air mass fixed, isentropic, re-solved: `bagwec.statics.fixed_float.cylinder_line_force`),
with the PTO open (V1 + V2 one chamber) and closed (V1 alone); and the natural period of an
undamped reduced case against 2 pi sqrt((m + A_cc) / k), exact when the bag modes carry no
mass (their dofs condense statically) and the PTO is closed, with k from that same finite
difference. Then one small BEM (coarse mesh, a few frequencies) for the real case.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bagwec.frequency import fixed_float as ff
from bagwec.frequency.linear import HydroCoefficients, clamp_float, linear_model
from bagwec.statics import fixed_float as sff
from tests.conftest import load_case


@pytest.fixture(scope="module")
def device():
    return load_case("M").device


@pytest.fixture(scope="module")
def deflation(device):
    return sff.fixed_float_trajectory(device, 1.0, n_points=8)


def fd_stiffness(state, v_rest, dz=2e-5):
    """dF/dz by central differences at dz and dz/2, Richardson-extrapolated (O(dz^4))."""
    def central(h):
        return (sff.cylinder_line_force(state, h, v_rest)
                - sff.cylinder_line_force(state, -h, v_rest)) / (2 * h)

    return (4 * central(dz / 2) - central(dz)) / 3


def test_clamp_float_removes_the_float_row_and_column(device, deflation):
    s = deflation.states[3]
    case = ff.fixed_float_case(device, s.bag_volume)
    free = linear_model(dataclasses.replace(s.equilibrium, case=case), case)
    model = clamp_float(free)
    assert model.float_fixed and not free.float_fixed
    assert model.mode_names == free.mode_names[1:]
    assert np.array_equal(model.stiffness, free.stiffness[1:, 1:])
    assert np.array_equal(model.constraints, free.constraints[:, 1:])
    assert model.mass[0, 0] == device.cylinder.mass and np.trace(model.mass) == \
        device.cylinder.mass
    assert clamp_float(model) is model
    with pytest.raises(ValueError, match="float_fixed = False"):
        ff.static_cylinder_stiffness(free)


@pytest.mark.parametrize("pto_open", [True, False])
def test_static_stiffness_matches_nonlinear_statics(device, deflation, pto_open):
    """Measured: at most 9e-9 relative over the deflation (6e-11 above 0.5 L); bound 5e-8."""
    air = device.air
    for s in deflation.states:
        model = ff.fixed_float_model(s, "1+3", 9)
        v_rest = air.pipe_air_volume + air.v1_tank + (3 * air.tank_volume if pto_open else 0)
        k_fd = fd_stiffness(s, v_rest)
        k_lin = ff.static_cylinder_stiffness(model, pto_open=pto_open)
        assert k_lin > 0
        assert k_lin == pytest.approx(k_fd, rel=5e-8)


def test_undamped_reduced_case_period_is_exact(device, deflation):
    """B = 0, A only on the cylinder (a constant a), PTO closed: T = 2 pi sqrt((m + a) / k)."""
    air = device.air
    for s in deflation.states[1:-1]:
        model = ff.fixed_float_model(s, "1+3", 9)
        n = len(model.mode_names)
        a_cc = 3.6
        w = np.linspace(0.5, 40.0, 30)
        a = np.zeros((w.size, n, n))
        a[:, 0, 0] = a_cc
        coeffs = HydroCoefficients(omega=w, added_mass=a, damping=np.zeros_like(a),
                                   excitation=np.zeros((w.size, n), dtype=complex),
                                   mode_names=list(model.mode_names))
        k = fd_stiffness(s, air.pipe_air_volume + air.v1_tank)
        expected = 2 * math.pi * math.sqrt((device.cylinder.mass + a_cc) / k)
        period, peak = ff.natural_period(model, coeffs, conductance=0.0)
        assert period == pytest.approx(expected, rel=1e-6)
        assert peak > 1e3 / k  # a pole: far above the static compliance


def test_auto_band_holds_the_undamped_periods(device, deflation):
    """The exact undamped periods with the PTO closed and open (disc added mass) lie inside
    the band `auto_band` gives, with room on both sides."""
    air = device.air
    disc = 8.0 / 3.0 * device.water.rho * device.cylinder.radius**3
    m = device.cylinder.mass
    for s in deflation.states:
        band = ff.auto_band(ff.fixed_float_model(s))
        assert band.size == ff.AUTO_BAND_OMEGAS and np.all(np.diff(band) > 0)
        for v_rest in (air.pipe_air_volume + air.v1_tank,
                       air.pipe_air_volume + air.v1_tank + 3 * air.tank_volume):
            w = math.sqrt(fd_stiffness(s, v_rest) / (m + disc))
            assert 1.2 * band[0] < w < band[-1] / 1.2


def test_an_unstable_point_has_no_band(device, deflation):
    """A negative static stiffness (here the model's K made softer by hand) is refused with
    the volume named, not passed to sqrt."""
    model = ff.fixed_float_model(deflation.states[2])
    soft = dataclasses.replace(model, stiffness=model.stiffness - 1e5 * np.eye(
        len(model.mode_names)))
    assert ff.static_cylinder_stiffness(soft, pto_open=False) < 0
    with pytest.raises(RuntimeError, match="static stiffness is not positive"):
        ff.auto_band(soft)


def test_peak_at_the_band_edge_is_an_error(device, deflation):
    s = deflation.states[2]
    model = ff.fixed_float_model(s)
    n = len(model.mode_names)
    w = np.linspace(20.0, 40.0, 5)  # well above the natural frequency
    a = np.zeros((w.size, n, n))
    coeffs = HydroCoefficients(omega=w, added_mass=a, damping=a.copy(),
                               excitation=np.zeros((w.size, n), dtype=complex),
                               mode_names=list(model.mode_names))
    with pytest.raises(RuntimeError, match="widen the BEM frequencies"):
        ff.natural_period(model, coeffs)


@pytest.mark.parametrize("periods, expected", [
    ([1.0, 1.2, 1.5, 1.3, 0.8], True), ([1.0, 1.2, 1.5], False), ([1.5, 1.2, 1.0], False),
    ([1.0, 1.3, 1.2, 1.4, 0.9], False),
])
def test_rises_then_falls(periods, expected):
    assert ff.rises_then_falls(periods) is expected


def test_bad_air_system(device):
    with pytest.raises(ValueError, match="tanks = '1-3'"):
        ff.fixed_float_case(device, 1e-2, "1-3", 9)
    with pytest.raises(ValueError, match="pto_tubes = 0"):
        ff.fixed_float_case(device, 1e-2, "1+3", 0)


@pytest.mark.integration
def test_small_bem_point(device, deflation, tmp_path):
    """One coarse BEM of a fixed-float shape (6 frequencies around the peak). The float is
    fixed: its heave is not a coordinate, the cylinder's added mass is of the order of a
    disc's of its radius (measured 1.40 times), and the natural period lies between the
    undamped estimates 2 pi sqrt((m + A_cc) / k) with the PTO closed and open (the 9 tubes
    are in between; measured 1.029 < 1.219 < 1.357 s at 19.2 L); the peak amplifies the
    static compliance (measured 2.8 times)."""
    s = deflation.states[3]  # about 19 L
    model = ff.fixed_float_model(s)
    omegas = np.array([3.5, 4.25, 5.0, 5.75, 6.5, 7.25])
    ds = ff.fixed_float_database(s, omegas=omegas, cache_dir=tmp_path)
    from bagwec.frequency.linear import hydro_coefficients

    coeffs = hydro_coefficients(ds, model.mode_names, equilibrium=s.equilibrium)
    period, peak = ff.natural_period(model, coeffs)
    a_cc = float(coeffs.at([2 * math.pi / period])[0][0, 0, 0])
    m = device.cylinder.mass
    t_closed = 2 * math.pi * math.sqrt((m + a_cc) / ff.static_cylinder_stiffness(
        model, pto_open=False))
    t_open = 2 * math.pi * math.sqrt((m + a_cc) / ff.static_cylinder_stiffness(model))
    # a thin disc of the same radius in unbounded fluid: 8/3 rho a^3 (the thickness adds)
    disc = 8.0 / 3.0 * device.water.rho * device.cylinder.radius**3
    assert 1.0 < a_cc / disc < 2.0
    assert t_closed < period < t_open
    assert peak * ff.static_cylinder_stiffness(model) > 2.0


@pytest.mark.slow
def test_auto_band_falls_back_to_the_fixed_band(device, tmp_path, monkeypatch):
    """A peak at the edge of an auto band (here a band three times too low: the response
    still rising at its top) is recomputed on the fixed band, not returned: three points,
    coarse BEM (about a minute). (A band three times too HIGH finds the peak of a higher
    mode of the bag and cylinder at 2.5 L: the band must hold the fundamental.)"""
    real = ff.auto_band
    monkeypatch.setattr(ff, "auto_band", lambda model: real(model) / 3.0)
    ds = ff.natural_period_curve(device, n_points=3, cache_dir=tmp_path,
                                 deflated_reference=False)
    assert list(ds["bem_n_omegas"].values) == [ff.DEFAULT_OMEGAS.size] * 3
    assert ds.attrs["band"] == "auto" and ds.attrs["rises_then_falls"] == 1
    # the fixed band's periods at these volumes (README: 1.0410, 1.1173, 0.3649 s)
    assert ds["natural_period"].values == pytest.approx([1.0410, 1.1173, 0.3649], abs=2e-4)
