"""Statics: the discrete chain equilibrium, the S trajectory, the paper's tables, eq 5."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import optimize

from bagwec.statics import chain as statics
from bagwec.statics import paper_method, trajectory
from bagwec.statics.trajectory import solve_case
from tests.conftest import load_case

TABLE = {  # name: (bag volume [L], pressure [m], branch)  -- paper Tables 1 and 2
    "U": (30.754, 1.1881, "upper"), "M": (11.165, 1.2301, "middle"),
    "L": (3.986, 1.2502, "lower"), "M1": (26.522, 1.1552, "middle"),
    "M2": (20.625, 1.1802, "middle"), "M3": (16.250, 1.2051, "middle"),
}


@pytest.fixture(scope="module")
def device():
    return load_case("M").device


def with_n(device, n):
    return dataclasses.replace(device, bag=dataclasses.replace(device.bag, n_elements=n))


@pytest.mark.parametrize("name", sorted(TABLE))
def test_table_points(name):
    """Tables 1-2: pressure at the tabulated volume within 0.002 m, and the right branch."""
    sc = load_case(name)
    eq = solve_case(sc.device, sc.case)
    volume_l, p_table, branch = TABLE[name]
    assert eq.bag_volume == pytest.approx(volume_l * 1e-3, rel=1e-12)
    assert abs(eq.pressure_m - p_table) < 0.002
    assert eq.branch == branch


def test_equilibrium_residuals_and_body_balances(device):
    """Newton residual at round-off; eq 2 exact; eqs 3-4 of the paper to O(h)."""
    weight = device.float_body.mass * device.water.g
    fb, cyl, water, bag = device.float_body, device.cylinder, device.water, device.bag
    errors = []
    for n in (16, 32, 64):
        eq = statics.solve_volume(with_n(device, n), 11.165e-3)
        assert eq.residual < 1e-11 * weight
        v_float = fb.cone_volume(eq.draught) + fb.pipe_volume
        whole = fb.mass + cyl.mass - water.rho * (v_float + eq.bag_volume + cyl.volume)
        assert abs(whole) < 1e-10 * fb.mass  # eq 2
        # eq 3 on the float, with the top element's tension and angle
        float_eq = ((fb.mass - water.rho * v_float) * water.g - eq.vertical_force
                    - math.pi * bag.r_top**2 * (water.rho_g * eq.z_top + eq.pressure))
        # eq 4 on the cylinder with the bottom element
        cyl_eq = ((cyl.mass - water.rho * cyl.volume) * water.g
                  + eq.tensions[-1] * math.sin(eq.angles[-1])
                  + math.pi * bag.r_bottom**2 * (water.rho_g * eq.z_bottom + eq.pressure))
        errors.append((abs(float_eq), abs(cyl_eq)))
    errors = np.array(errors)
    # the lumped load of half an element at the end node is O(h): halves with N doubled
    assert np.all(errors[1:] < 0.6 * errors[:-1])
    assert np.all(errors[-1] < 0.01 * weight)


def test_convergence_in_n_at_fixed_air(device):
    """Bag volume at the case's amount of air changes < 0.3 % from N to 2N (default N).

    Measured (2026-12-15, N = 16 -> 32): case M dV/V = 9.6e-4 and, at fixed volume,
    dp/p = -5.7e-4; bounds 3e-3 and 1.5e-3 (were 5e-3 and 1e-3 "much less than 0.1 %").
    For the other cases dV/V is 1.1e-3 (U) and 6.5e-3 (L: the default N converges slowest on
    the lower branch), dp/p -2.3e-3 (U) and -5.1e-4 (L): not asserted here.
    """
    sc = load_case("M")
    case = sc.case
    water = device.water
    n = device.bag.n_elements
    eq = solve_case(device, case)
    v_rest = case.v1_mean(device) - case.bag_volume  # pipe + tanks
    p_abs = water.p_atm + eq.pressure
    v1 = case.bag_volume + v_rest

    def gas_pressure(v_bag):  # isentropic, same air mass
        return p_abs * (v1 / (v_bag + v_rest)) ** water.gamma_air - water.p_atm

    fine = with_n(device, 2 * n)
    y0 = statics.solve_volume(fine, case.bag_volume)

    def mismatch(v):
        e = statics.solve_volume(fine, v, guess=np.r_[y0.q, y0.pressure,
                                                      y0.horizontal_reaction])
        return e.pressure - gas_pressure(v)

    v_fine = optimize.brentq(mismatch, 0.9 * case.bag_volume, 1.1 * case.bag_volume)
    assert abs(v_fine - case.bag_volume) / case.bag_volume < 3e-3
    # at fixed volume, the pressure changes by 0.057 %
    assert abs(y0.pressure - eq.pressure) / eq.pressure < 1.5e-3


def test_chain_converges_to_paper_shooting(device):
    """Chain model (straight elements) -> paper arc elements, second order in h."""
    ref = paper_method.paper_equilibrium(device, 11.165e-3, n_elements=400)
    err = [abs(statics.solve_volume(with_n(device, n), 11.165e-3).pressure - ref["pressure"])
           for n in (8, 16, 32)]
    ratios = np.array(err[:-1]) / np.array(err[1:])
    assert np.all((ratios > 3.0) & (ratios < 5.5)), ratios
    assert err[-1] < 2e-4 * ref["pressure"]


def test_uniform_pressure_first_integral():
    """No hydrostatic gradient: no-hoop-stress shape obeys sin A + pi P R^2 / T = const.

    With uniform net pressure, eq 1 is T dA/ds = -2 pi R P and dR/ds = cos A, so
    d(sin A)/ds = -(2 pi P / T) R dR/ds: sin A + pi P R^2 / T is constant along the tendon
    (Taylor's parachute equation). The arc discretisation keeps it to O(h^2).
    """
    p, t = 2000.0, 300.0
    devs = []
    for n in (20, 40, 80):
        prof = paper_method.paper_profile(p, -1.0, 0.3, t, 0.58, 0.02, n, 9810.0,
                                          hydrostatic=False)
        invariant = np.sin(prof["angles"]) + math.pi * p * prof["r"] ** 2 / t
        devs.append(np.max(np.abs(invariant - invariant[0])))
    assert devs[-1] < 2e-4
    assert devs[0] / devs[1] > 3.5 and devs[1] / devs[2] > 3.5


def test_frustum_volume_exact_for_cylinder_and_cone(device):
    """The chain volume is exact for straight profiles (cylinder and cone frusta)."""
    fns = statics.chain_equations(device)
    n = device.bag.n_elements
    vertical = np.r_[0.6, np.full(n, -math.pi / 2)]
    r = device.bag.r_top
    assert float(fns["volume"](vertical)) == pytest.approx(math.pi * r**2 * 0.58, rel=1e-12)


def test_trajectory_has_two_vertical_tangents_and_three_equilibria(device):
    traj = trajectory.trajectory(device)
    assert len(traj.turning_points) == 2
    low, up = traj.turning_points
    assert low.bag_volume < up.bag_volume and low.pressure > up.pressure
    for tp in traj.turning_points:
        slope, _ = statics.dp_dv(device, np.r_[tp.q, tp.pressure, tp.horizontal_reaction],
                                  tp.bag_volume)
        assert abs(slope) < 1e-6 * abs(traj.dp_dv).max()
    # P(V) rises on the lower section, falls on the middle, rises on the upper one
    v = traj.bag_volume
    assert np.all(traj.dp_dv[v < low.bag_volume] > 0)
    assert np.all(traj.dp_dv[(v > low.bag_volume) & (v < up.bag_volume)] < 0)
    assert np.all(traj.dp_dv[v > up.bag_volume] > 0)
    p_mid = 0.5 * (low.pressure + up.pressure)
    eqs = trajectory.equilibria_at_pressure(device, p_mid)
    assert [e.branch for e in eqs] == ["lower", "middle", "upper"]
    for e in eqs:
        assert e.pressure == pytest.approx(p_mid, rel=1e-9)
    # top elevations differ: three draughts for the same pressure (paper abstract)
    assert np.all(np.diff([e.z_top for e in eqs]) > 1e-3)
    # outside the tangents' range there is one equilibrium
    above = trajectory.equilibria_at_pressure(device, low.pressure + 0.01 * p_mid)
    assert [e.branch for e in above] == ["upper"]


def test_vertical_force_below_20_newton(device):
    """Paper figure 7: the upward force per tendon on the float stays below 20 N."""
    traj = trajectory.trajectory(device)
    assert traj.vertical_force_per_tendon.max() < 20.0
    assert traj.vertical_force_per_tendon.min() < 0 < traj.vertical_force_per_tendon.max()


def test_stability_limit_reproduces_paper_figure_6():
    """45-deg cone, M_float = rho pi 0.5^3/3, d_G = 0.15, d_T = 0.5: limit at R_w = 0.42 m.

    Eq 3 with R_top = 0 gives the required T_v = rho g pi (0.5^3 - R_w^3)/3; it is zero at
    R_w = 0.5 m and meets the eq 5 limit near 0.42 m (paper section 4b).
    """
    rho, g = 1000.0, 9.81

    def required(r_w):
        return rho * g * math.pi * (0.5**3 - r_w**3) / 3

    def gap(r_w):
        return required(r_w) - statics.stability_limit(r_w, 0.15, 0.5, rho, g)

    r_cross = optimize.brentq(gap, 0.3, 0.5)
    assert r_cross == pytest.approx(0.42, abs=0.005)
    assert required(0.5) == pytest.approx(0.0, abs=1e-9)


def test_deflated_equilibrium(device):
    eq = statics.deflated_equilibrium(device)
    fb, cyl, water = device.float_body, device.cylinder, device.water
    v_float = fb.cone_volume(eq.draught) + fb.pipe_volume
    assert fb.mass + cyl.mass == pytest.approx(water.rho * (v_float + cyl.volume), rel=1e-12)
    assert eq.z_top - eq.z_bottom == pytest.approx(device.bag.tendon_length, rel=1e-12)
    assert eq.pressure is None and eq.bag_volume == 0.0


def test_bad_requests(device):
    with pytest.raises(ValueError, match="bag_volume"):
        statics.solve_volume(device, -1e-3)
    with pytest.raises(ValueError, match="bag_volume"):
        statics.solve_volume(device, float("nan"))
    with pytest.raises(statics.StaticsError, match="no equilibrium at pressure"):
        trajectory.equilibria_at_pressure(device, 5.0 * device.water.rho_g)
    with pytest.raises(ValueError, match="cg_above_apex"):
        statics.stability_limit(0.4, 0.5, 0.5)


def test_basis_mode_names_order_and_bad_counts():
    assert statics.basis_mode_names(3) == ["float_heave", "cylinder_heave", "bag_r_02",
                                           "bag_r_03", "bag_z_02", "bag_z_03"]
    assert statics.basis_mode_names(1) == ["float_heave", "cylinder_heave"]
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match=f"n_elements = {bad!r}: must be an integer >= 1"):
            statics.basis_mode_names(bad)


def test_solve_case_refuses_a_declared_branch_it_is_not_on():
    """A deflated bag is on the lower section: a case declaring "middle" is refused, with
    the volume ranges of the sections (was never compared)."""
    from bagwec.statics.trajectory import BranchMismatchError

    sc = load_case("deflated")
    case = dataclasses.replace(sc.case, branch="middle")
    with pytest.raises(BranchMismatchError, match=r"case deflated: case.branch = 'middle': "
                       r"the mean bag volume 0.000 L lies on the lower section .* "
                       r"\(sections by bag volume: lower < 4.100 L, middle"):
        solve_case(sc.device, case)
    assert solve_case(sc.device, dataclasses.replace(case, branch="lower")).branch == "lower"
