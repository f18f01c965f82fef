"""Regenerate the committed BEM reference databases src/bagwec/hydro/data/hydro_<case>.nc.

For each reference case (U, M, L, M1, M2, M3, deflated) the scenario file is loaded, its mean
equilibrium solved (`bagwec.statics.chain.solve_case`) and the database computed with the default
mesh and frequency list (`bagwec.hydro.bem.compute_database`), then written in capytaine's
convention (`bagwec.hydro.bem.save_database`; read back with `bagwec.hydro.bem.load_database`).

Usage::

    .venv/bin/python scripts/make_reference_databases.py [CASE ...]

About 1-3 minutes per case on 2 cores; about 1 MB per file.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from bagwec.config.scenario import load_scenario
from bagwec.hydro import bem as hydro
from bagwec.statics.chain import solve_case

ROOT = Path(__file__).resolve().parents[1]
CASES = ("U", "M", "L", "M1", "M2", "M3", "deflated")


def scenario_path(case: str) -> Path:
    """Scenario file of a reference case."""
    name = "deflated.toml" if case == "deflated" else f"case_{case}.toml"
    return ROOT / "scenarios" / name


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=list(CASES), help="cases (default: all)")
    ap.add_argument("--out-dir", default=str(ROOT / "src" / "bagwec" / "hydro" / "data"))
    args = ap.parse_args(argv)
    for case in args.cases:
        if case not in CASES:
            raise SystemExit(f"case {case!r}: must be one of {', '.join(CASES)}")
        scenario = load_scenario(scenario_path(case))
        eq = solve_case(scenario.device, scenario.case)
        start = time.perf_counter()
        ds = hydro.compute_database(eq, progress=True)
        path = hydro.save_database(ds, Path(args.out_dir) / f"hydro_{case}.nc")
        print(f"case {case}: {path} ({path.stat().st_size / 1e6:.2f} MB, "
              f"{ds.sizes['omega']} omegas, {ds.sizes['radiating_dof']} modes, "
              f"{time.perf_counter() - start:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
