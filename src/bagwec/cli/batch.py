"""``bagwec batch SCENARIOS... --jobs N [--out DIR]``: many runs in parallel processes.

One `bagwec.workflow.run.run` per scenario file in ``--jobs`` worker processes
(`bagwec.workflow.batch.run_batch`), each into ``DIR/<scenario stem>/``; prints the summary table
(mean power, max excursion, validity status, validation per sea state) and writes it to
``DIR/summary.md`` and ``DIR/summary.json``. Exit status 1 if any run failed a check.

Every scenario file is validated first, as by every other command
(`bagwec.workflow.case.assemble`: ``[sea]``, ``[run]`` and ``[case] branch`` against the
statics): one invalid file stops the batch before anything runs (exit status 2, every
invalid file named).
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["register", "check_scenarios"]


def check_scenarios(paths) -> None:
    """Validate scenario files before a batch runs them (`bagwec.workflow.case.assemble` and
    the mean equilibrium's branch check).

    A statics failure that is not an input error (`bagwec.statics.chain.StaticsError`) is
    left to the run, which reports it in the table.

    Raises
    ------
    ValueError
        Naming every invalid file and its first error.
    """
    from bagwec.statics.chain import StaticsError
    from bagwec.workflow.case import assemble

    errors = []
    for path in paths:
        try:
            assemble(path).equilibrium
        except ValueError as exc:
            errors.append(str(exc))
        except StaticsError:
            continue
    if len(errors) == 1:
        raise ValueError(f"{errors[0]} (nothing was run)")
    if errors:
        raise ValueError(f"{len(errors)} invalid scenario files (nothing was run):\n  "
                         + "\n  ".join(errors))


def _run(args) -> int:
    from bagwec.config.paths import writable_dir
    from bagwec.workflow.batch import run_batch, summary_markdown
    from bagwec.workflow.distributed import check_executor, check_scheduler

    check_executor(args.jobs, args.scheduler, args.local_cluster)
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    check_scenarios(args.scenarios)
    writable_dir(args.out, "--out")  # before the runs, not at the end
    summaries = run_batch(args.scenarios, args.out, jobs=args.jobs, shorten=args.short,
                          fmu=False if args.no_fmu else None, max_seas=args.max_seas,
                          stream=None if args.quiet else sys.stderr,
                          scheduler=args.scheduler, local_cluster=args.local_cluster,
                          resume=args.resume)
    print(summary_markdown(summaries))
    print(f"\nsummary: {Path(args.out) / 'summary.md'}")
    return batch_exit_status(summaries)


def batch_exit_status(summaries) -> int:
    """0 if every scenario passed, 1 if one failed or errored, 3 if none failed but one or
    more graded nothing (the exit statuses of ``bagwec run``)."""
    verdicts = [s.get("verdict", "fail") if "error" not in s else "fail" for s in summaries]
    if not verdicts or any(v == "fail" for v in verdicts):
        return 1
    return 3 if any(v == "not graded" for v in verdicts) else 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "batch", help="run many scenarios in parallel with a summary table",
        description="Run scenario files with `bagwec run` in parallel worker processes and "
        "print a summary table (mean power, max excursion, validity status, validation).")
    p.add_argument("scenarios", nargs="+", type=Path, metavar="SCENARIO",
                   help="case files, e.g. scenarios/sea_*.toml")
    p.add_argument("--jobs", "-j", type=int, default=1, metavar="N",
                   help="worker processes (default 1; the machine's cores at most)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="run on a Dask scheduler, tcp://HOST:PORT (instead of --jobs)")
    p.add_argument("--local-cluster", type=int, default=None, metavar="N",
                   help="run on a local Dask cluster of N one-thread workers")
    p.add_argument("--resume", action="store_true",
                   help="keep the complete run folders of an earlier batch in DIR")
    p.add_argument("--out", type=Path, default=Path("runs/batch"), metavar="DIR",
                   help="batch folder (default runs/batch)")
    p.add_argument("--short", action="store_true", help="shortened runs (as bagwec run --short)")
    p.add_argument("--no-fmu", action="store_true", help="skip the FMU in every run")
    p.add_argument("--max-seas", type=int, default=None, metavar="N",
                   help="only the first N sea states of each sweep")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_run)
