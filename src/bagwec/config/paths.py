"""Where bagwec keeps its caches: the one rule for ``$BAGWEC_CACHE_DIR``.

``cache_dir(kind)`` is ``$BAGWEC_CACHE_DIR/<kind>`` if the variable is set and not empty,
else ``~/.cache/bagwec/<kind>``. The kinds are the BEM databases (``hydro``, by
`bagwec.hydro.bem`) and the compiled model libraries (``codegen``, by
`bagwec.timedomain.codegen`). The folder is not created here.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_KINDS", "CACHE_ENV", "cache_dir"]

#: Environment variable of the cache root.
CACHE_ENV = "BAGWEC_CACHE_DIR"
#: Subfolders of the cache root, one per kind of cached file.
CACHE_KINDS = ("hydro", "codegen")


def cache_dir(kind: str) -> Path:
    """Cache folder of one kind of file, ``$BAGWEC_CACHE_DIR/<kind>`` or ``~/.cache/bagwec/<kind>``.

    Parameters
    ----------
    kind : str
        One of `CACHE_KINDS`.
    """
    if kind not in CACHE_KINDS:
        raise ValueError(f"kind = {kind!r}: must be one of {', '.join(CACHE_KINDS)}")
    base = os.environ.get(CACHE_ENV) or str(Path.home() / ".cache" / "bagwec")
    return Path(base).expanduser() / kind
