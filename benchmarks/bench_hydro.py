"""Benchmark of the BEM database of case M.

Prints (1) the wall time of the full database (2N basis modes, the default frequency list,
plus the deep-water infinite frequency) as ``bagwec.hydro.bem.compute_database`` runs it, and (2)
the speed-up from the rotation symmetry, measured at ONE frequency on the same body: the
symmetric mesh with the batched block-circulant solve (what the database uses), capytaine's
own per-problem solve on the symmetric mesh, and capytaine on the merged (non-symmetric) mesh.

Usage::

    .venv/bin/python benchmarks/bench_hydro.py [--skip-database] [--omega 5.0]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _one_frequency(body, omega, depth, batched):
    import capytaine as cpt

    from bagwec.hydro import bem as hydro

    solver = hydro._solver()
    problems = [cpt.RadiationProblem(body=body, radiating_dof=d, omega=omega, water_depth=depth)
                for d in body.dofs]
    problems.append(cpt.DiffractionProblem(body=body, omega=omega, water_depth=depth))
    opts = {"keep_details": False, "_check_wavelength": False}
    start = time.perf_counter()
    with hydro._quiet_capytaine():
        if batched:
            results = hydro._solve_same_frequency(solver, problems, opts)
        else:
            results = [solver.solve(p, **opts) for p in problems]
    return time.perf_counter() - start, results


def main(argv=None) -> int:
    import capytaine as cpt

    from bagwec.config.scenario import load_scenario
    from bagwec.hydro import bem as hydro
    from bagwec.hydro import mesh as bm
    from bagwec.statics.trajectory import solve_case

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-database", action="store_true", help="only the one-frequency part")
    ap.add_argument("--omega", type=float, default=5.0, help="frequency of the comparison")
    args = ap.parse_args(argv)

    scenario = load_scenario(ROOT / "scenarios" / "case_M.toml")
    eq = solve_case(scenario.device, scenario.case)
    depth = eq.device.water.depth
    if not args.skip_database:
        start = time.perf_counter()
        ds = hydro.compute_database(eq, progress=False)
        wall = time.perf_counter() - start
        print(f"case M database: {ds.sizes['radiating_dof']} modes, {ds.sizes['omega']} "
              f"frequencies + infinity, {ds.attrs['mesh_nb_faces']} hull + "
              f"{ds.attrs['mesh_lid_nb_faces']} lid panels: {wall:.1f} s (target < 120 s)",
              flush=True)

    meshes = bm.meshes_from_equilibrium(eq)
    body = hydro.device_body(meshes)
    merged = cpt.FloatingBody(mesh=body.mesh.merged(), dofs=body.dofs,
                              lid_mesh=meshes.lid.merged())
    t_batched, r_batched = _one_frequency(body, args.omega, depth, batched=True)
    t_sym, r_sym = _one_frequency(body, args.omega, depth, batched=False)
    print(f"one frequency ({args.omega} rad/s, {len(r_sym)} problems): symmetric + batched "
          f"{t_batched:.2f} s, symmetric capytaine {t_sym:.2f} s", flush=True)
    t_merged, r_merged = _one_frequency(merged, args.omega, depth, batched=False)
    diff = max(abs(a.added_mass[k] - b.added_mass[k]) for a, b in zip(r_sym[:-1], r_merged[:-1])
               for k in a.added_mass)
    scale = max(abs(b.added_mass[k]) for b in r_merged[:-1] for k in b.added_mass)
    print(f"merged mesh (no symmetry) {t_merged:.1f} s: speed-up from symmetry "
          f"{t_merged / t_sym:.1f}x (capytaine solve), {t_merged / t_batched:.1f}x (batched); "
          f"max |dA| symmetric vs merged {diff / scale:.1e} of max |A|")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
