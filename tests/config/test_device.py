"""Device dataclasses: defaults, derived quantities, validation messages."""

import dataclasses
import math

import numpy as np
import pytest

from bagwec.config.device import (
    PTO,
    AirSystem,
    Bag,
    Case,
    Cylinder,
    Device,
    FieldValueError,
    FloatBody,
    Water,
)


def make_float(**overrides):
    kwargs = dict(cone_half_angle=math.radians(37.5), cone_height=0.75, pipe_length=0.32,
                  pipe_radius=0.02, cg_above_apex=0.25)
    kwargs.update(overrides)
    return FloatBody(**kwargs)


def make_device(**overrides):
    kwargs = dict(float_body=make_float(), cylinder=Cylinder(radius=0.10, height=0.1305))
    kwargs.update(overrides)
    return Device(**kwargs)


def test_reference_numbers_are_defaults():
    device = make_device()
    assert device.float_body.mass == 157.0
    assert device.cylinder.mass == 21.6
    assert (device.bag.n_tendons, device.bag.tendon_length) == (12, 0.58)
    assert device.bag.r_top == device.bag.r_bottom == 0.02
    assert device.air.tank_volume == 0.220
    assert device.water.rho_g == pytest.approx(9810.0, rel=1e-15)


def test_frozen_and_keyword_only():
    water = Water()
    with pytest.raises(dataclasses.FrozenInstanceError):
        water.rho = 1025.0
    with pytest.raises(TypeError):
        Water(1000.0)


def test_cone_geometry_against_closed_forms():
    body = make_float(cone_half_angle=math.pi / 4, cone_height=1.0)
    # 45 degree cone: R_w = d and V = pi d^3 / 3 exactly
    assert body.tan_alpha == pytest.approx(1.0, rel=1e-15)
    assert body.waterplane_radius(0.6) == pytest.approx(0.6, rel=1e-14)
    assert body.cone_volume(0.6) == pytest.approx(math.pi * 0.6**3 / 3, rel=1e-14)
    assert body.top_radius == pytest.approx(1.0, rel=1e-14)
    # the volume is the integral of the water-plane area over the draught
    d = np.linspace(0.0, 0.6, 2001)
    area = np.pi * body.waterplane_radius(d) ** 2
    integral = np.sum(0.5 * (area[1:] + area[:-1]) * np.diff(d))
    assert integral == pytest.approx(body.cone_volume(0.6), rel=1e-6)
    assert body.pipe_volume == pytest.approx(math.pi * 0.02**2 * 0.32, rel=1e-14)


def test_draught_outside_cone_rejected():
    body = make_float()
    with pytest.raises(ValueError, match=r"FloatBody\.draught = 0\.8"):
        body.cone_volume(0.8)
    with pytest.raises(ValueError, match=r"FloatBody\.draught = -0\.1"):
        body.waterplane_radius(-0.1)


def test_case_volumes_and_resistance():
    device = make_device()
    case = Case(name="M", bag_volume=0.011165, tanks_v1=1, tanks_v2=3, pto_tubes=9)
    assert case.v1_mean(device) == pytest.approx(0.011165 + 0.002 + 0.220, rel=1e-14)
    assert case.v2_mean(device) == pytest.approx(0.660, rel=1e-14)
    # paper: 73 kPa s/m3 with 9 tubes, 39 with 17 (quoted to 2 digits)
    assert case.pto_resistance(device) == pytest.approx(73e3, rel=0.01)
    case17 = dataclasses.replace(case, pto_tubes=17)
    assert case17.pto_resistance(device) == pytest.approx(39e3, rel=0.01)
    closed = Case(name="deflated", bag_volume=0.0, tanks_v1=0, tanks_v2=0, pto_tubes=0)
    assert closed.pto_resistance(device) == math.inf


@pytest.mark.parametrize(
    "factory, pattern",
    [
        (lambda: make_float(mass=-1.0), r"FloatBody\.mass = -1\.0: must be > 0 \[kg\]"),
        (lambda: Cylinder(mass=0, radius=0.1, height=0.1), r"Cylinder\.mass = 0\.0: must be > 0"),
        (lambda: make_float(cone_half_angle=math.pi / 2), r"FloatBody\.cone_half_angle = 1\.57"),
        (lambda: make_float(cone_height="tall"), r"FloatBody\.cone_height = 'tall'"),
        (lambda: make_float(pipe_radius=math.nan), r"FloatBody\.pipe_radius = nan: must be finite"),
        (lambda: Bag(r_top=0.02, r_bottom=0.7), r"Bag\.tendon_length = 0\.58: must be > "
                                                r"\|r_bottom - r_top\| = 0\.68"),
        (lambda: Bag(r_top=-0.01), r"Bag\.r_top = -0\.01: must be >= 0"),
        (lambda: Bag(n_elements=3), r"Bag\.n_elements = 3: must be >= 4"),
        (lambda: Bag(n_tendons=12.0), r"Bag\.n_tendons = 12\.0: must be an integer"),
        (lambda: Bag(n_tendons=True), r"Bag\.n_tendons = True: must be an integer"),
        (lambda: Water(gamma_air=1.0), r"Water\.gamma_air = 1\.0: must be > 1"),
        (lambda: AirSystem(tank_volume=0.0), r"AirSystem\.tank_volume = 0\.0"),
        (lambda: PTO(law="cubic"), r"PTO\.law = 'cubic': must be one of linear, quadratic"),
        (lambda: make_device(cylinder=Cylinder(radius=0.01, height=0.1)),
         r"Device\.cylinder\.radius = 0\.01: must be >= bag\.r_bottom = 0\.02"),
        (lambda: make_device(water=Water(depth=1.0)),
         r"Device\.float_body\.pipe_length \+ bag\.tendon_length \+ cylinder\.height = 1\.03"),
        (lambda: make_device(bag="big"), r"Device\.bag = 'big': must be a Bag"),
    ],
)
def test_bad_device_input_names_field_and_value(factory, pattern):
    with pytest.raises(FieldValueError, match=pattern):
        factory()


@pytest.mark.parametrize(
    "overrides, pattern",
    [
        (dict(bag_volume=-0.001), r"Case\.bag_volume = -0\.001: must be >= 0"),
        (dict(tanks_v1=0), r"Case\.tanks_v1 = 0: .*zero tanks where V1 needs air"),
        (dict(tanks_v2=0), r"Case\.tanks_v2 = 0: must be >= 1"),
        (dict(pto_tubes=0), r"Case\.pto_tubes = 0: must be in 1\.\.200"),
        (dict(pto_tubes=201), r"Case\.pto_tubes = 201: must be in 0\.\.200"),
        (dict(tanks_v1=True), r"Case\.tanks_v1 = True: must be an integer"),
        (dict(pto_tubes=9.0), r"Case\.pto_tubes = 9\.0: must be an integer"),
        (dict(branch="top"), r"Case\.branch = 'top': must be one of upper, middle, lower"),
        (dict(pressure_table=-5.0), r"Case\.pressure_table = -5\.0: must be > 0"),
        (dict(name=""), r"Case\.name = '': must be a non-empty string"),
    ],
)
def test_bad_case_input_names_field_and_value(overrides, pattern):
    kwargs = dict(name="M", bag_volume=0.011165, tanks_v1=1, tanks_v2=3, pto_tubes=9,
                  pressure_table=1.2301 * 9810.0, branch="middle")
    kwargs.update(overrides)
    with pytest.raises(ValueError, match=pattern):
        Case(**kwargs)


def test_deflated_case_allows_no_tanks_and_closed_pto():
    case = Case(name="deflated", bag_volume=0.0, tanks_v1=0, tanks_v2=0, pto_tubes=0)
    assert not case.inflated
    assert case.v1_mean(make_device()) == pytest.approx(0.002, rel=1e-14)
