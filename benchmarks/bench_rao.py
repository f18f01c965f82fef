"""Benchmark: the linear frequency-domain model of case M over 200 periods, given the
database. Target < 0.5 s for the whole response (model, interpolation, solve, bounds, rigid
reference, Dataset).

    .venv/bin/python benchmarks/bench_rao.py [DATABASE.nc]

Default database: src/bagwec/hydro/data/hydro_M.nc.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from bagwec.config.scenario import load_scenario
from bagwec.frequency import linear as frequency
from bagwec.frequency import response
from bagwec.hydro import bem as hydro
from bagwec.statics.trajectory import solve_case

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else hydro.reference_dir() / "hydro_M.nc"
    if not path.exists():
        raise SystemExit(f"database {path} not found: pass one as the first argument")
    database = hydro.load_database(path)
    scenario = load_scenario(ROOT / "scenarios" / "case_M.toml")
    eq = solve_case(scenario.device, scenario.case)
    omegas = 2 * math.pi / np.linspace(0.6, 3.0, 200)
    w_db = database["omega"].values
    omegas = omegas[(omegas >= w_db.min()) & (omegas <= w_db.max())]
    times, solve_times, optimal_times = [], [], []
    for _ in range(5):
        t0 = time.perf_counter()
        model = frequency.linear_model(eq)
        coeffs = frequency.hydro_coefficients(database, model.mode_names, equilibrium=eq)
        ds = response.response_dataset(model, coeffs, omegas)
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        frequency.solve(model, coeffs, omegas)
        solve_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        response.response_dataset(model, coeffs, omegas, optimal_pto=True)
        optimal_times.append(time.perf_counter() - t0)
    size = model.mass.shape[0] + model.constraints.shape[0] + 2
    print(f"case M, N = {model.n_elements}, Y is {size} x {size}, {omegas.size} periods "
          f"{2 * math.pi / omegas.max():.3f}..{2 * math.pi / omegas.min():.3f} s, database "
          f"{path.name} ({w_db.size} frequencies)")
    print(f"full response (model + coefficients + solve + bounds + rigid + Dataset): "
          f"best {min(times):.4f} s, median {sorted(times)[2]:.4f} s (target < 0.5 s)")
    print(f"solve only: best {min(solve_times) * 1e3:.2f} ms")
    print(f"response with optimal PTO (3 solves): best {min(optimal_times):.4f} s")
    print(f"peak capture width {float(ds['capture_width'].max()):.4f} m at T = "
          f"{float(ds['period'].values[np.argmax(ds['capture_width'].values)]):.3f} s")


if __name__ == "__main__":
    main()
