"""Benchmark: the optimal passive PTO (`bagwec.timedomain.optimal`) against n_intervals.

Case M, a 5 mm regular wave, g_max = 45 tubes. For each period and number of control
intervals N: solve time, IPOPT iterations, NLP size, the mean power of the best constant
conductance and of the free g(t), the gain, the ratio to the lambda/2pi bound, the energy
balance residual and the CVODES replay (3 periods from x(0), `replay`) of the free history:
the discretisation error of the collocation.

Run:  .venv/bin/python benchmarks/bench_optimal.py [PERIOD,...] [N,...]
      (default 1.4,2.0 and 20,40)
"""

import math
import sys
import time
from pathlib import Path

from bagwec.frequency.bounds import incident_power_flux, lambda_over_2pi_bound
from bagwec.hydro.bem import reference_dir
from bagwec.timedomain.optimal import optimal_periodic, replay
from bagwec.timedomain.waves import RegularWave
from bagwec.workflow.case import assemble

ROOT = Path(__file__).resolve().parents[1]
AMPLITUDE = 0.005


def main() -> None:
    periods = [float(v) for v in (sys.argv[1] if len(sys.argv) > 1 else "1.4,2.0").split(",")]
    counts = [int(v) for v in (sys.argv[2] if len(sys.argv) > 2 else "20,40").split(",")]
    case = assemble(ROOT / "scenarios" / "case_M.toml", database=reference_dir() / "hydro_M.nc")
    model = case.nonlinear
    g_max = 45 / case.device.pto.tube_resistance
    water = case.device.water
    print(f"case M, {model.n_x} states, A = {AMPLITUDE * 1e3:g} mm, g_max = {g_max:.4g} "
          "m3/(s Pa) (45 tubes)")
    print("| T [s] | N | variables | constraints | iterations | solve [s] | P const [W] | "
          "P free [W] | gain | P free / (J lambda/2pi) | energy residual | "
          "replay P / P - 1 |")
    print("| --- " * 12 + "|")
    for period in periods:
        wave = RegularWave(amplitude=AMPLITUDE, period=period)
        w = 2 * math.pi / period
        bound = float(lambda_over_2pi_bound(w, water.depth)
                      * incident_power_flux(w, water.depth, water.rho, amplitude=AMPLITUDE))
        for n in counts:
            const = optimal_periodic(model, wave, g_max=g_max, n_intervals=n, constant=True,
                                     linear=case.linear)
            start = time.perf_counter()
            free = optimal_periodic(model, wave, g_max=g_max, n_intervals=n,
                                    linear=case.linear)
            wall = time.perf_counter() - start
            run = replay(model, free, wave=wave, n_repeat=3)
            info = free.info
            print(f"| {period:g} | {n} | {info['n_variables']} | {info['n_constraints']} | "
                  f"{info['iterations']} | {wall:.1f} | {const.mean_power_W:.6g} | "
                  f"{free.mean_power_W:.6g} | {free.mean_power_W / const.mean_power_W:.4f} | "
                  f"{free.mean_power_W / bound:.4f} | "
                  f"{free.energy_balance['relative_residual']:.2e} | "
                  f"{run.attrs['mean_power_W'] / free.mean_power_W - 1:.2e} |"
                  + ("" if free.status == "ok" and const.status == "ok"
                     else f" {free.status}: {free.message}"), flush=True)


if __name__ == "__main__":
    main()
