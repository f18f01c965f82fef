"""FMUs with linux64 and win64 binaries (``--platforms linux64,win64``), the sources that
rebuild them elsewhere, and the win64 DLL run under wine.

The win64 DLL is cross-compiled with Debian's mingw-w64 (``make platform-deps`` installs
gcc-mingw-w64-x86-64 and wine64). tests/fmu/harness/fmi2_harness.c, a small FMI 2.0 master
(dlopen / LoadLibrary; Co-Simulation, and Model Exchange with a fixed-step explicit Euler,
the arithmetic of fmpy's "Euler" solver), is built natively and with mingw-w64; its runs of
the linux64 .so, of the win64 .dll under wine and fmpy's runs agree to 1e-9 of each output's
range.
"""

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import scenario_path

HARNESS = Path(__file__).resolve().parent / "harness" / "fmi2_harness.c"
MINGW = "x86_64-w64-mingw32-gcc"
#: regular wave of the comparisons (value references: bagwec.fmu.description.VR)
START = {"wave_amplitude": 0.01, "wave_period": 1.5, "ramp_time": 0.5}
OUTPUTS = ["eta", "z_float", "z_bottom", "p1", "p2", "tension", "pto_power"]
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"]


def _wine():
    for name in ("wine", "wine64"):
        if shutil.which(name):
            return shutil.which(name)
    return "/usr/lib/wine/wine64" if os.path.exists("/usr/lib/wine/wine64") else None


def _need_mingw():
    if shutil.which(MINGW) is None:
        pytest.fail(f"{MINGW} not on the PATH: run `make platform-deps` (Debian package "
                    "gcc-mingw-w64-x86-64)")


def test_missing_cross_compiler_is_named(monkeypatch, tmp_path, capsys):
    """No mingw-w64: a clear error naming the compiler and the Debian package, before any
    code generation."""
    import bagwec.fmu.export as ex

    real = shutil.which
    monkeypatch.setattr(ex.shutil, "which", lambda n: None if n == MINGW else real(n))
    with pytest.raises(RuntimeError, match=f"{MINGW}.*gcc-mingw-w64-x86-64"):
        ex.platform_compiler("win64")
    with pytest.raises(ValueError, match="win32"):
        ex.platform_compiler("win32")
    from bagwec.cli.main import main

    status = main(["export-fmu", str(scenario_path("M")), "-o", str(tmp_path / "never.fmu"),
                   "--hydro", "strip", "--platforms", "linux64,win64"])
    err = capsys.readouterr().err
    assert status == 1 and err.startswith("bagwec: error:") and "gcc-mingw-w64-x86-64" in err
    assert "Traceback" not in err and not (tmp_path / "never.fmu").exists()


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """{2: path, 3: path}: case M (strip hydrodynamics) with linux64 and win64 binaries,
    built by the command line."""
    pytest.importorskip("fmpy")
    _need_mingw()
    from bagwec.cli.main import main

    folder = tmp_path_factory.mktemp("platforms")
    out = {}
    for v in (2, 3):
        out[v] = folder / f"case_M_fmi{v}.fmu"
        assert main(["export-fmu", str(scenario_path("M")), "-o", str(out[v]), "--hydro",
                     "strip", "--fmi", str(v), "--platforms", "linux64,win64",
                     "--optimisation=-O1"]) == 0
    return out


@pytest.mark.slow
def test_fmu_carries_both_binaries_and_complete_sources(fmus):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    expected = {2: ("linux64/bagwec_M.so", "win64/bagwec_M.dll"),
                3: ("x86_64-linux/bagwec_M.so", "x86_64-windows/bagwec_M.dll")}
    for v, path in fmus.items():
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            dll = zf.read(f"binaries/{expected[v][1]}")
        assert {f"binaries/{b}" for b in expected[v]} <= names, sorted(names)
        assert dll[:2] == b"MZ"  # a PE image
        assert b"fmi%dDoStep" % v in dll
        assert validate_fmu(str(path)) == []
        md = read_model_description(str(path))
        sources = {n[len("sources/"):] for n in names if n.startswith("sources/")}
        # FMI 2.0 <SourceFiles> of ME and CS, FMI 3.0 buildDescription.xml (fmpy reads both
        # as build configurations)
        listed = [set(c.sourceFileSets[0].sourceFiles) for c in md.buildConfigurations]
        assert listed and all(s == listed[0] for s in listed)
        assert {n for n in sources if n.endswith(".c")} == listed[0]
        # every header the sources include is there (besides the importer's FMI headers)
        with zipfile.ZipFile(path) as zf:
            for name in sources:
                text = zf.read(f"sources/{name}").decode()
                for inc in re.findall(r'#include "([^"]+)"', text):
                    assert inc in sources or inc.startswith("fmi"), (name, inc)


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_sources_rebuild_with_fmpy_compile(fmus, version, tmp_path):
    """The FMU without its binaries: `python -m fmpy compile` (CMake, the FMI 2.0
    <SourceFiles> / FMI 3.0 buildDescription.xml) builds it, and it runs as the shipped one."""
    from fmpy import simulate_fmu

    if shutil.which("cmake") is None:
        pytest.skip("fmpy compile needs cmake")
    source_only = tmp_path / "source_only.fmu"
    with zipfile.ZipFile(fmus[version]) as zin, zipfile.ZipFile(source_only, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
    subprocess.run([sys.executable, "-m", "fmpy", "compile", str(source_only)], check=True,
                   capture_output=True)
    with zipfile.ZipFile(source_only) as zf:
        assert any(n.startswith("binaries/") and n.endswith(".so") for n in zf.namelist())
    runs = [simulate_fmu(str(p), stop_time=5.0, output_interval=0.05, start_values=START,
                         output=OUTPUTS) for p in (fmus[version], source_only)]
    for name in OUTPUTS:
        ref = runs[0][name]
        assert np.max(np.abs(runs[1][name] - ref)) <= 1e-12 * np.ptp(ref), name


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    """The harness built with gcc and with mingw-w64, both warning-free."""
    from bagwec.fmu.export import fmi_header_dir

    _need_mingw()
    folder = tmp_path_factory.mktemp("harness")
    out = {"linux64": folder / "fmi2_harness", "win64": folder / "fmi2_harness.exe"}
    for cc, exe, libs in (("gcc", out["linux64"], ["-ldl"]), (MINGW, out["win64"], [])):
        proc = subprocess.run([cc, *WARN, f"-I{fmi_header_dir()}", str(HARNESS), "-o", str(exe),
                               *libs], capture_output=True, text=True)
        assert proc.returncode == 0 and not proc.stderr.strip(), proc.stderr
    return out


def _harness_run(cmd, vr_of, mode, stop, dt, nx, env=None):
    args = [mode, str(stop), repr(dt), str(nx), ",".join(str(vr_of[n]) for n in OUTPUTS)]
    args += [f"{vr_of[k]}={v!r}" for k, v in START.items()]
    proc = subprocess.run([*cmd, *args], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = [line.strip() for line in proc.stdout.splitlines() if line.strip()]
    data = np.array([[float(v) for v in r.split(",")] for r in rows[1:]])
    return {"time": data[:, 0], **{n: data[:, 1 + i] for i, n in enumerate(OUTPUTS)}}


def _agree(got, ref, what, rel=1e-9):
    assert got["time"].size == ref["time"].size, what
    assert np.max(np.abs(got["time"] - ref["time"])) < 1e-12, what
    worst = 0.0
    for name in OUTPUTS:
        dev = np.max(np.abs(got[name] - ref[name])) / np.ptp(ref[name])
        worst = max(worst, dev)
        assert dev <= rel, f"{what}: {name} deviates by {dev:.2e} of its range"
    return worst


@pytest.mark.slow
def test_win64_under_wine_equals_linux64_and_fmpy(fmus, harness, tmp_path):
    """FMI 2.0, 10 s of Co-Simulation (0.05 s) and 0.5 s of Model Exchange (explicit Euler,
    5e-5 s): harness on linux64 = fmpy, harness on win64 under wine = linux64, to 1e-9 of
    each output's range (measured: see the test output with -s)."""
    from fmpy import extract, read_model_description, simulate_fmu

    wine = _wine()
    if wine is None:
        pytest.skip("wine (Debian package wine64) is not installed: make platform-deps")
    env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=str(tmp_path.parent / "wineprefix"))
    probe = subprocess.run([wine, str(harness["win64"])], capture_output=True, text=True,
                           env=env, timeout=600)
    if probe.returncode != 2 or "usage" not in probe.stderr:
        pytest.skip(f"wine cannot run a win64 program in this sandbox: {probe.stderr[-500:]}")
    md = read_model_description(str(fmus[2]))
    vr_of = {v.name: v.valueReference for v in md.modelVariables}
    nx = sum(1 for v in md.modelVariables if v.derivative is not None)
    unzipped = Path(extract(str(fmus[2]), unzipdir=str(tmp_path / "fmu")))
    so = unzipped / "binaries" / "linux64" / "bagwec_M.so"
    dll = "Z:" + str(unzipped / "binaries" / "win64" / "bagwec_M.dll").replace("/", "\\")
    report = []
    for mode, stop, dt in (("cs", 10.0, 0.05), ("me", 0.5, 5e-5)):
        lin = _harness_run([str(harness["linux64"]), str(so), md.guid], vr_of, mode, stop, dt,
                           nx)
        win = _harness_run([wine, str(harness["win64"]), dll, md.guid], vr_of, mode, stop, dt,
                           nx, env=env)
        kw = ({"fmi_type": "CoSimulation", "output_interval": dt} if mode == "cs" else
              {"fmi_type": "ModelExchange", "solver": "Euler", "step_size": dt,
               "output_interval": dt})
        ref = simulate_fmu(str(fmus[2]), stop_time=stop, start_values=START, output=OUTPUTS,
                           **kw)
        ref = {"time": ref["time"], **{n: ref[n] for n in OUTPUTS}}
        report.append(f"{mode}: linux64 harness vs fmpy {_agree(lin, ref, mode + ' fmpy'):.1e}, "
                      f"win64 (wine) vs linux64 {_agree(win, lin, mode + ' wine'):.1e}")
    print("; ".join(report))
