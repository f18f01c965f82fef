"""Time-domain runs of the nonlinear model against the frequency-domain model, limits, CLI."""

import json
import math

import numpy as np
import pytest

from bagwec.timedomain.integrate import irregular_input, save_run, simulate
from bagwec.timedomain.model import Hydrodynamics, build_model
from bagwec.timedomain.waves import RegularWave
from tests.conftest import load_case, reference_database, reference_path

AMPLITUDE = 0.001  # [m] small enough for the linear model (1 mm)


@pytest.fixture(scope="module")
def case_m():
    from bagwec.workflow.case import assemble

    return assemble(load_case("M"), database=reference_path("M"))


def _harmonic(ds, omega, n_periods=10):
    """Complex amplitude Re(Z e^{iwt}) of every output over the last whole periods."""
    t = ds["time"].values
    period = 2 * math.pi / omega
    sel = t > t[-1] - n_periods * period + 1e-9
    phase = np.exp(-1j * omega * t[sel])
    return {name: 2 * np.mean(ds[name].values[sel] * phase) for name in
            ("z_top", "z_bottom", "p1", "p2")}, sel


def _frequency_reference(model, scenario, database, omegas):
    from bagwec.frequency import linear as frequency
    from bagwec.hydro import bem as hydro

    ds = hydro.load_database(database)
    lin = frequency.linear_model(model.equilibrium, scenario.case)
    coeffs = frequency.hydro_coefficients(ds, lin.mode_names, model.equilibrium)
    order = np.argsort(omegas)
    ref = frequency.solve(lin, coeffs, np.asarray(omegas)[order])
    back = np.argsort(order)
    return {"z_top": ref["xi"][back, 0], "z_bottom": ref["xi"][back, 1],
            "p1": ref["p1"][back], "p2": ref["p2"][back], "power": ref["power"][back]}


def _fitted_reference(model, omega):
    """The model's own linear response: exact linearisation with the A(w), B(w) of the fitted
    radiation state space and X(w) of its excitation table (what the time domain integrates),
    fabric damping included (its default)."""
    from bagwec.timedomain.linearise import linearised_response

    a, b = model.hydro.frequency_coefficients([omega])
    lin = linearised_response(model, [omega], a, b, model.hydro.excitation.at([omega]))
    return {"z_top": lin["xi"][0, 0], "z_bottom": lin["xi"][0, 1], "p1": lin["p1"][0],
            "p2": lin["p2"][0], "power": lin["power"][0], "q": lin["q"][0]}


def _check_regular(model, ref, k, period):
    """A 1 mm regular wave against the linear model, in two steps (measured over U, M, L at
    the 6 periods of the slow sweep, compiled right-hand side, with the default
    spectral-factor fit, 2026-12-25; the slow test prints these figures):

    1. against the model's own linearisation with the fitted memory (`_fitted_reference`),
       which leaves only the time integration, the harmonic estimate and the nonlinearity
       at 1 mm: measured amplitudes <= 4.9e-4, phases <= 1.0e-3 rad, power <= 1.2e-3 (all
       three case U, the most nonlinear; M and L below 1.7e-4); bounds 1.5e-3, 3e-3 rad,
       3.5e-3 (before 2026-12-25: 2e-3, 4e-3 rad, 4e-3);
    2. against the frequency model on the BEM data, which adds the radiation fit's error
       and the interpolation of X between database frequencies. Relative to each output's
       peak over the periods checked (the fit's own criterion, issue 13.2): measured complex
       error |z - z_fd| <= 1.5e-3 of the peak, power error <= 1.5e-3 of the peak power
       (both M; the common-pole fit: 1.5e-3 and 1.8e-3); bounds 4e-3 (the fit judged on the
       kernel alone was 0.55-0.68 % of the peak in the frequency model, 1.17 % in power: it
       fails them). Relative to the local value: measured amplitudes <= 5.0e-3, phases
       <= 2.9e-3 rad, power <= 9.2e-3, all case U, where p1 is 0.7 % of its peak at 0.8 s
       and the power 1e-4 of its peak (the common-pole fit: 8.7e-3, 0.012 rad, 1.7e-2);
       bounds 1.5 %, 0.01 rad, 3 % (before: 2 %, 0.03 rad, 3.5 %). The fit's error itself
       is bounded in tests/timedomain/test_model.py.

    And the energy balance (excitation - radiation - fabric damping = PTO) to 1 %.
    """
    omega = 2 * math.pi / period
    wave = RegularWave(amplitude=AMPLITUDE, period=period, ramp_duration=5 * period)
    # at least 45 s: the slowest free transients (lightly damped bag modes) must have died out
    duration = period * math.ceil(max(30 * period, 45.0) / period)
    res = simulate(model, duration=duration, dt=period / 40, wave=wave, rtol=1e-7,
                   atol=1e-10)
    assert res.status == "ok"
    harm, sel = _harmonic(res.dataset, omega)
    ds = res.dataset
    power = ds["pto_power"].values[sel].mean()
    own = _fitted_reference(model, omega)
    seen = {}

    def note(key, value):
        seen[key] = max(seen.get(key, 0.0), float(value))
        return value

    for name, z in harm.items():
        fd = own[name] * AMPLITUDE
        assert note("own amplitude", abs(abs(z) / abs(fd) - 1)) < 1.5e-3, (name, period)
        assert note("own phase", abs(np.angle(z / fd))) < 3e-3, (name, period)
    p_own = own["power"] * AMPLITUDE**2
    assert note("own power", abs(power / p_own - 1)) < 3.5e-3
    for name, z in harm.items():
        fd = ref[name][k] * AMPLITUDE
        peak = np.max(np.abs(ref[name])) * AMPLITUDE
        assert note("of peak", abs(z - fd) / peak) < 4e-3, (name, period)
        assert note("local amplitude", abs(abs(z) / abs(fd) - 1)) < 0.015, (name, period)
        assert note("local phase", abs(np.angle(z / fd))) < 0.01, (name, period)
    p_fd = ref["power"][k] * AMPLITUDE**2
    peak_power = np.max(ref["power"]) * AMPLITUDE**2
    assert note("power of peak", abs(power - p_fd) / peak_power) < 4e-3
    assert note("local power", abs(power / p_fd - 1)) < 0.03
    absorbed = (ds["excitation_power"].values[sel].mean() - ds["radiation_power"].values[sel].mean()
                - ds["damping_power"].values[sel].mean())
    assert absorbed == pytest.approx(power, rel=0.01)
    # the fabric damping's share of the energy, E_fabric / E_PTO, against linear theory:
    # w^2 / 2 q^H zeta C_f q / P. Measured at 1 mm (2026-12-15, the 6 periods): M and L within
    # 2.2e-3 of it (M at 5 mm: 3e-3 to 2.9e-2, nonlinear), bound 5e-3 relative; U (upper
    # branch, the most nonlinear) up to +74 % at 1.14 s, where the linear share is only
    # 3.1e-5 and the pumping of the fast modes (quadratic in A) adds 2.3e-5: bound 5e-5 of
    # the PTO energy in absolute terms
    q = own["q"]
    c_f = model.defaults["fabric_damping"] * model.fabric_damping_matrix
    linear_share = 0.5 * omega**2 * float(np.real(q.conj() @ c_f @ q)) / own["power"]
    share = ds["damping_power"].values[sel].mean() / power
    bound = 5e-5 if model.equilibrium.branch == "upper" else 5e-3 * linear_share
    assert abs(share - linear_share) < bound, (share, linear_share, period)
    return seen


def test_calm_water_stays_at_rest(case_m):
    res = simulate(case_m.nonlinear, duration=10.0, dt=0.1, rtol=1e-6, atol=1e-9)
    ds = res.dataset
    assert res.status == "ok" and ds.sizes["time"] == 101
    for name in ("z_float", "z_cylinder", "z_top", "z_bottom"):
        assert np.max(np.abs(ds[name].values)) < 1e-9
    assert np.max(np.abs(ds["p1"].values)) < 1e-5  # [Pa]
    assert np.max(np.abs(ds["mass_flow"].values)) < 1e-12
    for name in ds.data_vars:
        assert "units" in ds[name].attrs


@pytest.mark.integration
def test_regular_wave_case_m_matches_frequency_model(case_m):
    """Default-tier version of the slow sweep: case M at one period."""
    period = 1.4
    ref = _frequency_reference(case_m.nonlinear, load_case("M"), reference_path("M"),
                               [2 * math.pi / period])
    _check_regular(case_m.nonlinear, ref, 0, period)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["U", "M", "L"])
def test_regular_waves_match_frequency_model(name):
    """1 mm regular waves at 6 periods in 0.8-2.5 s, cases U, M, L (fitted radiation)."""
    from bagwec.workflow.case import assemble

    scenario = load_case(name)
    database = reference_path(name)
    model = assemble(scenario, database=database).nonlinear
    periods = np.linspace(0.8, 2.5, 6)
    ref = _frequency_reference(model, scenario, database, 2 * np.pi / periods)
    worst = {}
    for k, period in enumerate(periods):
        for key, value in _check_regular(model, ref, k, period).items():
            worst[key] = max(worst.get(key, 0.0), value)
    print(f"case {name}, {model.n_r} radiation states: "
          + ", ".join(f"{key} {value:.2e}" for key, value in worst.items()))


@pytest.mark.integration
def test_exact_memory_model_matches_its_linearisation():
    """With a synthetic memory model whose A(w), B(w) are exact (no fit error), the 1 mm run
    reproduces the model's own linear response to 0.5 % (time integration check)."""
    from dataclasses import replace

    from bagwec.statics.chain import basis_mode_names
    from bagwec.statics.trajectory import solve_case
    from bagwec.timedomain.excitation import ExcitationTable
    from bagwec.timedomain.linearise import linearised_response

    sc = load_case("U")
    eq = solve_case(sc.device, sc.case)
    period = 1.2
    omega = 2 * math.pi / period
    omegas = np.linspace(0.3, 14.0, 100)
    x_basis = np.zeros((omegas.size, 2 * eq.n_elements), dtype=complex)
    x_basis[:, 0] = sc.device.water.rho_g * math.pi * eq.waterplane_radius**2
    x_basis[:, 1] = -0.2j * x_basis[:, 0]
    table = ExcitationTable(omega=omegas, force=x_basis,
                            components=tuple(basis_mode_names(eq.n_elements)))
    hyd = replace(Hydrodynamics.synthetic(eq, seed=2), excitation=table)
    model = build_model(sc.device, sc.case, hyd, equilibrium=eq)
    a, b = hyd.frequency_coefficients([omega])
    lin = linearised_response(model, [omega], a, b, x_basis[:1])
    wave = RegularWave(amplitude=AMPLITUDE, period=period, ramp_duration=5 * period)
    res = simulate(model, duration=30 * period, dt=period / 40, wave=wave, rtol=1e-7,
                   atol=1e-10)
    harm, _ = _harmonic(res.dataset, omega)
    for name, ref in (("z_top", lin["xi"][0, 0]), ("z_bottom", lin["xi"][0, 1]),
                      ("p1", lin["p1"][0]), ("p2", lin["p2"][0])):
        assert abs(harm[name] / (ref * AMPLITUDE) - 1) < 5e-3, name


def test_large_wave_stops_at_a_limit_and_saves(case_m, tmp_path):
    """A 15 cm wave drives the bag past a validity limit: stopped, reported, no NaN, saved."""
    import xarray as xr

    wave = RegularWave(amplitude=0.15, period=1.6, ramp_duration=3.0)
    res = simulate(case_m.nonlinear, duration=30.0, wave=wave, rtol=1e-5, atol=1e-8)
    assert res.status in ("limit", "integration_failure")
    assert res.limit is not None and 0 < res.limit_time < 30.0
    ds = res.dataset
    assert ds["time"].values[-1] <= res.limit_time
    assert all(np.all(np.isfinite(ds[v].values)) for v in ds.data_vars)
    path = save_run(res, tmp_path / "run.nc")
    with xr.open_dataset(path) as back:
        assert back.attrs["status"] == res.status and back.attrs["limit"] == res.limit
        assert back["p1"].attrs["units"] == "Pa" and back.sizes["time"] == ds.sizes["time"]


def test_integration_failure_is_reported(case_m):
    wave = RegularWave(amplitude=0.01, period=1.4, ramp_duration=2.0)
    res = simulate(case_m.nonlinear, duration=5.0, wave=wave, max_steps=3)
    assert res.status == "integration_failure" and res.limit == "integration_failure"
    assert res.dataset.sizes["time"] >= 1
    assert all(np.all(np.isfinite(res.dataset[v].values)) for v in res.dataset.data_vars)


def test_irregular_run_of_any_length(case_m):
    """A JONSWAP run whose length is not a whole number of integrator chunks (5 s): the
    padding of the last chunk is discarded and must not fail the run (it did, with a
    repeated quintic input column); its samples are those of a longer run."""
    from bagwec.timedomain.waves import jonswap_wave

    model = case_m.nonlinear
    wave = jonswap_wave(hs=0.01, tp=1.107, seed=1, duration=20.0 / 1.05,
                        omega_range=model.excitation.omega_range)
    short = simulate(model, duration=31.0, dt=0.05, wave=wave, ramp_duration=5.5,
                     compiled=True)
    long = simulate(model, duration=35.0, dt=0.05, wave=wave, ramp_duration=5.5,
                    compiled=True)
    assert short.status == "ok" and short.dataset.sizes["time"] == 621
    n = short.dataset.sizes["time"]
    assert np.allclose(short.dataset["z_top"].values, long.dataset["z_top"].values[:n],
                       rtol=0, atol=1e-9)


def test_irregular_input_reproduces_the_excitation(case_m):
    """The quintic input polynomials follow the exact excitation between the knots."""
    from bagwec.timedomain.waves import WaveComponents, jonswap_wave

    model = case_m.nonlinear
    omega_db, x_model = model.excitation.omega, model.excitation.force
    waves = jonswap_wave(hs=0.04, tp=1.6, seed=1, duration=120.0,
                         omega_range=model.excitation.omega_range)
    t, eta, u = irregular_input(model, waves, 0.05, 2401)
    mid = t[:-1] + 0.025
    coef = u[:-1].reshape(6, model.n_exc, -1)
    tau = mid - u[-1]
    poly = sum(coef[j] * tau**j for j in range(6))
    plain = WaveComponents(omega=waves.omega, amplitude=waves.amplitude, phase=waves.phase)
    exact = plain.excitation_force(mid, omega_db, x_model).T
    assert np.max(np.abs(poly - exact)) < 1e-3 * np.max(np.abs(exact))
    assert eta.shape == t.shape and 4 * np.std(eta) == pytest.approx(0.04, rel=0.1)


def test_jonswap_run_and_json_cli(scenario_dir, tmp_path, capsys):
    from bagwec.cli.main import main

    out = tmp_path / "js.nc"
    status = main(["simulate", str(scenario_dir / "case_M.toml"), "--wave", "jonswap",
                   "--hs", "0.04", "--tp", "1.6", "--gamma", "3.3", "--seed", "1",
                   "--duration", "20", "--database", str(reference_path("M")), "--out", str(out),
                   "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert status == 0 and summary["status"] == "ok"
    assert set(summary) >= {"mean_power_W", "duration_s", "wall_time_s", "n_steps", "status"}
    assert summary["duration_s"] == pytest.approx(20.0) and summary["mean_power_W"] > 0
    assert out.exists()


def test_excitation_vector_maps_the_database(case_m):
    """The model's own excitation table is the database's X(w) through T (and w_1 for the
    top tension), on the database's frequencies."""
    ds = reference_database("M")
    model = case_m.nonlinear
    table = model.excitation
    assert table.force.shape == (ds.sizes["omega"], model.n_exc)
    assert np.array_equal(table.omega, ds["omega"].values)
    raw = ds["excitation_force"].isel(wave_direction=0).transpose("omega", "influenced_dof")
    assert np.allclose(table.force[:, :-1], raw.values @ model.basis_jacobian)
    assert np.allclose(table.force[:, -1], raw.values @ model.tension_basis)
    assert np.allclose(table.force, model.excitation_vector(raw.values))


@pytest.mark.slow
def test_compiled_run_matches_interpreted(case_m, tmp_path, monkeypatch):
    """The C build of the right-hand side gives the interpreted run's states; the library is
    cached (a second build of the same model is a file lookup)."""
    from bagwec.config.paths import cache_dir
    from bagwec.timedomain.waves import jonswap_wave

    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    model = case_m.nonlinear
    waves = jonswap_wave(hs=0.04, tp=1.6, seed=1, duration=20.0,
                         omega_range=model.excitation.omega_range)
    runs = [simulate(model, duration=20.0, wave=waves, rtol=1e-8, atol=1e-11,
                     compiled=flag).dataset for flag in (False, True)]
    z = [r["z_float"].values for r in runs]
    assert np.max(np.abs(z[1] - z[0])) < 1e-5 * np.max(np.abs(z[0]))
    assert len(list(cache_dir("codegen").glob("bag_dae_*.so"))) == 1
