"""scripts/check_architecture.py: the layer contract checker, on synthetic packages and on
the real one."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "check_architecture.py"


@pytest.fixture(scope="module")
def checker():
    spec = importlib.util.spec_from_file_location("check_architecture", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look the module up while defining
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


def make_package(root: Path, files: dict[str, str]) -> Path:
    """A package ``bagwec`` under ``root`` with the given modules (and every __init__)."""
    pkg = root / "bagwec"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""API."""\n__version__ = "0"\n')
    for name, text in files.items():
        path = pkg / name
        for parent in reversed(path.relative_to(pkg).parents[:-1]):
            init = pkg / parent / "__init__.py"
            init.parent.mkdir(parents=True, exist_ok=True)
            if not init.exists():
                init.write_text("")
        path.write_text(textwrap.dedent(text))
    return pkg


def messages(violations):
    return [(v.path.name, v.line, v.message) for v in violations]


CLEAN = {
    "config/device.py": "WATER = 1000.0\n\ndef _helper():\n    return WATER\n",
    "statics/chain.py": """\
        from bagwec import __version__
        from bagwec.config.device import WATER
        from bagwec.config import device

        def solve():
            from bagwec.config.device import WATER as W
            return W + device.WATER
        """,
    "hydro/bem.py": "import bagwec.statics.chain\nfrom bagwec.statics import chain as ch\n",
}


def test_a_package_that_keeps_the_contract_passes(checker, tmp_path):
    pkg = make_package(tmp_path, CLEAN)
    assert checker.check(pkg, allowed={}) == []


def test_upward_imports_at_module_level_and_in_functions_are_caught(checker, tmp_path):
    pkg = make_package(tmp_path, {
        **CLEAN,
        "config/device.py": "from bagwec.hydro.bem import ch\n",
        "statics/chain.py": "def solve():\n    from bagwec.hydro import bem\n    return bem\n",
    })
    found = messages(checker.check(pkg, allowed={}))
    assert ("device.py", 1, "upward import: bagwec.config.device (config) imports "
                            "bagwec.hydro.bem (hydro)") in found
    assert ("chain.py", 2, "upward import: bagwec.statics.chain (statics) imports "
                           "bagwec.hydro.bem (hydro)") in found


def test_a_cycle_through_a_function_level_import_is_caught(checker, tmp_path):
    pkg = make_package(tmp_path, {
        **CLEAN,
        "statics/trajectory.py": "from bagwec.statics.chain import solve\n",
        "statics/chain.py": """\
            def solve():
                from bagwec.statics.trajectory import solve as s
                return s
            """,
    })
    found = messages(checker.check(pkg, allowed={}))
    cycle = ("import cycle: bagwec.statics.chain -> bagwec.statics.trajectory "
             "-> bagwec.statics.chain")
    assert found == [("chain.py", 2, cycle), ("trajectory.py", 1, cycle)]


def test_taking_another_modules_private_names_is_caught(checker, tmp_path):
    pkg = make_package(tmp_path, {
        **CLEAN,
        "statics/chain.py": """\
            from bagwec.config.device import WATER, _helper
            from bagwec.config import device as dev

            def solve():
                return dev._helper() + _helper() + WATER
            """,
        "statics/own.py": "def _mine():\n    return 1\n\nVALUE = _mine()\n",
    })
    found = messages(checker.check(pkg, allowed={}))
    private = "bagwec.statics.chain uses the private name bagwec.config.device._helper"
    assert found == [("chain.py", 1, private), ("chain.py", 5, private)]


def test_relative_imports_unlayered_modules_and_the_api_are_caught(checker, tmp_path):
    pkg = make_package(tmp_path, {
        **CLEAN,
        "statics/chain.py": "from . import trajectory\nfrom bagwec import solve\n",
        "statics/trajectory.py": "",
        "extras/tool.py": "",
    })
    found = messages(checker.check(pkg, allowed={}))
    assert [f[:2] for f in found] == [("__init__.py", 1), ("tool.py", 1), ("chain.py", 1),
                                      ("chain.py", 2)]
    assert found[0][2].startswith("module bagwec.extras is in no layer")
    assert found[1][2].startswith("module bagwec.extras.tool is in no layer")
    assert found[2][2].startswith("relative import")
    assert "`from bagwec import solve`" in found[3][2] and "public API" in found[3][2]


def test_the_allow_list_exempts_one_import_and_reports_a_stale_entry(checker, tmp_path):
    pkg = make_package(tmp_path, {
        **CLEAN,
        "config/device.py": "def f():\n    from bagwec.plotting import save\n    return save._x\n",
        "plotting/save.py": "_x = 1\n",
    })
    allowed = {("bagwec.config.device", "bagwec.plotting.save"): "temporary",
               ("bagwec.config.device", "bagwec.plotting.save._x"): "temporary",
               ("bagwec.hydro.bem", "bagwec.cli.main"): "gone"}
    found = messages(checker.check(pkg, allowed=allowed))
    assert len(found) == 1
    assert found[0][0] == SCRIPT.name
    assert "stale allow-list entry ('bagwec.hydro.bem', 'bagwec.cli.main')" in found[0][2]


def test_main_prints_file_line_message_and_exits_1(checker, tmp_path, capsys):
    pkg = make_package(tmp_path, {**CLEAN, "config/device.py": "import bagwec.cli.main\n",
                                  "cli/main.py": ""})
    # the real allow-list is stale for this package: its entries are reported too
    assert checker.main([str(pkg)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert any(line.endswith("config/device.py:1: upward import: bagwec.config.device "
                             "(config) imports bagwec.cli.main (cli)") for line in lines)
    assert checker.main([str(tmp_path / "missing")]) == 2


def test_the_real_package_keeps_the_contract():
    result = subprocess.run([sys.executable, str(SCRIPT)], cwd=ROOT, capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout == ""
