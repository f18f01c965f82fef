"""``bagwec power-matrix SCENARIO --hm0 A:B:N --te A:B:N --out DIR``: a power matrix.

Mean power of the nonlinear model (and of the linear model) over a grid of irregular sea
states (Hm0, Te) in the IEC TS 62600-100 conventions, each cell run with ``--seeds``
realisations of ``--duration`` seconds (`bagwec.workflow.matrix.power_matrix`), on this
process, a process pool (``--jobs``) or Dask (``--scheduler``, ``--local-cluster``).
Writes ``DIR/power_matrix.nc``, ``power_matrix.md``, ``power_matrix.png`` and
``summary.json``; with ``--scatter`` the annual energy at the site. Every run is written to
``DIR/cells/`` as it finishes, so the same command resumes a stopped matrix. Exit status 0,
or 1 if a run raised an error (a cell stopped at a validity limit is a result, not an
error); 2 for bad input, as every command.
"""

from __future__ import annotations

import sys
from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.workflow.matrix import SPECTRA, parse_grid, power_matrix

    hm0 = parse_grid(args.hm0, "--hm0", "m")
    te = parse_grid(args.te, "--te", "s")
    if args.spectrum not in SPECTRA:
        raise ValueError(f"--spectrum = {args.spectrum!r}: must be one of {', '.join(SPECTRA)}")
    kwargs = {}
    if args.rtol is not None:
        kwargs["rtol"] = args.rtol
    if args.atol is not None:
        kwargs["atol"] = args.atol
    outcome = power_matrix(args.scenario, hm0=hm0, te=te, out=args.out,
                           spectrum=args.spectrum, gamma=args.gamma, seeds=args.seeds,
                           window=args.duration, jobs=args.jobs, scheduler=args.scheduler,
                           local_cluster=args.local_cluster, scatter=args.scatter,
                           stream=None if args.quiet else sys.stderr, **kwargs)
    summary = outcome.summary
    if args.json:
        print_json(summary)
    else:
        print(Path(outcome.files["markdown"]).read_text().rstrip())
        print(f"\n{summary['n_cells']} cells: {summary['n_ok']} ok, {summary['n_failed']} "
              f"stopped ({summary['runs_computed']} runs computed, {summary['runs_reused']} "
              f"reused) in {summary['wall_time_s']:.1f} s")
        if "aep_MWh" in summary:
            print(f"annual energy at {summary['scatter']}: {summary['aep_MWh']:.4g} MWh "
                  f"(linear model {summary['aep_linear_MWh']:.4g} MWh), mean capture-width "
                  f"ratio {summary['mean_capture_width_ratio']:.3f}; probability outside "
                  f"the grid {summary['probability_outside_grid']:.3g}, on stopped cells "
                  f"{summary['probability_failing']:.3g}")
        for name, path in summary["files"].items():
            print(f"{name}: {path}")
    return 1 if summary["n_errors"] else 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "power-matrix", help="mean power over a grid of sea states (Hm0 x Te), annual energy",
        description="Mean power of the nonlinear and linear models over a grid of irregular "
        "seas (IEC TS 62600-100: Hm0 = 4 sqrt(m0), Te = m_-1/m0), with the validity status, "
        "the largest excursions and tendon tension and the capture-width ratio of every "
        "cell; the annual energy at a site from a scatter diagram. Resumable: the runs are "
        "kept in DIR/cells/.")
    add_scenario_argument(p)
    p.add_argument("--hm0", required=True, metavar="A:B:N",
                   help="significant wave heights: N values from A to B [m]")
    p.add_argument("--te", required=True, metavar="A:B:N",
                   help="energy periods: N values from A to B [s]")
    p.add_argument("--spectrum", default="jonswap", metavar="NAME",
                   help="jonswap (default, gamma 3.3) or bretschneider")
    p.add_argument("--gamma", type=float, default=None, metavar="G",
                   help="JONSWAP peak enhancement (default 3.3)")
    p.add_argument("--seeds", type=int, default=1, metavar="K",
                   help="realisations per cell, seeds 1..K (default 1)")
    p.add_argument("--duration", type=float, default=None, metavar="D",
                   help="analysis window of every run [s] (default the scenario's "
                   "[run] window_s); a transient of 10 peak periods comes first")
    p.add_argument("--rtol", type=float, default=None, help="CVODES relative tolerance "
                   "(default 1e-4, see the README)")
    p.add_argument("--atol", type=float, default=None, help="CVODES absolute tolerance "
                   "(default 1e-7)")
    p.add_argument("--jobs", "-j", type=int, default=1, metavar="N",
                   help="worker processes on this machine (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="a Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--local-cluster", type=int, default=None, metavar="N",
                   help="a local Dask cluster of N one-thread workers")
    p.add_argument("--scatter", type=Path, default=None, metavar="FILE.csv",
                   help="scatter diagram (hm0_m, te_s, probability) for the annual energy")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)
