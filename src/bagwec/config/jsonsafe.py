"""Object trees to plain JSON types, with one policy for non-finite numbers.

Used for everything bagwec writes as JSON (the CLI's ``--json`` output, run summaries).

NaN policy: every non-finite float (NaN, +inf, -inf; Python or numpy, alone or inside an
array) becomes ``None``, i.e. JSON ``null``, "no value". The output therefore always passes
``json.dumps(..., allow_nan=False)``: strict JSON, readable by any parser.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["to_jsonable", "dumps"]


def to_jsonable(obj, where: str = "$"):
    """Convert an object tree to plain JSON types; non-finite floats become None (null).

    numpy arrays become (nested) lists, numpy scalars Python scalars, dataclass instances
    dicts of their fields, paths strings.

    Parameters
    ----------
    obj : object
        dict (string keys), list, tuple, ndarray, numpy scalar, dataclass instance, Path,
        str, int, float, bool or None.
    where : str
        Place of ``obj`` in the tree, for the error message (``$`` is the root).

    Raises
    ------
    ValueError
        For a complex number, a non-string dict key or a type JSON cannot hold, naming its
        place in the tree.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist(), where)
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item(), where)
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, complex):
        raise ValueError(f"to_jsonable: {where} = {obj}: complex; split into real and imag")
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name), f"{where}.{f.name}")
                for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        out = {}
        for key, value in obj.items():
            if not isinstance(key, str):
                raise ValueError(f"to_jsonable: {where} has key {key!r}: keys must be strings")
            out[key] = to_jsonable(value, f"{where}.{key}")
        return out
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(value, f"{where}[{i}]") for i, value in enumerate(obj)]
    raise ValueError(f"to_jsonable: {where} = {obj!r}: type {type(obj).__name__} not JSON")


def dumps(obj, indent: int | None = 2) -> str:
    """Strict JSON text of ``to_jsonable(obj)`` (non-finite floats as null)."""
    return json.dumps(to_jsonable(obj), indent=indent, allow_nan=False)
