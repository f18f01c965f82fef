"""The wheel carries what the library needs at run time: built, installed in a fresh virtual
environment, ``bagwec run`` on a copy of the default scenario in another folder finds the
shipped reference database (no BEM) and the FMU's C sources."""

import json
import shutil
import subprocess
import sys
import venv

import pytest

from tests.conftest import REPO


@pytest.mark.slow
def test_installed_wheel_runs_the_default_scenario_without_bem(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q", "-w",
                    str(wheels)], check=True, capture_output=True)
    wheel = next(wheels.glob("bagwec-*.whl"))
    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", str(wheel)], check=True,
                   capture_output=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for name in ("default.toml", "device.toml"):
        shutil.copy(REPO / "scenarios" / name, elsewhere / name)
    cache = tmp_path / "cache"  # empty: a database can only come from the package
    proc = subprocess.run([str(env_dir / "bin" / "bagwec"), "run", "default.toml", "--short",
                           "--out", "run", "--json", "--quiet"], cwd=elsewhere,
                          capture_output=True, text=True, timeout=1200,
                          env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path),
                               "BAGWEC_CACHE_DIR": str(cache)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads(proc.stdout)
    assert summary["database"].startswith("reference database hydro_M.nc"), summary["database"]
    assert not list((cache / "hydro").glob("*.nc")) if (cache / "hydro").exists() else True
    module = subprocess.run([str(python), "-c", "import bagwec; print(bagwec.__file__)"],
                            capture_output=True, text=True, check=True).stdout.strip()
    assert module.startswith(str(env_dir))  # the installed wheel ran, not the checkout
    assert (elsewhere / "run" / "bagwec_M.fmu").is_file()
    assert all(s["fmu_status"] == "ok" for s in summary["seas"])
