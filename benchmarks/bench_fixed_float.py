"""Benchmark: one point of the fixed-float sweep (bagwec fixed-float), BEM computed.

    .venv/bin/python benchmarks/bench_fixed_float.py

One fixed-float equilibrium of case M's device near the longest natural period (25 L),
its BEM database computed in a fresh temporary cache with the coarse mesh on the auto band
(10 frequencies, the default), on the fixed band (29) and with the fine mesh on the auto
band, then the natural period: prints the wall time of each and the ratios (a sweep of N
points costs about N times the first line).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from bagwec.config.scenario import load_scenario
from bagwec.frequency import fixed_float as ff
from bagwec.frequency.linear import hydro_coefficients
from bagwec.hydro import mesh as bmesh
from bagwec.statics import fixed_float as sff

ROOT = Path(__file__).resolve().parents[1]
FINE = {"n_sectors": bmesh.DEFAULT_N_SECTORS, "panel_size": bmesh.DEFAULT_PANEL_SIZE,
        "panels_per_element": bmesh.DEFAULT_PANELS_PER_ELEMENT}


def one_point(state, model, omegas, bem, cache) -> tuple[float, float]:
    t0 = time.perf_counter()
    ds = ff.fixed_float_database(state, omegas=omegas, cache_dir=cache, bem=bem)
    coeffs = hydro_coefficients(ds, model.mode_names, equilibrium=state.equilibrium)
    period, _ = ff.natural_period(model, coeffs)
    return time.perf_counter() - t0, period


def main() -> None:
    device = load_scenario(ROOT / "scenarios" / "case_M.toml").device
    t0 = time.perf_counter()
    state = sff.solve_fixed_float(device, 25e-3, 1.0)
    model = ff.fixed_float_model(state)
    t_statics = time.perf_counter() - t0
    band = ff.auto_band(model)
    with tempfile.TemporaryDirectory() as cache:
        # warm-up: capytaine tabulates its Green function on the first solve
        ff.fixed_float_database(state, omegas=band[:2], cache_dir=Path(cache) / "warm-up",
                                bem=ff.COARSE_BEM)
        runs = {
            "coarse mesh, auto band": one_point(state, model, band, ff.COARSE_BEM, cache),
            "coarse mesh, fixed band": one_point(state, model, ff.DEFAULT_OMEGAS,
                                                 ff.COARSE_BEM, cache),
            "fine mesh, auto band": one_point(state, model, band, FINE, cache),
        }
    print(f"fixed-float statics and linear model at 25 L: {t_statics:.3f} s")
    first = next(iter(runs.values()))[0]
    for name, (seconds, period) in runs.items():
        print(f"{name}: {seconds:.1f} s per point ({seconds / first:.2f} x the first), "
              f"T_n = {period:.4f} s")


if __name__ == "__main__":
    main()
