"""``bagwec export-ssp SCENARIO --strategy S [sea options] -o system.ssp``.

Writes an SSP 1.0 archive (`bagwec.fmu.ssp`) of the case's WEC FMU driven by the sampled
controller FMU (`bagwec.fmu.controller`): the sea as ``bagwec simulate`` takes it
(`bagwec.cli.simulate.sea_of`: ``--wave regular --amplitude A --period T`` or ``--wave
jonswap --hs --tp --gamma --seed``, ``--ramp``), the strategy ``--strategy
latching|declutching|constant`` with ``--g-on G`` [m3/(s Pa)] (default: the best constant
conductance of the linear model at the period), ``--hold H`` [s], ``--control-interval
DT`` [s] (the communication step, default 0.01 s x sqrt(S)), ``--g-max`` [m3/(s Pa)],
``--duration`` [s] (the SSP's stopTime, default 30 s x sqrt(S)). One call of
`bagwec.workflow.cosim.export_ssp_case` on `bagwec.workflow.case.assemble`. Bad input
(a parameter outside its range, a wave outside the FMU's hydrodynamic table): exit 2.

Run it with ``bagwec.validation.cosim.run_engine("ecospy" | "libcosimpy" | "fmpy", FILE)``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from bagwec.cli.common import add_scenario_argument, export_platforms, print_json

__all__ = ["register", "DEFAULT_DURATION"]

#: ``--duration`` without the option [s] (times sqrt(S) for a [scale] scenario).
DEFAULT_DURATION = 30.0


def _run(args) -> int:
    from bagwec.cli.simulate import sea_of
    from bagwec.config.runspec import froude_default
    from bagwec.workflow.case import assemble
    from bagwec.workflow.cosim import export_ssp_case
    from bagwec.workflow.export import UnstableEquilibriumError

    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ValueError(f"--duration = {args.duration!r}: must be > 0 [s]")
    platforms = export_platforms(args)
    case = assemble(args.scenario, hydro=args.hydro, database=args.database)
    sea, source, _ = sea_of(args, case.scenario)
    if sea.kind == "calm":
        raise ValueError("--wave calm: the controlled system needs waves (regular or jonswap)")
    duration = args.duration if args.duration is not None else \
        froude_default(DEFAULT_DURATION, "s", case.scenario.length_scale)
    try:
        result = export_ssp_case(case, args.output, sea=sea, strategy=args.strategy,
                                 duration=duration, g_on=args.g_on, hold_s=args.hold,
                                 control_interval_s=args.control_interval, g_max=args.g_max,
                                 platforms=platforms, optimisation=args.optimisation,
                                 force=args.force)
    except UnstableEquilibriumError as exc:
        print(f"bagwec: error: {exc}", file=sys.stderr)
        return 1
    summary = {"ssp": str(result.path), "ssp_bytes": result.ssp_bytes, "sea": sea.label,
               "sea_source": source, "strategy": result.strategy,
               "g_on_m3_per_s_Pa": result.g_on_m3_per_s_Pa,
               "g_special_m3_per_s_Pa": result.g_special_m3_per_s_Pa,
               "g_nominal_m3_per_s_Pa": result.g_nominal_m3_per_s_Pa,
               "g_max_m3_per_s_Pa": result.g_max_m3_per_s_Pa,
               # the design's names: hold_s (latching, constant), free_s (declutching)
               ("free_s" if result.strategy == "declutching" else "hold_s"): result.hold_s,
               "control_interval_s": result.control_interval_s,
               "duration_s": result.duration_s, "controller": result.controller_parameters,
               "platforms": list(platforms)}
    if args.json:
        print_json(summary)
        return 0
    for key, value in summary.items():
        print(f"  {key:22s} {value}")
    return 0


def register(subparsers) -> None:
    from bagwec.cli.simulate import add_sea_arguments
    from bagwec.workflow.cosim import STRATEGIES

    p = subparsers.add_parser(
        "export-ssp", help="SSP of the WEC FMU driven by a controller FMU",
        description="Export the case's FMU and a sampled PTO controller FMU (latching, "
        "declutching or constant) connected in an SSP 1.0 archive (System Structure and "
        "Parameterization), with the sea and the controller parameters as parameter values "
        "and the control interval as the communication step.")
    add_scenario_argument(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.ssp",
                   help="SSP file to write")
    p.add_argument("--strategy", required=True, choices=STRATEGIES,
                   help="the causal control strategy")
    p.add_argument("--g-on", dest="g_on", type=float, default=None, metavar="G",
                   help="conductance in normal mode [m3/(s Pa)], in (0, g_max] (default: "
                   "the best constant conductance of the linear model at the period)")
    p.add_argument("--hold", type=float, default=None, metavar="H",
                   help="latching hold / declutching free time after a reversal of p1 - p2 "
                   "[s], in [0, 2 T] (default 0: constant)")
    p.add_argument("--control-interval", dest="control_interval", type=float, default=None,
                   metavar="DT", help="sample interval = communication step [s], in (0, T/10] "
                   "(default 0.01, times sqrt(S) for a [scale] scenario)")
    p.add_argument("--g-max", dest="g_max", type=float, default=None,
                   help="largest conductance [m3/(s Pa)], > 0 (default: all tubes open); "
                   "declutching's special conductance")
    add_sea_arguments(p, kinds=("regular", "jonswap"))
    p.add_argument("--duration", type=float, default=None,
                   help="stopTime of the SSP's default experiment [s] (default 30, times "
                   "sqrt(S)); also the JONSWAP realisation's length")
    p.add_argument("--hydro", choices=("bem", "strip"), default=None,
                   help="BEM database + radiation fit (default) or the strip estimate")
    p.add_argument("--database", type=Path, default=None, metavar="FILE.nc",
                   help="BEM database to use (default: the cached one of the case)")
    p.add_argument("--platforms", default="linux64", metavar="LIST",
                   help="binaries of both FMUs: linux64 (default), win64 (mingw-w64)")
    p.add_argument("--optimisation", default="-O2", choices=["-O0", "-O1", "-O2", "-O3"],
                   help="gcc optimisation level (default -O2)")
    p.add_argument("--force", action="store_true",
                   help="export a statically unstable mean equilibrium too")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)
