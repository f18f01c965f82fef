"""Tests of bagwec.timedomain.radiation: impulse responses, Ogilvie relations, MIMO state-space fit.

Tier 1: synthetic passive kernels K(s) = sum_k Gamma_k s / (s^2 + alpha_k s + beta_k) with PSD
Gamma_k, whose impulse responses and state spaces are known in closed form.
Tier 2: the float-alone capytaine database tests/data/float_alone.nc (make_float_alone.py).
"""

import numpy as np
import pytest

from bagwec.timedomain import radiation as rad
from bagwec.timedomain.vectorfit import section_impulse, section_response
from tests.conftest import DATA, reference_path, scenario_path

OMEGA = np.concatenate([np.arange(0.3, 12.0, 0.15), np.arange(12.5, 25.01, 0.5)])


def synthetic_kernel(n=5, seed=1, n_sec=4, rank=2):
    """A passive MIMO kernel with known sections; returns (alpha, beta, gamma, a_inf)."""
    gen = np.random.default_rng(seed)
    alpha = np.array([3.0, 5.0, 2.0, 4.0, 4.0, 6.0])[:n_sec]
    beta = np.array([9.0, 30.0, 60.0, 100.0, 20.0, 90.0])[:n_sec]
    gamma = []
    for _ in range(n_sec):
        m = gen.normal(size=(n, rank))
        gamma.append(40.0 * m @ m.T)
    a_inf = 80.0 * np.eye(n) + 5.0
    return alpha, beta, np.array(gamma), a_inf


def synthetic_database(omega, alpha, beta, gamma, a_inf):
    k = np.einsum("wk,kij->wij", section_response(omega, alpha, beta), gamma)
    return a_inf[None] + k.imag / omega[:, None, None], k.real


def test_fourier_integral_is_exact_for_linear_functions():
    x = np.array([0.0, 0.7, 1.5, 4.0])
    f = np.array([0.0, 2.0, 1.0, 3.0])
    t = np.array([0.0, 1e-5, 0.3, 2.0, 17.0])
    fine = np.linspace(0, 4, 400_001)
    ff = np.interp(fine, x, f)
    for kind, fun in (("cos", np.cos), ("sin", np.sin)):
        ref = [np.trapezoid(ff * fun(ti * fine), fine) for ti in t]
        np.testing.assert_allclose(rad.fourier_integral_linear(x, f, t, kind), ref,
                                   rtol=1e-8, atol=1e-9)


def test_impulse_response_with_tail_matches_closed_form():
    alpha, beta, gamma, a_inf = synthetic_kernel()
    _, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    t = np.linspace(0.0, 15.0, 1501)
    exact = np.einsum("tk,kij->tij", section_impulse(t, alpha, beta)[0], gamma)
    scale = np.abs(exact).max()
    k_tail, share = rad.impulse_response(OMEGA, b, t)
    k_cut, _ = rad.impulse_response(OMEGA, b, t, tail="none")
    assert 0.03 < share < 0.2  # this kernel has a lot of its K(0+) above 25 rad/s
    # the truncated integral is biased at t = 0 (data stop at 25 rad/s); the tail removes it
    assert np.abs(k_cut[0] - exact[0]).max() > 0.05 * scale
    assert np.abs(k_tail - exact).max() < 0.01 * scale


def test_ogilvie_relations_round_trip():
    alpha, beta, gamma, a_inf = synthetic_kernel()
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    t = np.linspace(0.0, 20.0, 2001)
    k, _ = rad.impulse_response(OMEGA, b, t)
    b_back = rad.damping_from_impulse_response(t, k, OMEGA)
    a_back = rad.added_mass_from_impulse_response(t, k, OMEGA)
    # K(t) carries the tail error (< 1 %) and the discretisation in t
    assert np.abs(b_back - b).max() < 0.01 * np.abs(b).max()
    assert np.abs(a_back - (a - a_inf)).max() < 0.02 * np.abs(a - a_inf).max()


def test_causality_deviation_of_a_causal_and_a_non_causal_kernel():
    """`causality_deviation` (Kramers-Kronig): ~0 on a causal kernel sampled like the
    databases (to 14 rad/s, the w^-2, w^-4 tail beyond), and the deviation of an added-mass
    bump no causal kernel has (A_01 + d g(w), B unchanged) where it is put, to its
    closed-form value max_band w |d g - mean_band(d g)|."""
    omega = OMEGA[OMEGA <= 14.0]
    alpha, beta, gamma, a_inf = synthetic_kernel()
    a, b = synthetic_database(omega, alpha, beta, gamma, a_inf)
    band = rad.wave_band()
    sel = (omega >= band[0]) & (omega <= band[1])
    dev, c = rad.causality_deviation(omega, a, b, band)
    size = np.max(np.abs(b[sel] + 1j * omega[sel, None, None] * (a[sel] - c)), axis=0)
    # measured: 0.52 % of the entry's size at most (the tail model), c within 0.083 % of A_inf
    assert np.max(dev / size) < 0.01
    np.testing.assert_allclose(c, a_inf, atol=3e-3 * np.abs(a_inf).max())
    bump = 0.01 * size[0, 1] * np.exp(-((omega - 5.0) / 0.6) ** 2)
    a_bad = a.copy()
    a_bad[:, 0, 1] += bump
    a_bad[:, 1, 0] += bump
    dev_bad, _ = rad.causality_deviation(omega, a_bad, b, band)
    g = bump[sel]
    expected = np.max(np.abs(omega[sel] * (g - g.mean())))  # 4.4 % of the entry's size
    # measured 1.1 % above it (the entry's own causal residual, 0.13 % of its size)
    assert abs(dev_bad[0, 1] - expected) < 0.03 * expected
    assert dev_bad[0, 1] / size[0, 1] > 0.04
    np.testing.assert_allclose(dev_bad[2:, 2:], dev[2:, 2:], rtol=1e-9, atol=1e-12)


def test_entry_judgement_reasons():
    """An entry is left out for non-causal data (deviation > 5 % of its size) or for a
    whole value below 1e-4 of every output's peak; the others are retained."""
    size = np.array([[1.0, 0.1], [0.1, 0.01]])
    whole = np.array([[0.5, 2e-3], [2e-3, 5e-5]])
    deviation = np.array([[0.01, 0.008], [0.008, 1e-4]])
    judged = rad.EntryJudgement(size=size, whole=whole, deviation=deviation)
    np.testing.assert_array_equal(judged.retained, [[True, False], [False, False]])
    assert judged.reason(0, 0) is None
    assert judged.reason(0, 1).startswith("not causal to 5%") and "8.0%" in judged.reason(0, 1)
    assert judged.reason(1, 1).startswith("negligible") and "5e-05" in judged.reason(1, 1)


def _check_structure(fit, omega):
    ss = fit.state_space
    assert np.all(ss.poles().real < 0)
    k = ss.transfer(np.array([1e-6, 1.0, 7.0]))
    np.testing.assert_allclose(k, np.swapaxes(k, 1, 2), atol=1e-12 * np.abs(k).max())
    assert np.abs(k[0]).max() < 1e-5 * np.abs(k[1:]).max()  # zero at s = 0
    # D = 0: K(iw) -> 0 like 1/w
    k_hi = ss.transfer(np.array([1e4, 1e5]))
    assert np.abs(k_hi[1]).max() < 0.2 * np.abs(k_hi[0]).max()
    # state space c (sI - a)^-1 b equals the section form
    w = 3.3
    direct = ss.c @ np.linalg.solve(1j * w * np.eye(ss.n_states) - ss.a, ss.b)
    np.testing.assert_allclose(direct, ss.transfer([w])[0], rtol=1e-9,
                               atol=1e-9 * np.abs(direct).max())
    # a fitted model is the one StateSpace type the nonlinear model takes
    assert isinstance(ss, rad.StateSpace)
    np.testing.assert_allclose(ss.realised_transfer([w, 2 * w])[0], direct, rtol=1e-13,
                               atol=1e-13 * np.abs(direct).max())
    grid = np.geomspace(omega[0] / 20, omega[-1] * 20, 3000)
    min_eig, _ = rad.passivity_check(ss, grid)
    # a Hermitian part of rank < n has exact zero eigenvalues: round-off allowed
    assert min_eig >= -1e-12 * np.abs(fit.damping).max()


def test_fit_recovers_synthetic_kernel_with_few_states():
    alpha, beta, gamma, a_inf = synthetic_kernel()
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    fit = rad.fit_radiation(OMEGA, a, b, a_inf)
    r = fit.report
    assert r.stable and r.passivity_margin >= 0
    assert r.max_rel_error <= 0.02
    # 4 sections generate it; 2 r states per section
    assert r.order <= 4 and r.n_states == 2 * r.subspace_rank * r.order
    _check_structure(fit, OMEGA)
    # impulse response of the fit agrees with the closed form
    t = np.linspace(0, 10, 501)
    exact = np.einsum("tk,kij->tij", section_impulse(t, alpha, beta)[0], gamma)
    assert np.abs(fit.state_space.impulse_response(t) - exact).max() < 0.03 * np.abs(exact).max()


def test_fit_corrects_an_inconsistent_added_mass_inf():
    alpha, beta, gamma, a_inf = synthetic_kernel()
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    wrong = 1.02 * a_inf  # a 2 % error in A_inf adds i w dA to K
    strict = rad.fit_radiation(OMEGA, a, b, wrong, fit_added_mass_inf=False, max_order=6)
    fitted = rad.fit_radiation(OMEGA, a, b, wrong)
    # without the correction the i w dA term costs extra (high-frequency) sections
    assert fitted.report.order < strict.report.order
    assert fitted.report.max_rel_error <= 0.02
    np.testing.assert_allclose(fitted.state_space.added_mass_inf, a_inf,
                               atol=2e-3 * np.abs(a_inf).max())


def test_passivity_is_enforced_when_the_data_are_marginal():
    # rank-one B(w) (one propagating mode, as for axisymmetric modes): many zero eigenvalues,
    # an unconstrained fit dips below zero; the enforced one must not
    n = 6
    alpha, beta, gamma, a_inf = synthetic_kernel(n=n, rank=1, n_sec=5, seed=4)
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    noise = np.random.default_rng(0).normal(size=b.shape) * 1e-3 * np.abs(b).max()
    noise = 0.5 * (noise + np.swapaxes(noise, 1, 2))
    fit = rad.fit_radiation(OMEGA, a, b + noise, a_inf)
    assert fit.report.passivity_margin >= 0
    _check_structure(fit, OMEGA)


def test_transform_congruence():
    alpha, beta, gamma, a_inf = synthetic_kernel(n=4)
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    tr = np.array([[1.0, 0.0], [1.0, 0.5], [0.0, 1.0], [0.2, 0.0]])
    fit_t = rad.fit_radiation(OMEGA, a, b, a_inf, transform=tr, dofs=["x", "y"])
    direct = rad.fit_radiation(OMEGA, np.einsum("ip,wij,jq->wpq", tr, a, tr),
                               np.einsum("ip,wij,jq->wpq", tr, b, tr), tr.T @ a_inf @ tr)
    w = np.array([2.0, 5.0])
    np.testing.assert_allclose(fit_t.state_space.transfer(w), direct.state_space.transfer(w),
                               rtol=1e-8)
    assert fit_t.state_space.dofs == ("x", "y")


def test_bad_input_raises():
    alpha, beta, gamma, a_inf = synthetic_kernel(n=2)
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    with pytest.raises(ValueError, match="max_rel_error"):
        rad.fit_radiation(OMEGA, a, b, a_inf, max_rel_error=0.0)
    with pytest.raises(ValueError, match="band"):
        rad.fit_radiation(OMEGA, a, b, a_inf, band=(0.1, 5.0))
    bad = b.copy()
    bad[3, 0, 0] = np.nan
    with pytest.raises(ValueError, match="radiation_damping"):
        rad.fit_radiation(OMEGA, a, bad, a_inf)


# --- tier 2: the float alone (capytaine database), rigid-body Cummins checks ---------------


def float_database():
    """(omega, A, B, A_inf, X, mass, c33) of tests/data/float_alone.nc (paper convention)."""
    xr = pytest.importorskip("xarray")
    path = DATA / "float_alone.nc"
    if not path.exists():
        pytest.fail("tests/data/float_alone.nc missing: run tests/data/make_float_alone.py")
    ds = xr.open_dataset(path).load()
    assert ds.attrs["convention"] == "exp(+iwt)"
    x = (ds["excitation_force_re"] + 1j * ds["excitation_force_im"]).isel(wave_direction=0)
    rho, g = ds.attrs["rho"], ds.attrs["g"]
    return (ds["omega"].values, ds["added_mass"].values, ds["radiation_damping"].values,
            ds["added_mass_inf"].values, x.values[:, 0], ds.attrs["displaced_mass"],
            rho * g * ds.attrs["waterplane_area"])


@pytest.fixture(scope="module")
def float_fit():
    omega, a, b, a_inf, x, mass, c33 = float_database()
    fit = rad.fit_radiation(omega, a, b, a_inf, dofs=["float_heave"])
    return fit, (omega, a, b, a_inf, x, mass, c33)


def test_float_fit_meets_the_acceptance(float_fit):
    fit, _ = float_fit
    r = fit.report
    assert r.stable and r.passivity_margin >= 0 and r.max_rel_error <= 0.02
    _check_structure(fit, fit.omega)


def test_float_ogilvie_consistency(float_fit):
    """K(t) from B reproduces A(w) - A_inf; the A_inf it implies matches the fitted one."""
    fit, (omega, a, b, a_inf, *_rest) = float_fit
    t = np.linspace(0.0, 30.0, 6001)
    k, _ = rad.impulse_response(omega, b, t)
    a_minus = rad.added_mass_from_impulse_response(t, k, omega)[:, 0, 0]
    a_inf_kk = a[:, 0, 0] - a_minus  # should be constant in omega
    band = (omega > 1.5) & (omega < 12.0)
    spread = np.ptp(a_inf_kk[band])
    assert spread < 0.02 * np.ptp(a[:, 0, 0])
    assert np.median(a_inf_kk[band]) == pytest.approx(fit.state_space.added_mass_inf[0, 0],
                                                      rel=0.01)
    b_back = rad.damping_from_impulse_response(t, k, omega)[:, 0, 0]
    assert np.abs(b_back - b[:, 0, 0])[band].max() < 0.01 * b.max()
    # the fitted state space has nearly the same impulse response after the first instants
    # (K(0+) = (2/pi) int B dw is set by B above the fitted band)
    k_fit = fit.state_space.impulse_response(t)[:, 0, 0]
    late = t >= 0.1
    assert np.abs(k_fit - k[:, 0, 0])[late].max() < 0.03 * np.abs(k).max()


def _ss_heave_rhs(ss, mass, c33, force):
    m_total = mass + ss.added_mass_inf[0, 0]

    def rhs(t, y):
        z, v, xr_ = y[0], y[1], y[2:]
        acc = (force(t) - c33 * z - ss.c[0] @ xr_) / m_total
        return np.concatenate([[v, acc], ss.a @ xr_ + ss.b[:, 0] * v])

    return rhs


def _harmonic(t, z, omega):
    """Complex amplitude Z of z = Re(Z e^{iwt}) by least squares."""
    design = np.column_stack([np.cos(omega * t), -np.sin(omega * t)])
    c = np.linalg.lstsq(design, z, rcond=None)[0]
    return c[0] + 1j * c[1]


@pytest.mark.integration
def test_cummins_regular_waves_reproduce_the_rao(float_fit):
    from scipy.integrate import solve_ivp

    from bagwec.timedomain.waves import RegularWave

    fit, (omega, a, b, _a_inf, x, mass, c33) = float_fit
    ss = fit.state_space
    amplitude = 0.03
    for period in (0.8, 1.0, 1.2, 1.6, 2.5):
        i = int(np.argmin(np.abs(omega - 2 * np.pi / period)))  # a BEM frequency
        w = omega[i]
        wave = RegularWave(amplitude=amplitude, period=2 * np.pi / w, ramp_duration=5 * period)
        x_col = x[:, None]

        def force(t, wave=wave, x_col=x_col):
            return wave.excitation_force([t], omega, x_col)[0, 0]

        t_end = 45 * wave.period
        sol = solve_ivp(_ss_heave_rhs(ss, mass, c33, force), (0, t_end),
                        np.zeros(2 + ss.n_states), method="DOP853", rtol=1e-9, atol=1e-12,
                        dense_output=True)
        t = np.linspace(t_end - 10 * wave.period, t_end, 2001)
        z_sim = _harmonic(t, sol.sol(t)[0], w)
        rao = x[i] / (-w**2 * (mass + a[i, 0, 0]) + 1j * w * b[i, 0, 0] + c33)
        # measured (2026-12-15): 0.20, 0.52, 0.60, 0.34, 0.09 % at the five periods, all of
        # it the fit's (its max_rel_error 8.0e-3; DOP853 at rtol 1e-9 adds < 1e-6): the
        # bound 1 % is that fit error rounded up, 1.7x the largest measured
        assert abs(z_sim - amplitude * rao) <= 0.01 * abs(amplitude * rao), period


def _convolution_heave(t, force, kernel, mass, a_inf, c33):
    """Newmark (average acceleration) Cummins integration with the memory integral by
    the trapezoidal rule over the stored velocities; kernel sampled on the same step."""
    dt = t[1] - t[0]
    n = t.size
    z, v, acc = np.zeros(n), np.zeros(n), np.zeros(n)
    m_total = mass + a_inf
    k0 = kernel[0]
    lhs = m_total + 0.25 * dt**2 * k0 + 0.25 * dt**2 * c33
    rev = kernel[::-1]
    nk = kernel.size
    for j in range(n - 1):
        # memory from the past velocities v_0..v_j at t_{j+1} (trapezoid, v_{j+1} term apart)
        lo = max(0, j + 1 - (nk - 1))
        past = v[lo:j + 1] @ rev[nk - 1 - (j + 1 - lo):nk - 1] * dt
        if lo == 0:
            past -= 0.5 * dt * kernel[j + 1] * v[0] if j + 1 < nk else 0.0
        v_pred = v[j] + 0.5 * dt * acc[j]
        z_pred = z[j] + dt * v[j] + 0.25 * dt**2 * acc[j]
        rhs = force[j + 1] - past - 0.5 * dt * k0 * v_pred - c33 * z_pred
        acc[j + 1] = rhs / lhs
        v[j + 1] = v_pred + 0.5 * dt * acc[j + 1]
        z[j + 1] = z_pred + 0.25 * dt**2 * acc[j + 1]
    return z


@pytest.mark.integration
def test_state_space_matches_direct_convolution_in_irregular_sea(float_fit):
    from scipy.integrate import solve_ivp

    from bagwec.timedomain.waves import jonswap_wave

    fit, (omega, _a, b, _a_inf, x, mass, c33) = float_fit
    ss = fit.state_space
    duration, dt = 150.0, 0.005
    sea = jonswap_wave(hs=0.1, tp=1.4, duration=duration, seed=5, ramp_duration=10.0)
    t = np.arange(0.0, duration + dt / 2, dt)
    force = sea.excitation_force(t, omega, x[:, None])[:, 0]
    kernel, _ = rad.impulse_response(omega, b, np.arange(0.0, 15.0, dt))
    z_conv = _convolution_heave(t, force, kernel[:, 0, 0], mass,
                                ss.added_mass_inf[0, 0], c33)

    def f_of_t(tt):
        return np.interp(tt, t, force)  # force on a 5 ms grid: smooth at these periods

    sol = solve_ivp(_ss_heave_rhs(ss, mass, c33, f_of_t), (0, duration),
                    np.zeros(2 + ss.n_states), method="DOP853", rtol=1e-8, atol=1e-11,
                    t_eval=t, max_step=0.02)
    z_ss = sol.y[0]
    sel = t > 20.0
    err = np.linalg.norm(z_ss[sel] - z_conv[sel]) / np.linalg.norm(z_conv[sel])
    # measured 0.46 % (README, Radiation): the fit's error (max_rel_error 8.0e-3), as in the
    # regular-wave test; bound 1 %
    assert err < 0.01


# --- tier 3: the device databases of cases U, M, L (committed by the hydro module) ------


@pytest.mark.parametrize("case", ["U", "M", "L"])
def test_device_fit_acceptance(case, capsys):
    """`bagwec fit --method common-pole --json` on the committed database (stdout must be that
    JSON alone; the default spectral-factor fit: `test_spectral.py`): stable,
    passive, the kernel within 3 % (Frobenius, measured 0.52-2.14 %), the responses within
    the issue's targets."""
    import json

    from bagwec.cli.main import main

    assert main(["fit", str(scenario_path(case)), "--database", str(reference_path(case)),
                 "--method", "common-pole", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "common-pole"
    assert out["stable"] is True
    assert out["passivity_margin"] >= 0
    assert out["max_rel_error"] <= 0.03
    assert out["n_states"] == 2 * out["subspace_rank"] * out["order"]
    # judged entry by entry (issue 13.2): every retained pair, sorted worst first, each by
    # its own size; the modes left out are named with the reason
    n = len(out["dofs"])
    errors = [e["max_rel_error"] for e in out["entry_errors"]]
    assert len(errors) == n * (n + 1) // 2 and errors == sorted(errors, reverse=True)
    assert out["entries_over_tolerance"] == sum(e > out["entry_tolerance"] for e in errors)
    assert max(e["size_relative"] for e in out["entry_errors"]) == 1.0
    # each entry's own effect on the outputs is reported (first order, relative to the peak)
    assert all(e["response_effect"] >= 0 for e in out["entry_errors"])
    # every entry is retained (the 5 % goal applies) or left out with its reason printed:
    # non-causal data or a whole value below 1e-4 of every output's peak
    left = [e for e in out["entry_errors"] if not e["retained"]]
    assert all(e["left_out_because"] is None for e in out["entry_errors"] if e["retained"])
    for e in left:
        causal = e["causality_deviation"] > out["entry_tolerance"]
        assert e["left_out_because"].startswith("not causal" if causal else "negligible")
        assert causal or e["whole_effect"] <= 1e-4
    assert out["entries_retained"] == len(out["entry_errors"]) - len(left)
    assert out["retained_over_tolerance"] == sum(
        e["max_rel_error"] > out["entry_tolerance"] for e in out["entry_errors"]
        if e["retained"])
    # float heave, the entry every output depends on, is retained and within the goal
    float_entry = next(e for e in out["entry_errors"]
                       if e["influenced_dof"] == e["radiating_dof"] == "float_heave")
    assert float_entry["retained"] and float_entry["max_rel_error"] <= 0.05
    dropped = {d["mode"] for d in out["dropped_modes"]}
    assert dropped == {"U": set(), "M": set(), "L": {"bag_z_15", "bag_z_16"}}[case]
    assert all("carries no radiation" in d["reason"] for d in out["dropped_modes"])
    assert n + len(dropped) == 32
    # the frequency model with the fitted A and B (issue 13.2: 0.2 % of each output's peak,
    # 0.3 % in power). Fitted on the response rows (2026-12-15): U 0.034-0.053 % / 0.076 %,
    # M 0.109-0.164 % / 0.077 %, L 0.036-0.049 % / 0.040 %; the fit judged on the kernel alone
    # (main before) 0.37-0.68 % and 0.66-1.17 %, which fails here
    resp = out["response_errors"]
    assert set(resp) == {"z_top", "z_bottom", "p1", "p2", "tension", "power"}
    assert max(v for k, v in resp.items() if k != "power") <= 0.002, resp
    assert resp["power"] <= 0.003, resp
    # the first-order rows the order was chosen on (target 1.5e-3), and the states it cost
    # (measured U 24, M 18, L 24; main had 18, 12, 12)
    assert out["response_error"] <= 1.5e-3
    assert out["n_states"] <= 24


def test_fit_response_errors_of_an_exact_and_a_perturbed_fit():
    """`fit_response_errors` against fits whose A, B are known: the BEM's own (0 to
    round-off) and the BEM's with B x 1.01 on the float (a 1 % damping error must show)."""
    from bagwec.validation.analysis import fit_response_errors
    from bagwec.workflow.case import assemble

    case = assemble(scenario_path("M"), database=reference_path("M"))
    coefficients = case.linear.coefficients
    names = list(coefficients.mode_names)

    class KnownFit:
        def __init__(self, factor):
            self.factor = factor
            self.state_space = type("SS", (), {"dofs": tuple(names)})()

        def fitted_coefficients(self, w):
            a, b, _ = coefficients.at(w)
            b = b.copy()
            b[:, 0, 0] *= self.factor
            return a, b

    w = np.linspace(1.6, 10.4, 120)
    exact = fit_response_errors(case.linear, KnownFit(1.0), w)
    assert max(exact.values()) < 1e-12, exact
    perturbed = fit_response_errors(case.linear, KnownFit(1.01), w)
    assert 1e-3 < perturbed["power"] < 0.05, perturbed
    assert perturbed["z_top"] > 1e-3, perturbed


def test_fit_on_response_rows_meets_them_passive_and_exact_in_structure():
    """`fit_radiation(response=...)` on a synthetic kernel with rows whose effect is known.

    Rows: left, right random complex (n_w, 6, n), scaled so the data's own effect is O(1).
    The fit must be stable, passive, symmetric, K(0) = 0, D = 0 (`_check_structure`); its
    reported response_error must be the first-order effect computed here from the fitted
    and the data kernels, and meet the target; and a target the order cannot meet must
    raise the order (one more section than the easy one)."""
    alpha, beta, gamma, a_inf = synthetic_kernel(n=5, n_sec=4, rank=2, seed=2)
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    band = rad.wave_band()
    rows = OMEGA[(OMEGA >= band[0]) & (OMEGA <= band[1])]
    gen = np.random.default_rng(5)
    shape = (rows.size, 6, 5)
    left = gen.normal(size=shape) + 1j * gen.normal(size=shape)
    right = gen.normal(size=shape) + 1j * gen.normal(size=shape)
    k_rows = b[np.isin(OMEGA, rows)] + 1j * rows[:, None, None] * (
        a[np.isin(OMEGA, rows)] - a_inf)
    size = np.max(np.abs(np.einsum("woi,wij,woj->wo", left, k_rows, right)))
    weights = rad.ResponseWeights(omega=rows, left=left / size, right=right,
                                  dofs=tuple(f"q{i}" for i in range(5)))
    loose = rad.fit_radiation(OMEGA, a, b, a_inf, dofs=weights.dofs, response=weights,
                              max_response_error=2e-2)
    tight = rad.fit_radiation(OMEGA, a, b, a_inf, dofs=weights.dofs, response=weights,
                              max_response_error=1e-4)
    for fit, target in ((loose, 2e-2), (tight, 1e-4)):
        r = fit.report
        assert r.stable and r.passivity_margin >= 0
        _check_structure(fit, OMEGA)
        k_fit = fit.state_space.transfer(rows)
        # the fit's A_inf correction moves K by -i w dA: the rows see the data with the
        # database's A_inf, so compare K_fit + i w (A_inf,fit - A_inf) with it
        d_a = fit.state_space.added_mass_inf - a_inf
        effect = weights.effect(k_fit + 1j * rows[:, None, None] * d_a - k_rows)
        assert np.max(np.abs(effect)) == pytest.approx(r.response_error, rel=1e-6)
        assert r.response_error <= target
    assert tight.report.order > loose.report.order
    # the rows must be on the data's frequencies, and on its modes
    with pytest.raises(ValueError, match="one of the data's"):
        rad.fit_radiation(OMEGA, a, b, a_inf, dofs=weights.dofs,
                          response=rad.ResponseWeights(omega=rows + 0.01, left=left,
                                                       right=right, dofs=weights.dofs))
    with pytest.raises(ValueError, match="no sensitivity for modes"):
        rad.fit_radiation(OMEGA, a, b, a_inf, dofs=["x0", "q1", "q2", "q3", "q4"],
                          response=weights)


def test_fit_database_keeps_its_fits(monkeypatch):
    """The same database and arguments give the same fit object without fitting again;
    other arguments fit again."""
    import xarray as xr

    alpha, beta, gamma, a_inf = synthetic_kernel(n=3, n_sec=2, rank=1, seed=7)
    a, b = synthetic_database(OMEGA, alpha, beta, gamma, a_inf)
    dofs = ["q0", "q1", "q2"]
    dims = ("omega", "influenced_dof", "radiating_dof")
    ds = xr.Dataset({"added_mass": (dims, a), "radiation_damping": (dims, b),
                     "added_mass_inf": (dims[1:], a_inf)},
                    coords={"omega": OMEGA, "influenced_dof": dofs, "radiating_dof": dofs})
    calls = []
    real = rad.fit_radiation
    monkeypatch.setattr(rad, "fit_radiation", lambda *x, **k: calls.append(1) or real(*x, **k))
    first = rad.fit_database(ds)
    assert rad.fit_database(ds) is first and len(calls) == 1
    other = rad.fit_database(ds, max_rel_error=0.01)
    assert other is not first and len(calls) == 2
    changed = ds.copy(deep=True)
    changed["radiation_damping"].values[3, 0, 0] *= 1.001
    assert rad.fit_database(changed) is not first and len(calls) == 3


def test_fit_of_the_deflated_case_is_strict_json(capsys):
    """The deflated case (no air: p1, p2 and power are zero) fits with the common-pole fit
    its scenario names, and its response errors leave those outputs out instead of
    dividing by their zero peaks. Before this test the JSON held NaN (not JSON) for them."""
    import json

    from bagwec.cli.main import main

    def no_nan(text):
        raise ValueError(f"{text} in the JSON")

    assert main(["fit", str(scenario_path("deflated")), "--database",
                 str(reference_path("deflated")), "--json"]) == 0
    out = json.loads(capsys.readouterr().out, parse_constant=no_nan)
    assert out["method"] == "common-pole"
    assert set(out["response_errors"]) == {"z_top", "z_bottom", "tension"}
    assert max(out["response_errors"].values()) <= 0.002


def test_max_response_error_option_sets_the_target(capsys):
    """`bagwec fit --method common-pole --max-response-error 0.005`: the first order whose
    rows meet 0.5 % (case M, measured: order 2, 12 states, 0.35 %), fewer states than the
    default 1.5e-3 (18)."""
    import json

    from bagwec.cli.main import main

    argv = ["fit", str(scenario_path("M")), "--database", str(reference_path("M")), "--json",
            "--method", "common-pole"]
    assert main(argv + ["--max-response-error", "0.005"]) == 0
    loose = json.loads(capsys.readouterr().out)
    assert main(argv) == 0
    default = json.loads(capsys.readouterr().out)
    assert default["response_error"] <= 1.5e-3 < loose["response_error"] <= 0.005
    assert loose["n_states"] < default["n_states"]
