"""Regenerate the committed BEM reference databases src/bagwec/hydro/data/hydro_<case>.nc.

For each reference case (U, M, L, M1, M2, M3, deflated) the scenario file is loaded, its mean
equilibrium solved (`bagwec.statics.trajectory.solve_case`) and the database computed with
the default mesh and frequency list (`bagwec.hydro.compute_database`), then written in capytaine's
convention (`bagwec.hydro.save_database`; read back with `bagwec.hydro.load_database`).

Usage::

    .venv/bin/python scripts/make_reference_databases.py [CASE ...]
    .venv/bin/python scripts/make_reference_databases.py --rehash [CASE ...]

About 1-3 minutes per case on 2 cores; about 1 MB per file. ``--rehash`` computes no BEM:
it gives each committed file the content hash of the current rule
(`bagwec.hydro.bem.rehash_database`, which first checks that the file was made for the
case's equilibrium), e.g. after the rule changed (2026-12-24: numbers rounded to
`bagwec.hydro.bem.HASH_DIGITS` significant digits).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from bagwec.config.scenario import load_scenario
from bagwec.hydro import bem as hydro
from bagwec.statics.trajectory import solve_case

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
    ap.add_argument("--rehash", action="store_true",
                    help="only rewrite the content hash of the existing files (no BEM)")
    args = ap.parse_args(argv)
    for case in args.cases:
        if case not in CASES:
            raise SystemExit(f"case {case!r}: must be one of {', '.join(CASES)}")
        scenario = load_scenario(scenario_path(case))
        eq = solve_case(scenario.device, scenario.case)
        if args.rehash:
            path = Path(args.out_dir) / f"hydro_{case}.nc"
            print(f"case {case}: {path} content hash {hydro.rehash_database(path, eq)[:12]}",
                  flush=True)
            continue
        start = time.perf_counter()
        ds = hydro.compute_database(eq, progress=True)
        path = hydro.save_database(ds, Path(args.out_dir) / f"hydro_{case}.nc")
        print(f"case {case}: {path} ({path.stat().st_size / 1e6:.2f} MB, "
              f"{ds.sizes['omega']} omegas, {ds.sizes['radiating_dof']} modes, "
              f"{time.perf_counter() - start:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
