"""Benchmark: MIMO radiation state-space fit of all modes of case M (target < 10 s).

Prints the fit time, the order, the state count (total, per mode, subspace rank) and the
frequency-domain errors. The BEM database is the cached one of case M's mean equilibrium
(computed on the first run, several minutes), or the file given as the first argument.

Run:  .venv/bin/python benchmarks/bench_fit.py [DATABASE.nc]
"""

import sys
import time
from pathlib import Path

from bagwec.hydro import bem as hydro
from bagwec.timedomain.radiation import fit_database

ROOT = Path(__file__).resolve().parents[1]


def load_case_m(path=None):
    if path is not None:
        return hydro.load_database(path)
    from bagwec.config.scenario import load_scenario
    from bagwec.statics.trajectory import solve_case

    scenario = load_scenario(ROOT / "scenarios" / "case_M.toml")
    return hydro.load_or_compute(solve_case(scenario.device, scenario.case), progress=False)


def main() -> None:
    ds = load_case_m(sys.argv[1] if len(sys.argv) > 1 else None)
    n_modes = ds.sizes["radiating_dof"]
    times = []
    for _ in range(3):
        start = time.perf_counter()
        fit = fit_database(ds)
        times.append(time.perf_counter() - start)
    r = fit.report
    print(f"case M: {n_modes} basis modes in the database, {len(r.dofs)} fitted, "
          f"{ds.sizes['omega']} frequencies")
    print(f"fit time: best {min(times):.2f} s, runs {', '.join(f'{t:.2f}' for t in times)} s "
          "(target < 10 s)")
    print(f"order {r.order} sections, subspace rank {r.subspace_rank}, {r.n_states} states "
          f"({r.states_per_mode:.3f} per mode, {2 * r.subspace_rank} per section)")
    print(f"max rel error {r.max_rel_error:.4f}, mean {r.mean_rel_error:.4f} over "
          f"{r.band[0]:.3f}-{r.band[1]:.3f} rad/s; passivity margin {r.passivity_margin:.3g} "
          f"(enforced: {r.passivity_enforced}); stable {r.stable}; "
          f"A_inf correction {r.a_inf_correction:.4f}")


if __name__ == "__main__":
    main()
