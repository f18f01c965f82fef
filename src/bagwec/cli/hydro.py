"""``bagwec hydro SCENARIO [--out FILE.nc] [--json] [--no-cache]``: the BEM database of a case.

Solves the case's mean equilibrium, then loads its database from the cache when the content
hash matches or computes it (progress bar over frequencies on stderr), and prints where it is
and how long it took. A ``[scale]`` scenario's database is the Froude-scaled model database;
with ``--out`` or ``--no-cache`` its BEM is solved directly at full scale (the model's mesh
and frequencies, Froude-scaled: `bagwec.hydro.bem.froude_bem_options`). ``--json`` prints
``database``, ``n_modes``, ``n_omega``, ``wall_time_s`` and ``heave_natural_period_s`` (the
deflated, rigid device only; null otherwise).
"""

from __future__ import annotations

import time

from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["register", "JSON_KEYS"]

JSON_KEYS = ("database", "n_modes", "n_omega", "wall_time_s", "heave_natural_period_s")


def _run(args) -> int:
    from bagwec.config.paths import writable_file
    from bagwec.hydro import bem as hydro
    from bagwec.workflow.case import assemble

    if args.out is not None:
        writable_file(args.out, "--out")  # before the BEM (minutes), not after
    start = time.perf_counter()
    case = assemble(args.scenario, hydro="bem", progress=True)
    eq = case.equilibrium
    if args.out is None and not args.no_cache:
        ds = case.database.dataset
    else:  # the database at another path, or recomputed: this command's own options
        scale = case.scenario.scale  # a prototype: its BEM on the model's mesh, scaled
        options = {} if scale is None else hydro.froude_bem_options(scale.factor)
        ds = hydro.load_or_compute(eq, out=args.out, use_cache=not args.no_cache,
                                   progress=True, **options)
    period = hydro.rigid_device_heave_period(eq, ds)
    wall = time.perf_counter() - start
    summary = {
        "database": ds.attrs["database_path"],
        "n_modes": int(ds.sizes["radiating_dof"]),
        "n_omega": int(ds.sizes["omega"]),
        "wall_time_s": wall,
        "heave_natural_period_s": period,
    }
    if args.json:
        print_json(summary)
        return 0
    source = {"cache": "reused from the cache", "reference": "shipped reference database",
              "computed": "computed", "scaled": "Froude-scaled from the model-scale database"
              }.get(ds.attrs.get("database_origin"), "given file")
    print(f"database {summary['database']} ({source}): {summary['n_modes']} modes, "
          f"{summary['n_omega']} frequencies + infinity, {wall:.1f} s")
    if period is not None:
        print(f"heave natural period of the rigid (deflated) device: {period:.4f} s")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("hydro", help="BEM hydrodynamic database of a case",
                              description="Capytaine database A(w), B(w), X(w), A_inf of the "
                              "case's mean equilibrium, cached by content hash.")
    add_scenario_argument(p)
    p.add_argument("--out", default=None, metavar="FILE.nc",
                   help="write (or reuse) the database at this path instead of the cache")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-cache", action="store_true",
                   help="recompute even if a database with the same hash exists")
    p.set_defaults(func=_run)
