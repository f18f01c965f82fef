"""``bagwec simulate SCENARIO``: a time-domain run of the nonlinear model.

The sea is the scenario's ``[sea]`` (`bagwec.config.runspec.sea_states`; without ``[sea]``
the JONSWAP of `bagwec.config.runspec.SEA_DEFAULTS`); of a sweep, the sea state
``--sea-index`` (0-based, default 0: the first, with a note on stderr). Options override
it: ``--wave KIND`` another kind of sea (its keys then default to `SEA_DEFAULTS`), and the
keys of the chosen kind (regular ``--amplitude --period``, JONSWAP ``--hs --tp --gamma
--seed``, both ``--ramp``). An option of another kind than the sea's is an error (e.g.
``--hs`` with a regular wave), not dropped. ``--dt``, ``--rtol`` and ``--atol`` default to
the scenario's ``[run]`` ``dt_s``, ``rtol`` and ``atol`` where it gives them (else 0.05 s,
1e-4, 1e-7); ``--duration`` to 60 s.

Regular: ``--wave regular --amplitude 0.005 --period 1.4 --duration 60 --out run.nc``;
irregular: ``--wave jonswap --hs 0.02 --tp 1.6 --gamma 3.3 --seed 1 --duration 10800``.
The text output starts with the sea that runs and where it came from; the summary (and
``--json``) has ``sea``, ``sea_source``, ``sea_index``, ``dt_s``, ``rtol``, ``atol``.
One call of `bagwec.workflow.simulate.simulate_case` on `bagwec.workflow.case.assemble`.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json
from bagwec.config.runspec import (
    RUN_KEYS,
    SEA_DEFAULTS,
    SEA_KEYS,
    froude_default,
    froude_spec,
)

__all__ = ["register", "sea_of", "add_sea_arguments", "SEA_OPTIONS", "SIMULATE_DEFAULTS"]

#: argparse dest -> (option, [sea] key, sea kind, type) of the sea options.
SEA_OPTIONS = {
    "amplitude": ("--amplitude", "amplitude_m", "regular", float),
    "period": ("--period", "period_s", "regular", float),
    "hs": ("--hs", "hs_m", "jonswap", float),
    "tp": ("--tp", "tp_s", "jonswap", float),
    "gamma": ("--gamma", "gamma", "jonswap", float),
    "seed": ("--seed", "seed", "jonswap", int),
    "ramp": ("--ramp", "ramp_s", ("regular", "jonswap"), float),
}
#: argparse dest -> (option, [run] key, default without it) of the integration options.
SIMULATE_DEFAULTS = {
    "dt": ("--dt", "dt_s", 0.05),
    "rtol": ("--rtol", "rtol", 1e-4),
    "atol": ("--atol", "atol", 1e-7),
}
#: ``--duration`` without the option [s] (times sqrt(S) for a [scale] scenario).
DEFAULT_DURATION = 60.0
_SEA_FIELDS = {"amplitude": "amplitude", "period": "period", "hs": "hs", "tp": "tp",
               "gamma": "gamma", "seed": "seed", "ramp": "ramp"}


def _checked(option: str, value, spec):
    """An option's value within the range of its scenario key (`SEA_KEYS` / `RUN_KEYS`)."""
    kind, lo, hi, unit, meaning = spec
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{option} = {value!r}: must be in {_range(spec)} ({meaning})")
    return value


def _range(spec) -> str:
    kind, lo, hi, unit, _ = spec
    f = "d" if kind == "int" else "g"
    return f"[{lo:{f}}, {hi:{f}}]" + (f" [{unit}]" if unit else "")


def sea_of(args, scenario):
    """The sea state of a run: the scenario's ``[sea]``, overridden by the options.

    Parameters
    ----------
    args : argparse.Namespace
        ``wave``, ``sea_index`` and the `SEA_OPTIONS` (None: not given).
    scenario : bagwec.config.scenario.Scenario

    Returns
    -------
    sea : SeaState
    source : str
        Where it came from, e.g. ``scenarios/sweep_M_hs.toml [sea], sea state 0 of 4``.
    index : int or None
        The sea state of the scenario's ``[sea]`` that was used (None for ``--wave`` of
        another kind).

    Raises
    ------
    ValueError
        ``--sea-index`` out of range or with another kind of sea; an option of another kind
        of sea than the one that runs; a value outside its key's range.
    """
    from bagwec.config.runspec import SeaState, sea_states

    size = scenario.length_scale  # 1, or the Froude scale of a [scale] scenario
    table = scenario.extras.get("sea")
    seas = sea_states(scenario)
    where = f"{scenario.path} [sea]" if table is not None else \
        f"SEA_DEFAULTS ({scenario.path} has no [sea])"
    given = {dest: getattr(args, dest) for dest in SEA_OPTIONS
             if getattr(args, dest) is not None}
    if args.wave is None or args.wave == seas[0].kind:
        index = 0 if args.sea_index is None else args.sea_index
        if not 0 <= index < len(seas):
            raise ValueError(f"--sea-index = {index}: must be in 0..{len(seas) - 1} ({where} "
                             f"has {len(seas)} sea state{'s' if len(seas) > 1 else ''})")
        base = seas[index]
        kind = base.kind
        kind_from = where if args.wave is None else f"--wave {args.wave}"
        source = where + (f", sea state {index} of {len(seas)}" if len(seas) > 1 else "")
    else:
        if args.sea_index is not None:
            raise ValueError(f"--sea-index = {args.sea_index}: selects a {seas[0].kind} sea "
                             f"state of {where}, not the --wave {args.wave} sea")
        base, index, kind = None, None, args.wave
        kind_from = f"--wave {args.wave}"
        source = f"--wave {args.wave}, SEA_DEFAULTS"
    for dest, value in given.items():
        option, key, kinds, _ = SEA_OPTIONS[dest]
        kinds = (kinds,) if isinstance(kinds, str) else kinds
        if kind not in kinds:
            raise ValueError(f"{option} = {value!r}: a {' or '.join(kinds)} option, but the "
                             f"sea is {kind} (from {kind_from}); give --wave {kinds[0]} or "
                             f"drop {option}")
        _checked(option, value, froude_spec(SEA_KEYS[key], size))
    if given:
        source += "; " + ", ".join(SEA_OPTIONS[d][0] for d in given) + " from the command line"
    if kind == "calm":
        return SeaState(kind="calm"), source, index

    def value(dest):
        if dest in given:
            return given[dest]
        if base is not None:
            return getattr(base, _SEA_FIELDS[dest])
        return froude_default(*SEA_DEFAULTS[SEA_OPTIONS[dest][1]], size)

    if kind == "regular":
        period = value("period")
        ramp_set = "ramp" in given or (base is not None and "ramp_s" in (table or {}))
        ramp = value("ramp") if ramp_set else 5 * period  # default: 5 periods
        return (SeaState(kind="regular", amplitude=value("amplitude"), period=period,
                         ramp=ramp, length_scale=size), source, index)
    return (SeaState(kind="jonswap", hs=value("hs"), tp=value("tp"), gamma=value("gamma"),
                     seed=value("seed"), ramp=value("ramp"), length_scale=size), source, index)


def integration_settings(args, scenario) -> dict:
    """``dt``, ``rtol``, ``atol``: the options, else the scenario's ``[run]``, else
    `SIMULATE_DEFAULTS`."""
    from bagwec.config.runspec import run_settings

    table = scenario.extras.get("run", {})
    settings = run_settings(scenario)
    size = scenario.length_scale
    out = {}
    for dest, (option, key, default) in SIMULATE_DEFAULTS.items():
        given = getattr(args, dest)
        spec = froude_spec(RUN_KEYS[key], size)
        if given is not None:
            out[dest] = _checked(option, given, spec)
        else:
            field = "dt" if key == "dt_s" else key
            out[dest] = (getattr(settings, field) if key in table
                         else froude_default(default, spec[3], size))
    return out


def _run(args) -> int:
    from bagwec.config.runspec import sea_states
    from bagwec.workflow.case import assemble
    from bagwec.workflow.simulate import simulate_case

    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ValueError(f"--duration = {args.duration!r}: must be > 0 [s]")
    case = assemble(args.scenario, hydro=args.hydro, database=args.database,
                    pto_law=args.pto_law, pto_quadratic=args.pto_quadratic)
    if args.duration is None:  # 60 s, Froude-scaled for a [scale] scenario
        args.duration = froude_default(DEFAULT_DURATION, "s", case.scenario.length_scale)
    sea, source, index = sea_of(args, case.scenario)
    settings = integration_settings(args, case.scenario)
    n_seas = len(sea_states(case.scenario))
    if args.sea_index is None and index is not None and n_seas > 1:
        print(f"bagwec simulate: note: {case.scenario.path} [sea] is a sweep of {n_seas} sea "
              f"states; running sea state 0 ({sea.label}); choose one with --sea-index N "
              f"(0..{n_seas - 1})", file=sys.stderr)
    if not args.json:
        print(f"  {'sea':16s} {sea.label} (from {source})", flush=True)
    result = simulate_case(case, sea, duration=args.duration, dt=settings["dt"],
                           rtol=settings["rtol"], atol=settings["atol"],
                           compiled=args.compiled, progress=not args.json and not args.quiet,
                           out=args.out, option="--")
    summary = {"sea": sea.label, "sea_source": source, "sea_index": index,
               **result.summary(), "dt_s": settings["dt"], "rtol": settings["rtol"],
               "atol": settings["atol"]}
    if args.out is not None:
        summary["out"] = str(args.out)
    if args.json:
        print_json(summary)
    else:
        for key, value in summary.items():
            if key not in ("sea", "sea_source"):
                print(f"  {key:16s} {value}")
    return 0 if result.status == "ok" else 1


def add_sea_arguments(p, kinds=("regular", "jonswap", "calm")) -> None:
    """The sea options of every command that runs a sea (``simulate``, ``control``,
    ``export-ssp``): ``--wave`` (of ``kinds``), ``--sea-index`` and `SEA_OPTIONS`, read
    back by `sea_of`."""
    p.add_argument("--wave", choices=kinds, default=None,
                   help="sea kind (default: the scenario's [sea] kind, else "
                   f"{SEA_DEFAULTS['kind'][0]} from SEA_DEFAULTS); another kind than the "
                   "scenario's takes its keys from SEA_DEFAULTS")
    p.add_argument("--sea-index", type=int, default=None, metavar="N",
                   help="sea state N (0-based) of the scenario's [sea] sweep (default 0)")
    for dest, (flag, key, kind, typ) in SEA_OPTIONS.items():
        if dest == "ramp":
            continue
        value, unit = SEA_DEFAULTS[key]
        p.add_argument(flag, dest=dest, type=typ, default=None,
                       help=f"{SEA_KEYS[key][4]}, in {_range(SEA_KEYS[key])} (default: the "
                       f"scenario's [sea] {key}, else {value}{f' {unit}' if unit else ''} "
                       "from SEA_DEFAULTS)")
    p.add_argument("--ramp", type=float, default=None,
                   help="start-up ramp [s] (default: the scenario's [sea] ramp_s, else 5 "
                   f"periods regular, {SEA_DEFAULTS['ramp_s'][0]:g} s jonswap from "
                   "SEA_DEFAULTS)")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "simulate", help="time-domain run of the nonlinear model",
        description="Run the nonlinear model of a case from its mean equilibrium in the "
        "scenario's [sea] (first sea state of a sweep, or --sea-index) or the sea the "
        "options give: regular, JONSWAP or calm water. Without [sea] the defaults are "
        "SEA_DEFAULTS of bagwec.config.runspec. Exit status 1 if the run stopped at a "
        "validity limit or an integration failure (what was computed is still written).")
    add_scenario_argument(p)
    add_sea_arguments(p)
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time [s] (default 60, times sqrt(S) for a scenario with "
                   "[scale] factor = S)")
    for dest, (flag, key, default) in SIMULATE_DEFAULTS.items():
        unit = RUN_KEYS[key][3]
        u = f" [{unit}]" if unit else ""
        scaled = " (scaled states: m, m/s, L)" if dest == "atol" else ""
        p.add_argument(flag, dest=dest, type=float, default=None,
                       help=f"{RUN_KEYS[key][4]}{u}{scaled} (default: the scenario's [run] "
                       f"{key}, else {default:g}{f' {unit}' if unit else ''})")
    p.add_argument("--out", type=Path, default=None, help="netCDF file of the time series")
    p.add_argument("--hydro", choices=("bem", "strip"), default=None,
                   help="BEM database + fitted radiation (default: the scenario's [run] "
                   "hydro, else bem) or a crude strip estimate without BEM (development)")
    p.add_argument("--database", type=Path, default=None,
                   help="BEM database file (default: the cache, computed if missing)")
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
