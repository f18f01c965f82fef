"""``bagwec export-fmu SCENARIO -o FILE.fmu [--fmi 2|3] [--hydro KIND] [--database FILE]``.

Exports the case's nonlinear model (`bagwec.workflow.case.assemble`) as one FMI 2.0 (default)
or 3.0 FMU with Model Exchange and Co-Simulation (`bagwec.workflow.export.export_case`):
CasADi C code, the wrapper of ``bagwec/fmu/c``, gcc.
Prints the FMU path, its size, the number of states, the generated C size and the compile
time. The hydrodynamics are the case's cached BEM database with its radiation fit (computed
if missing) unless ``--database`` names one, as for ``bagwec simulate``; ``--hydro strip``
is simulate's no-BEM estimate; ``--hydro synthetic`` the made-up memory model of
`bagwec.timedomain.hydrodynamics.Hydrodynamics.synthetic` (tests).
"""

from __future__ import annotations

from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import export_case

    if args.fmi not in (2, 3):
        raise ValueError(f"--fmi = {args.fmi}: must be 2 or 3")
    if args.hydro not in (None, "bem") and args.database is not None:
        raise ValueError(f"--database: only with --hydro bem, got --hydro {args.hydro}")
    case = assemble(args.scenario, hydro=args.hydro, database=args.database)
    result = export_case(case, args.output, fmi_version=args.fmi,
                         optimisation=args.optimisation, option="-o")
    summary = {"fmu": str(result.path), "fmu_bytes": result.fmu_bytes,
               "model_identifier": result.model_identifier, "guid": result.guid,
               "n_states": result.n_states, "generated_c_bytes": result.generated_c_bytes,
               "compile_time_s": result.compile_time_s}
    if args.json:
        print_json(summary)
        return 0
    print(f"FMU {result.path}: {result.fmu_bytes / 1e6:.2f} MB, FMI {args.fmi}.0 ME + CS, "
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
    p.add_argument("--optimisation", default="-O2", choices=["-O0", "-O1", "-O2", "-O3"],
                   help="gcc optimisation level (default -O2)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)
