"""`bagwec.workflow.distributed` for real: a ``dask scheduler`` and two ``dask worker``
processes on 127.0.0.1 run a small power matrix, which must equal the process pool's bit
for bit (and a local Dask cluster's)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from bagwec.workflow.distributed import check_executor, run_tasks
from tests.conftest import REPO, SCENARIOS


def _square(x):
    return x * x


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_executor_options_are_checked():
    with pytest.raises(ValueError, match="--jobs = 0: must be an integer >= 1"):
        check_executor(0)
    with pytest.raises(ValueError, match="--scheduler = 'localhost:8786'"):
        check_executor(1, "localhost:8786")
    with pytest.raises(ValueError, match="--local-cluster = 0"):
        check_executor(1, None, 0)
    with pytest.raises(ValueError, match="choose one executor"):
        check_executor(1, "tcp://127.0.0.1:1", 2)


def test_run_tasks_in_process_and_pool():
    for jobs in (1, 2):
        seen = {}
        run_tasks(_square, [1, 2, 3], lambda i, r: seen.setdefault(i, r), jobs=jobs)
        assert seen == {0: 1, 1: 4, 2: 9}


def _dask_command(*args):
    exe = Path(sys.executable).with_name("dask")
    return [str(exe), *args] if exe.exists() else [sys.executable, "-m", "dask", *args]


@pytest.fixture
def dask_cluster(tmp_path):
    """A scheduler and two one-thread workers on free ports of 127.0.0.1; killed after."""
    pytest.importorskip("distributed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=str(REPO / "src") + os.pathsep
               + os.environ.get("PYTHONPATH", ""), OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    logs = [open(tmp_path / f"dask{i}.log", "w") for i in range(3)]
    procs = [subprocess.Popen(_dask_command("scheduler", "--host", "127.0.0.1", "--port",
                                            str(port), "--no-dashboard"),
                              env=env, stdout=logs[0], stderr=subprocess.STDOUT,
                              cwd=tmp_path)]
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        while True:
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=1):
                    break
            except OSError:
                if time.monotonic() > deadline or procs[0].poll() is not None:
                    raise RuntimeError("dask scheduler did not start: "
                                       + (tmp_path / "dask0.log").read_text())
                time.sleep(0.3)
        for i in (1, 2):
            procs.append(subprocess.Popen(
                _dask_command("worker", address, "--nthreads", "1", "--no-dashboard",
                              "--name", f"w{i}", "--local-directory", str(tmp_path / f"w{i}")),
                env=env, stdout=logs[i], stderr=subprocess.STDOUT, cwd=tmp_path))
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=90)
            assert sorted(w["nthreads"] for w in
                          client.scheduler_info()["workers"].values()) == [1, 1]
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for log in logs:
            log.close()


@pytest.mark.slow
def test_dask_cluster_matches_the_process_pool(dask_cluster, tmp_path):
    from bagwec.workflow.matrix import power_matrix

    case = SCENARIOS / "case_M.toml"
    args = dict(hm0=[0.01, 0.03], te=[1.0, 1.6], seeds=2, window=10.0, stream=None)
    pool = power_matrix(case, out=tmp_path / "pool", jobs=2, **args)
    dask = power_matrix(case, out=tmp_path / "dask", scheduler=dask_cluster, **args)
    local = power_matrix(case, out=tmp_path / "local", local_cluster=2, **args)
    assert dask.summary["runs_computed"] == 8 and dask.summary["n_errors"] == 0
    assert set(dask.dataset["status"].values.ravel()) == {"ok"}
    for other in (dask, local):
        for name in pool.dataset.data_vars:
            a, b = pool.dataset[name].values, other.dataset[name].values
            if a.dtype.kind == "f":
                assert np.array_equal(a, b, equal_nan=True), name
            else:
                assert (a == b).all(), name
    # the cells were written as they finished: one file per run
    assert len(list((tmp_path / "dask" / "cells").glob("*.json"))) == 8


@pytest.mark.slow
def test_batch_on_the_dask_cluster_and_resume(dask_cluster, tmp_path):
    """``bagwec batch --scheduler``: the same summaries as the pool; ``--resume`` keeps the
    complete run folders (nothing runs again) and reruns a removed one."""
    import shutil

    from bagwec.workflow.batch import run_batch

    paths = [SCENARIOS / "calm_M.toml", SCENARIOS / "default.toml"]
    dask = run_batch(paths, tmp_path / "b", scheduler=dask_cluster, shorten=True, fmu=False)
    assert all(s["passed"] for s in dask), dask
    assert [Path(s["scenario"]).name for s in dask] == ["calm_M.toml", "default.toml"]
    shutil.rmtree(tmp_path / "b" / "calm_M")
    again = run_batch(paths, tmp_path / "b", jobs=1, shorten=True, fmu=False, resume=True)
    assert again[1]["seas"] == dask[1]["seas"]  # read back, not run again
    assert (tmp_path / "b" / "calm_M" / "summary.json").is_file()
    assert again[0]["seas"][0]["mean_power_W"] == dask[0]["seas"][0]["mean_power_W"]
