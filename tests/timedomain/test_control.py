"""The causal PTO control (`bagwec.timedomain.control`): the law, the runs, the tuning.

The law is checked on hand-made dp sequences whose switch samples are worked out by hand
from the shared design (docs: the module docstring). The runs are checked against
independent results: a constant strategy against `bagwec.timedomain.integrate.simulate`
with the same conductance, the linearised run against the nonlinear one at small amplitude
and against the frequency-domain model, the two exact discretisations of the linear run
against each other, and the energy balance of a controlled nonlinear run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bagwec.config.device import FieldValueError
from bagwec.timedomain.control import (
    Controller,
    Schedule,
    Strategy,
    linear_controlled,
    simulate_controlled,
    tune_strategy,
    window_mean_power,
)
from bagwec.timedomain.waves import RegularWave
from tests.conftest import scenario_path

ON, MAX = 2e-5, 3e-5


@pytest.fixture(scope="module")
def case_m():
    import bagwec

    return bagwec.assemble(scenario_path("M"))


@pytest.fixture(scope="module")
def model_m(case_m):
    return case_m.nonlinear


# --- the law -----------------------------------------------------------------------------

def test_latching_law_switches_at_the_samples_worked_out_by_hand():
    """N_hold = 3: after each reversal of the sign of dp (from the last nonzero normal-mode
    sign) the next three intervals are latched; zeros neither trigger nor set s; a sign
    change inside the hold does not re-trigger; the exit takes s from that sample."""
    ctl = Controller(Strategy.latching(ON, 0.03, 0.01))
    dp = [0, 1, 2, 1, -1, -2, -3, -1, -2, 1, 0, 0, 0, -1, 1, -1, 1, 1, 1]
    g = ctl.run(dp)
    # g_{k+1} after sample k: k=4 triggers (g5..g7 latched), k=7 exits; k=9 triggers
    # (g10..g12), k=12 exits with dp = 0 (s = 0), k=13 sets s = -1, k=14 triggers
    # (g15..g17; the flips at k=15, 16 inside the hold change nothing), k=17 exits
    expected = [ON, ON, ON, ON, ON, 0, 0, 0, ON, ON, 0, 0, 0, ON, ON, 0, 0, 0, ON, ON]
    assert g.tolist() == expected
    assert (ctl.mode, ctl.n, ctl.s) == (0, 0, 1)


def test_declutching_uses_g_max_and_exit_with_zero_sign():
    ctl = Controller(Strategy.declutching(ON, 0.02, MAX, 0.01))
    g = ctl.run([3, -3, 5, 0, 0, 2, -1])
    # k=1 triggers (s=+1 -> -1): intervals 2, 3 free; k=3 exits with dp = 0: s = 0; k=4
    # (0) sets nothing; k=5 sets s = +1; k=6 triggers
    assert g.tolist() == [ON, ON, MAX, MAX, ON, ON, ON, MAX]


def test_hold_zero_is_constant_and_rounding_of_n_hold():
    rng = np.random.default_rng(1)
    dp = rng.normal(size=500)
    assert np.all(Controller(Strategy.latching(ON, 0.0, 0.01)).run(dp) == ON)
    assert np.all(Controller(Strategy.constant(ON, 0.01)).run(dp) == ON)
    assert Strategy.latching(ON, 0.025, 0.01).n_hold == 3  # floor(2.5 + 0.5)
    assert Strategy.latching(ON, 0.0249, 0.01).n_hold == 2
    # a long hold: exactly n_hold latched intervals after the one reversal
    g = Controller(Strategy.latching(ON, 0.05, 0.01)).run([1.0] * 3 + [-1.0] * 20)
    assert int(np.sum(g == 0)) == 5 and g[4] == 0 and g[8] == 0 and g[9] == ON


def test_controller_rejects_non_finite_samples():
    ctl = Controller(Strategy.latching(ON, 0.03, 0.01))
    with pytest.raises(ValueError, match="dp = nan"):
        ctl.sample(float("nan"))


@pytest.mark.parametrize("strategy, field", [
    (Strategy.latching(4e-5, 0.1, 0.01), "g_on_m3_per_s_Pa"),
    (Strategy.latching(0.0, 0.1, 0.01), "g_on_m3_per_s_Pa"),
    (Strategy.latching(ON, 4.1, 0.01), "hold_s"),
    (Strategy.declutching(ON, -0.1, MAX, 0.01), "free_s"),
    (Strategy.latching(ON, 0.1, 0.25), "control_interval_s"),
    (Strategy.latching(ON, 0.1, 0.0), "control_interval_s"),
    (Strategy.declutching(ON, 0.1, 2 * MAX, 0.01), "g_special"),
])
def test_validated_names_the_field_value_and_range(strategy, field):
    with pytest.raises(FieldValueError, match=rf"Strategy\.{field} = .*: must be"):
        strategy.validated(MAX, 2.0)


def test_validated_rejects_g_max_not_positive():
    for g_max in (0.0, -1e-5, float("nan")):
        with pytest.raises(FieldValueError, match="g_max_m3_per_s_Pa"):
            Strategy.constant(ON, 0.01).validated(g_max, 2.0)
    assert Strategy.latching(ON, 4.0, 0.2).validated(MAX, 2.0).hold_s == 4.0  # the bounds


# --- the linearised run ------------------------------------------------------------------

def test_linear_sine_and_quintic_discretisations_agree(model_m):
    """A steady regular wave by the exact sinusoidal formula and, as a one-component sea,
    by the quintic-input Van Loan exponential: the same run to round-off."""
    wave = RegularWave(amplitude=0.01, period=2.0)
    s = Strategy.latching(ON, 0.3, 0.01)
    a = linear_controlled(model_m, wave=wave, strategy=s, duration=12.0)
    b = linear_controlled(model_m, wave=wave.components(), strategy=s, duration=12.0,
                          ramp_duration=0.0)
    assert np.array_equal(a["pto_conductance"].values, b["pto_conductance"].values)
    scale = np.abs(a["p1"].values).max()
    assert np.abs(a["p1"].values - b["p1"].values).max() < 1e-8 * scale  # measured 2e-12
    pa, pb = (window_mean_power(d, 6.0, 2.0)["mean_power_W"] for d in (a, b))
    assert abs(pa / pb - 1) < 1e-8


def test_linear_constant_run_matches_the_frequency_domain_power(case_m, model_m):
    """Constant g: the periodic mean power of the linearised time-domain model (radiation
    state space) against 1/2 g |dp|^2 A^2 of `bagwec.frequency.linear` (BEM A(w), B(w)),
    independent code; they differ by the radiation fit: measured -0.24 % (1.4 s), -0.04 %
    (2.0 s) with the fit made on the responses, -1.31 % and +0.91 % with the fit judged on
    the kernel alone (which fails the bound)."""
    from bagwec.frequency.linear import solve

    lin = case_m.linear
    for period, g in ((1.4, 1.3636e-5), (2.0, 2.5e-5)):
        fd = solve(lin.model, lin.coefficients, [2 * math.pi / period], conductance=g)
        p_fd = float(fd["power"][0]) * 0.01**2
        ds = linear_controlled(model_m, wave=RegularWave(amplitude=0.01, period=period),
                               strategy=Strategy.constant(g, 0.01), duration=30 * period,
                               record=False)
        p_td = window_mean_power(ds, 10 * period, period)["mean_power_W"]
        assert abs(p_td / p_fd - 1) < 6e-3, (period, p_td, p_fd)


def test_schedule_replays_the_controller_history(model_m):
    """The g history of a latching run, replayed open loop, gives the same run."""
    wave = RegularWave(amplitude=0.01, period=1.6)
    s = Strategy.latching(ON, 0.2, 0.01)
    a = linear_controlled(model_m, wave=wave, strategy=s, duration=8.0)
    g = a["pto_conductance"].values
    b = linear_controlled(model_m, wave=wave, strategy=Schedule(t_s=a["time"].values,
                                                                  g=g), duration=8.0)
    assert np.array_equal(b["pto_conductance"].values, g)
    assert np.array_equal(a["p1"].values, b["p1"].values)
    with pytest.raises(ValueError, match="uniformly spaced"):
        Schedule(t_s=[0.0, 0.01, 0.03], g=[1e-5, 0, 1e-5])


@pytest.mark.integration
def test_tuned_latching_beats_the_best_constant_off_resonance(case_m, model_m):
    """T = 2 s, well above case M's resonance (1.4 s): tuned latching on the linear model
    gains over the best constant conductance (measured 1.68 with the coarse grid here, 1.66
    in the README table); the constant is itself one point of the grid (hold 0)."""
    from bagwec.workflow.control import best_constant_conductance, default_g_max

    period = 2.0
    g_max = default_g_max(case_m)
    g_ref = best_constant_conductance(case_m, period, g_max)
    res = tune_strategy(model_m, RegularWave(amplitude=1.0, period=period), "latching",
                        g_max=g_max, control_interval_s=0.01, g_ref=g_ref, n_settle=8,
                        n_window=4, refine=1, g_grid_size=4,
                        hold_grid=(0.0, 0.1, 0.2, 0.3))
    const = linear_controlled(model_m, wave=RegularWave(amplitude=1.0, period=period),
                              strategy=Strategy.constant(g_ref, 0.01), duration=12 * period,
                              record=False)
    p_const = window_mean_power(const, 4 * period, period)["mean_power_W"]
    assert res.strategy.kind == "latching" and 0 < res.strategy.g_on <= g_max
    assert 0.1 * period < res.strategy.hold_s < 0.4 * period
    assert res.mean_power_W >= p_const
    assert res.mean_power_W > 1.3 * p_const


# --- the nonlinear run -------------------------------------------------------------------

@pytest.mark.integration
def test_constant_strategy_equals_simulate_with_the_same_conductance(model_m):
    """One CVODES call per 0.01 s interval against `simulate`'s chunked run: the same
    trajectory to the integrator's tolerance, the same mean power (measured: 1.5e-5 of the
    largest value in heave and pressures, 3.6e-6 of the power)."""
    from bagwec.timedomain.integrate import simulate

    g = 1.3636e-5
    wave = RegularWave(amplitude=0.01, period=1.4, ramp_duration=2.8)
    ctl = simulate_controlled(model_m, wave=wave, strategy=Strategy.constant(g, 0.01),
                              duration=8.4).dataset
    ref = simulate(model_m, duration=8.4, dt=0.01, wave=wave, compiled=True,
                   parameters={"pto_conductance": g}, rtol=1e-8, atol=1e-11).dataset
    for name in ("z_float", "z_cylinder", "p1", "p2"):
        a, b = ctl[name].values, ref[name].values
        assert a.shape == b.shape
        assert np.abs(a - b).max() < 1e-4 * np.abs(b).max(), name
    t = ref["time"].values
    sel = t >= 8.4 - 2.8 - 1e-9
    p = ref["pto_power"].values[sel]
    trap = float(np.sum(0.5 * (p[1:] + p[:-1])) * 0.01 / 2.8)
    assert abs(window_mean_power(ctl, 2.8, 1.4)["mean_power_W"] / trap - 1) < 1e-4
    assert np.all(ctl["pto_conductance"].values == g)
    assert ctl["pto_conductance"].attrs["units"] == "m3/(s Pa)"


@pytest.fixture(scope="module")
def latched_run(model_m):
    wave = RegularWave(amplitude=0.005, period=2.0, ramp_duration=4.0)
    s = Strategy.latching(2.5e-5, 0.36, 0.01)
    nl = simulate_controlled(model_m, wave=wave, strategy=s, duration=24.0)
    lin = linear_controlled(model_m, wave=wave, strategy=s, duration=24.0)
    return nl, lin


@pytest.mark.integration
def test_linear_and_nonlinear_latching_agree_at_small_amplitude(latched_run):
    """A = 5 mm, T = 2 s, the tuned latching of 1 cm: the same switch pattern and mean
    power within a few times the measured differences (power 1.4e-3, switch samples 0.5 %,
    float heave 1.4 % of its largest value)."""
    nl, lin = latched_run
    assert nl.status == "ok"
    p_nl = window_mean_power(nl.dataset, 12.0, 2.0)["mean_power_W"]
    p_lin = window_mean_power(lin, 12.0, 2.0)["mean_power_W"]
    assert abs(p_nl / p_lin - 1) < 5e-3
    g_nl, g_lin = nl.dataset["pto_conductance"].values, lin["pto_conductance"].values
    assert np.mean(g_nl != g_lin) < 0.02  # a switch may move by a sample
    assert 0.3 < np.mean(g_nl == 0) < 0.45  # 2 x 0.36 s of every 2 s (measured 0.375)
    z = nl.dataset["z_float"].values
    assert np.abs(z - lin["z_float"].values).max() < 0.05 * np.abs(z).max()


@pytest.mark.integration
def test_energy_balance_of_a_latched_run(latched_run):
    """Over whole periods in the periodic steady state, the excitation work equals the
    PTO, radiation and fabric damping work (the stored energy returns): the four works are
    integrated with the state, independently of one another (measured residual 1.1e-3 of
    the excitation over the 6 periods after 6, the PTO taking 31 % of it)."""
    nl, _ = latched_run
    w = window_mean_power(nl.dataset, 12.0, 2.0)
    exc = w["excitation_power_W"]
    rest = w["mean_power_W"] + w["radiation_power_W"] + w["damping_power_W"]
    assert w["mean_power_W"] > 0.1 * exc
    assert abs(rest / exc - 1) < 5e-3


@pytest.mark.integration
def test_schedule_replay_and_an_irregular_sea_on_the_nonlinear_model(model_m):
    """A JONSWAP sea (Hs 1 cm, Tp 1.6 s) under latching: the nonlinear run and the linear
    one agree (the irregular input of each, built independently: quintic knots per interval
    in the CVODES input, Van Loan exponential of the quintic in the linear run; measured
    0.55 % of mean power here, 31 % of the intervals latched); replaying the run's g
    history as an open-loop schedule gives the same run to the last bit."""
    from bagwec.timedomain.waves import jonswap_wave

    wave = jonswap_wave(hs=0.01, tp=1.6, duration=20.0, seed=3,
                        omega_range=model_m.excitation.omega_range)
    s = Strategy.latching(2.5e-5, 0.2, 0.01)
    nl = simulate_controlled(model_m, wave=wave, strategy=s, duration=16.0, ramp_duration=4.0)
    lin = linear_controlled(model_m, wave=wave, strategy=s, duration=16.0, ramp_duration=4.0)
    assert nl.status == "ok"
    p_nl = window_mean_power(nl.dataset)["mean_power_W"]
    p_lin = window_mean_power(lin)["mean_power_W"]
    assert p_nl > 0 and abs(p_nl / p_lin - 1) < 0.02
    g = nl.dataset["pto_conductance"].values
    assert 0.15 < np.mean(g == 0) < 0.45
    replay = simulate_controlled(model_m, wave=wave, duration=4.0, ramp_duration=4.0,
                                 strategy=Schedule(t_s=nl.dataset["time"].values, g=g))
    n = replay.dataset.sizes["time"]
    assert np.array_equal(replay.dataset["pto_conductance"].values, g[:n])
    assert np.array_equal(replay.dataset["p1"].values, nl.dataset["p1"].values[:n])
