"""Benchmark: the full static trajectory (200 points) at the default N. Target < 1 s.

    .venv/bin/python benchmarks/bench_statics.py
"""

from __future__ import annotations

import time
from pathlib import Path

from bagwec.config.scenario import load_scenario
from bagwec.statics import chain as statics
from bagwec.statics import trajectory

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    device = load_scenario(ROOT / "scenarios" / "case_M.toml").device
    times = []
    for _ in range(3):
        # clear the per-device caches so every repeat pays the whole cost
        statics._chain_functions.cache_clear()
        statics._seed_state.cache_clear()
        trajectory._trajectory_cached.cache_clear()
        t0 = time.perf_counter()
        traj = trajectory.trajectory(device, n_points=200)
        times.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    for _ in range(20):
        statics.solve_volume(device, 11.165e-3)
    one = (time.perf_counter() - t0) / 20
    print(f"trajectory: {len(traj.bag_volume)} points, N = {device.bag.n_elements}, "
          f"best {min(times):.3f} s, median {sorted(times)[1]:.3f} s "
          f"(target < 1 s, including building the CasADi functions)")
    print(f"one equilibrium (continuation from the cached seed): {one * 1e3:.2f} ms")
    print("vertical tangents: " + ", ".join(
        f"P = {tp.pressure_m:.5f} m at V = {tp.bag_volume * 1e3:.3f} L"
        for tp in traj.turning_points))


if __name__ == "__main__":
    main()
