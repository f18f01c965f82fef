"""``bagwec simulate SCENARIO``: a time-domain run of the nonlinear model.

Regular: ``--wave regular --amplitude 0.001 --period 1.4 --duration 60 --out run.nc``;
irregular: ``--wave jonswap --hs 0.04 --tp 1.6 --gamma 3.3 --seed 1 --duration 10800``.
One call of `bagwec.workflow.simulate.run_scenario`.
"""

from __future__ import annotations

from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.config.scenario import load_scenario
    from bagwec.workflow.simulate import run_scenario

    scenario = load_scenario(args.scenario)
    result = run_scenario(
        scenario, wave=args.wave, duration=args.duration, dt=args.dt,
        amplitude=args.amplitude, period=args.period, hs=args.hs, tp=args.tp,
        gamma=args.gamma, seed=args.seed, ramp_duration=args.ramp, hydro=args.hydro,
        database=args.database, rtol=args.rtol, atol=args.atol,
        compiled=args.compiled, progress=not args.json and not args.quiet, out=args.out,
        pto_law=args.pto_law, pto_quadratic=args.pto_quadratic)
    summary = result.summary()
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
    p.add_argument("--amplitude", type=float, default=0.001, help="regular: amplitude [m]")
    p.add_argument("--period", type=float, default=1.4, help="regular: period [s]")
    p.add_argument("--hs", type=float, default=0.04, help="jonswap: Hs [m]")
    p.add_argument("--tp", type=float, default=1.6, help="jonswap: peak period [s]")
    p.add_argument("--gamma", type=float, default=3.3, help="jonswap: peak enhancement [-]")
    p.add_argument("--seed", type=int, default=1, help="jonswap: random phase seed")
    p.add_argument("--ramp", type=float, default=None,
                   help="start-up ramp [s] (default 5 periods regular, 10 s jonswap)")
    p.add_argument("--duration", type=float, default=60.0, help="simulated time [s]")
    p.add_argument("--dt", type=float, default=0.05, help="output interval [s]")
    p.add_argument("--out", type=Path, default=None, help="netCDF file of the time series")
    p.add_argument("--hydro", choices=("bem", "strip"), default="bem",
                   help="BEM database + fitted radiation (default) or a crude strip "
                   "estimate without BEM (development only)")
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
