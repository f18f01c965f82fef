"""``bagwec batch SCENARIOS... --jobs N [--out DIR]``: many runs in parallel processes.

One `bagwec.workflow.run.run` per scenario file in ``--jobs`` worker processes
(`bagwec.workflow.batch.run_batch`), each into ``DIR/<scenario stem>/``; prints the summary table
(mean power, max excursion, validity status, validation per sea state) and writes it to
``DIR/summary.md`` and ``DIR/summary.json``. Exit status 1 if any run failed a check.
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.config.paths import writable_dir
    from bagwec.workflow.batch import run_batch, summary_markdown

    writable_dir(args.out, "--out")  # before the runs, not at the end
    summaries = run_batch(args.scenarios, args.out, jobs=args.jobs, shorten=args.short,
                          fmu=False if args.no_fmu else None, max_seas=args.max_seas,
                          stream=None if args.quiet else sys.stderr)
    print(summary_markdown(summaries))
    print(f"\nsummary: {Path(args.out) / 'summary.md'}")
    return 0 if all(s.get("passed") for s in summaries) else 1


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "batch", help="run many scenarios in parallel with a summary table",
        description="Run scenario files with `bagwec run` in parallel worker processes and "
        "print a summary table (mean power, max excursion, validity status, validation).")
    p.add_argument("scenarios", nargs="+", type=Path, metavar="SCENARIO",
                   help="case files, e.g. scenarios/sea_*.toml")
    p.add_argument("--jobs", "-j", type=int, default=1, metavar="N",
                   help="worker processes (default 1; the machine's cores at most)")
    p.add_argument("--out", type=Path, default=Path("runs/batch"), metavar="DIR",
                   help="batch folder (default runs/batch)")
    p.add_argument("--short", action="store_true", help="shortened runs (as bagwec run --short)")
    p.add_argument("--no-fmu", action="store_true", help="skip the FMU in every run")
    p.add_argument("--max-seas", type=int, default=None, metavar="N",
                   help="only the first N sea states of each sweep")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_run)
