"""config.jsonsafe: one JSON conversion, non-finite floats -> null."""

from __future__ import annotations

import dataclasses
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from bagwec.config.jsonsafe import dumps, to_jsonable


@dataclasses.dataclass
class _Point:
    x: float
    where: Path


def test_non_finite_floats_become_null_everywhere():
    tree = {"nan": math.nan, "inf": math.inf, "ninf": -math.inf, "np": np.float64("nan"),
            "array": np.array([[1.0, np.nan], [np.inf, -2.5]]), "ok": 0.25,
            "list": (np.int64(3), np.float32(np.inf), True, None, "s")}
    out = to_jsonable(tree)
    assert out == {"nan": None, "inf": None, "ninf": None, "np": None,
                   "array": [[1.0, None], [None, -2.5]], "ok": 0.25,
                   "list": [3, None, True, None, "s"]}
    assert type(out["list"][0]) is int
    # strict JSON: the text parses back to the same tree
    assert json.loads(dumps(tree)) == out


def test_dataclasses_and_paths():
    assert to_jsonable([_Point(math.nan, Path("runs/a"))]) == [{"x": None, "where": "runs/a"}]


@pytest.mark.parametrize("obj, match", [
    ({"a": [1, 2j]}, r"\$\.a\[1\] = 2j: complex"),
    ({"a": {3: 1.0}}, r"\$\.a has key 3: keys must be strings"),
    ({"a": {1, 2}}, r"\$\.a = \{1, 2\}: type set not JSON"),
])
def test_what_json_cannot_hold_is_an_error_naming_its_place(obj, match):
    with pytest.raises(ValueError, match=match):
        to_jsonable(obj)


def test_the_cli_prints_with_the_same_policy():
    from bagwec.cli.common import print_json

    buf = io.StringIO()
    print_json({"power_W": np.array([1.5, np.nan])}, file=buf)
    assert json.loads(buf.getvalue()) == {"power_W": [1.5, None]}
