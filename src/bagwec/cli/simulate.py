"""``bagwec simulate SCENARIO``: a time-domain run of the nonlinear model.

Regular: ``--wave regular --amplitude 0.005 --period 1.4 --duration 60 --out run.nc``;
irregular: ``--wave jonswap --hs 0.02 --tp 1.6 --gamma 3.3 --seed 1 --duration 10800``.
Defaults of the sea from `bagwec.config.runspec.SEA_DEFAULTS` (shown in ``--help``).
One call of `bagwec.workflow.simulate.simulate_case` on `bagwec.workflow.case.assemble`.
"""

from __future__ import annotations

from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json
from bagwec.config.runspec import SEA_DEFAULTS

__all__ = ["register"]


def sea_of(args):
    """The `SeaState` of the command line: ``--wave`` and its keys, defaults `SEA_DEFAULTS`.

    The ramp defaults to 5 periods (regular) or ``ramp_s`` (JONSWAP).
    """
    from bagwec.config.runspec import SeaState

    if args.wave == "calm":
        return SeaState(kind="calm")
    if args.wave == "regular":
        ramp = 5 * args.period if args.ramp is None else args.ramp
        return SeaState(kind="regular", amplitude=args.amplitude, period=args.period,
                        ramp=ramp)
    return SeaState(kind="jonswap", hs=args.hs, tp=args.tp, gamma=args.gamma, seed=args.seed,
                    ramp=SEA_DEFAULTS["ramp_s"][0] if args.ramp is None else args.ramp)


def _run(args) -> int:
    from bagwec.workflow.case import assemble
    from bagwec.workflow.simulate import simulate_case

    sea = sea_of(args)
    case = assemble(args.scenario, hydro=args.hydro, database=args.database,
                    pto_law=args.pto_law, pto_quadratic=args.pto_quadratic)
    result = simulate_case(case, sea, duration=args.duration, dt=args.dt, rtol=args.rtol,
                           atol=args.atol, compiled=args.compiled,
                           progress=not args.json and not args.quiet, out=args.out,
                           option="--")
    summary = {"sea": sea.label, **result.summary()}
    if args.out is not None:
        summary["out"] = str(args.out)
    if args.json:
        print_json(summary)
    else:
        for key, value in summary.items():
            print(f"  {key:16s} {value}")
    return 0 if result.status == "ok" else 1


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate", help="time-domain run of the nonlinear model",
        description="Run the nonlinear model of a case from its mean equilibrium in a "
        "regular or JONSWAP sea (or calm water). Exit status 1 if the run stopped at a "
        "validity limit or an integration failure (what was computed is still written).")
    add_scenario_argument(p)
    p.add_argument("--wave", choices=("regular", "jonswap", "calm"), default="regular")
    for flag, key, kind, what in (("--amplitude", "amplitude_m", float, "regular: amplitude"),
                                  ("--period", "period_s", float, "regular: period"),
                                  ("--hs", "hs_m", float, "jonswap: significant height"),
                                  ("--tp", "tp_s", float, "jonswap: peak period"),
                                  ("--gamma", "gamma", float, "jonswap: peak enhancement"),
                                  ("--seed", "seed", int, "jonswap: random phase seed")):
        value, unit = SEA_DEFAULTS[key]
        p.add_argument(flag, type=kind, default=value,
                       help=f"{what}{f' [{unit}]' if unit else ''} (default {value})")
    p.add_argument("--ramp", type=float, default=None,
                   help="start-up ramp [s] (default 5 periods regular, 10 s jonswap)")
    p.add_argument("--duration", type=float, default=60.0, help="simulated time [s]")
    p.add_argument("--dt", type=float, default=0.05, help="output interval [s]")
    p.add_argument("--out", type=Path, default=None, help="netCDF file of the time series")
    p.add_argument("--hydro", choices=("bem", "strip"), default=None,
                   help="BEM database + fitted radiation (default: the scenario's [run] "
                   "hydro, else bem) or a crude strip estimate without BEM (development)")
    p.add_argument("--database", type=Path, default=None,
                   help="BEM database file (default: the cache, computed if missing)")
    p.add_argument("--rtol", type=float, default=1e-4, help="CVODES relative tolerance")
    p.add_argument("--atol", type=float, default=1e-7,
                   help="CVODES absolute tolerance (scaled states: m, m/s, L)")
    p.add_argument("--compiled", action="store_true", default=None,
                   help="compile the right-hand side to C (default: runs > 600 s)")
    p.add_argument("--interpreted", dest="compiled", action="store_false",
                   help="never compile")
    p.add_argument("--pto-law", choices=("linear", "quadratic"), default=None)
    p.add_argument("--pto-quadratic", type=float, default=0.0,
                   help="quadratic PTO coefficient K [Pa s2/m6] (R Q + K Q|Q| = dp)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)
