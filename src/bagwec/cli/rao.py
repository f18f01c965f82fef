"""``bagwec rao SCENARIO... [--periods 0.6:3.0:200] [--json] [--plot FILE.png]``.

The linear frequency-domain response of one or several cases (`bagwec.frequency.response`): RAOs of
the top and bottom of the bag, pressure RAOs in V1 and V2, their phase difference, power and
capture width, with the lambda/2pi and Budal bounds on the plot (paper figure 10 layout,
one column per case). ``--tanks n1+n2`` and ``--tubes N`` override the case's air system,
``--optimal-pto`` optimises the PTO conductance at every period. The BEM database is the
cached one of the case's mean equilibrium (`bagwec.hydro.bem.load_or_compute`, computed if
missing) unless ``--database FILE`` names one.

Output: per case, its name, air system, peak capture width and the database used (origin
and file, `bagwec.workflow.case.DatabaseRecord.description`). ``--json`` prints, for one
SCENARIO, one object: ``scenario`` (the file as given), ``case``, ``tanks``, ``tubes`` (null
with ``--optimal-pto``), ``optimal_pto``, ``database`` (``origin``, ``path``,
``content_hash``, ``description``), the arrays over ``period_s`` (`JSON_KEYS`) and
``units`` (the unit of every array key); for several SCENARIO files, a list of these objects
in the order given (two files of the same case stay two entries). ``--plot FILE`` writes
the figure there (``.png`` added to a name without a suffix; an existing folder is an
error) and prints the file written.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from bagwec.cli.common import plot_path, print_json
from bagwec.config.paths import writable_file
from bagwec.plotting.rao import plot_figure10

__all__ = ["register", "parse_periods", "rao_summary", "DEFAULT_PERIODS"]

#: Default ``--periods`` start [s], stop [s], count of the tank model; a Froude-scaled
#: scenario's are sqrt(S) times longer.
DEFAULT_PERIODS = (0.6, 3.0, 200)

#: The keys of one case's ``--json`` object, in order (arrays over ``period_s``).
JSON_KEYS = ("scenario", "case", "tanks", "tubes", "optimal_pto", "database", "period_s",
             "top_rao", "bottom_rao", "top_phase_rad", "bottom_phase_rad", "p1_rao_m",
             "p2_rao_m", "pressure_phase_difference_rad", "power_W_per_m2", "capture_width_m",
             "waterplane_diameter_m", "units")
#: JSON key -> response variable (its ``units`` attribute goes into ``units``).
_VARIABLES = {"period_s": "period", "top_rao": "top_rao", "bottom_rao": "bottom_rao",
              "top_phase_rad": "top_phase", "bottom_phase_rad": "bottom_phase",
              "p1_rao_m": "p1_rao", "p2_rao_m": "p2_rao",
              "pressure_phase_difference_rad": "pressure_phase_difference",
              "power_W_per_m2": "power", "capture_width_m": "capture_width",
              "waterplane_diameter_m": "waterplane_diameter"}


def parse_periods(text: str) -> np.ndarray:
    """Periods from ``start:stop:count`` [s] (count 1: the single period ``start``).

    Raises
    ------
    ValueError
        Naming the option, the value and the allowed form.
    """
    parts = str(text).split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ValueError(f"--periods = {text!r}: must be start:stop:count, e.g. 0.6:3.0:200 "
                         "(seconds, integer count >= 1)") from None
    if not (math.isfinite(start) and math.isfinite(stop)) or start <= 0 or stop <= 0:
        raise ValueError(f"--periods = {text!r}: start and stop must be finite and > 0 [s]")
    if count < 1 or count > 100000:
        raise ValueError(f"--periods = {text!r}: count must be in 1..100000")
    if count == 1:
        return np.array([start])
    if stop <= start:
        raise ValueError(f"--periods = {text!r}: stop must be > start [s] when count > 1")
    return np.linspace(start, stop, count)


def rao_summary(ds, *, scenario=None, database=None) -> dict:
    """The JSON object of ``bagwec rao`` for one case (`JSON_KEYS`, periods increasing).

    Parameters
    ----------
    ds : xarray.Dataset
        `bagwec.frequency.response.response_dataset`.
    scenario : str or Path, optional
        The scenario file (as given on the command line).
    database : bagwec.workflow.case.DatabaseRecord, optional
        The database the response was computed from.
    """
    order = np.argsort(ds["period"].values)
    optimal = bool(ds.attrs.get("optimal_pto", 0))
    out = {
        "scenario": None if scenario is None else str(scenario),
        "case": ds.attrs.get("case"),
        "tanks": ds.attrs.get("tanks"),
        "tubes": None if optimal else int(ds.attrs["pto_tubes"]),
        "optimal_pto": optimal,
        "database": None if database is None else {
            "origin": database.origin, "path": str(database.path),
            "content_hash": database.content_hash, "description": database.description},
    }
    for key, name in _VARIABLES.items():
        values = np.asarray(ds[name].values)
        out[key] = float(values) if values.ndim == 0 else values[order]
    out["units"] = {key: ds[name].attrs.get("units", "") for key, name in _VARIABLES.items()}
    return out


def _response_of(path, args, periods):
    """(case assembly, response Dataset) of one scenario file."""
    from bagwec.frequency.response import scenario_response
    from bagwec.workflow.case import assemble

    case = assemble(path, hydro="bem", database=args.database)
    if periods is None:  # the default periods, Froude-scaled for a [scale] scenario
        root = case.scenario.length_scale ** 0.5
        periods = parse_periods(f"{DEFAULT_PERIODS[0] * root!r}:{DEFAULT_PERIODS[1] * root!r}:"
                                f"{DEFAULT_PERIODS[2]}")
    omegas = 2 * math.pi / periods
    return case, scenario_response(case.scenario, case.database.dataset, omegas,
                                   tanks=args.tanks, tubes=args.tubes,
                                   optimal_pto=args.optimal_pto)


def _run(args) -> int:
    periods = None if args.periods is None else parse_periods(args.periods)
    if args.database is not None and len(args.scenario) > 1:
        raise ValueError("--database: allowed with one SCENARIO only")
    if args.tubes is not None and args.tubes < 1:
        raise ValueError(f"--tubes = {args.tubes}: must be >= 1")
    plot = None if args.plot is None else plot_path(args.plot)
    if plot is not None:
        writable_file(plot, "--plot")  # before a BEM the database may need
    results = [_response_of(p, args, periods) for p in args.scenario]
    datasets = [ds for _, ds in results]
    for ds in datasets:
        if float(ds["static_stiffness_min"]) < 0:
            print(f"bagwec rao: warning: case {ds.attrs['case']} with tanks "
                  f"{ds.attrs['tanks']}: the mean equilibrium is statically unstable "
                  f"(quasi-static stiffness {float(ds['static_stiffness_min']):.3g} N/m < 0); "
                  "the linear response is not physical", file=sys.stderr)
    written = None if plot is None else plot_figure10(datasets, plot)
    summaries = [rao_summary(ds, scenario=path, database=case.database)
                 for path, (case, ds) in zip(args.scenario, results)]
    if args.json:
        print_json(summaries[0] if len(summaries) == 1 else summaries)
        return 0
    for (case, ds), s in zip(results, summaries):
        cw = s["capture_width_m"]
        i = int(np.argmax(cw))
        print(f"case {ds.attrs['case']} ({s['scenario']}): tanks {ds.attrs['tanks']}, "
              f"{'optimal PTO' if args.optimal_pto else str(ds.attrs['pto_tubes']) + ' tubes'}"
              f"; peak capture width {cw[i]:.4f} m = {cw[i] / s['waterplane_diameter_m']:.1%} "
              f"of the waterplane diameter at T = {s['period_s'][i]:.3f} s")
        print(f"  database: {case.database.description}")
    if written is not None:
        print(f"figure: {written}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("rao", help="linear frequency-domain response (RAOs, power)",
                              description="Linear frequency-domain model Y x = F of the case: "
                              "RAOs, pressures, power, capture width (paper section 2b).")
    p.add_argument("scenario", type=Path, nargs="+", metavar="SCENARIO",
                   help="case file(s), e.g. scenarios/case_M.toml")
    p.add_argument("--periods", default=None,
                   help="wave periods start:stop:count [s] (default 0.6:3.0:200, times "
                   "sqrt(S) for a scenario with [scale] factor = S)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object per case (the arrays, the case, its database, "
                   "units); a list of them for several SCENARIO files")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="draw the paper's figure 10 layout (one column per case) into this "
                   "file (.png added to a name without a suffix; not an existing folder)")
    p.add_argument("--tanks", default=None, metavar="N1+N2",
                   help="override the V1+V2 tanks, e.g. 1+6")
    p.add_argument("--tubes", type=int, default=None, metavar="N",
                   help="override the number of open PTO tubes")
    p.add_argument("--optimal-pto", action="store_true",
                   help="PTO conductance optimised at every period")
    p.add_argument("--database", type=Path, default=None, metavar="FILE.nc",
                   help="BEM database to use (default: the cached one of the case)")
    p.set_defaults(func=_run)
