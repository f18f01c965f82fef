"""One validation for every command: the whole scenario ([sea], [run], [case] branch) is
checked the same way by every ``bagwec`` subcommand, before any long stage runs."""

from __future__ import annotations

import re
import shutil

import pytest

from bagwec.cli.main import main
from tests.conftest import SCENARIOS, reference_path

#: Each command with the options that keep it short (no BEM, no compiler before the check).
COMMANDS = {
    "statics": [],
    "trajectory": [],
    "hydro": [],
    "rao": ["--periods", "1:2:3"],
    "fixed-float": ["--quiet", "--points", "3"],
    "fit": [],
    "simulate": ["--hydro", "strip", "--duration", "1"],
    "export-fmu": ["-o", "{tmp}/x.fmu", "--hydro", "synthetic"],
    "run": ["--short", "--no-fmu", "--quiet", "--out", "{tmp}/run"],
    "batch": ["--short", "--no-fmu", "--quiet", "--out", "{tmp}/batch"],
    "control": ["--strategy", "constant", "--quiet"],
}


@pytest.fixture(autouse=True)
def _own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))


def write_scenario(folder, name: str, *, replace=(), append: str = ""):
    """A copy of scenarios/case_M.toml (with device.toml) in ``folder``, edited."""
    shutil.copy(SCENARIOS / "device.toml", folder / "device.toml")
    text = (SCENARIOS / "case_M.toml").read_text()
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    path = folder / name
    path.write_text(text + append)
    return path


def run_cli(command, path, tmp_path, capsys):
    argv = [command, str(path), *(a.format(tmp=tmp_path) for a in COMMANDS[command])]
    status = main(argv)
    return status, capsys.readouterr().err


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("sea, message", [
    ('kind = "tsunami"', r"sea.kind = 'tsunami': must be one of jonswap, regular, calm"),
    ('kind = "jonswap"\nhs_m = nan', r"sea.hs_m = nan: must be in \[1e-05, 30\] \[m\]"),
])
def test_every_command_validates_the_sea(command, sea, message, tmp_path, capsys):
    """Failed before for trajectory (exit 0: it read only the device) and batch (exit 1
    after the run was tried, the message cut in the table)."""
    path = write_scenario(tmp_path, "bad_sea.toml", append=f"\n[sea]\n{sea}\n")
    status, err = run_cli(command, path, tmp_path, capsys)
    assert status == 2, err
    assert str(path) in err
    assert re.search(message, err), err


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_validates_the_run_section(command, tmp_path, capsys):
    path = write_scenario(tmp_path, "bad_run.toml", append="\n[run]\ndt_s = -1.0\n")
    status, err = run_cli(command, path, tmp_path, capsys)
    assert status == 2 and f"{path}: run.dt_s = -1.0: must be in [0.001, 0.5] [s]" in err, err


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_checks_the_declared_branch(command, tmp_path, capsys):
    """Case M's 11.165 L is on the middle section: ``branch = "upper"`` is refused, naming
    the file, both sections and the volume ranges (was never checked: exit 0, or a run)."""
    path = write_scenario(tmp_path, "bad_branch.toml",
                          replace=[('branch = "middle"', 'branch = "upper"')])
    status, err = run_cli(command, path, tmp_path, capsys)
    assert status == 2, err
    assert (f"{path}: case.branch = 'upper': the mean bag volume 11.165 L lies on the middle "
            "section") in err, err
    assert "lower < 4.100 L, middle 4.100..26.629 L, upper > 26.629 L" in err


def test_branch_checked_with_a_database_file(tmp_path, capsys):
    """``--database`` skips the cache lookup, not the statics: the branch is still checked."""
    path = write_scenario(tmp_path, "bad_branch.toml",
                          replace=[('branch = "middle"', 'branch = "lower"')])
    assert main(["fit", str(path), "--database", str(reference_path("M"))]) == 2
    assert "case.branch = 'lower'" in capsys.readouterr().err


def test_every_shipped_scenario_declares_its_branch():
    """scenarios/*.toml: the declared branch is the equilibrium's (the check passes)."""
    from bagwec.workflow.case import assemble

    for path in sorted(SCENARIOS.glob("*.toml")):
        if path.name != "device.toml":
            eq = assemble(path).equilibrium
            assert assemble(path).case.branch in (None, eq.branch), path


def test_batch_names_every_invalid_file_before_running(tmp_path, capsys):
    good = write_scenario(tmp_path, "good.toml")
    bad1 = write_scenario(tmp_path, "bad1.toml", append='\n[sea]\nkind = "tsunami"\n')
    bad2 = write_scenario(tmp_path, "bad2.toml",
                          replace=[('branch = "middle"', 'branch = "upper"')])
    status = main(["batch", str(good), str(bad1), str(bad2), "--out", str(tmp_path / "b")])
    err = capsys.readouterr().err
    assert status == 2
    assert "2 invalid scenario files (nothing was run)" in err
    assert str(bad1) in err and str(bad2) in err and str(good) not in err
    assert not (tmp_path / "b").exists()


# --- export-fmu: a statically unstable mean equilibrium -------------------------------------

def test_export_fmu_refuses_a_statically_unstable_device(tmp_path, capsys):
    """Tanks 20+3 on case M's middle section: quasi-static stiffness -10.2 N/m (the check
    of bagwec rao). The FMU was exported silently (exit 0); now refused, exit 1, no file."""
    path = write_scenario(tmp_path, "unstable.toml", replace=[('"1+3"', '"20+3"')])
    out = tmp_path / "u.fmu"
    status = main(["export-fmu", str(path), "-o", str(out), "--hydro", "synthetic"])
    err = capsys.readouterr().err
    assert status == 1 and not out.exists()
    assert (f"bagwec: error: {path}: case M: the mean equilibrium is statically "
            "unstable (smallest quasi-static stiffness -10.2 N/m < 0 with the PTO open") in err
    assert "tanks 20+3 of 220 L" in err and "--force" in err


def test_export_fmu_force_exports_with_a_warning(tmp_path, monkeypatch, capsys):
    import json

    from bagwec.fmu.export import ExportResult
    from bagwec.workflow import export

    calls = []

    def stand_in(model, path, **kwargs):  # the exporter without gcc
        calls.append(path)
        return ExportResult(path=path, guid="g", model_identifier=kwargs["model_identifier"],
                            compile_time_s=0.0, generated_c_bytes=1, fmu_bytes=1,
                            n_states=model.n_x)

    monkeypatch.setattr(export, "export_fmu", stand_in)
    path = write_scenario(tmp_path, "unstable.toml", replace=[('"1+3"', '"20+3"')])
    status = main(["export-fmu", str(path), "-o", str(tmp_path / "u.fmu"), "--hydro",
                   "synthetic", "--force", "--json"])
    assert status == 0 and len(calls) == 1
    captured = capsys.readouterr()
    assert re.search(r"^bagwec: warning: .*statically unstable .* exported anyway \(force\) "
                     r"\(UnstableEquilibriumWarning\)$", captured.err, re.MULTILINE), captured.err
    summary = json.loads(captured.out)
    assert summary["static_stiffness_min_N_per_m"] == pytest.approx(-10.158, abs=1e-3)
    from bagwec.workflow.case import assemble

    stable = assemble(SCENARIOS / "case_M.toml")
    assert export.stability_problem(stable) is None
    assert export.static_stiffness(stable) == pytest.approx(69.18, abs=0.01)


# --- simulate: the scenario's sea, options override it --------------------------------------

def simulate_args(*argv):
    from bagwec.cli.main import build_parser

    return build_parser().parse_args(["simulate", "x.toml", *argv])


def sea_of(path, *argv):
    from bagwec.cli.simulate import sea_of as resolve
    from bagwec.config.scenario import load_scenario

    return resolve(simulate_args(*argv), load_scenario(path))


def test_simulate_takes_the_scenario_sea(tmp_path):
    """The sea was always --wave's default (regular 5 mm, 1.4 s), whatever [sea] said."""
    path = write_scenario(tmp_path, "js.toml", append='\n[sea]\nkind = "jonswap"\nhs_m = 0.03'
                          '\ntp_s = 1.8\nseed = 7\n')
    sea, source, index = sea_of(path)
    assert (sea.kind, sea.hs, sea.tp, sea.seed, sea.ramp) == ("jonswap", 0.03, 1.8, 7, 10.0)
    assert source == f"{path} [sea]" and index == 0
    sea, source, _ = sea_of(path, "--hs", "0.01", "--ramp", "5")
    assert (sea.hs, sea.tp, sea.ramp) == (0.01, 1.8, 5.0)
    assert source == f"{path} [sea]; --hs, --ramp from the command line"
    sea, source, index = sea_of(SCENARIOS / "case_M.toml")  # no [sea]: SEA_DEFAULTS
    assert (sea.kind, sea.hs, sea.tp, sea.gamma) == ("jonswap", 0.02, 1.6, 3.3)
    assert "SEA_DEFAULTS" in source and index == 0


def test_simulate_sweep_and_another_kind():
    sweep = SCENARIOS / "sweep_M_amplitude.toml"
    sea, source, index = sea_of(sweep)
    assert (sea.kind, sea.amplitude, sea.period, index) == ("regular", 0.002, 1.4, 0)
    assert source.endswith("[sea], sea state 0 of 6")
    sea, _, index = sea_of(sweep, "--sea-index", "3")
    assert (sea.amplitude, sea.ramp, index) == (0.02, 10.0, 3)  # the file's ramp_s
    sea, source, index = sea_of(sweep, "--wave", "jonswap", "--hs", "0.04")
    assert (sea.kind, sea.hs, sea.tp, index) == ("jonswap", 0.04, 1.6, None)
    assert source.startswith("--wave jonswap, SEA_DEFAULTS")
    sea, _, _ = sea_of(SCENARIOS / "case_M.toml", "--wave", "regular", "--period", "1.2")
    assert (sea.amplitude, sea.period, sea.ramp) == (0.005, 1.2, pytest.approx(6.0))
    assert sea_of(SCENARIOS / "calm_M.toml")[0].kind == "calm"


@pytest.mark.parametrize("path, argv, message", [
    ("sweep_M_amplitude.toml", ["--hs", "0.1"], r"--hs = 0.1: a jonswap option, but the sea "
     r"is regular \(from .*sweep_M_amplitude.toml \[sea\]\); give --wave jonswap or drop --hs"),
    ("case_M.toml", ["--amplitude", "0.01"], r"--amplitude = 0.01: a regular option, but the "
     r"sea is jonswap \(from SEA_DEFAULTS"),
    ("case_M.toml", ["--wave", "regular", "--tp", "2"], r"--tp = 2.0: a jonswap option, but "
     r"the sea is regular \(from --wave regular\)"),
    ("calm_M.toml", ["--ramp", "3"], r"--ramp = 3.0: a regular or jonswap option, but the "
     r"sea is calm"),
    ("sweep_M_amplitude.toml", ["--sea-index", "6"], r"--sea-index = 6: must be in 0..5 "
     r"\(.*sweep_M_amplitude.toml \[sea\] has 6 sea states\)"),
    ("case_M.toml", ["--wave", "regular", "--sea-index", "0"], r"--sea-index = 0: selects a "
     r"jonswap sea state of SEA_DEFAULTS"),
    ("case_M.toml", ["--hs", "nan"], r"--hs = nan: must be in \[1e-05, 30\] \[m\] \(JONSWAP"),
    ("case_M.toml", ["--seed", "-1"], r"--seed = -1: must be in \[0, 2147483647\]"),
])
def test_simulate_refuses_options_of_another_sea(path, argv, message):
    """An option of another kind of sea was dropped silently (e.g. --hs in a regular wave)."""
    with pytest.raises(ValueError, match=message):
        sea_of(SCENARIOS / path, *argv)


def test_simulate_run_defaults_and_output(tmp_path, capsys):
    """[run] dt_s / rtol / atol are the defaults where given; the text output starts with
    the sea; the JSON says which sea ran and from where."""
    import json

    path = write_scenario(tmp_path, "run.toml", append='\n[sea]\nkind = "regular"\n'
                          'amplitude_m = 0.004\nperiod_s = 1.3\n\n[run]\ndt_s = 0.1\n'
                          'rtol = 1e-5\ntransient_s = 30.0\n')
    argv = ["simulate", str(path), "--hydro", "strip", "--duration", "1", "--quiet"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["sea", "regular", "A", "0.004", "m", "T", "1.3", "s", "(from",
                                f"{path}", "[sea])"]
    assert main([*argv, "--json", "--atol", "1e-8"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["sea"] == "regular A 0.004 m T 1.3 s" and summary["sea_index"] == 0
    assert (summary["dt_s"], summary["rtol"], summary["atol"]) == (0.1, 1e-5, 1e-8)
    assert summary["n_steps"] > 0 and summary["duration_s"] == pytest.approx(1.0)
    assert main([*argv, "--dt", "0"]) == 2
    assert "--dt = 0.0: must be in [0.001, 0.5] [s]" in capsys.readouterr().err


def test_simulate_help_shows_defaults_and_their_origin(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: the scenario's [sea] kind, else jonswap from SEA_DEFAULTS)" in text
    assert "(default: the scenario's [sea] hs_m, else 0.02 m from SEA_DEFAULTS)" in text
    assert "(default: the scenario's [run] dt_s, else 0.05 s)" in text
    assert "--sea-index N" in text


# --- rao: one entry per scenario file, the database named; --plot files --------------------

def test_rao_json_one_entry_per_scenario_file(tmp_path, capsys):
    """Two files of case M: the JSON was {"M": ...}, one entry (the second overwrote the
    first), without the file, the database or units. Now a list in the order given."""
    import json

    other = write_scenario(tmp_path, "case_M_more_tubes.toml",
                           replace=[("pto_tubes = 9", "pto_tubes = 12")])
    first = SCENARIOS / "case_M.toml"
    assert main(["rao", str(first), str(other), "--periods", "1:2:3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert isinstance(out, list) and [o["scenario"] for o in out] == [str(first), str(other)]
    assert [(o["case"], o["tanks"], o["tubes"]) for o in out] == [("M", "1+3", 9),
                                                                 ("M", "1+3", 12)]
    assert out[0]["capture_width_m"] != out[1]["capture_width_m"]
    db = out[0]["database"]
    assert db["origin"] == "reference" and db["path"] == str(reference_path("M"))
    assert db["description"].startswith("reference database hydro_M.nc (content hash ")
    assert out[0]["units"]["power_W_per_m2"] == "W/m2" and out[0]["units"]["period_s"] == "s"
    assert main(["rao", str(first), "--periods", "1:2:3", "--optimal-pto"]) == 0
    text = capsys.readouterr().out
    assert f"case M ({first}): tanks 1+3, optimal PTO" in text
    assert "  database: reference database hydro_M.nc (content hash " in text


@pytest.mark.parametrize("command, argv", [
    ("rao", ["--periods", "1:2:3"]),
    ("fit", ["--database", str(reference_path("M"))]),
    ("trajectory", []),
])
def test_plot_options_write_the_file_they_print(command, argv, tmp_path, capsys):
    """``--plot NAME`` wrote NAME.png but printed NAME; ``--plot FOLDER`` failed after the
    whole computation. Now NAME gets .png up front, the file written is printed, and a
    folder (or an unknown suffix) is refused before anything runs."""
    folder = tmp_path / "figs"
    folder.mkdir()
    scenario = str(SCENARIOS / "case_M.toml")
    assert main([command, scenario, *argv, "--plot", str(folder)]) == 2
    assert f"--plot = '{folder}': is an existing folder" in capsys.readouterr().err
    assert main([command, scenario, *argv, "--plot", str(tmp_path / "f.v2")]) == 2
    assert "suffix '.v2' is not a figure format" in capsys.readouterr().err
    assert main([command, scenario, *argv, "--plot", str(folder / "fig")]) == 0
    assert f"figure: {folder / 'fig.png'}\n" in capsys.readouterr().out
    assert [p.name for p in folder.iterdir()] == ["fig.png"]


def test_warnings_print_as_bagwec_warnings(tmp_path, monkeypatch, capsys):
    """A warning on the way (here a corrupt cached database moved aside) prints as
    ``bagwec: warning: ...`` with its category, not in Python's file:line format (before:
    ``.../workflow/case.py:230: CorruptDatabaseWarning: ...``); ``--debug`` keeps Python's."""
    from bagwec.cli.main import main
    from bagwec.hydro import bem
    from tests.conftest import scenario_path, solve_equilibrium

    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))
    path = bem.cache_path(solve_equilibrium("M"))
    for debug in (False, True):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"not a netCDF file")
        argv = ["rao", str(scenario_path("M")), "--periods", "1:2:3", "--json"]
        assert main(argv + (["--debug"] if debug else [])) == 0
        err = capsys.readouterr().err
        if debug:  # Python's own handler (under pytest: its recorder, not stderr)
            assert "bagwec: warning" not in err
            continue
        lines = [line for line in err.splitlines() if "moved aside" in line]
        assert len(lines) == 1, err
        assert lines[0].startswith("bagwec: warning: database ")
        assert lines[0].endswith("(CorruptDatabaseWarning)") and ".py:" not in err
