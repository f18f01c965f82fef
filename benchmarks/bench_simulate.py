"""Benchmark: 3-hour JONSWAP run of case M (Hs 0.04 m, Tp 1.6 s) with the nonlinear model.

Target: at least 360 times faster than real time (30 s wall for 10,800 s), aim 1000.
Prints the state count, the C build time, the wall time and real-time factor, the CVODES
steps, the cost of the right-hand side (per call and per simulated second), the accuracy
of the run's tolerances against a tight reference over the first 300 s, and the long-run
drift checks (mean float position per hour, constraint error, air volume transfer).

Database: src/bagwec/hydro/data/hydro_M.nc if present, else the cache of case M's equilibrium
(computed on the first run: minutes of BEM), or the file given as the first argument.

Run:  .venv/bin/python benchmarks/bench_simulate.py [DATABASE.nc] [--radiation-fit METHOD]
(METHOD: spectral-factor, the default, or common-pole: to compare the two fits' cost)
"""

import argparse
import time
from pathlib import Path

import numpy as np

from bagwec.config.runspec import RADIATION_FITS, SeaState
from bagwec.timedomain.integrate import simulate
from bagwec.timedomain.waves import REPEAT_FACTOR
from bagwec.workflow.case import assemble
from bagwec.workflow.simulate import sea_wave, simulate_case

ROOT = Path(__file__).resolve().parents[1]
DURATION = 10800.0
SEA = SeaState(kind="jonswap", hs=0.04, tp=1.6, gamma=3.3, seed=1)
RUN = dict(dt=0.1, rtol=1e-3, atol=1e-6)  # output at 10 Hz (16 samples per Tp)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("database", nargs="?", default=None,
                        help="BEM database (default: the case's own)")
    parser.add_argument("--radiation-fit", choices=RADIATION_FITS, default=None,
                        help="default: the scenario's [run] radiation_fit")
    args = parser.parse_args()
    start = time.perf_counter()
    cm = assemble(ROOT / "scenarios" / "case_M.toml", database=args.database,
                  radiation_method=args.radiation_fit)
    model = cm.nonlinear
    print(f"model: case M, N = {model.equilibrium.n_elements} elements, {model.n_x} states "
          f"({2 * model.n_q} mechanical, 1 air, {model.n_r} radiation, "
          f"{cm.radiation_fit.report.method} fit); "
          f"build + fit {time.perf_counter() - start:.1f} s; database {model.hydro.source}")
    start = time.perf_counter()
    simulate_case(cm, SEA, duration=5.0, compiled=True, **RUN)
    print(f"C code of the RHS + Jacobian (gcc -O1, cached by bagwec.timedomain.codegen) + 5 s "
          f"warm-up: {time.perf_counter() - start:.1f} s")

    result = simulate_case(cm, SEA, duration=DURATION, compiled=True, **RUN)
    ds = result.dataset
    wall = result.wall_time_s
    n_rhs, rhs_wall = ds.attrs["n_rhs_calls"], ds.attrs["rhs_wall_time_s"]
    print(f"3-hour JONSWAP run: status {result.status}, wall {wall:.1f} s, "
          f"real-time factor {DURATION / wall:.0f} (target 360, aim 1000)")
    print(f"  CVODES steps {result.n_steps} ({result.n_steps / DURATION:.0f} per simulated s), "
          f"rtol {RUN['rtol']:g}, atol {RUN['atol']:g}, BDF max order 2")
    print(f"  right-hand side: {n_rhs} calls, {1e6 * rhs_wall / max(n_rhs, 1):.1f} us per call, "
          f"{1e3 * rhs_wall / DURATION:.2f} ms per simulated second "
          f"({100 * rhs_wall / wall:.0f} % of the wall time)")
    print(f"  mean PTO power {float(ds.pto_power.mean()):.4f} W, Hs of eta "
          f"{4 * float(ds.eta.std()):.4f} m")
    hours = [ds.z_float.sel(time=slice(h * 3600, (h + 1) * 3600)).mean().item()
             for h in range(3)]
    print("  drift: mean z_float per hour " + ", ".join(f"{1e3 * h:.3f}" for h in hours)
          + f" mm; max |constraint error| {float(abs(ds.constraint_error).max()):.2e} m; "
          f"mean air volume transfer {1e3 * float(ds.air_volume_transfer.mean()):.4f} L")

    ref_duration = 300.0
    waves = sea_wave(SEA, repeat_period=REPEAT_FACTOR * DURATION,  # the same sea
                     omega_range=model.excitation.omega_range)
    ref = simulate(model, duration=ref_duration, dt=RUN["dt"], wave=waves, rtol=1e-6,
                   atol=1e-9, ramp_duration=SEA.ramp).dataset
    part = ds.sel(time=slice(0, ref_duration))
    rel_power = float(part.pto_power.mean()) / float(ref.pto_power.mean()) - 1
    rel_z = float(np.abs(part.z_float.values - ref.z_float.values).max()
                  / np.abs(ref.z_float.values).max())
    print(f"  accuracy over the first {ref_duration:.0f} s vs rtol 1e-6: mean power "
          f"{100 * rel_power:+.3f} %, max z_float error {100 * rel_z:.3f} % of its peak")


if __name__ == "__main__":
    main()
