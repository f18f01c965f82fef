"""``bagwec rao SCENARIO... [--periods 0.6:3.0:200] [--json] [--plot FILE.png]``.

The linear frequency-domain response of one or several cases (`bagwec.frequency.response`): RAOs of
the top and bottom of the bag, pressure RAOs in V1 and V2, their phase difference, power and
capture width, with the lambda/2pi and Budal bounds on the plot (paper figure 10 layout,
one column per case). ``--tanks n1+n2`` and ``--tubes N`` override the case's air system,
``--optimal-pto`` optimises the PTO conductance at every period. The BEM database is the
cached one of the case's mean equilibrium (`bagwec.hydro.bem.load_or_compute`, computed if
missing) unless ``--database FILE`` names one.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from bagwec.cli.common import print_json
from bagwec.config.paths import writable_file
from bagwec.plotting.rao import plot_figure10

__all__ = ["register", "parse_periods", "rao_summary"]

JSON_KEYS = ("period_s", "top_rao", "bottom_rao", "top_phase_rad", "bottom_phase_rad",
             "p1_rao_m", "p2_rao_m", "pressure_phase_difference_rad", "power_W_per_m2",
             "capture_width_m", "waterplane_diameter_m")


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


def rao_summary(ds) -> dict:
    """The JSON keys of ``bagwec rao`` from a response Dataset (periods increasing)."""
    order = np.argsort(ds["period"].values)
    def col(name):
        return np.asarray(ds[name].values)[order]

    return {
        "period_s": col("period"),
        "top_rao": col("top_rao"),
        "bottom_rao": col("bottom_rao"),
        "top_phase_rad": col("top_phase"),
        "bottom_phase_rad": col("bottom_phase"),
        "p1_rao_m": col("p1_rao"),
        "p2_rao_m": col("p2_rao"),
        "pressure_phase_difference_rad": col("pressure_phase_difference"),
        "power_W_per_m2": col("power"),
        "capture_width_m": col("capture_width"),
        "waterplane_diameter_m": float(ds["waterplane_diameter"]),
    }


def _response_of(path, args, periods):
    from bagwec.frequency.response import scenario_response
    from bagwec.workflow.case import assemble

    case = assemble(path, hydro="bem", database=args.database)
    omegas = None if periods is None else 2 * math.pi / periods
    return scenario_response(case.scenario, case.database.dataset, omegas, tanks=args.tanks,
                             tubes=args.tubes, optimal_pto=args.optimal_pto)


def _run(args) -> int:
    periods = parse_periods(args.periods)
    if args.database is not None and len(args.scenario) > 1:
        raise ValueError("--database: allowed with one SCENARIO only")
    if args.tubes is not None and args.tubes < 1:
        raise ValueError(f"--tubes = {args.tubes}: must be >= 1")
    if args.plot is not None:
        writable_file(args.plot, "--plot")  # before a BEM the database may need
    datasets = [_response_of(p, args, periods) for p in args.scenario]
    for ds in datasets:
        if float(ds["static_stiffness_min"]) < 0:
            print(f"bagwec rao: warning: case {ds.attrs['case']} with tanks "
                  f"{ds.attrs['tanks']}: the mean equilibrium is statically unstable "
                  f"(quasi-static stiffness {float(ds['static_stiffness_min']):.3g} N/m < 0); "
                  "the linear response is not physical", file=sys.stderr)
    if args.plot is not None:
        plot_figure10(datasets, args.plot)
    summaries = [rao_summary(ds) for ds in datasets]
    if args.json:
        if len(summaries) == 1:
            print_json(summaries[0])
        else:
            print_json({ds.attrs["case"]: s for ds, s in zip(datasets, summaries)})
        return 0
    for ds, s in zip(datasets, summaries):
        cw = s["capture_width_m"]
        i = int(np.argmax(cw))
        print(f"case {ds.attrs['case']}: tanks {ds.attrs['tanks']}, "
              f"{'optimal PTO' if args.optimal_pto else str(ds.attrs['pto_tubes']) + ' tubes'}"
              f"; peak capture width {cw[i]:.4f} m = {cw[i] / s['waterplane_diameter_m']:.1%} "
              f"of the waterplane diameter at T = {s['period_s'][i]:.3f} s")
    if args.plot is not None:
        print(f"figure: {args.plot}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("rao", help="linear frequency-domain response (RAOs, power)",
                              description="Linear frequency-domain model Y x = F of the case: "
                              "RAOs, pressures, power, capture width (paper section 2b).")
    p.add_argument("scenario", type=Path, nargs="+", metavar="SCENARIO",
                   help="case file(s), e.g. scenarios/case_M.toml")
    p.add_argument("--periods", default="0.6:3.0:200",
                   help="wave periods start:stop:count [s] (default 0.6:3.0:200)")
    p.add_argument("--json", action="store_true", help="print the arrays as JSON")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="draw the paper's figure 10 layout (one column per case)")
    p.add_argument("--tanks", default=None, metavar="N1+N2",
                   help="override the V1+V2 tanks, e.g. 1+6")
    p.add_argument("--tubes", type=int, default=None, metavar="N",
                   help="override the number of open PTO tubes")
    p.add_argument("--optimal-pto", action="store_true",
                   help="PTO conductance optimised at every period")
    p.add_argument("--database", type=Path, default=None, metavar="FILE.nc",
                   help="BEM database to use (default: the cached one of the case)")
    p.set_defaults(func=_run)
