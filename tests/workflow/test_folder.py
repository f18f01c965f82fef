"""Output folders that cannot lie (`bagwec.workflow.folder`) and `bagwec run`'s use of them:
whole replacement, nothing left by a failed job, one writer at a time, real Ctrl-C."""

import os
import signal
import subprocess
import sys
import time

import pytest

from bagwec.workflow.folder import FolderInUse, OutputFolder
from tests.conftest import REPO


def test_commit_replaces_the_folder_whole(tmp_path):
    dest = tmp_path / "run"
    dest.mkdir()
    (dest / "old_report.md").write_text("an earlier run")
    folder = OutputFolder(dest)
    with folder as work:
        (work / "report.md").write_text("new")
        assert not (dest / "report.md").exists()  # nothing visible before the commit
        folder.commit()
    assert sorted(p.name for p in dest.iterdir()) == ["report.md"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no work folder, no lock left


def test_a_failed_job_leaves_the_previous_folder_untouched(tmp_path):
    dest = tmp_path / "run"
    dest.mkdir()
    (dest / "report.md").write_text("complete earlier run")
    with pytest.raises(RuntimeError, match="stage failed"):
        with OutputFolder(dest) as work:
            (work / "timeseries.nc").write_text("half")
            raise RuntimeError("stage failed")
    assert sorted(p.name for p in dest.iterdir()) == ["report.md"]
    assert (dest / "report.md").read_text() == "complete earlier run"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_a_second_writer_is_refused_and_a_stale_lock_taken_over(tmp_path):
    dest = tmp_path / "run"
    with OutputFolder(dest):
        with pytest.raises(FolderInUse, match=r"another run \(pid \d+\)"):
            # the lock holds this (live) process's pid: a different writer is refused
            other = OutputFolder(dest)
            other.lock.write_text(f"{os.getppid()}\n")
            other._acquire()
    stale = OutputFolder(dest)
    stale.lock.write_text("999999999\n")  # no such process
    with stale as work:
        assert work.is_dir()


def test_bad_destinations_are_refused_before_any_work(tmp_path):
    file = tmp_path / "a_file"
    file.write_text("x")
    with pytest.raises(ValueError, match="is an existing file"):
        OutputFolder(file)


@pytest.mark.integration
def test_sigint_stops_bagwec_run_with_130_and_no_folder(tmp_path):
    """A real Ctrl-C (SIGINT) during the time-domain stage: exit status 130 at once, no run
    folder, no work folder or lock left (before the fix the run went on, built the FMU and
    wrote a complete-looking folder reporting an integration failure)."""
    out = tmp_path / "demo"
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "bagwec.cli.main", "run",
                             str(REPO / "scenarios" / "default.toml"), "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if "time domain" in line and "..." in line:  # the integration has begun
            break
    time.sleep(0.2)
    start = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    status = proc.wait(timeout=60)
    stopped_in = time.perf_counter() - start
    assert status == 130, f"status {status}\n" + "".join(seen) + rest
    assert "bagwec: interrupted" in rest and "Traceback" not in rest
    assert stopped_in < 10.0
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
