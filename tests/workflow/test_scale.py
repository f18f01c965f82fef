"""A Froude-scaled prototype (``[scale]``) through the whole pipeline, against its model.

With the air volumes of paper eq. 6 the prototype's non-dimensional responses (heave per
wave amplitude, p / (rho g A), power / (rho g^1.5 L^3.5 (A/L)^2)) at Froude-scaled periods
are the model's: the linear frequency-domain model to round-off, the nonlinear model
(`bagwec simulate`, a small regular wave) to second order in the amplitude (p_atm does not
scale, so the isentropic law's curvature differs). With the air volumes x S^3 alone they
are not.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import xarray as xr

import bagwec
from bagwec.cli.main import main
from tests.conftest import SCENARIOS

S = 20.0
R = 1025.0 / 1000.0


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A private cache: the scaled database is written there, not in ~/.cache."""
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _prototype_file(tmp_path, air_volumes="eq6"):
    shutil.copy(SCENARIOS / "device.toml", tmp_path)
    text = (SCENARIOS / "prototype_M.toml").read_text()
    path = tmp_path / f"prototype_{air_volumes}.toml"
    path.write_text(text.replace('air_volumes = "eq6"', f'air_volumes = "{air_volumes}"'))
    return path


def nondimensional(case) -> dict:
    """The linear responses of a case in Froude-invariant form, per frequency."""
    r = case.response
    w = case.device.water
    length = case.device.bag.tendon_length
    return {
        "omega": r["omega"].values * (length / w.g) ** 0.5,
        "top": r["top_rao"].values * np.exp(1j * r["top_phase"].values),
        "bottom": r["bottom_rao"].values * np.exp(1j * r["bottom_phase"].values),
        "p1": r["p1"].values / w.rho_g, "p2": r["p2"].values / w.rho_g,
        # power per A^2 [W/m2] / (rho g^1.5 L^1.5) = power / (rho g^1.5 L^3.5 (A/L)^2)
        "power": r["power"].values / (w.rho * w.g**1.5 * length**1.5),
    }


def _deviation(a: dict, b: dict) -> dict:
    """max |a - b| / max |a| per entry (each entry normalised by its own size)."""
    return {k: float(np.max(np.abs(a[k] - b[k])) / np.max(np.abs(a[k]))) for k in a}


def test_linear_responses_with_eq6_volumes_are_the_models(cache):
    model = bagwec.assemble(SCENARIOS / "case_M.toml")
    proto = bagwec.assemble(SCENARIOS / "prototype_M.toml")
    dev = _deviation(nondimensional(model), nondimensional(proto))
    assert max(dev.values()) < 1e-6, dev  # measured 1.2e-12


def test_linear_responses_with_cube_volumes_differ(cache, tmp_path):
    model = nondimensional(bagwec.assemble(SCENARIOS / "case_M.toml"))
    cube = nondimensional(bagwec.assemble(_prototype_file(tmp_path, "cube")))
    dev = _deviation(model, cube)
    # measured: power 1.64, p1 1.22, top heave 0.69 of the model's peak: the air spring is
    # 0.150 times as stiff as similarity needs and the resonances move; eq. 6 exists for this
    assert dev["power"] > 0.5 and dev["top"] > 0.3 and dev["p1"] > 0.5, dev
    peak_model = model["omega"][np.argmax(model["power"])]
    peak_cube = cube["omega"][np.argmax(cube["power"])]
    assert peak_cube != peak_model


def test_statics_pressure_is_s_times_the_models_in_metres_of_water():
    model = bagwec.assemble(SCENARIOS / "case_M.toml").equilibrium
    proto = bagwec.assemble(SCENARIOS / "prototype_M.toml").equilibrium
    head = proto.pressure / proto.device.water.rho_g
    assert head == pytest.approx(S * model.pressure / model.device.water.rho_g, rel=1e-9)
    assert proto.pressure == pytest.approx(R * S * model.pressure, rel=1e-9)
    np.testing.assert_allclose(proto.nodes_z, S * model.nodes_z, rtol=0, atol=1e-9 * S)
    np.testing.assert_allclose(proto.nodes_r, S * model.nodes_r, rtol=0, atol=1e-9 * S)
    assert proto.branch == model.branch == "middle"


def test_scaled_database_is_cached_and_used(cache):
    first = bagwec.assemble(SCENARIOS / "prototype_M.toml").database
    assert first.origin == "scaled" and first.scaled_from.origin == "reference"
    assert first.description.startswith("scaled from reference database hydro_M.nc")
    assert first.path.parent == cache / "hydro" and first.path.is_file()
    assert first.dataset.attrs["from_cache"] == 0
    again = bagwec.assemble(SCENARIOS / "prototype_M.toml").database
    assert again.origin == "scaled" and again.dataset.attrs["from_cache"] == 1
    assert again.content_hash == first.content_hash != first.scaled_from.content_hash
    model = first.scaled_from.dataset
    ds = again.dataset
    np.testing.assert_allclose(ds["omega"].values, model["omega"].values / S**0.5, rtol=1e-15)
    for name, factor in (("added_mass", R * S**3), ("radiation_damping", R * S**2.5),
                         ("excitation_force", R * S**2), ("excitation_force_bem", R * S**2),
                         ("added_mass_inf", R * S**3)):
        assert ds[name].attrs["units"] == model[name].attrs["units"]
        scale = float(np.max(np.abs(model[name].values)))
        np.testing.assert_allclose(ds[name].values / factor, model[name].values, rtol=0,
                                   atol=1e-12 * scale)


@pytest.mark.parametrize("method", ["common-pole",
                                    pytest.param("spectral-factor", marks=pytest.mark.slow)])
def test_radiation_fit_is_the_froude_image_of_the_models(cache, method):
    model = bagwec.assemble(SCENARIOS / "case_M.toml", radiation_method=method).radiation_fit
    proto = bagwec.assemble(SCENARIOS / "prototype_M.toml",
                            radiation_method=method).radiation_fit
    assert model.report.method == proto.report.method == method
    w = np.linspace(0.3, 14.0, 60)
    k_model = model.state_space.realised_transfer(w)
    k_proto = proto.state_space.realised_transfer(w / S**0.5) / (R * S**2.5)
    assert np.max(np.abs(k_proto - k_model)) < 1e-9 * np.max(np.abs(k_model))
    assert proto.report.max_rel_error == pytest.approx(model.report.max_rel_error, rel=1e-9)
    assert proto.report.band == pytest.approx(tuple(b / S**0.5 for b in model.report.band))


def _simulate(path, tmp_path, amplitude, period, name):
    out = tmp_path / f"{name}.nc"
    argv = ["simulate", str(path), "--wave", "regular", "--amplitude", repr(amplitude),
            "--period", repr(period), "--ramp", repr(5 * period), "--duration",
            repr(20 * period), "--dt", repr(period / 28), "--rtol", "1e-8", "--atol", "1e-10",
            "--out", str(out), "--json", "--quiet"]
    assert main(argv) == 0
    return xr.open_dataset(out).load()


def _harmonics(ds, case, amplitude, period) -> dict:
    """First harmonics over the last 10 periods, non-dimensional, and the mean power."""
    t = ds["time"].values
    sel = t > t[-1] - 10 * period + 1e-9
    w = 2 * np.pi / period
    water = case.device.water
    length = case.device.bag.tendon_length
    out = {}
    for name in ("z_top", "z_bottom", "p1", "p2"):
        c = 2 * np.mean(ds[name].values[sel] * np.exp(-1j * w * t[sel]))
        out[name] = c / (amplitude if name.startswith("z") else water.rho_g * amplitude)
    out["power"] = float(np.mean(ds["pto_power"].values[sel])) / (
        water.rho * water.g**1.5 * length**3.5 * (amplitude / length) ** 2)
    return out


def test_nonlinear_model_at_small_amplitude_is_the_models(cache, tmp_path):
    """bagwec simulate, regular wave A = 5 mm, T = 1.4 s (model) vs A x S, T x S^0.5."""
    a, t = 0.005, 1.4
    model_case = bagwec.assemble(SCENARIOS / "case_M.toml")
    proto_case = bagwec.assemble(SCENARIOS / "prototype_M.toml")
    model = _harmonics(_simulate(SCENARIOS / "case_M.toml", tmp_path, a, t, "m"),
                       model_case, a, t)
    proto = _harmonics(_simulate(SCENARIOS / "prototype_M.toml", tmp_path, a * S,
                                 t * S**0.5, "p"), proto_case, a * S, t * S**0.5)
    dev = {k: abs(proto[k] - model[k]) / abs(model[k]) for k in model}
    # measured (25 periods): power 2.5e-4, pressures 3.1e-4, heave 1.3e-4 .. 3.1e-4; at
    # A = 2 mm 4e-5 (the A^2 of the air law's curvature)
    assert max(dev.values()) < 5e-3, dev


def test_cli_json_of_the_prototype_states_its_units(cache, capsys):
    assert main(["rao", str(SCENARIOS / "prototype_M.toml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["case"] == "M_S20" and out["database"]["origin"] == "scaled"
    assert out["units"]["power_W_per_m2"] == "W/m2"
    # the default periods are Froude-scaled: 0.6..3.0 s x sqrt(20)
    assert out["period_s"][0] == pytest.approx(0.6 * S**0.5)
    assert out["period_s"][-1] == pytest.approx(3.0 * S**0.5)


def test_scale_command_writes_the_same_prototype(cache, tmp_path, capsys):
    out = tmp_path / "written" / "proto.toml"
    out.parent.mkdir()
    assert main(["scale", str(SCENARIOS / "case_M.toml"), "--factor", "20", "--water", "sea",
                 "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["case"] == "M_S20" and (out.parent / "hydro_M_S20.nc").is_file()
    text = out.read_text()
    assert text.startswith("# Written by `bagwec scale") and "applied = true" in text
    written = bagwec.assemble(out)
    inline = bagwec.assemble(SCENARIOS / "prototype_M.toml")
    assert written.scenario.model is None and written.scenario.length_scale == 20.0
    assert written.database.origin == "file"
    assert summary["p_prototype_m"] == pytest.approx(24.599521792178503, rel=1e-12)
    dev = _deviation(nondimensional(inline), nondimensional(written))
    assert max(dev.values()) < 1e-9, dev
    assert written.equilibrium.pressure == pytest.approx(inline.equilibrium.pressure, rel=1e-12)


def test_scale_command_refuses_a_scaled_source(tmp_path, capsys):
    assert main(["scale", str(SCENARIOS / "prototype_M.toml"), "--factor", "2",
                 "--out", str(tmp_path / "p.toml")]) == 2
    assert "has a [scale] section" in capsys.readouterr().err
    assert main(["scale", str(SCENARIOS / "case_M.toml"), "--factor", "0.5",
                 "--out", str(tmp_path / "p.toml")]) == 2
    assert "scale.factor = 0.5" in capsys.readouterr().err
    assert not (tmp_path / "p.toml").exists()
