"""Output folders that cannot lie: written aside, moved into place whole, one writer at a time.

A job (``bagwec run``) writes into a fresh work folder beside its destination
(``.<name>.partial-<pid>``) and only `OutputFolder.commit` puts it in place: the previous
folder of the same name (a complete earlier run) is moved aside, the new one renamed onto the
name, the old one deleted. Until then the destination is untouched, so an interrupted or
failed job leaves either the previous complete folder or nothing, never a mix of two runs, and
its work folder is removed. A lock file beside the destination (``.<name>.lock``, holding the
writer's pid) refuses a second job into the same folder while the first runs; a lock whose
process is gone is taken over.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

__all__ = ["OutputFolder", "FolderInUse", "FolderLock"]


class FolderInUse(ValueError):
    """Another job is writing the same output folder."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def acquire_lock(lock: Path, destination: Path) -> None:
    """Create ``lock`` holding this pid; take over a lock whose process is gone.

    Raises
    ------
    FolderInUse
        A live process holds it.
    """
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and pid != os.getpid() and _alive(pid):
                raise FolderInUse(f"--out {str(destination)!r}: another run (pid "
                                  f"{pid}) is writing this folder; wait for it or choose "
                                  f"another --out (lock {lock})") from None
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(f"{os.getpid()}\n")
        return
    raise FolderInUse(f"--out {str(destination)!r}: could not take the lock {lock}")


class FolderLock:
    """``with FolderLock(folder):`` one writer at a time in a folder that is written in
    place (``bagwec power-matrix``, whose cell files must survive a stopped run): the lock
    file ``.<name>.lock`` beside it, as `OutputFolder`'s.

    Raises
    ------
    FolderInUse
        Another live process holds the lock.
    """

    def __init__(self, destination):
        self.destination = Path(destination)
        self.lock = self.destination.resolve().parent / f".{self.destination.resolve().name}.lock"

    def __enter__(self) -> Path:
        acquire_lock(self.lock, self.destination)
        return self.destination

    def __exit__(self, exc_type, exc, tb):
        self.lock.unlink(missing_ok=True)
        return False


class OutputFolder:
    """Context manager: ``with OutputFolder(out) as work: ...; folder.commit()``.

    Parameters
    ----------
    destination : path
        The folder the job produces (created or replaced whole by `commit`).

    Raises
    ------
    ValueError
        ``destination`` is an existing file, or its parent cannot be created or written.
    FolderInUse
        Another live process holds the folder's lock.
    """

    def __init__(self, destination):
        self.destination = Path(destination)
        if self.destination.exists() and not self.destination.is_dir():
            raise ValueError(f"--out {str(self.destination)!r}: is an existing file, not a "
                             "folder")
        parent = self.destination.resolve().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ValueError(f"--out {str(self.destination)!r}: cannot create its parent "
                             f"folder {parent} ({exc.strerror})") from None
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ValueError(f"--out {str(self.destination)!r}: the folder {parent} is not "
                             "writable")
        name = self.destination.resolve().name
        self.lock = parent / f".{name}.lock"
        self.work = parent / f".{name}.partial-{os.getpid()}"
        self.committed = False

    def _acquire(self) -> None:
        acquire_lock(self.lock, self.destination)

    def __enter__(self) -> Path:
        self._acquire()
        try:
            if self.work.exists():
                shutil.rmtree(self.work)
            self.work.mkdir()
        except BaseException:
            self.lock.unlink(missing_ok=True)
            raise
        return self.work

    def commit(self) -> Path:
        """Put the finished work folder in place of the destination; returns it."""
        old = None
        if self.destination.exists():
            old = self.work.with_name(self.work.name.replace(".partial-", ".old-"))
            if old.exists():
                shutil.rmtree(old)
            os.replace(self.destination, old)
        os.replace(self.work, self.destination)
        self.committed = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.destination

    def __exit__(self, exc_type, exc, tb):
        try:
            if not self.committed and self.work.exists():
                shutil.rmtree(self.work, ignore_errors=True)
        finally:
            self.lock.unlink(missing_ok=True)
        return False
