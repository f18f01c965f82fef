"""``bagwec export-fmu SCENARIO -o FILE.fmu [--fmi 2|3] [--platforms linux64,win64] ...``.

Exports the case's nonlinear model (`bagwec.workflow.case.assemble`) as one FMI 2.0 (default)
or 3.0 FMU with Model Exchange and Co-Simulation (`bagwec.workflow.export.export_case`):
CasADi C code, the wrapper of ``bagwec/fmu/c``, gcc.
Prints the FMU path, its size, the number of states, the generated C size and the compile
time. The hydrodynamics are the case's cached BEM database with its radiation fit (computed
if missing) unless ``--database`` names one, as for ``bagwec simulate``; ``--hydro strip``
is simulate's no-BEM estimate; ``--hydro synthetic`` the made-up memory model of
`bagwec.timedomain.hydrodynamics.Hydrodynamics.synthetic` (tests).

A statically unstable mean equilibrium (the check of ``bagwec rao``: smallest quasi-static
stiffness < 0 with the PTO open) is refused before anything is built: the error on stderr,
no FMU, exit status 1. ``--force`` exports it anyway, with the warning on stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path

from bagwec.cli.common import add_scenario_argument, export_platforms, print_json

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import UnstableEquilibriumError, export_case, static_stiffness

    if args.fmi not in (2, 3):
        raise ValueError(f"--fmi = {args.fmi}: must be 2 or 3")
    platforms = export_platforms(args)
    case = assemble(args.scenario, hydro=args.hydro, database=args.database)
    try:
        result = export_case(case, args.output, fmi_version=args.fmi,
                             optimisation=args.optimisation, force=args.force,
                             platforms=platforms, option="-o")
    except UnstableEquilibriumError as exc:
        print(f"bagwec: error: {exc}", file=sys.stderr)
        return 1
    summary = {"fmu": str(result.path), "fmu_bytes": result.fmu_bytes,
               "model_identifier": result.model_identifier, "guid": result.guid,
               "n_states": result.n_states, "generated_c_bytes": result.generated_c_bytes,
               "compile_time_s": result.compile_time_s, "platforms": list(result.platforms),
               "static_stiffness_min_N_per_m": static_stiffness(case)}
    if args.json:
        print_json(summary)
        return 0
    print(f"FMU {result.path}: {result.fmu_bytes / 1e6:.2f} MB, FMI {args.fmi}.0 ME + CS, "
          f"{'+'.join(result.platforms)}, "
          f"{result.n_states} states; generated C {result.generated_c_bytes / 1e6:.2f} MB, "
          f"compile time {result.compile_time_s:.1f} s")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("export-fmu", help="export the model as an FMU (FMI 2.0 or 3.0)",
                              description="Export the case's nonlinear model as a Functional "
                              "Mock-up Unit (C code, no Python at run time).")
    add_scenario_argument(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.fmu",
                   help="FMU file to write")
    p.add_argument("--fmi", type=int, default=2, metavar="2|3",
                   help="FMI version: 2 (default) or 3 (both with ME + CS)")
    p.add_argument("--database", type=Path, default=None, metavar="FILE.nc",
                   help="BEM database to use (default: the cached one of the case)")
    p.add_argument("--hydro", choices=("bem", "strip", "synthetic"), default=None,
                   help="BEM database + radiation fit (default: the scenario's [run] hydro, "
                   "else bem), strip estimate (no BEM, as bagwec simulate --hydro strip) or "
                   "synthetic memory (tests; not physical)")
    p.add_argument("--platforms", default="linux64", metavar="LIST",
                   help="binaries to build, comma-separated: linux64 (gcc, default), win64 "
                   "(cross-compiled with x86_64-w64-mingw32-gcc, Debian package "
                   "gcc-mingw-w64-x86-64); FMI 3.0 folders x86_64-linux, x86_64-windows")
    p.add_argument("--optimisation", default="-O2", choices=["-O0", "-O1", "-O2", "-O3"],
                   help="gcc optimisation level (default -O2)")
    p.add_argument("--force", action="store_true",
                   help="export a statically unstable mean equilibrium too (refused by "
                   "default: exit status 1; the check of bagwec rao)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)
