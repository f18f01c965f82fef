"""``bagwec batch``: many scenarios in parallel processes, one summary table.

Each scenario is one `bagwec.workflow.run.run` in a worker process
(`concurrent.futures.ProcessPoolExecutor`, ``spawn`` start method so that CasADi and the BLAS
threads of the parent are not forked), written to ``<out>/<scenario stem>/``. `run_one` is a
plain picklable function of plain arguments, so the same batch runs on a Dask cluster
unchanged (README, "Batch runs on a Dask cluster")::

    from dask.distributed import Client
    from bagwec.workflow.batch import run_one, summary_markdown
    client = Client("tcp://scheduler:8786")
    futures = client.map(run_one, paths, [f"runs/batch/{p.stem}" for p in paths])
    print(summary_markdown(client.gather(futures)))
"""

from __future__ import annotations

import multiprocessing
import os
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from bagwec.config.jsonsafe import dumps

__all__ = ["run_one", "run_batch", "summary_rows", "summary_markdown", "verdict"]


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


def run_batch(scenarios, out, *, jobs: int = 1, shorten: bool = False,
              fmu: bool | None = None, max_seas: int | None = None, stream=None) -> list[dict]:
    """Run scenario files in ``jobs`` processes; write ``summary.md`` / ``summary.json``.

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
        One line per finished scenario.

    Returns
    -------
    list of dict
        The summaries, in the order of ``scenarios``.
    """
    if max_seas is not None and (isinstance(max_seas, bool) or int(max_seas) != max_seas
                                 or max_seas < 1):
        raise ValueError(f"--max-seas = {max_seas!r}: must be an integer >= 1")
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs = {jobs!r}: must be an integer >= 1")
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
    args = [(str(p), str(out / p.stem), shorten, fmu, max_seas) for p in paths]
    if jobs == 1:
        for i, a in enumerate(args):
            results[i] = run_one(*a)
            _progress(stream, results[i], len(results), len(paths))
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = {pool.submit(run_one, *a): i for i, a in enumerate(args)}
            for future in as_completed(futures):
                results[futures[future]] = future.result()
                _progress(stream, results[futures[future]], len(results), len(paths))
    ordered = [results[i] for i in range(len(paths))]
    (out / "summary.json").write_text(dumps(ordered) + "\n")
    (out / "summary.md").write_text(summary_markdown(ordered) + "\n")
    return ordered


def _progress(stream, summary, done, total):
    if stream is not None:
        state = "error" if "error" in summary else summary.get("verdict", "fail")
        print(f"[{done}/{total}] {summary['scenario']}: {state} "
              f"({summary['wall_time_s']:.1f} s)", file=stream, flush=True)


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
                         "validation": s["error"].splitlines()[0][:80]})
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
