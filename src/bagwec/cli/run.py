"""``bagwec run SCENARIO [--out DIR]``: the main job, end to end (`bagwec.workflow.run.run`).

Statics, hydrodynamics (reference database, cache or BEM), the linear model, the radiation
fit, a nonlinear time-domain run per sea state, the FMU export and FMU runs of the same
seas, then the run folder: ``timeseries.nc``, PNG plots, ``report.md`` with the validation
table, ``summary.json``, written aside and moved into place whole when complete
(`bagwec.workflow.folder`). Exit status (`EXIT_STATUS`): 0 when at least one check was
graded and every graded check passes, 1 when one fails or a run stops at a validity limit,
3 when nothing was graded; 2 for bad input and 130 when interrupted, as for every command.
"""

from __future__ import annotations

import sys
from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["register", "EXIT_STATUS"]

#: Exit status of ``bagwec run`` by verdict (2: bad input, 130: interrupted, as every command).
EXIT_STATUS = {"pass": 0, "fail": 1, "not graded": 3}


def _run(args) -> int:
    from bagwec.config.paths import writable_dir
    from bagwec.workflow.batch import verdict
    from bagwec.workflow.run import run

    if args.out is not None:
        writable_dir(args.out, "--out")  # before the stages, not at the end
    overrides = {}
    if args.no_fmu:
        overrides["fmu"] = False
    outcome = run(args.scenario, args.out, shorten=args.short, overrides=overrides or None,
                  max_seas=args.max_seas, stream=None if args.quiet else sys.stderr)
    if args.json:
        print_json(outcome.summary())
    else:
        print(f"report: {outcome.files['report']}")
        for s in outcome.summary()["seas"]:
            power = s["mean_power_W"]
            print(f"  {s['sea']}: {s['status']}, mean power "
                  f"{'-' if power is None else f'{power:.4g} W'}, validation {verdict(s)}")
    return EXIT_STATUS[outcome.verdict]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="the whole job: statics to FMU, with a validation report",
        description="Run a scenario end to end: statics, hydrodynamics, linear model, "
        "radiation fit, nonlinear time-domain runs of the [sea] states, FMU export and FMU "
        "runs, validation (linear vs nonlinear vs FMU) and a run folder with timeseries.nc, "
        "PNG plots and report.md. Exit status 0 if every graded check passes (at least one "
        "ran), 1 if a graded check fails or a run stops at a validity limit, 3 if nothing "
        "was graded, 2 for bad input, 130 if interrupted. The folder is written whole into "
        "place when the run is complete; an interrupted or failed run leaves the previous "
        "folder (or none).")
    add_scenario_argument(p)
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="run folder (default runs/<scenario name>)")
    p.add_argument("--short", action="store_true",
                   help="shortened run: 40 s window, short transient (quick look, tests)")
    p.add_argument("--no-fmu", action="store_true", help="skip the FMU export and runs")
    p.add_argument("--max-seas", type=int, default=None, metavar="N",
                   help="only the first N sea states of a sweep")
    p.add_argument("--quiet", action="store_true", help="no per-stage progress on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_run)
