"""The linear frequency-domain model: bagwec.frequency.linear, .response and .bounds.

Tiers: the hand-derived loads and stiffness against the lead's statics (round-off and an
independent finite difference of the CasADi residual); physics identities that hold for ANY
database (energy balance, optimal PTO, the rigid-body limit against capytaine's own RAO)
checked on a small synthetic database that obeys the finite-depth Haskind relation; then
the committed BEM databases (src/bagwec/hydro/data/hydro_<case>.nc) when they exist: the deflated
natural period, and the RAOs of U, M, L against the exact linearisation of the nonlinear
model (a second derivation) on the same data.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace as dataclasses_replace

import numpy as np
import pytest

from bagwec.frequency import bounds, response
from bagwec.frequency import linear as frequency
from bagwec.hydro import dispersion
from bagwec.hydro.bem import rigid_heave_resonance
from bagwec.statics import chain as statics
from tests.conftest import (
    load_case,
    reference_database,
    reference_path,
    scenario_path,
    solve_equilibrium,
)


def synthetic_database(model, omegas=None, seed=0):
    """Paper-convention database with rank-one B from the finite-depth Haskind relation.

    X_i(w) = X_f(w) s_i e^{i phi(w)}, B_ij = k / (4 rho g v_g) Re(X_i conj(X_j)) (so the
    absorbed power cannot exceed lambda/2pi times J), A symmetric positive definite.
    """
    import xarray as xr

    rng = np.random.default_rng(seed)
    eq = model.equilibrium
    water = eq.device.water
    names = model.mode_names
    n = len(names)
    w = np.linspace(1.0, 12.0, 45) if omegas is None else np.asarray(omegas, dtype=float)
    k = dispersion.wave_number(w, water.depth, water.g)
    vg = dispersion.group_velocity(w, water.depth, water.g)
    shape = np.concatenate([[1.0, 0.05], 0.3 * rng.standard_normal(n - 2)])
    xf = water.rho_g * model.waterplane_area * np.exp(-0.5 * k * eq.draught)
    x = xf[:, None] * shape[None, :] * np.exp(1j * 0.3 * k * eq.draught)[:, None]
    b = k[:, None, None] / (4 * water.rho * water.g * vg[:, None, None]) * np.real(
        x[:, :, None] * x[:, None, :].conj())
    m = rng.standard_normal((n, n)) * 5
    a0 = m @ m.T / n + np.diag(np.concatenate([[100.0, 5.0], np.full(n - 2, 3.0)]))
    a = a0[None] * (1 + 0.2 * np.exp(-w / 3))[:, None, None]
    dims3 = ("omega", "influenced_dof", "radiating_dof")
    ds = xr.Dataset(
        {"added_mass": (dims3, a), "radiation_damping": (dims3, b),
         "excitation_force": (("omega", "wave_direction", "influenced_dof"), x[:, None, :])},
        coords={"omega": w, "radiating_dof": names, "influenced_dof": names,
                "wave_direction": [0.0]})
    ds.attrs["time_convention"] = "exp(+i omega t) (paper)"
    ds.attrs.update(device_water_rho=water.rho, device_water_g=water.g,
                    device_water_depth=water.depth)
    return ds


def test_haskind_excitation_recovers_a_consistent_database():
    """On a database built rank-one from X by the Haskind relation (independent of
    `haskind_excitation`), the excitation recovered from B alone is X to round-off."""
    from bagwec.hydro.bem import haskind_excitation

    ds = synthetic_database(frequency.linear_model(solve_equilibrium("M")))
    out = haskind_excitation(ds)
    x, x0 = out["excitation_force"].values, ds["excitation_force"].values
    assert np.max(np.abs(x - x0) / np.abs(x0).max(axis=-1, keepdims=True)) < 1e-9
    assert np.array_equal(out["excitation_force_bem"].values, x0)
    bad = ds.copy()
    bad.attrs = {"time_convention": ds.attrs["time_convention"]}
    with pytest.raises(ValueError, match="water 'rho'"):
        haskind_excitation(bad)


# --- the hand-derived model against the statics -------------------------------------------

@pytest.mark.parametrize("name", ["U", "M", "L", "deflated"])
def test_node_loads_balance_the_statics(name):
    eq = solve_equilibrium(name)
    device = eq.device
    weight = (device.float_body.mass + device.cylinder.mass) * device.water.g
    res = frequency.static_node_residual(eq)
    assert np.max(np.abs(res)) < 1e-9 * weight


def test_load_jacobian_matches_finite_difference():
    eq = solve_equilibrium("M")
    rho_g = eq.device.water.rho_g
    r, z = eq.nodes_r, eq.nodes_z
    loads, jac, d_p = frequency.bag_node_loads(r, z, eq.pressure, rho_g)
    x0 = np.concatenate([r, z])
    n1 = r.size
    step = 1e-6 * eq.device.bag.tendon_length
    fd = np.zeros_like(jac)
    for i in range(x0.size):
        xp, xm = x0.copy(), x0.copy()
        xp[i] += step
        xm[i] -= step
        fd[:, i] = (frequency.bag_node_loads(xp[:n1], xp[n1:], eq.pressure, rho_g)[0]
                    - frequency.bag_node_loads(xm[:n1], xm[n1:], eq.pressure, rho_g)[0]) / (
                        2 * step)
    assert np.max(np.abs(jac - fd)) < 1e-7 * np.max(np.abs(jac))
    dp = 1.0
    fd_p = (frequency.bag_node_loads(r, z, eq.pressure + dp, rho_g)[0]
            - frequency.bag_node_loads(r, z, eq.pressure - dp, rho_g)[0]) / (2 * dp)
    assert np.allclose(d_p, fd_p, rtol=0, atol=1e-9 * np.max(np.abs(d_p)))
    assert np.max(np.abs(jac - jac.T)) < 1e-12 * np.max(np.abs(jac))  # exact gradient


@pytest.mark.parametrize("name", ["U", "M", "L"])
def test_stiffness_matches_finite_difference_of_statics_residual(name):
    """T^T K T equals d(grad_q L)/dq of the lead's CasADi residual (numeric FD), on the
    motions that keep the bottom node at R_bot; T^T v equals dV/dq."""
    from scipy.linalg import null_space

    eq = solve_equilibrium(name)
    fns = statics.chain_equations(eq.device)
    n = eq.n_elements
    y0 = np.concatenate([eq.q, [eq.pressure, eq.horizontal_reaction]])

    def residual(y):
        return np.asarray(fns["residual"](y, eq.bag_volume)).ravel()

    step = 1e-6
    jac = np.zeros((n + 3, n + 1))
    for i in range(n + 1):
        yp, ym = y0.copy(), y0.copy()
        yp[i] += step
        ym[i] -= step
        jac[:, i] = (residual(yp) - residual(ym)) / (2 * step)
    hqq, dv_dq, dr_end = jac[:n + 1], -jac[n + 1], -jac[n + 2]
    model = frequency.linear_model(eq)
    t, names = eq.basis_jacobian()
    assert names == model.mode_names
    q = null_space(dr_end[None, :])
    k_model = q.T @ t.T @ model.stiffness @ t @ q
    k_fd = q.T @ hqq @ q
    assert np.max(np.abs(k_model - k_fd)) < 1e-7 * np.max(np.abs(k_fd))
    assert np.max(np.abs(q.T @ (t.T @ model.volume_gradient - dv_dq))) < 1e-7 * np.max(
        np.abs(dv_dq))
    # angle motions keep the element lengths: they satisfy the linearised constraints
    # (on the motions that keep R_{N+1} = R_bot, the only ones the basis can represent)
    assert np.max(np.abs(model.constraints @ t @ q)) < 1e-9


def test_chamber_compliances():
    eq = solve_equilibrium("M")
    model = frequency.linear_model(eq)
    water = eq.device.water
    p_bar = water.p_atm + eq.pressure
    assert model.compliance_v1 == pytest.approx(eq.case.v1_mean(eq.device)
                                                / (water.gamma_air * p_bar), rel=1e-14)
    assert model.pto_resistance == pytest.approx(eq.device.pto.tube_resistance / 9, rel=1e-14)


@pytest.mark.parametrize("name, middle", [("U", False), ("M", True), ("L", False),
                                          ("M2", True)])
def test_middle_section_is_stabilised_by_the_air(name, middle):
    """Paper fig. 4: at one pressure the middle section has three equilibria, so at constant
    pressure its stiffness has a negative eigenvalue; the air spring of V1 (+ V2) of the
    tested tanks makes it stable, and far larger air volumes lose it again."""
    eq = solve_equilibrium(name)
    stab = response.static_stability(frequency.linear_model(eq))
    assert (stab["constant_pressure"] < 0) == middle
    assert stab["pto_closed"] > 0 and stab["pto_open"] > 0
    assert stab["pto_closed"] >= stab["pto_open"]  # more air, softer spring
    if middle:
        huge = response.case_with_air_system(eq.case, "40+40")
        assert response.static_stability(frequency.linear_model(eq, huge))["pto_open"] < 0


# --- identities on a synthetic database ---------------------------------------------------

@pytest.mark.parametrize("name", ["U", "M", "L"])
@pytest.mark.parametrize("optimal", [False, True])
def test_energy_balance(name, optimal):
    """Absorbed = excitation power - radiated power, at every frequency."""
    model = frequency.linear_model(solve_equilibrium(name))
    coeffs = frequency.hydro_coefficients(synthetic_database(model), model.mode_names)
    ds = response.response_dataset(model, coeffs, optimal_pto=optimal)
    absorbed = ds["power"].values
    balance = ds["excitation_power"].values - ds["radiated_power"].values
    assert np.all(absorbed > 0)
    assert np.max(np.abs(balance - absorbed) / absorbed) < 1e-8


@pytest.mark.parametrize("name", ["U", "M", "L"])
def test_response_rows_predict_the_change_of_every_output(name):
    """`response_sensitivity` against a second derivation: solving again with K + dK.

    dK = i w dA + dB with dA, dB random symmetric, 1e-5 of |A|, |B| (small enough that the
    change is linear: the second-order part is ~1e-5 of the first). Each row's
    left^T dK right must equal (output(K + dK) - output(K)) / peak of that output, the power
    row bounding |dP| / peak x 2/3 from above. Checked for the case's PTO, the optimal one and
    the PTO shut, on a synthetic database."""
    model = frequency.linear_model(solve_equilibrium(name))
    coeffs = frequency.hydro_coefficients(synthetic_database(model), model.mode_names)
    w = coeffs.omega[(coeffs.omega > 2.0) & (coeffs.omega < 9.0)][::3]
    omega, left, right, labels = frequency.response_sensitivity(model, coeffs, w)
    assert omega.shape == w.shape and left.shape == right.shape
    assert left.shape[:2] == (w.size, len(labels))
    gen = np.random.default_rng(3)
    a, b, x = coeffs.at(w)
    sym = lambda m: 0.5 * (m + np.swapaxes(m, 1, 2))  # noqa: E731
    da = sym(gen.normal(size=a.shape)) * 1e-5 * np.abs(a).max()
    db = sym(gen.normal(size=b.shape)) * 1e-5 * np.abs(b).max()
    dk = db + 1j * w[:, None, None] * da
    predicted = np.einsum("woi,wij,woj->wo", left, dk, right)
    base = dataclasses_replace(coeffs, omega=w, added_mass=a, damping=b, excitation=x)
    moved = dataclasses_replace(base, added_mass=a + da, damping=b + db)
    g_opt = frequency.optimal_pto_conductance(model, coeffs, w)
    settings = [model.pto_conductance, g_opt, 0.0] if model.has_air else [0.0]
    checked = 0
    for k, g in enumerate(settings):
        s0 = frequency.solve(model, base, w, conductance=g)
        s1 = frequency.solve(model, moved, w, conductance=g)
        for j, label in enumerate(labels):
            out, setting = label.split("@")
            if int(setting) != k:
                continue
            if out == "power":
                change = (s1["power"] - s0["power"]) / np.max(s0["power"]) * (2 / 3)
                assert np.all(np.abs(change) <= np.abs(predicted[:, j]) * (1 + 1e-3)
                              + 1e-12), label
                checked += 1
                continue
            fixed = {"z_top": ("xi", 0), "z_bottom": ("xi", 1), "p1": ("p1", None),
                     "p2": ("p2", None)}
            key, col = fixed[out] if out in fixed else ("tension", int(out[-2:]) - 1)
            v0, v1 = (np.asarray(s[key]) if col is None else np.asarray(s[key])[:, col]
                      for s in (s0, s1))
            change = (v1 - v0) / np.max(np.abs(v0))
            scale = np.max(np.abs(change))
            assert scale > 0, label
            np.testing.assert_allclose(predicted[:, j], change, rtol=0, atol=1e-3 * scale,
                                       err_msg=label)
            checked += 1
    assert checked == len(labels)


@pytest.mark.parametrize("name", ["U", "M", "L"])
def test_capture_width_below_lambda_over_2pi(name):
    model = frequency.linear_model(solve_equilibrium(name))
    coeffs = frequency.hydro_coefficients(synthetic_database(model), model.mode_names)
    for optimal in (False, True):
        ds = response.response_dataset(model, coeffs, optimal_pto=optimal)
        assert np.all(ds["capture_width"].values <= ds["bound_lambda_2pi"].values * (1 + 1e-9))
        assert np.all(ds["rigid_capture_width_optimal"].values
                      <= ds["bound_lambda_2pi"].values * (1 + 1e-9))


def test_optimal_pto_is_the_maximum():
    model = frequency.linear_model(solve_equilibrium("M"))
    coeffs = frequency.hydro_coefficients(synthetic_database(model), model.mode_names)
    w = coeffs.omega
    g_opt = frequency.optimal_pto_conductance(model, coeffs, w)
    best = frequency.solve(model, coeffs, w, conductance=g_opt)["power"]
    for factor in (0.7, 0.95, 1.05, 1.4):
        other = frequency.solve(model, coeffs, w, conductance=g_opt * factor)["power"]
        assert np.all(other < best)


def test_linear_constraints_hold():
    model = frequency.linear_model(solve_equilibrium("M"))
    coeffs = frequency.hydro_coefficients(synthetic_database(model), model.mode_names)
    sol = frequency.solve(model, coeffs, coeffs.omega)
    scale = np.max(np.abs(sol["xi"]))
    assert np.max(np.abs(sol["xi"] @ model.constraints.T)) < 1e-10 * scale


def _capytaine_rigid_rao(model, ds_paper):
    """capytaine.post_pro.rao for the rigid heave combination of the same database."""
    import capytaine as cpt  # noqa: F401  (post_pro needs the package)
    from capytaine.post_pro import rao

    from bagwec.hydro.modes import rigid_heave_combination

    c = rigid_heave_combination(model.mode_names)
    sel = dict(radiating_dof=model.mode_names, influenced_dof=model.mode_names)
    a = np.einsum("i,wij,j->w", c, ds_paper["added_mass"].sel(**sel).transpose(
        "omega", "influenced_dof", "radiating_dof").values, c)
    b = np.einsum("i,wij,j->w", c, ds_paper["radiation_damping"].sel(**sel).transpose(
        "omega", "influenced_dof", "radiating_dof").values, c)
    fex = ds_paper["excitation_force"].sel(influenced_dof=model.mode_names)
    x = np.conj(fex.isel(wave_direction=0).transpose("omega", "influenced_dof").values @ c)
    import xarray as xr

    w = ds_paper["omega"].values
    one = ["rigid_heave"]
    dims = ("omega", "influenced_dof", "radiating_dof")
    ds = xr.Dataset(
        {"added_mass": (dims, a[:, None, None]), "radiation_damping": (dims, b[:, None, None]),
         "excitation_force": (("omega", "wave_direction", "influenced_dof"),
                              x[:, None, None]),
         "inertia_matrix": (("influenced_dof", "radiating_dof"), [[model.total_mass]]),
         "hydrostatic_stiffness": (("influenced_dof", "radiating_dof"),
                                   [[model.equilibrium.device.water.rho_g
                                     * model.waterplane_area]])},
        coords={"omega": w, "radiating_dof": one, "influenced_dof": one,
                "wave_direction": [0.0]})
    # capytaine's e^{-i w t}: conjugate back to the paper's convention for the comparison
    return np.conj(rao(ds).isel(wave_direction=0).sel(radiating_dof="rigid_heave").values)


@pytest.mark.parametrize("source", ["synthetic", "bem"])
def test_deflated_device_is_one_rigid_body(source):
    """Deflated bag: float, bag and cylinder heave together, equal to capytaine's RAO."""
    model = frequency.linear_model(solve_equilibrium("deflated"))
    ds = synthetic_database(model) if source == "synthetic" else reference_database("deflated")
    coeffs = frequency.hydro_coefficients(ds, model.mode_names)
    sol = frequency.solve(model, coeffs, coeffs.omega)
    xi = sol["xi"]
    n = model.n_elements
    ref = _capytaine_rigid_rao(model, ds)
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(xi[:, 0] - ref)) < 1e-10 * scale
    assert np.max(np.abs(xi[:, 1] - ref)) < 1e-10 * scale
    assert np.max(np.abs(xi[:, n + 1:] - ref[:, None])) < 1e-10 * scale  # bag z
    assert np.max(np.abs(xi[:, 2:n + 1])) < 1e-10 * scale  # bag r
    assert np.all(sol["power"] == 0)


def test_deflated_undamped_resonance_is_the_natural_period():
    """C33 - w^2 (M + A33(w)) = 0 of this model gives the hydro natural period (1.17 s)."""
    from bagwec.hydro.bem import rigid_device_heave_period

    ds = reference_database("deflated")
    eq = solve_equilibrium("deflated")
    model = frequency.linear_model(eq)
    coeffs = frequency.hydro_coefficients(ds, model.mode_names)
    # the model's rigid-heave stiffness and mass, from its matrices on the constraint null space
    from scipy.linalg import null_space

    z = null_space(model.constraints)
    assert z.shape[1] == 1
    z = z[:, 0] / z[0, 0]
    stiffness = float(z @ model.stiffness @ z)
    mass = float(z @ model.mass @ z)
    a33 = np.einsum("i,wij,j->w", z, coeffs.added_mass, z)
    period = 2 * math.pi / rigid_heave_resonance(coeffs.omega, a33, mass, stiffness)
    hydro_period = rigid_device_heave_period(eq, ds)  # what `bagwec hydro --json` prints
    assert period == pytest.approx(hydro_period, rel=1e-6)
    assert period == pytest.approx(1.17, abs=0.03)


#: Every configuration the README shows or the CLI offers with ``--optimal-pto``: the cases U,
#: M, L with the tanks 1+3, 1+6 and 6+3, M1-M3 with their own, and U with 1+9.
BOUND_CONFIGURATIONS = ([(c, t) for c in ("U", "M", "L") for t in ("1+3", "1+6", "6+3")]
                        + [("M1", None), ("M2", None), ("M3", None), ("U", "1+9")])


@pytest.mark.parametrize("name, tanks", BOUND_CONFIGURATIONS)
def test_bem_database_energy_balance_and_bound(name, tanks):
    """On the committed BEM database (Haskind excitation): energy balance to 1e-8, and the
    capture width of the case's PTO and of the optimal PTO at most 1.001 lambda/2pi at 241
    periods over 0.6-3 s.

    Before the excitation was made consistent with the damping (`haskind_excitation`), case
    M with tanks 1+6 and the optimal PTO reached 1.024 lambda/2pi at 0.91 s, M 1+3 1.016,
    M3 1.023, L 1+6 1.006 and L 6+3 1.008; now every configuration stays below 0.99999.
    """
    ds_db = reference_database(name)
    scenario = load_case(name)
    w = 2 * math.pi / np.linspace(0.6, 3.0, 241)
    for optimal in (False, True):
        ds = response.scenario_response(scenario, ds_db, w, tanks=tanks, optimal_pto=optimal)
        absorbed = ds["power"].values
        balance = ds["excitation_power"].values - ds["radiated_power"].values
        assert np.max(np.abs(balance - absorbed) / absorbed) < 1e-8
        ratio = ds["capture_width"].values / ds["bound_lambda_2pi"].values
        worst = int(np.argmax(ratio))
        assert ratio[worst] <= 1.001, (optimal, float(ratio[worst]),
                                       float(ds["period"].values[worst]))


# --- bounds ---------------------------------------------------------------------------------

def test_dispersion_limits():
    depth, g = 3.0, 9.81
    w = np.array([0.05, 8.0])
    k = dispersion.wave_number(w, depth, g)
    assert k[0] == pytest.approx(w[0] / math.sqrt(g * depth), rel=1e-3)  # shallow
    assert k[1] == pytest.approx(w[1] ** 2 / g, rel=1e-9)  # deep (kh = 19.6)
    vg = dispersion.group_velocity(w, depth, g)
    assert vg[0] == pytest.approx(math.sqrt(g * depth), rel=1e-3)
    assert vg[1] == pytest.approx(g / (2 * w[1]), rel=1e-9)


def test_budal_bound_formula():
    w = np.array([2.0, 5.0])
    sw = 0.8
    got = bounds.budal_bound(w, 3.0, sw)
    vg = dispersion.group_velocity(w, 3.0)
    assert np.allclose(got, 2 * math.pi * sw / (2 * math.pi / w * vg), rtol=1e-14)


def test_bad_input():
    model = frequency.linear_model(solve_equilibrium("M"))
    coeffs = frequency.hydro_coefficients(synthetic_database(model), model.mode_names)
    with pytest.raises(ValueError, match="omega range"):
        frequency.solve(model, coeffs, [0.5])
    with pytest.raises(ValueError, match="conductance"):
        frequency.solve(model, coeffs, [2.0], conductance=-1.0)
    with pytest.raises(ValueError, match="tanks"):
        response.case_with_air_system(model.case, tanks="1-6")
    from bagwec.cli.rao import parse_periods

    with pytest.raises(ValueError, match="--periods"):
        parse_periods("0.6:3.0")
    assert parse_periods("1.2:1.2:1").tolist() == [1.2]


def test_cli_json_keys(tmp_path, capsys):
    """``bagwec rao`` on a synthetic database file: the keys of the issue, one per period."""
    from bagwec.cli.main import main
    from bagwec.cli.rao import JSON_KEYS
    from bagwec.hydro import bem as hydro

    model = frequency.linear_model(solve_equilibrium("M"))
    ds = synthetic_database(model)
    ds["excitation_force"] = np.conj(ds["excitation_force"])
    ds.attrs["time_convention"] = hydro.CAPYTAINE_CONVENTION
    path = hydro.save_database(ds, tmp_path / "db.nc")
    status = main(["rao", str(scenario_path("M")), "--database", str(path), "--periods",
                   "0.6:3.0:7", "--json", "--tanks", "1+6", "--plot", str(tmp_path / "f.png")])
    assert status == 0
    out = json.loads(capsys.readouterr().out)
    assert tuple(out) == JSON_KEYS
    assert len(out["period_s"]) == 7 and (tmp_path / "f.png").stat().st_size > 0
    assert (out["case"], out["tanks"], out["tubes"]) == ("M", "1+6", 9)
    assert out["database"]["origin"] == "file" and out["database"]["path"] == str(path)
    status = main(["rao", str(scenario_path("M")), "--database", str(path), "--periods",
                   "0.1:3.0:7", "--json"])
    assert status == 2


# --- the committed BEM databases against a second derivation -------------------------------
# (replaces tests/data/frequency_regression.json: values written by this same code, with no
# independent origin, that could only catch a change, never an error)

CHECK_PERIODS = np.linspace(0.7, 2.6, 12)  # [s]


@pytest.mark.parametrize("name", ["U", "M", "L"])
def test_bem_responses_equal_the_linearised_nonlinear_model(name):
    """On the committed BEM database, the RAOs of `bagwec.frequency.linear` (node coordinates,
    hand-derived loads) equal those of the exact CasADi linearisation of the nonlinear model
    (`bagwec.timedomain.linearise`: chain angles, a multiplier, AD Jacobians) with the same
    A(w), B(w), X(w), at 12 periods in 0.7-2.6 s: top and bottom heave, p1, p2, power, each
    output to 1e-10 of its own largest value (measured: at most 6e-13; round-off of systems
    with condition numbers up to 1e9), at the case's PTO and at
    the optimal PTO of `optimal_pto_conductance`, which must be a maximum of the second
    derivation's power (10 % more or less conductance absorbs less at every period).
    """
    from bagwec.timedomain.linearise import linearised_response
    from bagwec.workflow.case import assemble

    scenario = load_case(name)
    ds_db = reference_database(name)
    model = assemble(scenario, database=reference_path(name)).nonlinear
    lin = frequency.linear_model(model.equilibrium, scenario.case)
    coeffs = frequency.hydro_coefficients(ds_db, lin.mode_names, model.equilibrium)
    w = np.sort(2 * math.pi / CHECK_PERIODS)
    a, b, x = coeffs.at(w)

    def second(omegas, a_, b_, x_, **values):
        return linearised_response(model, omegas, a_, b_, x_,
                                   model.parameters(fabric_damping=0.0, **values))

    def agree(ref, mine):
        for key in ("xi", "p1", "p2", "power"):
            got, want = mine[key], ref[key]
            if key == "xi":
                got, want = got[:, :2], want[:, :2]  # float (top) and cylinder (bottom)
            err = np.max(np.abs(got - want), axis=0) / np.max(np.abs(want), axis=0)
            assert np.all(err < 1e-10), (key, err)

    agree(frequency.solve(lin, coeffs, w), second(w, a, b, x))
    g_opt = frequency.optimal_pto_conductance(lin, coeffs, w)
    best = frequency.solve(lin, coeffs, w, conductance=g_opt)
    powers = []
    for k in range(w.size):
        one = (w[k:k + 1], a[k:k + 1], b[k:k + 1], x[k:k + 1])
        mine = second(*one, pto_conductance=g_opt[k])
        agree({key: best[key][k:k + 1] for key in ("xi", "p1", "p2", "power")}, mine)
        powers.append([float(second(*one, pto_conductance=f * g_opt[k])["power"][0])
                       for f in (1 / 1.1, 1.0, 1.1)])
    powers = np.array(powers)
    assert np.all(powers[:, 1] > powers[:, 0]) and np.all(powers[:, 1] > powers[:, 2])
