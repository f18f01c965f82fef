"""Benchmark: throughput of ``bagwec power-matrix`` on this machine, 1 and 2 workers.

The matrix of the issue: 12 Hm0 x 13 Te cells, 3 seeds, 20 minutes of full-scale time per
run. On the prototype scenario (scenarios/prototype_M.toml, if it exists; its [scale]
factor S) that is a window of 1200 s on the grid S x (1..12 cm) and sqrt(S) x (0.8..2.0 s);
on the model-scale case M (``--model-scale``, or no prototype) it is the Froude-equivalent
1200 / sqrt(25) = 240 s (scale 1:25) on Hm0 = 1..12 cm, Te = 0.8..2.0 s.
Each executor (a process pool of 1 and of 2 workers) computes the same cells into
its own fresh folder; the script prints the wall time, the runs and cells per minute and
the speed-up of 2 workers over 1 (goal >= 1.8).

``--subset AxB`` computes only a sub-grid of A Hm0 x B Te values (evenly spread over the
grid, every seed, one matrix) and extrapolates the wall time of the whole matrix from the
measured cells per minute; the output says so.

Run:  .venv/bin/python benchmarks/bench_power_matrix.py [--subset 3x4] [--workers 1,2]
"""

import argparse
import json
import math
import os
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from bagwec.workflow.matrix import power_matrix

ROOT = Path(__file__).resolve().parents[1]
FULL_SCALE_WINDOW = 1200.0  # 20 minutes [s]
MODEL_SCALE = 25.0
N_HM0, N_TE, SEEDS = 12, 13, 3


def setup():
    prototype = ROOT / "scenarios" / "prototype_M.toml"
    if prototype.exists() and "--model-scale" not in sys.argv:
        scale = float(tomllib.loads(prototype.read_text())["scale"]["factor"])
        return prototype, scale, FULL_SCALE_WINDOW
    return ROOT / "scenarios" / "case_M.toml", 1.0, FULL_SCALE_WINDOW / math.sqrt(MODEL_SCALE)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--subset", default=None, metavar="AxB",
                        help="compute a sub-grid of A x B cells of the 12 x 13 and extrapolate")
    parser.add_argument("--workers", default="1,2", help="pool sizes to time (default 1,2)")
    parser.add_argument("--model-scale", action="store_true",
                        help="case M at model scale (240 s windows) even if the prototype "
                        "scenario exists")
    args = parser.parse_args()
    scenario, scale, window = setup()
    hm0 = scale * np.linspace(0.01, 0.12, N_HM0)
    te = math.sqrt(scale) * np.linspace(0.8, 2.0, N_TE)
    if args.subset is not None:
        a, b = (int(x) for x in args.subset.lower().split("x"))
        hm0 = hm0[np.linspace(0, N_HM0 - 1, a).round().astype(int)]
        te = te[np.linspace(0, N_TE - 1, b).round().astype(int)]
    n_cells = hm0.size * te.size
    print(f"scenario {scenario.name}: {N_HM0} x {N_TE} cells x {SEEDS} seeds, window "
          f"{window:g} s per run (20 min full scale{', Froude 1:25' if scale == 1 else ''}; "
          f"grid scaled by {scale:g}); "
          + (f"SUBSET of {hm0.size} x {te.size} = {n_cells} cells, figures for the 156 cells "
             "EXTRAPOLATED from its cells per minute" if args.subset is not None
             else "the whole matrix"))
    print(f"Hm0 {', '.join(f'{h:.3g}' for h in hm0)} m; Te {', '.join(f'{t:.3g}' for t in te)} s")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the "
          "start (other processes share the cores: the speed-up is this machine's now)")
    results = {}
    for workers in [int(w) for w in args.workers.split(",")]:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            outcome = power_matrix(scenario, hm0=hm0, te=te, seeds=SEEDS, window=window,
                                   jobs=workers, out=Path(tmp) / "m", stream=None)
            wall = time.perf_counter() - start
            busy = sum(json.loads(f.read_text())["wall_time_s"]
                       for f in (Path(tmp) / "m" / "cells").glob("*.json"))
        runs = outcome.summary["runs_computed"]
        ds = outcome.dataset
        spread = (ds["power_nonlinear_std"] / ds["power_nonlinear"]).values
        per_minute = n_cells / (wall / 60)
        results[workers] = wall
        whole = N_HM0 * N_TE / per_minute
        print(f"{workers} worker(s): {n_cells} cells ({runs} runs, "
              f"{outcome.summary['n_failed']} cells stopped at a limit) in {wall:.1f} s: "
              f"{per_minute:.2f} cells/min, {runs / (wall / 60):.1f} runs/min; the 156-cell "
              f"matrix {'(extrapolated) ' if args.subset is not None else ''}{whole:.1f} min "
              f"(load average {os.getloadavg()[0]:.1f}); seed-to-seed spread of the mean "
              f"power: median {np.nanmedian(spread):.2e}, min {np.nanmin(spread):.2e} "
              f"(relative std); time inside the runs {busy:.1f} s = {busy / wall:.2f} x the "
              f"wall time, {busy / runs:.2f} s per run")
    if 1 in results and 2 in results:
        print(f"speed-up of 2 workers over 1: {results[1] / results[2]:.2f} (goal >= 1.8)")


if __name__ == "__main__":
    main()
