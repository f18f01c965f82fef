"""Controlled runs (`bagwec.timedomain.control`): what a tuning evaluation and a check cost.

Case M, regular wave A = 1 cm, T = 2 s, latching (g_on = g_max, hold 0.36 s: the tuned
strategy of the README), 40 s at the 0.01 s control interval (4000 intervals):

- the nonlinear model, one CVODES call per interval (`simulate_controlled`, compiled,
  warm cache) against the same 40 s at constant g by `bagwec.timedomain.integrate.simulate`
  (chunked, 0.01 s outputs): the price of restarting the integrator every interval;
- the linearised model (`linear_controlled`), first call (matrix exponentials of both g)
  and again (cached): one evaluation of the tuning;
- one `tune_strategy` of latching (the grid and refinement of the README).

Prints wall times and ratios, and the mean powers (nonlinear and linear must agree within
the model's nonlinearity, about 1e-3 here).

    .venv/bin/python benchmarks/bench_control.py
"""

from __future__ import annotations

import time
from pathlib import Path

from bagwec.timedomain.control import (
    Strategy,
    linear_controlled,
    simulate_controlled,
    tune_strategy,
    window_mean_power,
)
from bagwec.timedomain.integrate import simulate
from bagwec.timedomain.waves import RegularWave
from bagwec.workflow.case import assemble
from bagwec.workflow.control import best_constant_conductance, default_g_max

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def main() -> None:
    case = assemble(ROOT / "scenarios" / "case_M.toml")
    model = case.nonlinear
    g_max = default_g_max(case)
    wave = RegularWave(amplitude=0.01, period=2.0, ramp_duration=4.0)
    strategy = Strategy.latching(g_max, 0.36, 0.01)
    simulate_controlled(model, wave=wave, strategy=strategy, duration=0.1)  # compile, warm
    simulate(model, duration=0.1, dt=0.01, wave=wave, compiled=True, rtol=1e-6, atol=1e-9)
    t_nl, nl = _timed(lambda: simulate_controlled(model, wave=wave, strategy=strategy,
                                                  duration=40.0))
    t_sim, _ = _timed(lambda: simulate(model, duration=40.0, dt=0.01, wave=wave,
                                       compiled=True, rtol=1e-6, atol=1e-9,
                                       parameters={"pto_conductance": g_max}))
    t_lin1, lin = _timed(lambda: linear_controlled(model, wave=wave, strategy=strategy,
                                                   duration=40.0, record=False))
    t_lin2, _ = _timed(lambda: linear_controlled(model, wave=wave, strategy=strategy,
                                                 duration=40.0, record=False))
    g_ref = best_constant_conductance(case, 2.0, g_max)
    t_tune, tuned = _timed(lambda: tune_strategy(
        model, RegularWave(amplitude=1.0, period=2.0), "latching", g_max=g_max,
        control_interval_s=0.01, g_ref=g_ref))
    p_nl = window_mean_power(nl.dataset, 20.0, 2.0)["mean_power_W"]
    p_lin = window_mean_power(lin, 20.0, 2.0)["mean_power_W"]
    print("case M, regular A 0.01 m T 2 s, latching g_on = g_max, hold 0.36 s, 40 s, "
          "dt_c 0.01 s")
    print(f"  nonlinear, one CVODES call per interval   {t_nl:7.2f} s  "
          f"({t_nl / 4000 * 1e3:.2f} ms per interval, {nl.n_steps} steps)")
    print(f"  simulate, chunked, constant g             {t_sim:7.2f} s  "
          f"(controlled / chunked: {t_nl / t_sim:.1f}x)")
    print(f"  linearised, first call (expm of 2 g)      {t_lin1:7.3f} s")
    print(f"  linearised, cached                        {t_lin2:7.3f} s  "
          f"(nonlinear / linear: {t_nl / t_lin2:.0f}x)")
    print(f"  tune_strategy latching                    {t_tune:7.2f} s  "
          f"({tuned.n_runs} linear runs of 20 periods; hold {tuned.strategy.hold_s:.2f} s)")
    print(f"  mean power: nonlinear {p_nl:.5g} W, linear {p_lin:.5g} W "
          f"(difference {p_lin / p_nl - 1:+.2e})")


if __name__ == "__main__":
    main()
