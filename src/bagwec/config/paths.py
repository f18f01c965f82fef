"""Where bagwec keeps its caches, and the checks of every path it is told to write.

``cache_dir(kind)`` is ``$BAGWEC_CACHE_DIR/<kind>`` if the variable is set and not empty,
else ``~/.cache/bagwec/<kind>``. The kinds are the BEM databases (``hydro``, by
`bagwec.hydro.bem`), the compiled model libraries (``codegen``, by
`bagwec.timedomain.codegen`), capytaine's own cache (``capytaine``, its tabulated Green
function, see `prepare_capytaine_cache`) and the spectral-factor radiation fits
(``radiation``, by `bagwec.timedomain.spectral`). The folder is not created here.

Output paths are checked before any expensive work (a BEM solve, a C build, a long run), so
that a bad path fails in a second with a message naming the option and the path, not after
minutes with the result lost: `writable_file` for a file to write (``--out FILE.nc``,
``-o FILE.fmu``), `writable_dir` for a folder to write in (``bagwec run --out DIR``),
`writable_cache_dir` for a cache folder about to be written. They raise `PathError`, a
`ValueError` (bad input: exit status 2 in the CLI). Writability is probed by creating and
removing a temporary file, which also tells the truth for read-only mounts and for root.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["CACHE_KINDS", "CACHE_ENV", "CAPYTAINE_CACHE_ENV", "PathError", "cache_dir",
           "cache_root", "writable_file", "writable_dir", "writable_cache_dir",
           "prepare_capytaine_cache"]

#: Environment variable of the cache root.
CACHE_ENV = "BAGWEC_CACHE_DIR"
#: Subfolders of the cache root, one per kind of cached file.
CACHE_KINDS = ("hydro", "codegen", "capytaine", "radiation")
#: capytaine's own variable for its cache folder (capytaine/tools/cache_on_disk.py).
CAPYTAINE_CACHE_ENV = "CAPYTAINE_CACHE_DIR"


class PathError(ValueError):
    """A path bagwec was given (or derived) that cannot be read or written as needed."""


def cache_root() -> Path:
    """The cache root, ``$BAGWEC_CACHE_DIR`` or ``~/.cache/bagwec``."""
    base = os.environ.get(CACHE_ENV) or str(Path.home() / ".cache" / "bagwec")
    return Path(base).expanduser()


def cache_dir(kind: str) -> Path:
    """Cache folder of one kind of file, ``$BAGWEC_CACHE_DIR/<kind>`` or ``~/.cache/bagwec/<kind>``.

    Parameters
    ----------
    kind : str
        One of `CACHE_KINDS`.
    """
    if kind not in CACHE_KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(CACHE_KINDS)}")
    return cache_root() / kind


def _nearest_existing(path: Path) -> Path:
    """``path`` or its nearest ancestor that exists."""
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _write_problem(folder: Path) -> str | None:
    """Why no file can be created in the existing folder ``folder`` (None if one can)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".bagwec-probe-")
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    os.unlink(name)
    return None


def _folder_problem(folder: Path) -> str | None:
    """Why ``folder`` (existing or to be created) cannot receive files, else None."""
    base = _nearest_existing(folder)
    if not base.is_dir():
        return f"{base} is a file, not a folder"
    problem = _write_problem(base)
    if problem is not None:
        return f"cannot write in folder {base} ({problem})"
    return None


def writable_file(path, what: str) -> Path:
    """Check, before any work, that a file can be written at ``path``; returns it as a Path.

    Accepted: a path whose folder exists and is writable or can be created; an existing
    file there is overwritten (it must be a regular file, writable).

    Parameters
    ----------
    path : str or Path
        The file to write.
    what : str
        What it is, for the message, e.g. ``"--out"`` or ``"FMU file -o"``.

    Raises
    ------
    PathError
        Naming ``what``, the path, the problem and what would be accepted.
    """
    path = Path(path)
    accepted = "give a file path in a writable folder"
    if path.is_dir():
        raise PathError(f"{what} {path}: is a folder; give a file path (a new file name in "
                        "that folder, for example)")
    if path.exists():
        try:
            with open(path, "ab"):
                pass
        except OSError as exc:
            raise PathError(f"{what} {path}: the file cannot be overwritten ({exc.strerror}); "
                            f"{accepted}") from None
    problem = _folder_problem(path.parent)
    if problem is not None:
        raise PathError(f"{what} {path}: {problem}; {accepted}")
    return path


def writable_dir(path, what: str) -> Path:
    """Check, before any work, that files can be written in folder ``path`` (created later
    if missing); returns it as a Path.

    Raises
    ------
    PathError
        ``path`` is a file, or neither it nor its nearest existing parent is writable.
    """
    path = Path(path)
    accepted = "give a folder path (created if missing) in a writable place"
    if path.exists() and not path.is_dir():
        raise PathError(f"{what} {path}: is a file, not a folder; {accepted}")
    problem = _folder_problem(path)
    if problem is not None:
        raise PathError(f"{what} {path}: {problem}; {accepted}")
    return path


def writable_cache_dir(folder) -> Path:
    """Create a cache folder and check that it is writable, before the work it would keep.

    Raises
    ------
    PathError
        Naming the folder and ``$BAGWEC_CACHE_DIR`` (its value, or the default).
    """
    folder = Path(folder)
    problem = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        problem = f"{exc.strerror or type(exc).__name__}: {exc.filename or folder}"
    if problem is None:
        problem = _write_problem(folder)
    if problem is None:
        return folder
    env = os.environ.get(CACHE_ENV)
    now = f"it is {env}" if env else f"unset, so the default {cache_root()}"
    raise PathError(f"cache folder {folder} is not writable ({problem}); set {CACHE_ENV} to "
                    f"a writable folder ({now})")


def prepare_capytaine_cache() -> Path:
    """Point capytaine's cache at a writable folder; call it before capytaine is imported.

    ``import capytaine`` creates its cache folder (for the tabulated Green function of
    `capytaine.green_functions.delhommeau.Delhommeau`, whose default argument is evaluated at
    import): ``$CAPYTAINE_CACHE_DIR/<version>`` if that variable is set, else
    ``$XDG_CACHE_HOME/capytaine/<version>``, else ``~/.cache/capytaine/<version>``, so a
    read-only home folder made the import fail even with ``$BAGWEC_CACHE_DIR`` set. Unless
    the user set ``$CAPYTAINE_CACHE_DIR``, it is set here to ``cache_dir("capytaine")``, or,
    if that folder cannot be written, to a per-user folder under the system's temporary
    folder (the tabulation is only a cache: reading the shipped databases must not need a
    writable home). Returns the folder.
    """
    if os.environ.get(CAPYTAINE_CACHE_ENV):
        return Path(os.environ[CAPYTAINE_CACHE_ENV])
    folder = cache_dir("capytaine")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        usable = _write_problem(folder) is None
    except OSError:
        usable = False
    if not usable:
        user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
        folder = Path(tempfile.gettempdir()) / f"bagwec-capytaine-{user}"
    os.environ[CAPYTAINE_CACHE_ENV] = str(folder)
    return folder
