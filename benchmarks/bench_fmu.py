"""FMU benchmark: export cost and a 3-hour JONSWAP run of case M through Co-Simulation in fmpy.

Prints the generated C size, the gcc compile time, the FMU size, the state count, and for
the CS run the wall time and real-time factor (target >= 1000) at the default internal step
and a finer one. Hydrodynamics: the case's BEM database (bagwec/hydro/data/hydro_M.nc when present,
else the cache) with its radiation fit; ``--hydro synthetic`` avoids BEM.

    python benchmarks/bench_fmu.py [--hydro bem|strip|synthetic] [--duration 10800]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from bagwec.fmu.export import export_fmu, model_identifier_for
from bagwec.workflow.case import assemble

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hydro", default="bem", choices=("bem", "strip", "synthetic"))
    parser.add_argument("--duration", type=float, default=10800.0)
    parser.add_argument("--output-interval", type=float, default=0.1)
    parser.add_argument("--steps", default="0.025,0.01",
                        help="largest internal ETD2RK steps [s], comma separated")
    args = parser.parse_args()
    database = REPO / "src" / "bagwec" / "hydro" / "data" / "hydro_M.nc"
    t0 = time.perf_counter()
    model = assemble(REPO / "scenarios" / "case_M.toml", hydro=args.hydro,
                     database=database if args.hydro == "bem" and database.exists() else None
                     ).nonlinear
    print(f"model build ({args.hydro} hydrodynamics): {time.perf_counter() - t0:.1f} s, "
          f"{model.n_x} states ({model.n_r} radiation)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case_M.fmu"
        t0 = time.perf_counter()
        res = export_fmu(model, path, model_identifier=model_identifier_for(model.case.name))
        print(f"export: {time.perf_counter() - t0:.1f} s in all; generated C "
              f"{res.generated_c_bytes / 1e6:.2f} MB; gcc -O2 compile time "
              f"{res.compile_time_s:.1f} s; FMU size {res.fmu_bytes / 1e6:.2f} MB")
        for step in (float(s) for s in args.steps.split(",")):
            start = {"wave_mode": 1, "hs": 0.04, "tp": 1.6, "gamma": 3.3, "seed": 1,
                     "ramp_time": 10.0, "wave_duration": args.duration, "step_size": step}
            t0 = time.perf_counter()
            out = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=args.duration,
                               output_interval=args.output_interval, start_values=start,
                               output=["eta", "z_float", "pto_power"])
            wall = time.perf_counter() - t0
            done = out["time"][-1]
            print(f"CS JONSWAP Hs 0.04 m Tp 1.6 s, {done:.0f} s simulated, step {step} s, "
                  f"output every {args.output_interval} s: wall {wall:.1f} s, real-time "
                  f"factor {done / wall:.0f}; mean PTO power {np.mean(out['pto_power']):.4g} W,"
                  f" Hs(eta) {4 * np.std(out['eta']):.4f} m")


if __name__ == "__main__":
    main()
