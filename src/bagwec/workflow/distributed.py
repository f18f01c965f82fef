"""Where many independent tasks run: this process, a local process pool, or Dask distributed.

`run_tasks` maps one plain, picklable, never-raising function over a list of plain
arguments and hands each result to a callback as soon as it finishes (in completion
order), so the caller can write it to disk at once (``bagwec power-matrix`` writes one file
per cell; a rerun skips the cells on disk). Three executors, the same results bit for bit
(each task is a deterministic function of its arguments, one BLAS thread per process):

- ``jobs = 1``: in this process, one task after the other;
- ``jobs = N``: `concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method
  (CasADi and the BLAS threads of the parent are not forked);
- ``scheduler = "tcp://HOST:PORT"``: an existing Dask cluster (``dask scheduler`` and
  ``dask worker --nthreads 1`` processes that can import bagwec and read the scenario
  files at the same paths: a shared folder); ``local_cluster = N``: a
  `distributed.LocalCluster` of N one-thread worker processes on this machine.

A task whose process dies (a worker lost, a pool broken) becomes the row
``on_error(argument, message)`` instead of stopping the others.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed

__all__ = ["run_tasks", "executor_description", "SCHEDULER_TIMEOUT_S", "check_executor",
           "check_scheduler"]

#: How long to wait for a Dask scheduler before calling it unreachable [s].
SCHEDULER_TIMEOUT_S = 10.0


def one_thread() -> None:
    """One BLAS / OpenMP thread per process (unless the caller set it): the tasks are the
    parallelism, and the result must not depend on a thread count."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def check_executor(jobs: int = 1, scheduler: str | None = None,
                   local_cluster: int | None = None) -> None:
    """Check the executor options before any work.

    Raises
    ------
    ValueError
        ``--jobs`` not an integer >= 1, two executors at once, a scheduler address that is
        not ``tcp://HOST:PORT`` (or ``tls://``, ``inproc://``), ``--local-cluster`` < 1, or
        Dask missing for a Dask executor.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"--jobs = {jobs!r}: must be an integer >= 1")
    chosen = [name for name, v in (("--jobs", jobs if jobs != 1 else None),
                                   ("--scheduler", scheduler),
                                   ("--local-cluster", local_cluster)) if v is not None]
    if len(chosen) > 1:
        raise ValueError(f"{' and '.join(chosen)}: choose one executor (a process pool, a "
                         "Dask scheduler or a local Dask cluster)")
    if scheduler is not None:
        text = str(scheduler)
        if "://" not in text or not text.split("://", 1)[1]:
            raise ValueError(f"--scheduler = {text!r}: must be a Dask scheduler address "
                             "tcp://HOST:PORT")
    if local_cluster is not None and (isinstance(local_cluster, bool)
                                      or not isinstance(local_cluster, int)
                                      or local_cluster < 1):
        raise ValueError(f"--local-cluster = {local_cluster!r}: must be an integer >= 1 "
                         "(worker processes)")
    if scheduler is not None or local_cluster is not None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            option = "--scheduler" if scheduler is not None else "--local-cluster"
            raise ValueError(f"{option}: Dask distributed is not installed (pip install "
                             "'bagwec[dask]')") from None


def executor_description(jobs: int = 1, scheduler: str | None = None,
                         local_cluster: int | None = None) -> str:
    """A short description of the executor, e.g. ``"2 processes"``."""
    if scheduler is not None:
        return f"Dask scheduler {scheduler}"
    if local_cluster is not None:
        return f"local Dask cluster of {local_cluster} workers"
    return "this process" if jobs == 1 else f"{jobs} processes"


def run_tasks(func, arguments: list, on_result, *, jobs: int = 1,
              scheduler: str | None = None, local_cluster: int | None = None,
              on_error=None) -> None:
    """Run ``func(argument)`` for every argument; ``on_result(index, result)`` as each ends.

    Parameters
    ----------
    func : callable
        Importable by name in the worker processes, never raising (its errors are rows).
    arguments : list
        Plain, picklable arguments, one per task.
    on_result : callable
        ``on_result(index, result)`` in this process, in completion order.
    jobs, scheduler, local_cluster
        The executor (`check_executor`; one of them).
    on_error : callable, optional
        ``on_error(argument, message) -> result`` for a task whose process died; default:
        the exception propagates.

    Raises
    ------
    ValueError
        Bad executor options, or a Dask scheduler that cannot be reached within
        `SCHEDULER_TIMEOUT_S` (message names the address).
    """
    check_executor(jobs, scheduler, local_cluster)
    if not arguments:
        return

    def lost(index, exc):
        if on_error is None:
            raise exc
        on_result(index, on_error(arguments[index], f"{type(exc).__name__}: {exc}"))

    if scheduler is not None or local_cluster is not None:
        _run_dask(func, arguments, on_result, lost, scheduler, local_cluster)
        return
    if jobs == 1:
        one_thread()
        for i, argument in enumerate(arguments):
            on_result(i, func(argument))
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                             initializer=one_thread) as pool:
        futures = {pool.submit(func, a): i for i, a in enumerate(arguments)}
        try:
            for future in as_completed(futures):
                try:
                    result = future.result()
                except Exception as exc:  # a process died: a row, not a crash
                    lost(futures[future], exc)
                    continue
                on_result(futures[future], result)
        except BaseException:
            for future in futures:
                future.cancel()
            raise


def check_scheduler(scheduler: str) -> None:
    """Connect to a Dask scheduler once and disconnect: an unreachable one is a clear
    `ValueError` before any work (`_client`)."""
    client, _ = _client(scheduler, None)
    client.close()


def _client(scheduler, local_cluster):
    from distributed import Client, LocalCluster

    if local_cluster is not None:
        one_thread()  # inherited by the worker processes
        cluster = LocalCluster(n_workers=local_cluster, threads_per_worker=1, processes=True,
                               dashboard_address=":0", scheduler_port=0)
        return Client(cluster), cluster
    try:
        client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"--scheduler = {scheduler!r}: cannot reach the Dask scheduler "
                         f"within {SCHEDULER_TIMEOUT_S:g} s ({type(exc).__name__}: {exc}); "
                         "start it with `dask scheduler` and check the address") from None
    return client, None


def _run_dask(func, arguments, on_result, lost, scheduler, local_cluster) -> None:
    from distributed import as_completed as dask_completed

    client, cluster = _client(scheduler, local_cluster)
    try:
        client.run(one_thread)
        futures = client.map(func, arguments, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in dask_completed(futures):
                i = index[future.key]
                try:
                    result = future.result()
                except Exception as exc:  # a worker died or the task was lost
                    lost(i, exc)
                    continue
                on_result(i, result)
                future.release()
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
