"""Scenario files: every shipped file loads; bad files are rejected with a precise message."""

import math
import textwrap

import pytest

from bagwec.config.device import Device
from bagwec.config.scenario import (
    Scenario,
    ScenarioError,
    dump_device_toml,
    load_device,
    load_scenario,
)
from tests.conftest import SCENARIOS

# The paper's Tables 1 and 2: name -> (pressure [m of water], bag volume [L], tanks, tubes, branch)
PAPER_CASES = {
    "U": (1.1881, 30.754, (1, 3), 17, "upper"),
    "M": (1.2301, 11.165, (1, 3), 9, "middle"),
    "L": (1.2502, 3.986, (3, 3), 9, "lower"),
    "M1": (1.1552, 26.522, (1, 3), 9, "middle"),
    "M2": (1.1802, 20.625, (1, 3), 9, "middle"),
    "M3": (1.2051, 16.250, (1, 3), 9, "middle"),
}


def test_every_case_file_loads(case_file):
    scenario = load_scenario(case_file)
    assert isinstance(scenario, Scenario)
    assert isinstance(scenario.device, Device)
    assert scenario.name == scenario.case.name
    assert scenario.path == case_file


def test_device_file_loads_with_si_conversions(scenario_dir):
    import tomllib

    raw = tomllib.loads((scenario_dir / "device.toml").read_text())
    device = load_device(scenario_dir / "device.toml")
    assert device.float_body.cone_half_angle == pytest.approx(
        math.radians(raw["float"]["cone_half_angle_deg"]), rel=1e-15)
    assert device.air.tank_volume == pytest.approx(raw["air"]["tank_volume_L"] * 1e-3, rel=1e-15)
    assert device.air.pipe_air_volume == pytest.approx(raw["air"]["pipe_air_volume_L"] * 1e-3,
                                                       rel=1e-15)
    # a few litres of bottom cylinder (the design's trial calibration gave about 4.1 L)
    assert 3e-3 < device.cylinder.volume < 6e-3


@pytest.mark.parametrize("name", sorted(PAPER_CASES))
def test_paper_cases_match_tables(scenario_dir, name):
    pressure_m, volume_l, (n1, n2), tubes, branch = PAPER_CASES[name]
    scenario = load_scenario(scenario_dir / f"case_{name}.toml")
    case, device = scenario.case, scenario.device
    rho_g = device.water.rho_g
    assert case.pressure_table == pytest.approx(pressure_m * rho_g, rel=1e-12)
    assert case.bag_volume == pytest.approx(volume_l * 1e-3, rel=1e-12)
    assert (case.tanks_v1, case.tanks_v2, case.pto_tubes, case.branch) == (n1, n2, tubes, branch)


def test_deflated_case(scenario_dir):
    case = load_scenario(scenario_dir / "deflated.toml").case
    assert case.bag_volume == 0.0 and case.pressure_table is None and case.branch is None
    assert (case.tanks_v1, case.tanks_v2, case.pto_tubes) == (0, 0, 0)


def test_round_trip_dump_load_equals(tmp_path, reference_device):
    path = tmp_path / "device.toml"
    path.write_text(dump_device_toml(reference_device, header="round trip"))
    assert load_device(path) == reference_device


def test_round_trip_awkward_values(tmp_path, reference_device):
    import dataclasses

    body = dataclasses.replace(reference_device.float_body, cone_half_angle=0.6544984694978736)
    air = dataclasses.replace(reference_device.air, tank_volume=0.1 + 0.2)
    device = dataclasses.replace(reference_device, float_body=body, air=air)
    path = tmp_path / "device.toml"
    path.write_text(dump_device_toml(device))
    assert load_device(path) == device


def write_case(tmp_path, body, device_text=None):
    """A case file next to a copy of the reference device file (or a given device text)."""
    text = device_text if device_text is not None else (SCENARIOS / "device.toml").read_text()
    (tmp_path / "device.toml").write_text(text)
    path = tmp_path / "case.toml"
    path.write_text(textwrap.dedent(body))
    return path


CASE_M = """
device = "device.toml"
[case]
name = "M"
bag_volume_L = 11.165
tanks = "1+3"
pto_tubes = 9
pressure_table_m = 1.2301
branch = "middle"
"""


def test_case_file_overrides_device(tmp_path):
    path = write_case(tmp_path, CASE_M + "\n[float]\nmass_kg = 160\n[bag]\nn_elements = 8\n")
    device = load_scenario(path).device
    assert device.float_body.mass == 160.0
    assert device.bag.n_elements == 8
    assert device.bag.tendon_length == 0.58  # untouched keys come from device.toml


def test_extras_kept_for_their_owners(tmp_path):
    path = write_case(tmp_path, CASE_M + "\n[sea]\nkind = \"irregular\"\nHs_m = 0.1\n")
    assert load_scenario(path).extras == {"sea": {"kind": "irregular", "Hs_m": 0.1}}


@pytest.mark.parametrize(
    "edit, pattern",
    [
        # a number out of range: file, key path, value, range
        (("bag_volume_L = 11.165", "bag_volume_L = -2.0"),
         r"case\.toml: case\.bag_volume_L = -2\.0: .*must be >= 0"),
        # zero tanks where V1 needs air
        (('tanks = "1+3"', 'tanks = "0+3"'),
         r"case\.tanks = '0\+3': must be >= 1 .*zero tanks where V1 needs air"),
        (('tanks = "1+3"', 'tanks = "one+3"'), r"case\.tanks = 'one\+3': must be \"n1\+n2\""),
        # wrong types
        (("pto_tubes = 9", "pto_tubes = 9.0"), r"case\.pto_tubes = 9\.0: must be an integer"),
        (("pto_tubes = 9", 'pto_tubes = "9"'), r"case\.pto_tubes = '9': must be an integer"),
        (("bag_volume_L = 11.165", 'bag_volume_L = "11"'),
         r"case\.bag_volume_L = '11': must be a number \[L\]"),
        # unknown key inside a case section, unknown top-level section
        (("branch = ", "colour = \"red\"\nbranch = "), r"\[case\]: unknown key 'colour'"),
        (("[case]", "[ocean]\ndepth = 3\n[case]"), r"unknown top-level key or section 'ocean'"),
        (('device = "device.toml"', 'device = "missing.toml"'), r"missing\.toml: no such file"),
        (("pto_tubes = 9\n", ""), r"\[case\] is missing required key 'pto_tubes'"),
    ],
)
def test_bad_case_file_rejected(tmp_path, edit, pattern):
    old, new = edit
    assert old in CASE_M
    path = write_case(tmp_path, CASE_M.replace(old, new, 1))
    with pytest.raises(ScenarioError, match=pattern):
        load_scenario(path)


@pytest.mark.parametrize(
    "override, pattern",
    [
        ("[float]\nmass_kg = -157.0", r"case\.toml: float\.mass_kg = -157\.0: must be > 0 \[kg\]"),
        ("[float]\nmass_kg = \"heavy\"", r"float\.mass_kg = 'heavy': must be a number \[kg\]"),
        ("[float]\nweight_kg = 157.0", r"\[float\]: unknown key 'weight_kg'"),
        ("[bag]\nn_tendons = 12.5", r"bag\.n_tendons = 12\.5: must be an integer"),
        ("[bag]\nr_bottom_m = 0.7",
         r"device\.toml: bag\.tendon_length_m = 0\.58: must be > \|r_bottom - r_top\| = 0\.68"),
        ("[float]\ncone_half_angle_deg = 95.0",
         r"float\.cone_half_angle_deg = 95\.0: FloatBody\.cone_half_angle = 1\.65"),
        ("[water]\ndepth_m = 0.9", r"pipe_length \+ bag\.tendon_length \+ cylinder\.height = "
                                  r"[0-9.]+: must be < water\.depth = 0\.9"),
        ("[air]\ntank_volume_L = 0", r"air\.tank_volume_L = 0: AirSystem\.tank_volume = 0\.0"),
        ("[pto]\nlaw = \"cubic\"", r"pto\.law = 'cubic': must be one of linear, quadratic"),
    ],
)
def test_bad_device_override_rejected(tmp_path, override, pattern):
    path = write_case(tmp_path, CASE_M + "\n" + override + "\n")
    with pytest.raises(ScenarioError, match=pattern):
        load_scenario(path)


def test_device_file_missing_required_key(tmp_path, scenario_dir):
    text = (scenario_dir / "device.toml").read_text().replace("cone_height_m = 0.75\n", "")
    path = write_case(tmp_path, CASE_M, device_text=text)
    pattern = r"\[float\] is missing required key\(s\) cone_height_m"
    with pytest.raises(ScenarioError, match=pattern):
        load_scenario(path)


def test_device_file_rejects_case_section(tmp_path, scenario_dir):
    text = (scenario_dir / "device.toml").read_text() + '\n[case]\nname = "X"\n'
    path = tmp_path / "device.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"unknown top-level key or section 'case'"):
        load_device(path)


def test_load_scenario_needs_case_section(scenario_dir):
    with pytest.raises(ScenarioError, match=r"no \[case\] section"):
        load_scenario(scenario_dir / "device.toml")


def test_invalid_toml_named(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[case\nname = 1\n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: not valid TOML"):
        load_scenario(path)
