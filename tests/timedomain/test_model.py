"""The nonlinear CasADi model (bagwec.timedomain.model): rest state, constraint, energy terms."""

import math

import numpy as np
import pytest

from bagwec.timedomain.model import LIMIT_NAMES, OUTPUT_NAMES, Hydrodynamics, build_model
from tests.conftest import load_case, reference_path

CASES = ["U", "M", "L"]


@pytest.fixture(scope="module", params=CASES)
def model(request):
    sc = load_case(request.param)
    return build_model(sc.device, sc.case)


def _rest(model):
    return 0.0, model.initial_state(), model.zero_input(), model.parameters()


def test_equilibrium_is_fixed_point(model):
    """At the static equilibrium the generalized force balance vanishes (< 1e-9 N) and so do
    the state derivatives (< 1e-8 g: a 1e-9 N residual on the lightest bag coordinate)."""
    args = _rest(model)
    xdot = np.array(model.ode(*args)).ravel()
    assert np.max(np.abs(xdot)) < 1e-8 * model.device.water.g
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
    assert y["p1"] == pytest.approx(eq.pressure, rel=1e-9)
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
    # the mechanics force excludes the hydrodynamic memory and excitation (none here) and
    # the fabric damping of the fast shape modes
    qd = scale * x[model.n_q:2 * model.n_q]
    zeta = model.defaults["fabric_damping"]
    resid = mass @ qdd - lam * g - f + zeta * model.fabric_damping_matrix @ qd
    assert np.max(np.abs(resid)) < 1e-9 * np.max(np.abs(f))


def test_strip_estimate_is_positive(model):
    a = model.hydro.added_mass_inf
    assert np.all(np.linalg.eigvalsh(a) > 0)
    assert isinstance(model.hydro, Hydrodynamics)
    assert math.isfinite(model.air_density) and model.air_density > 1.2


def _synthetic_coefficients(model, omegas, seed=1):
    """Frequency-dependent symmetric A(w), B(w) >= 0 and X(w) on the basis modes.

    Any coefficients serve the algebraic check that two derivations of the same linear
    physics agree; these are scaled like the strip estimate so every coupling is active.
    """
    rng = np.random.default_rng(seed)
    a0 = model.hydro.added_mass_inf
    n_b = a0.shape[0]
    mix = 0.05 * rng.standard_normal((n_b, n_b))
    b0 = 2 * a0 + (mix @ mix.T) * np.mean(np.diag(a0))
    a = np.array([a0 * (1 + 0.2 * np.sin(w)) + 0.1 * b0 / (1 + w) for w in omegas])
    b = np.array([b0 * w * np.exp(-w / 4) for w in omegas])
    x = 100 * (rng.standard_normal((omegas.size, n_b)) + 1j * rng.standard_normal((omegas.size,
                                                                                     n_b)))
    x[:, 0] += model.device.water.rho_g * math.pi * model.equilibrium.waterplane_radius**2
    return a, b, x


def test_linearisation_reproduces_frequency_model(model):
    """Exact CasADi linearisation + A(w), B(w) == bagwec.frequency.linear (node coordinates) at 20
    periods in 0.8-2.5 s, for every output, to relative 1e-6 (two independent derivations)."""
    from bagwec.frequency import linear as frequency
    from bagwec.timedomain.linearise import linearised_response

    eq = model.equilibrium
    omegas = 2 * np.pi / np.linspace(2.5, 0.8, 20)  # increasing
    a, b, x = _synthetic_coefficients(model, omegas)
    lin = frequency.linear_model(eq, model.case)
    coeffs = frequency.HydroCoefficients(omega=omegas, added_mass=a, damping=b, excitation=x,
                                         mode_names=lin.mode_names)
    ref = frequency.solve(lin, coeffs, omegas)
    # without the fabric damping of the fast modes (the frequency model has none)
    mine = linearised_response(model, omegas, a, b, x, model.parameters(fabric_damping=0.0))
    for key in ("xi", "p1", "p2", "mass_flow", "power"):
        err = np.max(np.abs(mine[key] - ref[key])) / np.max(np.abs(ref[key]))
        assert err < 1e-6, key
    err = np.max(np.abs(mine["tension"] - ref["tension"][:, 0])) / np.max(
        np.abs(ref["tension"][:, 0]))
    assert err < 1e-6


def _undamped_modes(model):
    """Natural frequencies [rad/s] and shapes (in q) of the linearised undamped model with the
    PTO closed, from the constrained pencil [[K, -G^T], [G S, 0]] = w^2 [[M S, 0], [0, 0]]
    on the exact Jacobians of `linearise.linear_matrices` (a second derivation: the model
    builds C_f from its own tangent stiffness restricted to the null space of G)."""
    from scipy.linalg import eig

    from bagwec.timedomain.linearise import linear_matrices

    lin = linear_matrices(model, model.parameters(fabric_damping=0.0))
    s, n_q, t0 = lin["scale"], model.n_q, model.basis_jacobian
    mass = lin["mass_mech"] + t0.T @ model.hydro.added_mass_inf @ t0  # [kg], on qd
    a, b = np.zeros((n_q + 1, n_q + 1)), np.zeros((n_q + 1, n_q + 1))
    a[:n_q, :n_q] = -lin["df_dxq"] - lin["lam0"] * lin["dg_dxq"]
    a[:n_q, n_q], a[n_q, :n_q] = -lin["g"], lin["g"] * s
    b[:n_q, :n_q] = mass * s[None, :]
    w2, v = eig(a, b)
    keep = np.isfinite(w2) & (np.abs(w2) < 1e12)  # the constraint's eigenvalues are infinite
    assert np.all(np.abs(w2[keep].imag) < 1e-9 * np.abs(w2[keep].real))
    shapes = s[:, None] * np.real(v[:n_q, keep])
    order = np.argsort(w2[keep].real)
    return np.sqrt(w2[keep].real[order]), shapes[:, order], mass


def test_fabric_damping_spares_the_wave_frequency_modes(model):
    """C_f phi = 0 for every mode below the cut-off; the fast modes sit far above the waves.

    For each undamped mode phi_i (an independent eigen-solve, `_undamped_modes`) the damping
    force per unit zeta and unit modal velocity, |C_f phi_i|, is normalised by what a mode at
    the cut-off would get, 2 w_cut |M phi_i|. C_f = M Phi_f diag(2 w) Phi_f^T M gives 0 for
    the slow modes and w_i / w_cut for the fast ones. Measured (U, M, L, strip hydro): slow
    modes (4.1-58 rad/s, the three below 60) at most 2.8e-11, so the bound 1e-9; fast modes
    w_i / w_cut to 1e-6. Would catch: a C_f without the mass (Phi Phi^T), a cut-off not
    applied (every mode damped: ratio w_i / w_cut 0.08-0.97 on the slow modes), C_f = 0.
    """
    cutoff = 60.0  # build_model's default cutoff_omega [rad/s]
    omegas, shapes, mass = _undamped_modes(model)
    c_f = model.fabric_damping_matrix
    assert omegas == pytest.approx(model.mode_omegas, rel=1e-6)
    ratio = (np.linalg.norm(c_f @ shapes, axis=0)
             / (2 * cutoff * np.linalg.norm(mass @ shapes, axis=0)))
    slow = omegas < cutoff
    assert np.sum(slow) >= 2 and omegas.max() > cutoff  # heave and breathing among the slow
    assert np.all(ratio[slow] < 1e-9), ratio[slow]
    assert ratio[~slow] == pytest.approx(omegas[~slow] / cutoff, rel=1e-6)
    assert np.all(np.linalg.eigvalsh(0.5 * (c_f + c_f.T)) > -1e-9 * np.abs(c_f).max())


@pytest.mark.parametrize("name, method", [(c, "spectral-factor") for c in CASES]
                         + [pytest.param(c, "common-pole", marks=pytest.mark.slow)
                            for c in CASES])
def test_linearisation_with_fitted_memory_within_fit_error(name, method):
    """With A(w), B(w) of the fitted state space (what the time-domain model integrates),
    the linear response differs from bagwec.frequency.linear on the BEM data by no more than
    the fit's response targets (issue 13.2): 0.2 % of the peak for p1, p2, z_top, z_bottom,
    0.3 % for the power, over 20 periods in 0.8-2.5 s. Measured with the common-pole fit made on the
    responses: U 0.031-0.041 % / 0.052 %, M 0.058-0.112 % / 0.077 %, L 0.035-0.044 % /
    0.038 %; with the fit judged on the kernel alone 0.37-0.60 % / 0.77-1.09 %, which fails.
    With the default spectral-factor fit (every retained entry within 5 %; 2026-12-25):
    U 0.019-0.033 % / 0.039 %, M 0.030-0.049 % / 0.050 %, L 0.029-0.041 % / 0.043 %; the
    common-pole fit (above) is the slow case."""

    from bagwec.frequency import linear as frequency
    from bagwec.hydro import bem as hydro
    from bagwec.timedomain.linearise import linearised_response
    from bagwec.workflow.case import assemble

    database = reference_path(name)
    sc = load_case(name)
    case = assemble(sc, database=database, radiation_method=method)
    assert case.radiation_fit.report.method == method
    model = case.nonlinear
    ds = hydro.load_database(database)
    lin = frequency.linear_model(model.equilibrium, sc.case)
    coeffs = frequency.hydro_coefficients(ds, lin.mode_names, model.equilibrium)
    omegas = np.sort(2 * np.pi / np.linspace(0.8, 2.5, 20))
    ref = frequency.solve(lin, coeffs, omegas)
    a, b = model.hydro.frequency_coefficients(omegas)
    x = coeffs.at(omegas)[2]
    mine = linearised_response(model, omegas, a, b, x, model.parameters(fabric_damping=0.0))
    errors = {}
    for key, bound in (("p1", 2e-3), ("p2", 2e-3), ("power", 3e-3)):
        errors[key] = np.max(np.abs(mine[key] - ref[key])) / np.max(np.abs(ref[key]))
        assert errors[key] < bound, (key, errors)
    err = np.max(np.abs(mine["xi"] - ref["xi"]), axis=0) / np.max(np.abs(ref["xi"]), axis=0)
    print(f"{name} {method}: {model.n_r} radiation states, p1 {errors['p1']:.3%}, p2 "
          f"{errors['p2']:.3%}, power {errors['power']:.3%}, z_float {err[0]:.3%}, "
          f"z_cylinder {err[1]:.3%}")
    assert np.all(err[:2] < 2e-3), err[:2]


def test_pto_conductance_is_a_parameter(model):
    """Changing the PTO conductance parameter (no rebuild) matches bagwec.frequency.linear at the
    same conductance."""
    from bagwec.frequency import linear as frequency
    from bagwec.timedomain.linearise import linearised_response

    omegas = 2 * np.pi / np.linspace(2.5, 0.8, 8)
    a, b, x = _synthetic_coefficients(model, omegas, seed=4)
    lin = frequency.linear_model(model.equilibrium, model.case)
    coeffs = frequency.HydroCoefficients(omega=omegas, added_mass=a, damping=b, excitation=x,
                                         mode_names=lin.mode_names)
    g = 3.0 * model.defaults["pto_conductance"]
    ref = frequency.solve(lin, coeffs, omegas, conductance=g)
    mine = linearised_response(model, omegas, a, b, x,
                              model.parameters(fabric_damping=0.0, pto_conductance=g))
    assert np.max(np.abs(mine["power"] - ref["power"])) < 1e-6 * np.max(ref["power"])


def test_quadratic_pto_law():
    """R Q + K Q|Q| = p1 - p2 for the quadratic option; K = 0 gives the linear law."""
    sc = load_case("M")
    k_quad = 5e10  # [Pa s2/m6]
    model = build_model(sc.device, sc.case, pto_law="quadratic", pto_quadratic=k_quad)
    x = model.initial_state()
    x[2 * model.n_q] = 0.05  # 0.05 L of air moved into V1: p1 > p2
    p = model.parameters()
    _, flow, p1, p2, *_ = model.parts(x, np.zeros(model.n_q), 0.0, 0.0, p)
    flow, dp = float(flow), float(p1 - p2)
    r = 1.0 / p[0]
    assert dp > 0 and flow > 0
    assert r * flow + k_quad * flow * abs(flow) == pytest.approx(dp, rel=1e-10)
    lin_flow = float(model.parts(x, np.zeros(model.n_q), 0.0, 0.0,
                                 model.parameters(pto_quadratic=0.0))[1])
    assert lin_flow == pytest.approx(dp / r, rel=1e-12)
    with pytest.raises(ValueError, match="pto_quadratic"):
        build_model(sc.device, sc.case, pto_law="quadratic")
