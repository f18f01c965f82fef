"""bagwec/__init__.py: the public API is discoverable (help, dir) and its example runs."""

from __future__ import annotations

import os
import pydoc
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import bagwec
from tests.conftest import SCENARIOS


def _listed_names() -> list[str]:
    """The names of the docstring's listing (indented lines after 'Public names')."""
    listing = bagwec.__doc__.split("Public names", 1)[1]
    return re.findall(r"^    (\w+) +\S", listing, flags=re.MULTILINE)


def test_every_public_name_resolves_and_is_in_dir():
    names = set(dir(bagwec))
    for name in bagwec.__all__:
        assert getattr(bagwec, name) is not None, name
        assert name in names, name
    assert len(set(bagwec.__all__)) == len(bagwec.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        bagwec.nope  # noqa: B018


def test_the_docstring_lists_each_public_name_once_with_a_line():
    listed = _listed_names()
    assert sorted(listed) == sorted(bagwec.__all__)
    assert len(listed) == len(set(listed))
    text = pydoc.plain(pydoc.render_doc(bagwec))  # what help(bagwec) prints
    for name in ("assemble", "simulate_case", "run_batch", "scenario_response", "Example"):
        assert name in text


@pytest.mark.integration
def test_the_docstring_example_runs_as_a_script(tmp_path):
    block = re.split(r"\nExample [^\n]*::\n", bagwec.__doc__)[1].split("\nPublic names")[0]
    script = tmp_path / "example.py"
    script.write_text(textwrap.dedent(block))
    (tmp_path / "scenarios").symlink_to(SCENARIOS)
    src = str(Path(bagwec.__file__).resolve().parents[1])  # the bagwec under test
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (src, os.environ.get("PYTHONPATH")) if p))
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    assert lines[0].endswith("m peak capture width")
    assert 0.2 < float(lines[0].split()[0]) < 0.5
    assert lines[-1].startswith("True [")
    assert (tmp_path / "runs" / "quick" / "report.md").exists()
