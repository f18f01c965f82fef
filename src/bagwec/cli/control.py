"""``bagwec control SCENARIO --strategy S``: the nonlinear model under a controlled PTO.

Strategies (`bagwec.timedomain.control`): ``constant`` (``--g-on``), ``latching``
(``--g-on``, ``--hold``: the valve bank shut for HOLD seconds after each reversal of the
flow), ``declutching`` (``--g-on``, ``--free``: the bank fully open for FREE seconds),
``optimal`` (the non-causal bound, `bagwec.timedomain.optimal`). Parameters not given are
tuned on the linearised model in a regular wave of the sea's period (Tp for an irregular
sea), and the output says so. ``--g-max`` is the largest conductance (default: every tube of
the bank open), ``--control-interval`` the sampling interval (default 0.01 s x sqrt(S)).

The sea is given as for ``bagwec simulate`` (`bagwec.cli.simulate.sea_of`): the scenario's
``[sea]``, ``--wave regular --amplitude A --period T`` or ``--wave jonswap --hs --tp
--gamma --seed``, ``--duration``. The mean powers are over the second half of the run
(whole periods of a regular wave); the reference is the best constant conductance of the
linear model at the period, run on the nonlinear model in the same sea. ``--json`` prints
``strategy``, ``mean_power_W``, ``reference_power_W``, ``gain``, ``status`` and the
parameters used; ``--plot FILE`` draws g(t), p1 - p2 and the float heave over the last two
periods. Exit status 1 if a run stopped at a validity limit or failed to integrate.
One call of `bagwec.workflow.control.control_case` on `bagwec.workflow.case.assemble`.
"""

from __future__ import annotations

import math
from pathlib import Path

from bagwec.cli.common import add_scenario_argument, plot_path, print_json
from bagwec.cli.simulate import SIMULATE_DEFAULTS, add_sea_arguments, sea_of

__all__ = ["register", "JSON_KEYS"]

#: Keys every ``--json`` output has.
JSON_KEYS = ("strategy", "mean_power_W", "reference_power_W", "gain", "status",
             "g_max_m3_per_s_Pa", "control_interval_s", "reference_g_m3_per_s_Pa", "sea",
             "duration_s", "window_s")


def _run(args) -> int:
    from bagwec.config.paths import writable_file
    from bagwec.workflow.case import assemble
    from bagwec.workflow.control import control_case

    plot = None if args.plot is None else plot_path(args.plot)
    if plot is not None:
        writable_file(plot, "--plot")
    for flag, value in (("--rtol", args.rtol), ("--atol", args.atol)):
        if value is not None and not (math.isfinite(value) and 0 < value < 1):
            raise ValueError(f"{flag} = {value!r}: must be in (0, 1)")
    case = assemble(args.scenario, database=args.database)
    if case.hydro != "bem":
        raise ValueError(f"{args.scenario}: run.hydro = {case.hydro!r}: bagwec control needs "
                         "the BEM database (hydro 'bem')")
    sea, source, _ = sea_of(args, case.scenario)
    if not args.json:
        print(f"  {'sea':26s} {sea.label} (from {source})", flush=True)
    result = control_case(case, sea, args.strategy, g_on=args.g_on, hold_s=args.hold,
                          free_s=args.free, g_max=args.g_max,
                          control_interval_s=args.control_interval, duration=args.duration,
                          rtol=1e-6 if args.rtol is None else args.rtol,
                          atol=1e-9 if args.atol is None else args.atol,
                          progress=not args.json and not args.quiet, option="--")
    ds, ref = result.pop("dataset"), result.pop("reference_dataset")
    result["sea_source"] = source
    if plot is not None:
        from bagwec.plotting.control import plot_control

        period = sea.period if sea.kind == "regular" else sea.tp
        title = (f"case {result['case']}, {sea.label}: {args.strategy}, mean power "
                 f"{result['mean_power_W']:.4g} W, gain {result['gain']:.3f}")
        result["plot"] = str(plot_control(ds, plot, period, reference=ref, title=title))
    if args.json:
        print_json(result)
    else:
        if result.get("tuned"):
            print(f"  {'tuned':26s} {', '.join(result['tuned'])} on the "
                  f"{result['tuned_on']}")
        for key, value in result.items():
            if key not in ("sea", "sea_source", "tuned", "tuned_on", "energy_W"):
                print(f"  {key:26s} {value}")
    bad = result["status"] != "ok" or result["reference_status"] != "ok"
    return 1 if bad else 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "control", help="nonlinear run with a controlled PTO (latching, declutching, ...)",
        description="Run the nonlinear model of a case with a time-varying PTO conductance "
        "(constant, latching, declutching, or the optimal bound) in the sea of the scenario "
        "or the options (as bagwec simulate), and compare its mean power with the best "
        "constant conductance in the same sea. Strategy parameters not given are tuned on "
        "the linearised model. Exit status 1 if a run stopped at a validity limit.")
    add_scenario_argument(p)
    p.add_argument("--strategy", required=True,
                   choices=("constant", "latching", "declutching", "optimal"))
    p.add_argument("--g-on", dest="g_on", type=float, default=None, metavar="G",
                   help="conductance in normal mode [m3/(s Pa)], in (0, g_max] (default: "
                   "constant: the best constant conductance; else tuned)")
    p.add_argument("--hold", type=float, default=None, metavar="H",
                   help="latching: valve shut for H s after each flow reversal, in [0, 2 T] "
                   "(default: tuned)")
    p.add_argument("--free", type=float, default=None, metavar="F",
                   help="declutching: bank fully open for F s after each flow reversal, in "
                   "[0, 2 T] (default: tuned)")
    p.add_argument("--g-max", dest="g_max", type=float, default=None, metavar="G",
                   help="largest conductance [m3/(s Pa)], > 0 (default: all 17 tubes of the "
                   "bank open, or the case's tubes if more)")
    p.add_argument("--control-interval", dest="control_interval", type=float, default=None,
                   metavar="DT", help="control interval [s], in (0, T/10] (default 0.01 s, "
                   "times sqrt(S) for a [scale] scenario)")
    add_sea_arguments(p, kinds=("regular", "jonswap"))
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time [s] (default: ramp + 25 periods regular, 200 s "
                   "jonswap, times sqrt(S) for a [scale] scenario)")
    for dest in ("rtol", "atol"):
        flag, _, default = SIMULATE_DEFAULTS[dest]
        p.add_argument(flag, dest=dest, type=float, default=None,
                       help=f"CVODES {dest} (default {1e-6 if dest == 'rtol' else 1e-9:g})")
    p.add_argument("--database", type=Path, default=None,
                   help="BEM database file (default: the cache or the reference databases)")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="figure of g(t), p1 - p2 and the float heave over the last two periods")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_run)

