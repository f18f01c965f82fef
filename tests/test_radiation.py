"""Tests of bagwec.radiation: impulse responses, Ogilvie relations, MIMO state-space fit.

Tier 1: synthetic passive kernels K(s) = sum_k Gamma_k s / (s^2 + alpha_k s + beta_k) with PSD
Gamma_k, whose impulse responses and state spaces are known in closed form.
Tier 2: the float-alone capytaine database tests/data/float_alone.nc (make_float_alone.py).
"""

from pathlib import Path

import numpy as np
import pytest

from bagwec import radiation as rad
from bagwec._vectorfit import section_impulse, section_response

DATA = Path(__file__).parent / "data"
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
