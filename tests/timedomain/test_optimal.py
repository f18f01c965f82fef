"""The optimal passive PTO (`bagwec.timedomain.optimal`): collocation of the nonlinear model
against the linear models, the lambda/2pi bound, its energy balance and CVODES.

Case M in 5 mm regular waves at T = 1.4 s (near the device's resonance) and 2.0 s, the
committed BEM database, g_max = 45 tubes (the paper's section 4 PTO, above the best constant
conductance at both periods). Measured figures quoted below are from
``pytest -m slow tests/timedomain/test_optimal.py`` (2026-12-15, n_intervals = 20, d = 3).
"""

import dataclasses
import math

import numpy as np
import pytest

from bagwec.config.device import FieldValueError
from bagwec.timedomain.optimal import (
    best_constant_linear,
    optimal_horizon,
    optimal_periodic,
    radau_coefficients,
    replay,
)
from bagwec.timedomain.waves import RegularWave, jonswap_wave
from tests.conftest import load_case, reference_path

AMPLITUDE = 0.005  # [m]
PERIODS = (1.4, 2.0)  # [s]
N_INTERVALS = 20


@pytest.fixture(scope="module")
def case_m():
    from bagwec.workflow.case import assemble

    return assemble(load_case("M"), hydro="bem", database=reference_path("M"))


@pytest.fixture(scope="module")
def g_max(case_m):
    return 45 / case_m.device.pto.tube_resistance  # [m3/(s Pa)]


_CACHE = {}


def _solve(case_m, g_max, period, constant):
    key = (period, constant)
    if key not in _CACHE:
        _CACHE[key] = optimal_periodic(case_m.nonlinear, RegularWave(amplitude=AMPLITUDE,
                                                                      period=period),
                                       g_max=g_max, n_intervals=N_INTERVALS,
                                       constant=constant, linear=case_m.linear)
    return _CACHE[key]


def _linear_optimum(case_m, period):
    """(g, P) of the best constant conductance: of the frequency model on the BEM data
    (`optimal_pto_conductance`, what ``bagwec rao --optimal-pto`` uses) and of the nonlinear
    model's own exact linearisation with its fitted radiation."""
    from bagwec.frequency.linear import solve
    from bagwec.timedomain.linearise import linearised_response

    model = case_m.nonlinear
    w = 2 * math.pi / period
    g_bem = best_constant_linear(model, w, case_m.linear)
    p_bem = solve(case_m.linear.model, case_m.linear.coefficients, [w],
                  conductance=g_bem)["power"][0] * AMPLITUDE**2
    g_own = best_constant_linear(model, w)
    a, b = model.hydro.frequency_coefficients([w])
    lin = linearised_response(model, [w], a, b, model.hydro.excitation.at([w]),
                              parameters=model.parameters(pto_conductance=g_own))
    return g_bem, p_bem, g_own, lin["power"][0] * AMPLITUDE**2


def test_radau_coefficients_integrate_polynomials():
    """Radau IIA with d points: quadrature exact to degree 2d - 2, derivative matrix exact
    on polynomials of degree d (independent: numpy's polynomial calculus)."""
    for d in (1, 2, 3, 4):
        tau, dmat, b = radau_coefficients(d)
        assert tau[0] == 0 and tau[-1] == pytest.approx(1.0, abs=1e-14)
        for k in range(2 * d - 1):
            assert b @ tau[1:] ** k == pytest.approx(1 / (k + 1), rel=1e-12)
        for k in range(d + 1):
            # sum_r D[r, j] tau_r^k = k tau_j^(k-1)
            lhs = tau**k @ dmat
            rhs = k * tau[1:] ** (k - 1) if k else np.zeros(d)
            assert np.allclose(lhs, rhs, atol=1e-12)


# --- 1. constant g: the best constant conductance ----------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("period", PERIODS)
def test_constant_reproduces_the_best_constant_conductance(case_m, g_max, period):
    """constant=True against the linear optimum. Measured (5 mm, the fit made on the
    responses): P / P_own - 1 = +8.7e-4 (1.4 s), +5.4e-4 (2.0 s) against the model's own
    linearisation (same fitted radiation: what is left is the nonlinearity at 5 mm and the
    collocation); against the frequency model on the BEM data (``bagwec rao --optimal-pto``,
    the issue's 1 %) -2.6e-3 and +1.3e-5 (with the fit judged on the kernel alone -1.30 % and
    +0.95 %, which fails the 1 %). Conductance: g / g_bem - 1 = +1.0e-3 (1.4 s), +7.7e-4
    (2.0 s); g / g_own - 1 = +2.9e-3, +1.2e-4 (the power is flat at the optimum:
    P(g (1 + e)) = P (1 - e^2 / 2 + ...), so a 1e-3 power error moves the argmax by ~4 %;
    bound 1e-2)."""
    res = _solve(case_m, g_max, period, constant=True)
    assert res.status == "ok", res.message
    g_bem, p_bem, g_own, p_own = _linear_optimum(case_m, period)
    assert np.all(res.g == res.g[0])
    assert res.mean_power_W == pytest.approx(p_own, rel=3e-3)
    # the 1 % against `bagwec rao --optimal-pto` (BEM data)
    assert abs(res.mean_power_W / p_bem - 1) < 1e-2
    assert res.g[0] == pytest.approx(g_bem, rel=1e-2)
    assert res.g[0] == pytest.approx(g_own, rel=1e-2)
    # the constant solution closes its energy balance (measured 1.0e-5, 2.5e-6)
    assert abs(res.energy_balance["relative_residual"]) < 5e-5
    for name in ("p1", "p2", "z_float", "pto_power", "pto_conductance"):
        assert "units" in res.dataset[name].attrs


# --- 2.-4. the free g(t) -----------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("period", PERIODS)
def test_free_conductance_between_constant_and_bound(case_m, g_max, period):
    """Best constant <= free g(t) <= lambda/2pi bound x incident power flux. Measured
    (N = 20): 1.4 s: 0.06325 W against 0.05543 W constant (gain 1.141), bound 0.06528 W
    (0.969 of it); 2.0 s: 0.03549 W against 0.01395 W (gain 2.544), bound 0.1939 W
    (0.183). N = 40 (benchmarks/bench_optimal.py): 0.06371 W, 0.03704 W."""
    from bagwec.frequency.bounds import incident_power_flux, lambda_over_2pi_bound

    free = _solve(case_m, g_max, period, constant=False)
    const = _solve(case_m, g_max, period, constant=True)
    assert free.status == "ok", free.message
    assert np.all((free.g >= 0) & (free.g <= g_max))
    assert free.mean_power_W >= const.mean_power_W * (1 - 1e-6)
    w = 2 * math.pi / period
    water = case_m.device.water
    bound = float(lambda_over_2pi_bound(w, water.depth)
                  * incident_power_flux(w, water.depth, water.rho, amplitude=AMPLITUDE))
    assert free.mean_power_W <= bound
    assert free.info["min_limit"] >= 0


@pytest.mark.slow
@pytest.mark.parametrize("period", PERIODS)
def test_free_conductance_energy_balance(case_m, g_max, period):
    """W_exc = E_pto + E_rad + E_fabric over one period; measured relative residual
    1.3e-3 (1.4 s, N = 20) and 4.7e-3 (2.0 s; 2.8e-3 with N = 40): the collocation's error
    where g jumps between intervals (the constant solutions close to 1e-5); bound 1.5e-2."""
    free = _solve(case_m, g_max, period, constant=False)
    e = free.energy_balance
    assert e["excitation_J"] > 0 and e["pto_J"] > 0 and e["radiation_J"] > 0
    assert e["pto_J"] == pytest.approx(free.mean_power_W * period, rel=1e-12)
    assert abs(e["relative_residual"]) < 1.5e-2


@pytest.mark.slow
@pytest.mark.parametrize("period", PERIODS)
def test_free_conductance_is_a_steady_state_of_cvodes(case_m, g_max, period):
    """CVODES (variable order BDF, rtol 1e-9) with the optimal g(t) as a piecewise-constant
    history from the solution's x(0) over 3 periods: the mean power and p1 at the interval
    ends of the last period match the collocation. Measured (N = 20): power +3.0e-3
    (1.4 s), +8.1e-3 (2.0 s; +6.9e-3 with N = 40), p1 9.9e-3 and 3.6e-2 of its amplitude:
    the L-stable collocation damps the fast bag modes that each jump of g excites and
    CVODES resolves; bounds 2e-2 and 8e-2."""
    wave = RegularWave(amplitude=AMPLITUDE, period=period)
    free = _solve(case_m, g_max, period, constant=False)
    run = replay(case_m.nonlinear, free, wave=wave, n_repeat=3)
    assert run.attrs["mean_power_W"] == pytest.approx(free.mean_power_W, rel=2e-2)
    n = free.g.size
    p1_run = run["p1"].values[4::4][-n:]  # interval ends, last period
    p1_col = free.dataset["p1"].values[1:][2::3]  # collocation point tau_3 = 1
    scale = np.max(np.abs(p1_col))
    assert np.max(np.abs(p1_run - p1_col)) < 8e-2 * scale
    # the constant solution too (tighter: no jumps of g; measured 5.2e-6, 2.4e-6)
    const = _solve(case_m, g_max, period, constant=True)
    run_c = replay(case_m.nonlinear, const, wave=wave, n_repeat=2)
    assert run_c.attrs["mean_power_W"] == pytest.approx(const.mean_power_W, rel=1e-4)


@pytest.mark.slow
def test_horizon_beats_the_best_constant_conductance(g_max):
    """An irregular record (JONSWAP Hs 1 cm, Tp 1.6 s) over a 1.5 s horizon with a 1 s tail:
    IPOPT converges, the collocation agrees with its CVODES replay over the horizon, and the
    bound is at least the power of the best constant conductance over the same horizon from
    the same state (CVODES, a bounded scalar search over [0, g_max]).

    Measured 2026-12-15 with the common-pole radiation fit: 19 iterations, 0.05879 W (replay
    0.05905 W, +4.4e-3), best constant 0.395 g_max with 0.05506 W: gain 1.068. Run with
    that fit: with the default spectral-factor fit (24 radiation states instead of 18) IPOPT
    stopped at the 60-iteration limit (clean-clone CI, 2026-12-25)."""
    from scipy.optimize import minimize_scalar

    from bagwec.workflow.case import assemble

    case_m = assemble(load_case("M"), hydro="bem", database=reference_path("M"),
                      radiation_method="common-pole")
    model = case_m.nonlinear
    sea = jonswap_wave(hs=0.01, tp=1.6, duration=40.0, seed=3,
                       omega_range=model.excitation.omega_range)
    res = optimal_horizon(model, sea, g_max=g_max, horizon_s=1.5, tail_s=1.0, start_s=12.0,
                          interval_s=0.07, linear=case_m.linear, max_iter=60)
    assert res.status == "ok", res.message
    assert res.t_s[0] == pytest.approx(12.04, abs=0.07)
    n_h = int(round(res.info["horizon_s"] / res.interval_s))

    def horizon_power(g):  # CVODES from res.x0 over the horizon alone
        return replay(model, dataclasses.replace(res, g=g), wave=sea).attrs["mean_power_W"]

    p_opt = horizon_power(res.g[:n_h])
    assert p_opt == pytest.approx(res.mean_power_W, rel=1.5e-2)  # the fast bag modes
    best = minimize_scalar(lambda c: -horizon_power(np.full(n_h, c * g_max)),
                           bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-3})
    p_const = -best.fun
    assert 0.0 < best.x < 1.0  # an interior maximum: the search found the best constant
    assert res.mean_power_W > p_const
    assert p_opt > p_const


# --- 5. bad input ------------------------------------------------------------------------

@pytest.mark.parametrize("value", [0.0, -1e-5, float("nan"), float("inf"), "x"])
def test_bad_g_max(case_m, value):
    with pytest.raises(FieldValueError, match="g_max"):
        optimal_periodic(case_m.nonlinear, RegularWave(amplitude=AMPLITUDE, period=1.4),
                         g_max=value)


@pytest.mark.parametrize("period", [0.3, 30.0])
def test_wave_outside_the_bem_band(case_m, g_max, period):
    with pytest.raises(FieldValueError, match="BEM band"):
        optimal_periodic(case_m.nonlinear, RegularWave(amplitude=AMPLITUDE, period=period),
                         g_max=g_max)


def test_bad_options(case_m, g_max):
    model = case_m.nonlinear
    wave = RegularWave(amplitude=AMPLITUDE, period=1.4)
    for kwargs, name in ((dict(n_intervals=2), "n_intervals"), (dict(degree=0), "degree"),
                         (dict(g_start=2 * g_max), "g_start")):
        with pytest.raises(FieldValueError, match=name):
            optimal_periodic(model, wave, g_max=g_max, **kwargs)
    with pytest.raises(FieldValueError, match="amplitude"):
        optimal_periodic(model, RegularWave(amplitude=0.0, period=1.4), g_max=g_max)
    with pytest.raises(FieldValueError, match="RegularWave"):
        optimal_periodic(model, wave.components(), g_max=g_max)
    sea = jonswap_wave(hs=0.01, tp=1.6, duration=40.0, seed=3,
                       omega_range=model.excitation.omega_range)
    with pytest.raises(FieldValueError, match="g_max"):
        optimal_horizon(model, sea, g_max=-1.0)
    with pytest.raises(FieldValueError, match="start_s"):
        optimal_horizon(model, sea, g_max=g_max, start_s=5.0)
    with pytest.raises(FieldValueError, match="WaveComponents"):
        optimal_horizon(model, wave, g_max=g_max)
    wide = dataclasses.replace(sea, omega=sea.omega * 3)
    with pytest.raises(FieldValueError, match="BEM band"):
        optimal_horizon(model, wide, g_max=g_max)
