"""README.md: its command examples name real commands, options, files and API, and its
Python snippets run as scripts.

Cheap checks (unit tier): every ``bagwec COMMAND ...`` of the README's code is a
subcommand whose ``--help`` runs and lists each option the README gives it; every
``python FILE`` / ``pytest PATH`` names a file of the repository; every ``make TARGET`` is a
Makefile target; every ``bagwec.dotted.name`` resolves.

Snippets (slow tier, 25-35 s): each ```python block is written to a file and run as a script
(``python snippet.py``) in a scratch folder that links ``scenarios/``, so relative paths
work as from the repository root and its run folders land in the scratch folder. A block
that cannot run here is listed in `PARSE_ONLY` with the reason; it is compiled and the
bagwec names it imports must exist. Nothing is shortened by the test: the README's
snippets are cheap as written (the main one ~25 s: shortened runs, as its text says).
"""

from __future__ import annotations

import ast
import contextlib
import importlib
import io
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import bagwec
from tests.conftest import REPO, SCENARIOS

README = (REPO / "README.md").read_text()
CODE_BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)
#: Files the README asks the reader to write (the snippet saved as a script).
READER_FILES = {"example.py"}
#: Snippets that need what the test machine does not have, by a string in them.
PARSE_ONLY: dict = {}


def _blocks(language: str) -> list[str]:
    return [body for lang, body in CODE_BLOCK.findall(README) if lang == language]


def _code_texts() -> list[str]:
    """The sh blocks (continuation lines joined, comments cut) and every inline code span."""
    texts = []
    for body in _blocks("sh"):
        for line in body.replace("\\\n", " ").splitlines():
            texts.append(line.split("#", 1)[0])
    prose = CODE_BLOCK.sub("", README)
    texts += [span.replace("\n", " ") for span in re.findall(r"`([^`]+)`", prose)]
    return texts


def _bagwec_commands() -> dict[str, set[str]]:
    """{subcommand: options} of every ``bagwec SUB ...`` in the README's code."""
    found: dict[str, set[str]] = {}
    for text in _code_texts():
        for match in re.finditer(r"(?:^|[\s;&(])(?:\.venv/bin/)?bagwec ([a-z][a-z-]*)(.*)",
                                 text):
            sub, rest = match.group(1), match.group(2)
            rest = re.split(r"\s(?:&&|;|\|\|)\s|\bbagwec\b", rest)[0]
            options = set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*|-o)\b", rest))
            found.setdefault(sub, set()).update(options)
    return found


def _help(argv) -> str:
    from bagwec.cli.main import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 0, argv
    return out.getvalue()


def test_the_readme_says_how_to_get_bagwec_on_the_path():
    quick = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert ". .venv/bin/activate" in quick
    assert ".venv/bin/bagwec" in quick
    # before any other bagwec command of the README is shown
    first_use = README.index("bagwec run SCENARIO")
    assert README.index(". .venv/bin/activate") < first_use


def test_every_bagwec_command_of_the_readme_exists_with_its_options():
    commands = _bagwec_commands()
    assert {"run", "batch", "statics", "trajectory", "hydro", "rao", "fit", "simulate",
            "export-fmu"} <= set(commands)
    assert _help(["--help"]).startswith("usage: bagwec")
    for sub, options in sorted(commands.items()):
        text = _help([sub, "--help"])
        assert text.startswith(f"usage: bagwec {sub}"), sub
        for option in sorted(options - {"--help"}):
            assert re.search(rf"(?<![\w-]){re.escape(option)}\b", text), (sub, option)


def test_every_file_the_readme_runs_exists():
    paths = set()
    for text in _code_texts():
        paths |= set(re.findall(r"\b(?:python|pytest)(?:\s+-m\s+\w+)?\s+([\w./-]+\.py)", text))
        paths |= set(re.findall(r"\bpython\s+([\w./-]+\.py)", text))
    assert "scripts/validation_table.py" in paths
    missing = sorted(p for p in paths - READER_FILES if not (REPO / p).exists())
    assert missing == []


def test_every_make_target_of_the_readme_exists():
    makefile = (REPO / "Makefile").read_text()
    targets = set(re.findall(r"^([\w-]+):", makefile, flags=re.MULTILINE))
    used = {t for text in _code_texts() for t in re.findall(r"\bmake ([\w-]+)", text)}
    assert {"demo", "test", "lint"} <= used
    assert used <= targets, used - targets


def _resolve(dotted: str):
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ModuleNotFoundError:
            continue
        for attr in parts[k:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(dotted)


def test_every_bagwec_name_of_the_readme_resolves():
    names = set()
    for text in _code_texts():
        names |= set(re.findall(r"(?<![\w/.])(bagwec(?:\.[A-Za-z_]\w*)+)", text))
    assert {"bagwec.assemble", "bagwec.hydro.bem.cache_path"} <= names
    unresolved = []
    for name in sorted(names):
        try:
            _resolve(name)
        except (ImportError, AttributeError):
            unresolved.append(name)
    assert unresolved == []


def test_the_python_snippets_are_scripts():
    blocks = _blocks("python")
    assert len(blocks) >= 2
    for body in blocks:
        tree = ast.parse(body)
        spawns = re.search(r"\brun_batch\(|\bClient\(", body)
        if spawns:  # spawn re-imports the script in each worker: the work must be guarded
            guards = [node for node in tree.body if isinstance(node, ast.If)
                      and "__name__" in ast.unparse(node.test)]
            assert guards, body[:200]
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module.startswith("bagwec"):
                module = importlib.import_module(node.module)
                for alias in node.names:
                    assert hasattr(module, alias.name), (node.module, alias.name)


@pytest.mark.slow  # the main snippet: 25-35 s (assemble, simulate, a run and a batch)
@pytest.mark.parametrize("index", range(len(_blocks("python"))))
def test_python_snippet_runs_as_a_script(index, tmp_path):
    body = _blocks("python")[index]
    reason = next((why for key, why in PARSE_ONLY.items() if key in body), None)
    if reason is not None:
        pytest.skip(f"parse-only snippet ({reason}): compiled and its bagwec imports "
                    "checked by test_the_python_snippets_are_scripts")
    script = tmp_path / f"snippet_{index}.py"
    script.write_text(body)
    (tmp_path / "scenarios").symlink_to(SCENARIOS)
    src = str(Path(bagwec.__file__).resolve().parents[1])
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join(p for p in (src, os.environ.get("PYTHONPATH")) if p))
    done = subprocess.run([sys.executable, script.name], cwd=tmp_path, env=env, text=True,
                          capture_output=True, timeout=600)
    assert done.returncode == 0, f"{done.stdout[-2000:]}\n{done.stderr[-4000:]}"
    if "run_batch(" in body:
        assert "batch passed: [True, True]" in done.stdout
        assert (tmp_path / "runs" / "batch" / "summary.md").exists()
