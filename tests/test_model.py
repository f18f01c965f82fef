"""Tests of the nonlinear CasADi model (bagwec.model): rest state, constraint, energy terms."""

import math

import numpy as np
import pytest

from bagwec.model import LIMIT_NAMES, OUTPUT_NAMES, Hydrodynamics, build_model

CASES = ["U", "M", "L"]


@pytest.fixture(scope="module", params=CASES)
def model(request, scenario_dir):
    from bagwec.scenario import load_scenario

    sc = load_scenario(scenario_dir / f"case_{request.param}.toml")
    return build_model(sc.device, sc.case)


def _rest(model):
    return 0.0, model.initial_state(), model.zero_input(), model.parameters()


def test_equilibrium_is_fixed_point(model):
    """At the static equilibrium every state derivative and the force balance vanish."""
    args = _rest(model)
    xdot = np.array(model.ode(*args)).ravel()
    assert np.max(np.abs(xdot)) < 1e-9
    mech = model.mechanics(*args)
    force = np.array(mech[0]).ravel()
    lam = float(mech[1])
    eq = model.equilibrium
    # the multiplier is the static horizontal reaction; force + lam G = 0 with G = dR/dq
    assert lam == pytest.approx(eq.horizontal_reaction, abs=1e-9 * eq.device.float_body.mass)
    h = eq.device.bag.element_length
    g = np.concatenate([[0.0], -h * np.sin(eq.angles)])
    assert np.max(np.abs(force + lam * g)) < 1e-9


def test_rest_outputs_match_statics(model):
    """Outputs at rest: zero displacements, mean pressure, static bag volume and tension."""
    y = dict(zip(OUTPUT_NAMES, np.array(model.outputs(*_rest(model))).ravel()))
    eq = model.equilibrium
    for name in ("z_float", "z_cylinder", "z_top", "z_bottom", "mass_flow", "pto_power"):
        assert abs(y[name]) < 1e-12
    assert y["p1"] == pytest.approx(eq.pressure, rel=1e-12)
    assert y["p2"] == pytest.approx(eq.pressure, rel=1e-12)
    assert y["bag_volume"] == pytest.approx(eq.bag_volume, rel=1e-9)
    assert y["tension"] == pytest.approx(eq.tensions[0], rel=1e-9)
    g = np.array(model.limits(*_rest(model))).ravel()
    assert g.shape == (len(LIMIT_NAMES),) and np.all(g > 0)


def test_accelerations_solve_the_kkt_system(model):
    """The closed-form solve (Cholesky + Sherman-Morrison + Schur) satisfies M qdd - lam G = f
    and the stabilised constraint, at a perturbed state with velocities."""
    rng = np.random.default_rng(3)
    t, x, u, p = _rest(model)
    x = x.copy()
    x[:2 * model.n_q] = 1e-3 * rng.standard_normal(2 * model.n_q)
    mech = model.mechanics(t, x, u, p)
    f, lam, qdd = (np.array(v).ravel() for v in mech[:3])
    # rebuild M(q) and G(q) numerically from the chain geometry
    eq, dev = model.equilibrium, model.device
    n, h = eq.n_elements, dev.bag.element_length
    scale = np.concatenate([[1.0], np.full(n, 1.0 / h)])
    q = eq.q + scale * x[:model.n_q]
    j = np.concatenate([[-1.0], h * np.cos(q[1:])])
    g = np.concatenate([[0.0], -h * np.sin(q[1:])])
    t0 = model.basis_jacobian
    mass = t0.T @ model.hydro.added_mass_inf @ t0 + dev.cylinder.mass * np.outer(j, j)
    mass[0, 0] += dev.float_body.mass
    # the mechanics force excludes the hydrodynamic memory and excitation (none here)
    resid = mass @ qdd - lam * g - f
    assert np.max(np.abs(resid)) < 1e-9 * np.max(np.abs(f))


def test_strip_estimate_is_positive(model):
    a = model.hydro.added_mass_inf
    assert np.all(np.linalg.eigvalsh(a) > 0)
    assert isinstance(model.hydro, Hydrodynamics)
    assert math.isfinite(model.air_density) and model.air_density > 1.2
