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
    "fit": [],
    "simulate": ["--hydro", "strip", "--duration", "1"],
    "export-fmu": ["-o", "{tmp}/x.fmu", "--hydro", "synthetic"],
    "run": ["--short", "--no-fmu", "--quiet", "--out", "{tmp}/run"],
    "batch": ["--short", "--no-fmu", "--quiet", "--out", "{tmp}/batch"],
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
    ('kind = "jonswap"\nhs_m = nan', r"sea.hs_m = nan: must be in \[1e-05, 1\] \[m\]"),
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
    assert (f"bagwec export-fmu: error: {path}: case M: the mean equilibrium is statically "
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
    with pytest.warns(export.UnstableEquilibriumWarning, match=r"statically unstable .* "
                      r"exported anyway \(force\)"):
        status = main(["export-fmu", str(path), "-o", str(tmp_path / "u.fmu"), "--hydro",
                       "synthetic", "--force", "--json"])
    assert status == 0 and len(calls) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["static_stiffness_min_N_per_m"] == pytest.approx(-10.158, abs=1e-3)
    from bagwec.workflow.case import assemble

    stable = assemble(SCENARIOS / "case_M.toml")
    assert export.stability_problem(stable) is None
    assert export.static_stiffness(stable) == pytest.approx(69.18, abs=0.01)
