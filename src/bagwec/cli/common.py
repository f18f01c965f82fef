"""Helpers shared by the CLI subcommands: scenario argument, JSON output."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["add_scenario_argument", "to_jsonable", "print_json"]


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    """Add the positional ``scenario`` argument (a case TOML file) to a subcommand parser."""
    parser.add_argument("scenario", type=Path, metavar="SCENARIO",
                        help="case file, e.g. scenarios/case_M.toml")


def to_jsonable(obj, where: str = "$"):
    """Convert an object tree to plain JSON types.

    numpy arrays become (nested) lists, numpy scalars Python scalars, dataclasses dicts,
    paths strings. NaN and infinities are rejected.

    Parameters
    ----------
    obj : object
        dict (string keys), list, tuple, ndarray, numpy scalar, dataclass, Path, str, int,
        float, bool or None.
    where : str
        Path of ``obj`` in the tree, for the error message.

    Raises
    ------
    ValueError
        For a non-finite number or a type JSON cannot hold, naming its place in the tree.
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
        if not math.isfinite(obj):
            raise ValueError(f"print_json: {where} = {obj}: must be finite (NaN/inf not allowed)")
        return obj
    if isinstance(obj, complex):
        raise ValueError(f"print_json: {where} = {obj}: complex; split into real and imag")
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name), f"{where}.{f.name}")
                for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        out = {}
        for key, value in obj.items():
            if not isinstance(key, str):
                raise ValueError(f"print_json: {where} has key {key!r}: keys must be strings")
            out[key] = to_jsonable(value, f"{where}.{key}")
        return out
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(value, f"{where}[{i}]") for i, value in enumerate(obj)]
    raise ValueError(f"print_json: {where} = {obj!r}: type {type(obj).__name__} not JSON")


def print_json(obj, file=None) -> None:
    """Print an object as indented JSON (see `to_jsonable` for what is accepted)."""
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False)
    print(text, file=sys.stdout if file is None else file)
