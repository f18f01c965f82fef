"""Benchmark: which time-domain engine for the cells of a power matrix.

Runs a few cells of case M (irregular seas of the power-matrix recipe,
`bagwec.workflow.matrix.MatrixJob.task`: window 240 s, the Froude equivalent of 20 min at
1:25) with
- CVODES through `bagwec.workflow.simulate.simulate_case` (compiled right-hand side) at
  rtol 1e-4, 1e-5, 1e-6 (atol = rtol / 1000),
- the Co-Simulation FMU (`bagwec.workflow.run.fmu_run`, ETD2RK) at steps 0.025 s and 0.01 s,
against a tight reference, CVODES at rtol 1e-9, and prints per engine the largest relative
error of the window's mean power and of the largest |z_top| over the cells, and the mean
wall time per run (the FMU export, a one-off C build, is printed apart).

Run:  .venv/bin/python benchmarks/bench_matrix_engine.py [--window 240]
"""

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from bagwec.config.runspec import RunSettings, SeaState
from bagwec.validation.analysis import window_indices
from bagwec.workflow.case import assemble
from bagwec.workflow.export import export_case
from bagwec.workflow.matrix import MatrixJob
from bagwec.workflow.run import fmu_run
from bagwec.workflow.simulate import simulate_case

ROOT = Path(__file__).resolve().parents[1]
CELLS = [(0.02, 1.0), (0.06, 1.4), (0.10, 1.8)]  # (Hm0 [m], Te [s]) of case M


def _metrics(ds, window):
    sl = window_indices(ds["time"].values, window)
    return float(np.mean(ds["pto_power"].values[sl])), float(np.max(np.abs(ds["z_top"].values)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--window", type=float, default=240.0)
    args = parser.parse_args()
    scenario = ROOT / "scenarios" / "case_M.toml"
    case = assemble(scenario)
    case.nonlinear
    job = MatrixJob(scenario=str(scenario), hm0=(), te=(), spectrum="jonswap", gamma=3.3,
                    seeds=(1,), window=args.window, rtol=1e-6, atol=1e-9, case_identity="")
    tasks = [job.task(h, t, 1) for h, t in CELLS]
    seas = [SeaState(kind="jonswap", hs=k["hs_parameter"], tp=k["tp"], gamma=3.3,
                     seed=1, ramp=k["ramp"]) for k in tasks]

    def cvodes(rtol):
        out, wall = [], []
        for k, sea in zip(tasks, seas):
            sim = simulate_case(case, sea, duration=k["transient"] + k["window"], dt=k["dt"],
                                rtol=rtol, atol=rtol * 1e-3, compiled=True,
                                repeat_period=k["window"])
            assert sim.status == "ok", (k, sim.limit)
            out.append(_metrics(sim.dataset, k["window"]))
            wall.append(sim.wall_time_s)
        return out, wall

    cvodes(1e-4)  # warm-up: the C build of the right-hand side, once
    reference, ref_wall = cvodes(1e-9)
    rows = []
    for rtol in (1e-4, 1e-5, 1e-6):
        res, wall = cvodes(rtol)
        rows.append((f"CVODES rtol {rtol:g}", res, wall))
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        path = export_case(case, Path(tmp) / "m.fmu", force=True).path
        print(f"FMU export (C build, once): {time.perf_counter() - start:.1f} s")
        for step in (0.025, 0.01):
            res, wall = [], []
            for k, sea in zip(tasks, seas):
                settings = replace(RunSettings(), window=k["window"], transient=k["transient"],
                                   dt=k["dt"], fmu_step=step)
                t0 = time.perf_counter()
                ds = fmu_run(path, sea, settings, k["window"])
                wall.append(time.perf_counter() - t0)
                res.append(_metrics(ds, k["window"]))
            rows.append((f"FMU CS step {step:g} s", res, wall))
    print(f"cells (Hm0 m, Te s): {CELLS}; window {args.window:g} s + transient 10 Tp; "
          f"reference CVODES rtol 1e-9 ({np.mean(ref_wall):.2f} s per run)")
    print(f"{'engine':<22} {'max rel err power':>18} {'max rel err max|z_top|':>23} "
          f"{'wall per run [s]':>17}")
    for name, res, wall in rows:
        e_p = max(abs(r[0] / q[0] - 1) for r, q in zip(res, reference))
        e_z = max(abs(r[1] / q[1] - 1) for r, q in zip(res, reference))
        print(f"{name:<22} {e_p:>18.2e} {e_z:>23.2e} {np.mean(wall):>17.2f}")


if __name__ == "__main__":
    main()
