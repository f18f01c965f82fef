"""``bagwec batch``: many scenarios in parallel processes, one summary table.

Each scenario is one `bagwec.workflow.run.run`, written to ``<out>/<scenario stem>/`` (the
run folder is moved into place whole when it is complete), on the executor of
`bagwec.workflow.distributed.run_tasks`: this process, a process pool (``jobs``, ``spawn``
start method so that CasADi and the BLAS threads of the parent are not forked), or Dask
(``scheduler``, ``local_cluster``). With ``resume`` a scenario whose run folder is already
complete (its ``summary.json``, written last) is not run again, so a rerun of a stopped
batch goes on where it ended. `run_one` is a plain picklable function of plain arguments,
so the same batch also runs from a Dask client by hand (README, "Batch runs on a Dask
cluster")::

    from dask.distributed import Client
    from bagwec.workflow.batch import run_one, summary_markdown
    client = Client("tcp://scheduler:8786")
    futures = client.map(run_one, paths, [f"runs/batch/{p.stem}" for p in paths])
    print(summary_markdown(client.gather(futures)))
"""

from __future__ import annotations

import json
import os
import time
import traceback
from pathlib import Path

from bagwec.config.jsonsafe import dumps

__all__ = ["run_one", "run_one_task", "run_batch", "summary_rows", "summary_markdown",
           "verdict"]


def run_one(scenario_path, out, shorten: bool = False, fmu: bool | None = None,
            max_seas: int | None = None) -> dict:
    """Run one scenario (`bagwec.workflow.run.run`, silent) and return its summary dict.

    Never raises: a failure becomes ``{"error": message}`` so one bad scenario does not
    stop a batch. Sets one BLAS/OpenMP thread per process unless the caller set it.
    """
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    start = time.perf_counter()
    try:
        from bagwec.workflow.run import run

        overrides = None if fmu is None else {"fmu": bool(fmu)}
        outcome = run(scenario_path, out, shorten=shorten, overrides=overrides,
                      max_seas=max_seas, stream=None)
        summary = outcome.summary()
    except Exception as exc:  # reported in the table, the batch goes on
        summary = {"scenario": str(scenario_path), "out": str(out), "passed": False,
                   "error": f"{type(exc).__name__}: {exc}",
                   "traceback": traceback.format_exc(limit=4), "seas": []}
    summary["wall_time_s"] = time.perf_counter() - start
    return summary


def run_one_task(args: tuple) -> dict:
    """`run_one` of one argument tuple (the task of `bagwec.workflow.distributed.run_tasks`)."""
    return run_one(*args)


def _lost(args, message) -> dict:
    return {"scenario": str(args[0]), "out": str(args[1]), "passed": False,
            "error": f"worker lost: {message}", "seas": [], "wall_time_s": None}


def _finished(folder: Path):
    """The summary of a complete run folder, or None."""
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and "seas" in summary else None


def run_batch(scenarios, out, *, jobs: int = 1, shorten: bool = False,
              fmu: bool | None = None, max_seas: int | None = None, stream=None,
              scheduler: str | None = None, local_cluster: int | None = None,
              resume: bool = False) -> list[dict]:
    """Run scenario files on an executor; write ``summary.md`` / ``summary.json``.

    Parameters
    ----------
    scenarios : list of path
        Case files (stems must be unique: each gets ``<out>/<stem>/``).
    out : path
        Batch folder.
    jobs : int
        Worker processes, >= 1.
    shorten, fmu, max_seas
        As `run_one`.
    stream : file, optional
        A progress bar and one line per finished scenario.
    scheduler, local_cluster
        A Dask scheduler address or a local Dask cluster of N workers instead of ``jobs``
        (`bagwec.workflow.distributed`).
    resume : bool
        Keep the scenarios whose run folder is complete (``summary.json``) from an earlier
        batch instead of running them again.

    Returns
    -------
    list of dict
        The summaries, in the order of ``scenarios``.
    """
    from bagwec.workflow.distributed import check_executor, run_tasks

    if max_seas is not None and (isinstance(max_seas, bool) or int(max_seas) != max_seas
                                 or max_seas < 1):
        raise ValueError(f"--max-seas = {max_seas!r}: must be an integer >= 1")
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
    check_executor(jobs, scheduler, local_cluster)
    paths = [Path(p) for p in scenarios]
    if not paths:
        raise ValueError("scenarios: at least one scenario file is needed")
    stems = [p.stem for p in paths]
    dupes = sorted({s for s in stems if stems.count(s) > 1})
    if dupes:
        raise ValueError(f"scenarios: file names must be unique, repeated: {', '.join(dupes)}")
    for p in paths:
        if not p.is_file():
            raise ValueError(f"scenario {p}: no such file")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[int, dict] = {}
    todo = []
    for i, p in enumerate(paths):
        earlier = _finished(out / p.stem) if resume else None
        if earlier is not None:
            earlier.setdefault("wall_time_s", 0.0)
            results[i] = earlier
        else:
            # absolute paths: a Dask worker may run in another folder
            todo.append((i, (str(p.resolve()), str((out / p.stem).resolve()), shorten, fmu,
                             max_seas)))
    bar = None
    if stream is not None:
        from tqdm import tqdm

        bar = tqdm(total=len(paths), initial=len(results), desc="batch", unit="scenario",
                   file=stream, dynamic_ncols=True)

    def done(k, summary):
        index = todo[k][0]
        summary["scenario"] = str(paths[index])
        results[index] = summary
        if bar is not None:
            bar.update(1)
            _progress(bar, summary, len(results), len(paths))

    try:
        run_tasks(run_one_task, [a for _, a in todo], done, jobs=jobs, scheduler=scheduler,
                  local_cluster=local_cluster, on_error=_lost)
    finally:
        if bar is not None:
            bar.close()
    ordered = [results[i] for i in range(len(paths))]
    (out / "summary.json").write_text(dumps(ordered) + "\n")
    (out / "summary.md").write_text(summary_markdown(ordered) + "\n")
    return ordered


def _progress(bar, summary, done, total):
    state = "error" if "error" in summary else summary.get("verdict", "fail")
    wall = summary.get("wall_time_s")
    bar.write(f"[{done}/{total}] {summary['scenario']}: {state} "
              f"({'-' if wall is None else f'{wall:.1f}'} s)")


def verdict(sea: dict) -> str:
    """"pass", "FAIL", "not graded", or "pass (FMU only)" when only the FMU was graded."""
    if sea["passed"] is None:
        return "not graded"
    if not sea["passed"]:
        return "FAIL"
    return "pass" if sea.get("linear_graded", True) else "pass (FMU only)"


def summary_rows(summaries) -> list[dict]:
    """One row per (scenario, sea state): mean power, max excursion, validity, validation."""
    rows = []
    for s in summaries:
        if "error" in s:
            rows.append({"scenario": Path(s["scenario"]).name, "sea": "-", "status": "error",
                         "mean_power_W": None, "mean_power_linear_W": None,
                         "max_abs_z_top_m": None, "max_abs_z_bottom_m": None,
                         "validation": s["error"].splitlines()[0]})
            continue
        for sea in s["seas"]:
            status = sea["status"] if sea["limit"] is None else f"{sea['status']}: {sea['limit']}"
            rows.append({"scenario": Path(s["scenario"]).name, "sea": sea["sea"],
                         "status": status, "mean_power_W": sea["mean_power_W"],
                         "mean_power_linear_W": sea["mean_power_linear_W"],
                         "max_abs_z_top_m": sea.get("max_abs_z_top_m"),
                         "max_abs_z_bottom_m": sea.get("max_abs_z_bottom_m"),
                         "validation": verdict(sea)})
    return rows


def summary_markdown(summaries) -> str:
    """The batch summary as a markdown table."""
    def num(x, scale=1.0, fmt=".4g"):
        return "-" if x is None else format(x * scale, fmt)

    lines = ["| scenario | sea state | validity | mean power [W] | linear [W] | "
             "max abs z top [mm] | max abs z bottom [mm] | validation |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in summary_rows(summaries):
        lines.append(f"| {r['scenario']} | {r['sea']} | {r['status']} | "
                     f"{num(r['mean_power_W'])} | {num(r['mean_power_linear_W'])} | "
                     f"{num(r['max_abs_z_top_m'], 1e3, '.2f')} | "
                     f"{num(r['max_abs_z_bottom_m'], 1e3, '.2f')} | {r['validation']} |")
    return "\n".join(lines)
