"""Froude scaling of a device and case (`bagwec.config.scaling`) and its ``[scale]`` section."""

from __future__ import annotations

import math
import shutil

import pytest

from bagwec.config.scaling import (
    ScaleError,
    ScaleSpec,
    air_volume_ratio,
    parse_scale,
    scale_device_case,
)
from bagwec.config.scenario import ScenarioError, dump_device_toml, load_device, load_scenario
from tests.conftest import SCENARIOS

P_ATM = 101325.0


def _model():
    return load_scenario(SCENARIOS / "case_M.toml")


def test_eq6_is_the_papers_formula_in_fresh_water():
    # paper eq. 6 written out: V_model / V_prototype = (1/s^3)(P_atm s + P_p)/(P_atm + P_p)
    for s, p_proto in ((1.0, 5e3), (10.0, 1.2e5), (20.0, 2.4e5), (50.0, 6e5)):
        spec = ScaleSpec(factor=s, water="fresh")
        paper = (1 / s**3) * (P_ATM * s + p_proto) / (P_ATM + p_proto)
        assert 1 / air_volume_ratio(spec, P_ATM, p_proto, 1000.0) == pytest.approx(paper,
                                                                                   rel=1e-14)
    spec = ScaleSpec(factor=20.0, air_volumes="cube")
    assert air_volume_ratio(spec, P_ATM, 2.4e5, 1000.0) == 8000.0


@pytest.mark.parametrize("water", ["sea", "fresh"])
def test_air_stiffness_scales_like_pressure_over_volume(water):
    """The derivation of eq. 6: gamma p_abs / V_i of each chamber x r S^-2 exactly."""
    model = _model()
    s = 20.0
    spec = ScaleSpec(factor=s, water=water, p_prototype_m=24.6)
    device, case = scale_device_case(model.device, model.case, spec)
    r = device.water.rho / model.device.water.rho
    p_proto = 24.6 * device.water.rho * device.water.g
    p_model = p_proto / (r * s)  # the gauge pressure is Froude-scaled
    for chamber in ("v1_mean", "v2_mean"):
        k_model = 1.4 * (P_ATM + p_model) / getattr(model.case, chamber)(model.device)
        k_proto = 1.4 * (P_ATM + p_proto) / getattr(case, chamber)(device)
        assert k_proto / k_model == pytest.approx(r / s**2, rel=1e-12)
    # the bag itself is geometry: x S^3, the V1 tanks take what is left
    assert case.bag_volume == pytest.approx(model.case.bag_volume * s**3, rel=1e-15)
    assert 0 < device.air.v1_tank < device.air.tank_volume


def test_froude_scaling_of_every_property():
    model = _model()
    s = 25.0
    device, case = scale_device_case(model.device, model.case, ScaleSpec(factor=s, water="sea"))
    m, r = model.device, 1025.0 / 1000.0
    assert device.water.rho == 1025.0 and device.water.depth == pytest.approx(3.0 * s)
    assert (device.water.g, device.water.p_atm, device.water.gamma_air,
            device.water.rho_air_atm) == (m.water.g, m.water.p_atm, m.water.gamma_air,
                                          m.water.rho_air_atm)
    for name in ("cone_height", "pipe_length", "pipe_radius", "cg_above_apex"):
        assert getattr(device.float_body, name) == pytest.approx(
            getattr(m.float_body, name) * s, rel=1e-15)
    assert device.float_body.cone_half_angle == m.float_body.cone_half_angle
    for name in ("tendon_length", "r_top", "r_bottom"):
        assert getattr(device.bag, name) == pytest.approx(getattr(m.bag, name) * s, rel=1e-15)
    assert device.cylinder.radius == pytest.approx(m.cylinder.radius * s, rel=1e-15)
    assert device.float_body.mass == pytest.approx(157.0 * r * s**3, rel=1e-15)
    assert device.cylinder.mass == pytest.approx(21.6 * r * s**3, rel=1e-15)
    # R [Pa s/m3] ~ rho g^0.5 L^-1.5: 660 kPa s/m3 per tube x r S^-1.5
    assert device.pto.tube_resistance == pytest.approx(660e3 * r * s**-1.5, rel=1e-15)
    # the table's pressure: x S in metres of water (of each scale's own water)
    assert case.pressure_table / device.water.rho_g == pytest.approx(1.2301 * s, rel=1e-14)
    assert case.name == "M_S25" and case.tanks_v1 == 1 and case.pto_tubes == 9


def test_cube_rule_scales_every_air_volume_by_s3():
    model = _model()
    device, case = scale_device_case(model.device, model.case,
                                     ScaleSpec(factor=20.0, air_volumes="cube"))
    for chamber in ("v1_mean", "v2_mean"):
        assert getattr(case, chamber)(device) == pytest.approx(
            getattr(model.case, chamber)(model.device) * 8000.0, rel=1e-14)


def test_scale_section_loads_the_prototype_and_keeps_the_model():
    proto = load_scenario(SCENARIOS / "prototype_M.toml")
    model = _model()
    assert proto.scale.factor == 20.0 and proto.length_scale == 20.0
    assert proto.model.device == model.device and proto.model.case == model.case
    assert proto.name == "M_S20" and proto.device.water.depth == pytest.approx(60.0)
    assert model.scale is None and model.length_scale == 1.0


def test_eq6_without_a_pressure_is_refused(tmp_path):
    shutil.copy(SCENARIOS / "device.toml", tmp_path)
    text = (SCENARIOS / "case_M.toml").read_text().replace("pressure_table_m = 1.2301\n", "")
    (tmp_path / "c.toml").write_text(text + '\n[scale]\nfactor = 20.0\n')
    with pytest.raises(ScenarioError, match="needs the prototype's mean gauge pressure"):
        load_scenario(tmp_path / "c.toml")
    (tmp_path / "c.toml").write_text(text + '\n[scale]\nfactor = 20.0\nair_volumes = "cube"\n')
    assert load_scenario(tmp_path / "c.toml").device.air.tank_volume == pytest.approx(1760.0)


@pytest.mark.parametrize("table, fragment", [
    ({"factor": 0.99}, "scale.factor = 0.99: must be a finite number in [1, 200]"),
    ({"factor": math.nan}, "scale.factor = nan"),
    ({"factor": math.inf}, "scale.factor = inf"),
    ({"factor": 201.0}, "scale.factor = 201.0"),
    ({"factor": "20"}, "scale.factor = '20'"),
    ({"factor": True}, "scale.factor = True"),
    ({"factor": 20.0, "water": "brine"}, "scale.water = 'brine': must be one of \"sea\""),
    ({"factor": 20.0, "air_volumes": "S3"}, "scale.air_volumes = 'S3'"),
    ({"factor": 20.0, "p_prototype_m": 0.0}, "scale.p_prototype_m = 0.0"),
    ({"factor": 20.0, "size": 2}, "unknown key 'size'; allowed: factor, water"),
    ({"water": "sea"}, "missing required key 'factor'"),
    ([1, 2], "must be a table [scale]"),
])
def test_bad_scale_sections(table, fragment):
    with pytest.raises(ScaleError) as err:
        parse_scale(table, "f.toml")
    assert fragment in str(err.value) and str(err.value).startswith("f.toml: ")


def test_v1_tank_volume_round_trips_through_a_device_file(tmp_path):
    proto = load_scenario(SCENARIOS / "prototype_M.toml")
    path = tmp_path / "device.toml"
    path.write_text(dump_device_toml(proto.device))
    assert "v1_tank_volume_L" in path.read_text()
    assert load_device(path) == proto.device
    plain = load_device(SCENARIOS / "device.toml")
    assert plain.air.v1_tank_volume is None and plain.air.v1_tank == plain.air.tank_volume
    assert "v1_tank_volume_L" not in dump_device_toml(plain)


def test_run_numbers_are_checked_at_the_device_scale():
    """`check_simulation` Froude-scales its time ranges: an output interval of 0.51 s (what
    `bagwec power-matrix` chose for the 1:20 prototype at Te 17.5 s) is refused at tank scale
    (at most 0.5 s) and accepted at S = 20 (at most 0.5 x 20^0.5 = 2.24 s); before the fix the
    prototype's matrix stopped with '--dt = 0.510204: must be a number in [0.001, 0.5]'."""
    import pytest

    from bagwec.config.runspec import check_simulation
    from bagwec.config.scenario import ScenarioError

    with pytest.raises(ScenarioError, match=r"--dt = 0.51: must be a number in \[0.001, 0.5\]"):
        check_simulation(duration=1200.0, dt=0.51, rtol=1e-4, atol=1e-7, option="--")
    check_simulation(duration=1200.0, dt=0.51, rtol=1e-4, atol=1e-7, option="--",
                     length_scale=20.0)
    with pytest.raises(ScenarioError,
                       match=r"--dt = 2.3: must be a number in \[0.00447214, 2.23607\]"):
        check_simulation(duration=1200.0, dt=2.3, rtol=1e-4, atol=1e-7, option="--",
                         length_scale=20.0)
