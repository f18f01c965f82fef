"""Every user-facing failure of the ``bagwec`` CLI: one line ``bagwec: error: ...``, a status.

One table of rows (command line built from files in ``tmp_path``, expected exit status,
fragments that must appear on stderr), run in-process through `bagwec.cli.main.main`; no
traceback may appear. The statuses are those of ``bagwec --help``: 0 success, 1 a failed
check or stage, 2 bad input, 130 interrupted, 141 stdout closed early (broken pipe). A few
rows run a real ``python -m bagwec.cli.main`` process: the broken pipe, Ctrl-C, the
exit status of the process and a read-only home folder.

Rows that would compute (a BEM solve, an FMU or C build) before the fix are the ones whose
error now comes before that work: none of them is slow any more.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from bagwec.cli.main import main
from tests.conftest import REPO, SCENARIOS

CASE_M = (SCENARIOS / "case_M.toml").read_text()


# --- files of the rows ------------------------------------------------------------------

def write_case(folder: Path, name: str = "case.toml", *, replace: dict | None = None,
               extra: str = "", device: bool = True) -> Path:
    """Case M with some lines replaced and sections appended, next to a copy of device.toml."""
    folder.mkdir(parents=True, exist_ok=True)
    if device:
        shutil.copy(SCENARIOS / "device.toml", folder / "device.toml")
    lines = []
    for line in CASE_M.splitlines():
        key = line.split("=")[0].strip()
        lines.append(f"{key} = {replace[key]}" if replace and key in replace else line)
    path = folder / name
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


def raw_file(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def device_folder(tmp: Path) -> Path:
    """A case whose ``device = "devices"`` names a folder."""
    case = write_case(tmp, replace={"device": '"devices"'}, device=False)
    (tmp / "devices").mkdir()
    return case


def _probe_writable(folder: Path) -> bool:
    try:
        fd, name = tempfile.mkstemp(dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.unlink(name)
    return True


@pytest.fixture
def readonly_dir(tmp_path):
    """A folder nobody can create files in: mode 0555, or immutable for root (chattr +i)."""
    folder = tmp_path / "readonly"
    folder.mkdir()
    (folder / ".keep").write_text("")
    folder.chmod(0o555)
    immutable = False
    if _probe_writable(folder):  # root ignores the mode
        immutable = subprocess.run(["chattr", "+i", str(folder)],
                                   capture_output=True).returncode == 0
    if _probe_writable(folder):
        folder.chmod(0o755)
        pytest.skip("cannot make a read-only folder here (root without chattr)")
    yield folder
    if immutable:
        subprocess.run(["chattr", "-i", str(folder)], check=True)
    folder.chmod(0o755)


# --- the table --------------------------------------------------------------------------

@dataclass(frozen=True)
class Row:
    """argv(tmp_path, readonly_dir) -> command line; status; fragments that stderr must hold
    (``{tmp}`` and ``{ro}`` stand for the two folders)."""

    argv: object
    status: int
    fragments: tuple
    env: dict = field(default_factory=dict)  # name -> value, or a callable(tmp, ro)
    builds: bool = False  # the error needs the nonlinear model (its compiled code)


def _eye_npy(tmp):  # a transform file (its content is not read before the error)
    import numpy as np

    path = tmp / "eye.npy"
    np.save(path, np.eye(2))
    return path


def _strip(tmp):  # cheap hydrodynamics for the time-domain rows (no BEM, no fit)
    return [str(write_case(tmp)), "--hydro", "strip", "--quiet"]


def _matrix(tmp):  # a one-cell power matrix of case M
    return ["power-matrix", str(write_case(tmp)), "--hm0", "0.01", "--te", "1.0",
            "--duration", "10", "--out", str(tmp / "m"), "--quiet"]


ROWS = {
    # --- the scenario file itself
    "scenario is a folder": Row(
        lambda tmp, ro: ["statics", str(tmp)], 2,
        ("is a folder, not a scenario file", "{tmp}")),
    "device file is a folder": Row(
        lambda tmp, ro: ["statics", str(device_folder(tmp))], 2,
        ("device = 'devices'", "is a folder, not a device file")),
    "scenario is not UTF-8": Row(
        lambda tmp, ro: ["statics", str(raw_file(
            tmp / "latin.toml", b'device = "device.toml"\n[case]\nname = "\xe9"\n'))], 2,
        ("latin.toml", "not UTF-8 text", "byte 38")),
    "scenario is empty": Row(
        lambda tmp, ro: ["statics", str(raw_file(tmp / "empty.toml", b""))], 2,
        ("empty.toml: the file is empty", "[case]")),
    "scenario without [case]": Row(
        lambda tmp, ro: ["statics", str(raw_file(tmp / "nocase.toml",
                                                 b"[water]\ndepth_m = 3.0\n"))], 2,
        ("nocase.toml: no [case] section",)),
    "device file missing": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp / "copy", device=False))], 2,
        ("device = 'device.toml': {tmp}/copy/device.toml: no such file",
         "relative to the folder of the scenario file")),
    # --- values the statics cannot take
    "bag volume beyond the trajectory": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, replace={"bag_volume_L": "40.0"}))], 2,
        ("case.bag_volume_L = 40", "36.1", "largest bag volume of this device")),
    "bag volume below the trajectory": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, replace={"bag_volume_L": "0.005"}))], 2,
        ("case.bag_volume_L = 0.005", "36.1", "0 (deflated)")),
    "float mass 1e300": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, extra="[float]\nmass_kg = 1e300\n"))],
        2, ("float.mass_kg + cylinder.mass_kg = 1e+300 kg", "must be in 16", "336.8 kg")),
    "cylinder mass 1e300": Row(
        lambda tmp, ro: ["rao", str(write_case(tmp, extra="[cylinder]\nmass_kg = 1e300\n"))],
        2, ("float.mass_kg + cylinder.mass_kg = 1e+300 kg", "cylinder.mass_kg")),
    "water depth 1e300": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, extra="[water]\ndepth_m = 1e300\n"))],
        2, ("water.depth_m = 1e+300", "<= 1000")),
    "case name of 300 characters": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, replace={"name": '"' + "x" * 300 + '"'}))],
        2, ("case.name = 'xxxx", "64 characters")),
    "case name with a slash": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, replace={"name": '"a/b"'}))],
        2, ("case.name = 'a/b'", "letters, digits")),
    # --- the [scale] section (bagwec.config.scaling), refused where the file is loaded
    "scale factor below 1": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, extra="[scale]\nfactor = 0.5\n"))],
        2, ("scale.factor = 0.5", "[1, 200]")),
    "scale factor nan": Row(
        lambda tmp, ro: ["rao", str(write_case(tmp, extra="[scale]\nfactor = nan\n"))],
        2, ("scale.factor = nan", "finite number in [1, 200]")),
    "scale factor inf": Row(
        lambda tmp, ro: ["simulate", str(write_case(tmp, extra="[scale]\nfactor = inf\n"))],
        2, ("scale.factor = inf", "finite number in [1, 200]")),
    "scale water unknown": Row(
        lambda tmp, ro: ["statics", str(write_case(
            tmp, extra='[scale]\nfactor = 20.0\nwater = "salt"\n'))],
        2, ("scale.water = 'salt'", '"sea" (1025 kg/m3)', '"fresh" (1000 kg/m3)')),
    "scale unknown key": Row(
        lambda tmp, ro: ["export-fmu", str(write_case(
            tmp, extra="[scale]\nfactor = 20.0\nlength = 2.0\n")), "--out",
                         str(tmp / "m.fmu")],
        2, ("[scale]: unknown key 'length'", "allowed: factor, water, air_volumes")),
    "scale air_volumes unknown": Row(
        lambda tmp, ro: ["statics", str(write_case(
            tmp, extra='[scale]\nfactor = 20.0\nair_volumes = "square"\n'))],
        2, ("scale.air_volumes = 'square'", '"eq6", "cube"')),
    "scale without factor": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, extra='[scale]\nwater = "sea"\n'))],
        2, ("[scale] is missing required key 'factor'", "[1, 200]")),
    "scale p_prototype_m negative": Row(
        lambda tmp, ro: ["statics", str(write_case(
            tmp, extra="[scale]\nfactor = 20.0\np_prototype_m = -3.0\n"))],
        2, ("scale.p_prototype_m = -3.0", "> 0 [m of prototype water]")),
    "bagwec scale --factor nan": Row(
        lambda tmp, ro: ["scale", str(write_case(tmp)), "--factor", "nan", "--out",
                         str(tmp / "p.toml")],
        2, ("scale.factor = nan", "finite number in [1, 200]")),
    "bagwec scale of a scaled scenario": Row(
        lambda tmp, ro: ["scale", str(write_case(tmp, extra="[scale]\nfactor = 20.0\n")),
                         "--factor", "2", "--out", str(tmp / "p.toml")],
        2, ("has a [scale] section", "model-scale scenario")),
    # --- simulate's numbers (the strip hydrodynamics: nothing is built before the check)
    "simulate --rtol -1": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--rtol", "-1"], 2,
        ("--rtol = -1", "[1e-12, 0.01]")),
    "simulate --atol 0": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--atol", "0"], 2,
        ("--atol = 0", "[1e-14, 0.01]")),
    "simulate --dt 1e-9": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--dt", "1e-9"], 2,
        ("--dt = 1e-09", "[0.001, 0.5]")),
    "simulate --duration 1e12": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--duration", "1e12"], 2,
        ("--duration = 1e+12", "1e+06")),
    "simulate --duration / --dt too many samples": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--duration", "1e5", "--dt", "0.001"], 2,
        ("--duration / --dt = 1e+08 output samples", "<= 2e+06")),
    "simulate --wave jonswap --tp 0": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--wave", "jonswap", "--tp", "0"], 2,
        ("--tp = 0.0", "[0.5, 30]")),
    # --- output paths, checked before any expensive work
    "simulate --out a folder": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--duration", "1", "--out", str(tmp)], 2,
        ("--out", "{tmp}", "is a folder", "give a file")),
    "simulate --out in a read-only folder": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--duration", "1", "--out",
                         str(ro / "x.nc")], 2,
        ("--out", "{ro}", "cannot write in folder")),
    "run --out an existing file": Row(
        lambda tmp, ro: ["run", str(write_case(tmp)), "--no-fmu", "--short", "--quiet",
                         "--out", str(write_case(tmp, "afile.toml"))], 2,
        ("--out", "afile.toml", "is a file, not a folder")),
    "run --out in a read-only folder": Row(
        lambda tmp, ro: ["run", str(write_case(tmp)), "--no-fmu", "--short", "--quiet",
                         "--out", str(ro / "run")], 2,
        ("--out", "{ro}", "cannot write in folder")),
    "export-fmu -o a folder": Row(
        lambda tmp, ro: ["export-fmu", str(write_case(tmp)), "--hydro", "synthetic", "-o",
                         str(tmp)], 2,
        ("-o", "{tmp}", "is a folder")),
    "export-fmu -o in a read-only folder": Row(
        lambda tmp, ro: ["export-fmu", str(write_case(tmp)), "--hydro", "synthetic", "-o",
                         str(ro / "x.fmu")], 2,
        ("-o", "{ro}", "cannot write in folder")),
    "hydro --out in a read-only folder": Row(
        lambda tmp, ro: ["hydro", str(write_case(tmp, replace={"bag_volume_L": "11.0"})),
                         "--out", str(ro / "x.nc")], 2,
        ("--out", "{ro}", "cannot write in folder")),
    "rao --plot a folder": Row(
        lambda tmp, ro: ["rao", str(write_case(tmp)), "--periods", "1:2:3", "--plot",
                         str(tmp)], 2,
        ("--plot", "{tmp}", "is an existing folder")),
    "fit --plot in a read-only folder": Row(
        lambda tmp, ro: ["fit", str(write_case(tmp, replace={"bag_volume_L": "11.0"})),
                         "--plot", str(ro / "fit.png")], 2,
        ("--plot", "{ro}", "cannot write in folder")),
    "fit --max-response-error 0": Row(
        lambda tmp, ro: ["fit", str(write_case(tmp)), "--max-response-error", "0"], 2,
        ("--max-response-error", "0.0", "must be in (0, 1)")),
    "fit --method spectral-factor with --transform": Row(
        lambda tmp, ro: ["fit", str(write_case(tmp)), "--method", "spectral-factor",
                         "--transform", str(_eye_npy(tmp))], 2,
        ("spectral-factor", "response rows", "not with a transform")),
    "read-only BEM cache": Row(
        lambda tmp, ro: ["hydro", str(write_case(tmp, replace={"bag_volume_L": "11.0"}))], 2,
        ("cache folder", "BAGWEC_CACHE_DIR", "not writable"),
        env={"BAGWEC_CACHE_DIR": lambda tmp, ro: str(ro)}),
    "read-only codegen cache": Row(
        lambda tmp, ro: ["simulate", *_strip(tmp), "--duration", "1", "--compiled"], 2,
        ("cache folder", "codegen", "BAGWEC_CACHE_DIR", "not writable"),
        env={"BAGWEC_CACHE_DIR": lambda tmp, ro: str(ro)}, builds=True),
    # --- failed stages: status 1, the stage named
    "cylinder on the seabed (statics fail)": Row(
        lambda tmp, ro: ["statics", str(write_case(tmp, extra="[water]\ndepth_m = 1.12\n"))],
        1, ("stage 'statics' failed", "the cylinder reaches the seabed",
            "--debug for the traceback")),
    # --- power-matrix: the scatter diagram, the grid, the executor (before any run)
    "power-matrix scatter sums to 0.9": Row(
        lambda tmp, ro: [*_matrix(tmp), "--scatter", str(raw_file(
            tmp / "site.csv", b"hm0_m,te_s,probability\n0.01,1.0,0.5\n0.02,1.0,0.4\n"))], 2,
        ("--scatter", "site.csv", "the probabilities sum to 0.9", "1 within 1e-3")),
    "power-matrix scatter with a negative cell": Row(
        lambda tmp, ro: [*_matrix(tmp), "--scatter", str(raw_file(
            tmp / "site.csv", b"hm0_m,te_s,probability\n0.01,1.0,1.5\n0.02,1.0,-0.5\n"))], 2,
        ("site.csv", "line 3: probability = -0.5 is negative")),
    "power-matrix scatter with an empty cell": Row(
        lambda tmp, ro: [*_matrix(tmp), "--scatter", str(raw_file(
            tmp / "site.csv", b"hm0_m,te_s,probability\n0.01,,1.0\n"))], 2,
        ("site.csv", "line 2: empty cell in column te_s")),
    "power-matrix scatter of another scale": Row(
        lambda tmp, ro: [*_matrix(tmp), "--scatter",
                         str(SCENARIOS / "sites" / "north_atlantic_dnv.csv")], 2,
        ("north_atlantic_dnv.csv", "no cell with a probability lies on the grid",
         "at the scale of the scenario")),
    "power-matrix grid outside the BEM range": Row(
        lambda tmp, ro: ["power-matrix", str(write_case(tmp)), "--hm0", "0.01", "--te",
                         "0.3:1.0:3", "--out", str(tmp / "m"), "--quiet"], 2,
        ("--te: Te = 0.3 s", "BEM database's frequency range", "0.3..14 rad/s")),
    "power-matrix unreachable scheduler": Row(
        lambda tmp, ro: [*_matrix(tmp), "--scheduler", "tcp://127.0.0.1:9"], 2,
        ("--scheduler = 'tcp://127.0.0.1:9'", "cannot reach the Dask scheduler")),
    "power-matrix --hm0 not a grid": Row(
        lambda tmp, ro: ["power-matrix", str(write_case(tmp)), "--hm0", "0.01:0.02",
                         "--te", "1.0", "--out", str(tmp / "m")], 2,
        ("--hm0 = '0.01:0.02'", "must be A:B:N")),
    "power-matrix --jobs and --scheduler": Row(
        lambda tmp, ro: [*_matrix(tmp), "--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"],
        2, ("--jobs and --scheduler", "choose one executor")),
}
# rows whose folder must be read-only: the fixture is only requested by them
READONLY = {name for name in ROWS if "read-only" in name}


def run_main(argv, capsys):
    """main(argv) in-process: (status, stdout, stderr); argparse's SystemExit included."""
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:
        status = exc.code
    except KeyboardInterrupt:  # escaped main: a failure here, not the end of the session
        status = "KeyboardInterrupt escaped main"
    out, err = capsys.readouterr()
    return status, out, err


def _expensive(name):
    def refuse(*args, **kwargs):
        raise AssertionError(f"{name} called before the input check")
    return refuse


@pytest.mark.parametrize("name", list(ROWS))
def test_bad_input(name, tmp_path, capsys, monkeypatch, request):
    row = ROWS[name]
    ro = request.getfixturevalue("readonly_dir") if name in READONLY else None
    for key, value in row.env.items():
        monkeypatch.setenv(key, value(tmp_path, ro) if callable(value) else value)
    # the error must come before the expensive work: the radiation fit and the nonlinear
    # model (seconds to minutes) are refused outright (a wall-time limit, as before, fails
    # only on a slow or loaded machine and passes on a fast one whatever the order)
    expensive = ["bagwec.timedomain.radiation.fit_database"]
    if not row.builds:
        expensive.append("bagwec.timedomain.model.build_model")
    for target in expensive:
        monkeypatch.setattr(target, _expensive(target))
    status, _, err = run_main(row.argv(tmp_path, ro), capsys)
    assert "Traceback" not in err, err
    assert status == row.status, err
    assert err.startswith("bagwec: error: "), err
    assert len(err.strip().splitlines()) == 1, err  # one line, nothing else
    for fragment in row.fragments:
        fragment = fragment.format(tmp=tmp_path, ro=ro)
        assert fragment in err, f"{fragment!r} not in {err!r}"


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_adds_the_traceback(tmp_path, capsys, where):
    argv = ["statics", str(tmp_path)]
    argv = ["--debug", *argv] if where == "before" else [*argv, "--debug"]
    status, _, err = run_main(argv, capsys)
    assert status == 2, err
    assert err.startswith("Traceback"), err
    assert err.splitlines()[-1].startswith("bagwec: error: "), err
    assert "is a folder" in err.splitlines()[-1]


def test_interrupt_anywhere_is_status_130(tmp_path, capsys, monkeypatch):
    import bagwec.statics.trajectory as trajectory

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(trajectory, "solve_case", interrupted)
    status, _, err = run_main(["statics", str(write_case(tmp_path))], capsys)
    assert (status, err) == (130, "bagwec: interrupted\n")


def test_interrupt_inside_a_c_extension_is_status_130(tmp_path, capsys, monkeypatch):
    """Ctrl-C during a C call (CasADi) surfaces as a SystemError caused by the interrupt."""
    import bagwec.statics.trajectory as trajectory

    def interrupted_in_c(*args, **kwargs):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("<function DM.__array__> returned a result with an exception "
                              "set") from exc

    monkeypatch.setattr(trajectory, "solve_case", interrupted_in_c)
    status, _, err = run_main(["statics", str(write_case(tmp_path))], capsys)
    assert (status, err) == (130, "bagwec: interrupted\n")


def test_a_numerical_failure_names_its_stage(tmp_path, capsys, monkeypatch):
    """A library error (not bagwec's ValueError) in the linear model: status 1, the stage."""
    import numpy as np

    import bagwec.frequency.response as response

    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(response, "linear_model", singular)
    status, _, err = run_main(["rao", str(write_case(tmp_path)), "--periods", "1:2:3"], capsys)
    assert status == 1, err
    assert "Traceback" not in err
    assert "stage 'linear model' failed: LinAlgError: Singular matrix" in err, err


def test_help_documents_the_exit_statuses(capsys):
    status, out, _ = run_main(["--help"], capsys)
    assert status == 0
    for text in ("exit status", "0 ", "1 ", "2 ", "130", "141", "--debug"):
        assert text in out, text


# --- real processes ---------------------------------------------------------------------

def _env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("XDG_CACHE_HOME", "CAPYTAINE_CACHE_DIR", "PYTHONWARNINGS")}
    env["PYTHONPATH"] = str(REPO / "src") + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def bagwec_process(*argv, **kwargs):
    return [sys.executable, "-m", "bagwec.cli.main", *map(str, argv)]


def test_process_exit_status_and_one_line(tmp_path):
    case = write_case(tmp_path, replace={"bag_volume_L": "40.0"})
    proc = subprocess.run(bagwec_process("statics", case), capture_output=True, text=True,
                          env=_env(), timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.startswith("bagwec: error: "), proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr  # no runpy warning either


def test_the_console_script_import_gives_the_function():
    """``from bagwec.cli import main`` (what the ``bagwec`` script did) is the function."""
    proc = subprocess.run([sys.executable, "-c", "import sys; from bagwec.cli import main; "
                           "sys.exit(main(['--version']))"], capture_output=True, text=True,
                          env=_env(), timeout=120)
    assert (proc.returncode, proc.stderr) == (0, ""), proc.stderr
    assert proc.stdout.startswith("bagwec ")


def test_broken_pipe_is_quiet_status_141(tmp_path):
    """``bagwec rao --json ... | head -1``: more output than a pipe holds, reader gone."""
    proc = subprocess.Popen(bagwec_process("rao", SCENARIOS / "case_M.toml", "--json",
                                           "--periods", "0.6:3:5000"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    first = proc.stdout.readline()
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert first.strip() == b"{"
    assert proc.returncode == 141, err
    assert b"Traceback" not in err and b"Exception ignored" not in err, err
    assert err == b"", err


def test_ctrl_c_is_status_130(tmp_path):
    """SIGINT in the middle of a time-domain run: ``bagwec: interrupted``, status 130."""
    proc = subprocess.Popen(bagwec_process("simulate", write_case(tmp_path), "--hydro",
                                           "strip", "--duration", "3000", "--interpreted"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())
    deadline = time.monotonic() + 60
    seen = b""
    while b"%" not in seen and time.monotonic() < deadline:  # the progress bar has started
        seen += os.read(proc.stderr.fileno(), 256)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    err = (seen + err).decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.rstrip().endswith("bagwec: interrupted"), err


@pytest.mark.parametrize("with_cache_dir", [True, False], ids=["BAGWEC_CACHE_DIR", "default"])
def test_read_only_home(tmp_path, readonly_dir, with_cache_dir):
    """capytaine makes its cache folder when imported: it goes under bagwec's cache (or a
    temporary folder when that is not writable), never into a read-only home."""
    env = _env(HOME=str(readonly_dir), MPLCONFIGDIR=str(tmp_path / "mpl"))
    env.pop("BAGWEC_CACHE_DIR", None)
    if with_cache_dir:
        env["BAGWEC_CACHE_DIR"] = str(tmp_path / "cache")
    proc = subprocess.run(bagwec_process("rao", SCENARIOS / "case_M.toml", "--json",
                                         "--periods", "1:2:3"),
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    if with_cache_dir:
        assert (tmp_path / "cache" / "capytaine").is_dir()
