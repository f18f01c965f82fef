"""The calibration family (`bagwec.workflow.family`): sampling, screening, the family file."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bagwec.config.scenario import load_device
from bagwec.statics import calibration
from bagwec.workflow import family as fam
from tests.conftest import SCENARIOS

FAMILY_FILE = SCENARIOS / "calibration_family.json"


def test_assumed_ranges_hold_the_reference_device():
    device = load_device(SCENARIOS / "device.toml")
    for dim in calibration.ASSUMED_DIMENSIONS:
        section, name = calibration.PARAMETERS[dim.name]
        value = getattr(getattr(device, section), name)
        assert dim.low <= value <= dim.high, dim.name
        assert dim.low < dim.high and dim.reason
    assert not set(calibration.FITTED_PARAMETERS) & {d.name for d in
                                                      calibration.ASSUMED_DIMENSIONS}


def test_samples_fill_the_ranges_reproducibly():
    a = fam.sample_dimensions(64, seed=5)
    assert a == fam.sample_dimensions(64, seed=5)
    assert a != fam.sample_dimensions(64, seed=6)
    assert fam.sample_dimensions(4, seed=5, start=60) == a[60:]  # an extension, not a repeat
    for dim in calibration.ASSUMED_DIMENSIONS:
        x = np.array([s[dim.name] for s in a])
        u = (x - dim.low) / (dim.high - dim.low)
        assert u.min() >= 0 and u.max() <= 1
        # a Sobol set: every quarter of the range holds 16 of the 64 points
        assert np.histogram(u, bins=4, range=(0, 1))[0].tolist() == [16, 16, 16, 16]


def test_device_dict_round_trip():
    device = load_device(SCENARIOS / "device.toml")
    assert fam.device_from_dict(fam.device_to_dict(device)) == device


def test_screen_accepts_a_refit_and_rejects_by_period():
    """A sampled radius refitted within 1 mm of water of all six table pressures (checked
    again here by the statics), then kept or rejected by the period criterion alone."""
    base = load_device(SCENARIOS / "device.toml")
    sampled = {"cylinder_radius": 0.13, "cone_height": 0.8, "cg_above_apex": 0.2,
               "pipe_radius": 0.025, "pipe_air_volume": 0.003}
    ok = fam.screen_sample(base, sampled, SCENARIOS, period=lambda d: 1.19)
    assert ok.accepted, ok.message
    assert ok.device.cylinder.radius == 0.13 and ok.device.air.pipe_air_volume == 0.003
    residuals = calibration.table_residuals(ok.device)
    assert np.max(np.abs(residuals)) <= fam.TABLE_TOLERANCE_M
    assert np.allclose(np.array(ok.residuals_mm) / 1e3, residuals, atol=1e-12)
    # the fitted cylinder keeps about the reference volume (the statics see the volume)
    assert ok.device.cylinder.volume == pytest.approx(base.cylinder.volume, rel=0.02)
    late = fam.screen_sample(base, sampled, SCENARIOS, period=lambda d: 1.19 + 0.021)
    assert not late.accepted and late.reason == "period" and "1.2110" in late.message


def test_screen_rejects_an_impossible_device_with_the_reason():
    """A cylinder of radius 0.021 m needs to be about 3 m tall for the fitted volume: the
    device no longer hangs in 3 m of water, a statics rejection naming the field."""
    base = load_device(SCENARIOS / "device.toml")
    bad = fam.screen_sample(base, {"cylinder_radius": 0.021}, SCENARIOS,
                            period=lambda d: 1.19)
    assert not bad.accepted and bad.reason == "statics"
    assert "water.depth" in bad.message


@pytest.mark.skipif(not FAMILY_FILE.exists(), reason="no committed family file")
def test_committed_family_members_meet_the_criteria():
    """Every member of the committed family, re-checked by the statics from its stored
    device: all six table pressures within 1 mm of water, its stored residuals, its
    sampled dimensions; member 0 is the reference device."""
    family = fam.load_family(FAMILY_FILE)
    assert len(family.members) >= 21
    assert family.members[0].device == load_device(SCENARIOS / "device.toml")
    for m in family.members:
        residuals = calibration.table_residuals(m.device)
        assert np.max(np.abs(residuals)) <= fam.TABLE_TOLERANCE_M
        assert np.allclose(np.array(m.residuals_mm) / 1e3, residuals, atol=1e-9)
        assert abs(m.deflated_period_s - fam.PERIOD_TARGET_S) <= fam.PERIOD_TOLERANCE_S
        for name, value in (m.sampled or {}).items():
            section, fld = calibration.PARAMETERS[name]
            assert getattr(getattr(m.device, section), fld) == value
    data = family.data
    assert data["samples"] == data["members_accepted"] + data["samples_rejected"]
    assert sum(data["rejected_by_reason"].values()) == data["samples_rejected"]
    assert math.isfinite(data["default"]["coarse_minus_full"]["U_phase_shift_period_s"])
    assert dataclasses.is_dataclass(family.members[0])
    wide = family.select(lambda m: m.device.cylinder.radius > 0.12)
    assert 0 < len(wide.members) < len(family.members)
    assert all(m.device.cylinder.radius > 0.12 for m in wide.members)


def test_add_fixed_float_refuses_too_few_points():
    with pytest.raises(ValueError, match="n_points = 2"):
        fam.add_fixed_float({"members": []}, n_points=2)


@pytest.mark.slow
def test_fixed_float_criterion_on_two_members(tmp_path):
    """Paper figure 8 on the family's smallest and largest cylinder: both rise then fall
    (4 bag volumes), and the larger cylinder (more added mass, the same statics: the float
    geometry and the cylinder radius at one volume do not enter the fixed-float statics)
    has the longer largest period (committed family at 8 points: 1.607 s at 0.081 m,
    1.847 s at 0.148 m)."""
    family = fam.load_family(FAMILY_FILE)
    members = sorted(family.data["members"], key=lambda m: m["device"]["cylinder"]["radius"])
    data = {"members": [dict(members[0], quantities={}), dict(members[-1], quantities={})]}
    fam.add_fixed_float(data, n_points=4, cache_dir=tmp_path)
    small, large = (m["quantities"] for m in data["members"])
    assert small["fixed_float_rises_then_falls"] and large["fixed_float_rises_then_falls"]
    assert large["fixed_float_max_period_s"] > 1.05 * small["fixed_float_max_period_s"]
    for m in data["members"]:
        curve = m["fixed_float"]
        assert len(curve["bag_volume_L"]) == 4 and curve["bag_volume_L"][0] > 30.0
        assert max(curve["natural_period_s"]) == pytest.approx(
            m["quantities"]["fixed_float_max_period_s"], abs=1e-5)
    assert data["fixed_float"]["n_points"] == 4 and data["fixed_float"]["tubes"] == 9
