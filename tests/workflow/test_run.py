"""bagwec run / batch: every scenario in a shortened form, the [sea]/[run] checks, the analysis.

The per-scenario test runs each file of scenarios/ with a short window (`RunSettings.
shortened`), no FMU and at most two sea states; scenarios whose case has no committed
reference database (and no ``[run] database``) use the strip hydrodynamics so the fast tier
needs no BEM. The FMU is compiled once, in the slow test of the default scenario.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from bagwec.config.runspec import run_settings, sea_states
from bagwec.config.scenario import ScenarioError, load_scenario
from bagwec.validation.analysis import component_amplitudes, harmonic_fit
from bagwec.workflow.run import run
from tests.conftest import CASE_FILES, SCENARIOS


def _has_reference(path: Path) -> bool:
    """A database the run can use without BEM: [run] database or a current reference one."""
    from bagwec.hydro.bem import reference_database_for
    from bagwec.statics.trajectory import solve_case

    sc = load_scenario(path)
    if sc.model is not None:  # a prototype: the Froude-scaled database of its model
        sc = sc.model
    return ("database" in sc.extras.get("run", {})
            or reference_database_for(solve_case(sc.device, sc.case)) is not None)


@pytest.mark.integration
@pytest.mark.parametrize("path", CASE_FILES, ids=[p.stem for p in CASE_FILES])
def test_every_scenario_runs_shortened(path, tmp_path):
    # 20 s at tank scale; a [scale] scenario's times are Froude-scaled (dt_s too)
    overrides = {"fmu": False, "window": 20.0 * load_scenario(path).length_scale ** 0.5}
    if not _has_reference(path):
        overrides["hydro"] = "strip"
    outcome = run(path, tmp_path / path.stem, shorten=True, overrides=overrides, max_seas=2,
                  stream=None, plots=path.stem == "default")
    assert (tmp_path / path.stem / "report.md").read_text().startswith("# bagwec run")
    if not load_scenario(path).case.inflated:  # deflated: statics, BEM and linear model only
        assert outcome.seas == [] and outcome.response is not None
        return
    ts = tmp_path / path.stem / "timeseries.nc"
    group = "sea_00" if len(outcome.seas) > 1 else None
    with xr.open_dataset(ts, group=group) as ds:
        assert ds.sizes["time"] == int(round(outcome.settings.duration / outcome.settings.dt)) + 1
    for s in outcome.seas:
        assert s.status == "ok", f"{s.sea.label}: {s.limit} at {s.limit_time}"
        # a graded sea state passes every row (small seas are linear to the tolerances of
        # the report); None is no pass: only a sea above linear_check_max_amplitude_m (or a
        # run without linear model) has ungraded rows, and then all of them are ungraded
        rows = s.analysis.get("rows", [])
        if s.analysis.get("graded", False) and outcome.linear is not None:
            assert rows, s.sea.label
            for row in rows:
                assert row.passed_nonlinear is True, (s.sea.label, row)
        else:
            assert all(row.passed_nonlinear is None for row in rows), s.sea.label
    if path.stem == "default":
        for name in ("shape", "raos", "fit", "timeseries_plot", "spectra"):
            assert outcome.files[name].stat().st_size > 10_000


@pytest.mark.integration
def test_default_irregular_power_matches_spectral_prediction(tmp_path):
    """Case M, Hs 2 cm, 60 s window: time-domain mean power = sum_k a_k^2 P(w_k), the
    response variances, amplitudes and phases at the peak against the linear model.

    Measured (2026-12-15, this shortened run with seeds 1, 2, 3 of sweep_M_seeds.toml, the
    radiation fit made on the responses): mean power +0.30 %, +0.13 %, +0.28 %; variances
    of top and bottom heave 0.14-0.20 %; amplitudes at most 0.09 %, phases at most
    0.0053 rad (with the fit judged on the kernel alone -0.015 to -0.19 %, 0.24-0.48 %,
    0.28 %, 0.0084 rad). Bounds a few times that: 0.6 %, 0.6 %, 0.3 %, 0.015 rad (the
    report's own tolerances, 5 % and 0.05 rad, are for every case and sea).
    """
    outcome = run(SCENARIOS / "default.toml", tmp_path, shorten=True,
                  overrides={"fmu": False, "window": 60.0}, stream=None, plots=False)
    a = outcome.seas[0].analysis
    mp = a["mean_power"]
    assert abs(mp["nonlinear"] / mp["linear"] - 1) < 0.006
    rows = {r.quantity: r for r in a["rows"]}
    for name in ("top heave (float)", "bottom heave (cylinder)"):
        assert rows[f"{name}: variance m0 over the wave band"].error_nonlinear < 0.006
    for quantity, row in rows.items():
        if "|H| at the peak" in quantity:
            assert row.error_nonlinear < 0.003, quantity
        elif "phase at the peak" in quantity:
            assert row.error_nonlinear < 0.015, quantity
    _check_fabric_energy(outcome, tmp_path)


def _check_fabric_energy(outcome, folder):
    """The fabric damping's energy in summary.json and report.md, against linear theory.

    Linear prediction of the share: E_fabric / E_PTO = sum_k a_k^2 P_f(w_k) / sum_k a_k^2
    P(w_k), P_f = w^2 / 2 q^H zeta C_f q with q the linearised model's response (fitted
    memory). Measured (2026-12-15, 60 s window, seeds 1): Hs 1, 2, 4 cm give 1.019, 1.078,
    1.368 times the prediction 2.87e-4: the excess grows like Hs^2, the nonlinear pumping of
    the fast modes that the damping is there to absorb. Bound at Hs 2 cm: 1 to 1.25 times.
    """
    import json

    from bagwec.timedomain.linearise import linearised_response

    s, model = outcome.seas[0], outcome.model
    energy = s.analysis["energy"]
    item = json.loads((folder / "summary.json").read_text())["seas"][0]
    for key in ("energy_window_s", "pto_energy_J", "fabric_damping_energy_J",
                "fabric_damping_share"):
        assert item[key] == pytest.approx(energy[key.replace("energy_window_s", "window_s")],
                                          rel=1e-12), key
    window = outcome.settings.window
    assert energy["window_s"] == pytest.approx(window)
    assert energy["pto_energy_J"] == pytest.approx(s.analysis["mean_power"]["nonlinear"] * window,
                                                   rel=1e-12)
    assert energy["fabric_damping_share"] == pytest.approx(
        energy["fabric_damping_energy_J"] / energy["pto_energy_J"], rel=1e-12)
    assert (f"E_fabric / E_PTO = {energy['fabric_damping_share']:.3g}"
            in (folder / "report.md").read_text())
    w, amp = s.components.omega, s.components.amplitude
    a, b = model.hydro.frequency_coefficients(w)
    lin = linearised_response(model, w, a, b, model.hydro.excitation.at(w))
    c_f = model.defaults["fabric_damping"] * model.fabric_damping_matrix
    p_f = 0.5 * w**2 * np.real(np.einsum("wi,ij,wj->w", lin["q"].conj(), c_f, lin["q"]))
    predicted = np.sum(amp**2 * p_f) / np.sum(amp**2 * lin["power"])
    assert 1.0 < energy["fabric_damping_share"] / predicted < 1.25


def test_energy_budget_of_a_periodic_window():
    """E = int P dt over the last window, exact for a periodic signal (rectangle rule)."""
    from bagwec.validation.analysis import energy_budget

    dt, window, w = 0.05, 20.0, 2 * math.pi / 4.0
    t = dt * np.arange(int(round(30.0 / dt)) + 1)
    pto = 2.0 + np.sin(w * t)
    fabric = 1e-3 * (1.0 + np.cos(3 * w * t))
    e = energy_budget(t, pto, fabric, window)
    assert e["window_s"] == pytest.approx(window)
    assert e["pto_energy_J"] == pytest.approx(2.0 * window, rel=1e-12)
    assert e["fabric_damping_energy_J"] == pytest.approx(1e-3 * window, rel=1e-12)
    assert e["fabric_damping_share"] == pytest.approx(5e-4, rel=1e-12)
    assert energy_budget(t, 0 * pto, fabric, window)["fabric_damping_share"] is None


@pytest.mark.integration
def test_calm_stays_at_rest(tmp_path):
    outcome = run(SCENARIOS / "calm_M.toml", tmp_path, stream=None, plots=False)
    ds = outcome.seas[0].nonlinear
    # a fixed point to round-off: micrometres over the run
    assert np.max(np.abs(ds["z_top"].values)) < 1e-6
    assert abs(float(np.mean(ds["pto_power"].values))) < 1e-9


@pytest.mark.integration
def test_strip_hydrodynamics_runs_without_linear_model(tmp_path):
    """[run] hydro = "strip": no BEM, no linear model, so nothing is graded (but it runs)."""
    path = _scenario(tmp_path, "kind = 'regular'\namplitude_m = 0.002\nperiod_s = 1.4\n",
                     "hydro = 'strip'\nwindow_s = 14.0\ntransient_s = 7.0\nfmu = false\n")
    outcome = run(path, tmp_path / "out", stream=None, plots=False)
    assert outcome.case.database is None and outcome.linear is None
    s = outcome.seas[0]
    assert s.status == "ok" and s.analysis["rows"] == [] and s.passed is None
    assert s.analysis["mean_power"]["nonlinear"] > 0
    assert "no linear validation" in (tmp_path / "out" / "report.md").read_text()
    # nothing graded: the verdict says so (it said PASS before), exit status 3
    assert outcome.verdict == "not graded" and not outcome.passed
    assert "NOT GRADED" in (tmp_path / "out" / "report.md").read_text()


def test_max_seas_below_one_is_refused(tmp_path):
    """--max-seas 0 ran "0 sea state(s)" and passed."""
    for bad in (0, -1):
        with pytest.raises(ValueError, match="--max-seas"):
            run(SCENARIOS / "calm_M.toml", tmp_path / "x", max_seas=bad, stream=None)
    assert not (tmp_path / "x").exists()


@pytest.mark.integration
def test_nothing_graded_is_not_a_pass_and_a_rerun_replaces_the_folder(tmp_path):
    """linear_check_max_amplitude_m = 0 with no FMU graded nothing and passed; a rerun left
    the previous run's files (here an FMU) beside the new ones; the report's Command line
    dropped --short/--no-fmu/--max-seas and did not quote paths."""
    from bagwec.cli.main import main

    path = _scenario(tmp_path, "kind = 'regular'\namplitude_m = 0.002\nperiod_s = 1.4\n",
                     "window_s = 14.0\ntransient_s = 7.0\nlinear_check_max_amplitude_m = 0.0\n")
    out = tmp_path / "out folder"
    out.mkdir()
    (out / "bagwec_M.fmu").write_text("an earlier run's FMU")
    status = main(["run", str(path), "--out", str(out), "--short", "--no-fmu",
                   "--max-seas", "1", "--quiet"])
    assert status == 3
    assert not (out / "bagwec_M.fmu").exists()
    report = (out / "report.md").read_text()
    assert "**Validation: NOT GRADED" in report
    assert f"Command: `bagwec run {path} --out '{out}' --short --no-fmu --max-seas 1`" in report
    summary = __import__("json").loads((out / "summary.json").read_text())
    assert summary["verdict"] == "not graded" and summary["out"] == str(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out folder", "s.toml"]


@pytest.mark.slow
def test_default_with_fmu(tmp_path):
    """One FMU compile: the FMU reproduces the nonlinear run of the same JONSWAP sea."""
    outcome = run(SCENARIOS / "default.toml", tmp_path, shorten=True,
                  overrides={"window": 40.0}, stream=None, plots=False)
    s = outcome.seas[0]
    assert s.fmu_status == "ok"
    assert (tmp_path / "bagwec_M.fmu").is_file()
    for row in s.analysis["rows"]:
        assert row.passed_fmu, row
    assert outcome.passed


@pytest.mark.slow
def test_batch_two_processes(tmp_path):
    from bagwec.workflow.batch import run_batch

    paths = [SCENARIOS / "calm_M.toml", SCENARIOS / "default.toml"]
    summaries = run_batch(paths, tmp_path, jobs=2, shorten=True, fmu=False)
    assert [Path(s["scenario"]).name for s in summaries] == ["calm_M.toml", "default.toml"]
    assert all(s["passed"] for s in summaries), summaries
    table = (tmp_path / "summary.md").read_text()
    assert "default.toml" in table and "calm water" in table
    assert summaries[1]["seas"][0]["mean_power_W"] > 0


# --- [sea] / [run] validation ------------------------------------------------------------

def _scenario(tmp_path, sea: str = "", run_: str = "") -> Path:
    text = (SCENARIOS / "case_M.toml").read_text()
    text = text.replace('device = "device.toml"',
                        f'device = "{(SCENARIOS / "device.toml").as_posix()}"')
    path = tmp_path / "s.toml"
    path.write_text(text + ("\n[sea]\n" + sea if sea else "") + ("\n[run]\n" + run_ if run_
                                                                  else ""))
    return path


@pytest.mark.parametrize("sea, run_, pattern", [
    ("kind = 'swell'\n", "", r"sea.kind = 'swell': must be one of"),
    ("kind = 'jonswap'\nhs_m = -1.0\n", "", r"sea.hs_m = -1.0: must be in \[1e-05, 30\] \[m\]"),
    ("kind = 'jonswap'\nhs = 0.1\n", "", r"unknown key 'hs'"),
    ("kind = 'jonswap'\nperiod_s = 1.4\n", "", r"sea.period_s: not a key of a 'jonswap' sea"),
    ("kind = 'regular'\nperiod_s = [1.0, 1.2]\namplitude_m = [0.01, 0.02]\n", "",
     "sweep one key at a time"),
    ("kind = 'regular'\nperiod_s = [1.0, 'x']\n", "", r"period_s\[1\] = 'x': must be a number"),
    ("kind = 'regular'\ngamma = 3.3\n", "", r"sea.gamma: not a key of a 'regular' sea"),
    ("", "window_s = 0.0\n", r"run.window_s = 0.0: must be in \[1, 100000\] \[s\]"),
    ("", "fmu = 1\n", "run.fmu = 1: must be true or false"),
    ("", "hydro = 'cfd'\n", "run.hydro = 'cfd': must be one of bem, strip"),
    ("", "radiation_fit = 'prony'\n",
     "run.radiation_fit = 'prony': must be one of spectral-factor, common-pole"),
    ("", "window_s = 10.01\n", "must be a whole number of dt_s"),
    ("", "transient_s = 5.0\n", r"run.transient_s = 5.0: must be >= the sea's ramp_s = 10.0"),
    ("", "duration = 5.0\n", "unknown key 'duration'"),
])
def test_bad_sea_or_run_rejected(tmp_path, sea, run_, pattern):
    sc = load_scenario(_scenario(tmp_path, sea, run_))
    with pytest.raises(ScenarioError, match=pattern):
        sea_states(sc)
        run_settings(sc)


def test_sweep_gives_one_sea_state_per_value(tmp_path):
    sc = load_scenario(_scenario(tmp_path, "kind = 'regular'\namplitude_m = 0.004\n"
                                 "period_s = [1.2, 1.4, 1.6]\n"))
    seas = sea_states(sc)
    assert [s.period for s in seas] == [1.2, 1.4, 1.6]
    assert all(s.amplitude == 0.004 for s in seas)
    assert seas[0].ramp == pytest.approx(5 * 1.2)  # default ramp: 5 periods


def test_cli_run_help_and_bad_input(capsys):
    from bagwec.cli.main import main

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    assert "--out DIR" in capsys.readouterr().out
    assert main(["run", str(SCENARIOS / "nonexistent.toml")]) == 2
    assert "no such file" in capsys.readouterr().err


# --- analysis -----------------------------------------------------------------------------

def test_component_amplitudes_exact_on_a_periodic_signal():
    window, dt = 20.0, 0.05
    t = 7.0 + dt * np.arange(int(window / dt))  # any start time: phases are absolute
    dw = 2 * math.pi / window
    omega = dw * np.array([13, 25, 40])
    y_true = np.array([0.3 - 0.1j, 1e-3j, 2.0])
    y = sum(np.real(c * np.exp(1j * w * t)) for c, w in zip(y_true, omega))
    np.testing.assert_allclose(component_amplitudes(t, y, omega), y_true, atol=1e-12)
    with pytest.raises(ValueError, match="multiples"):
        component_amplitudes(t, y, omega + 0.3 * dw)


def test_harmonic_fit_recovers_harmonics_of_a_regular_response():
    w = 2 * math.pi / 1.4
    t = np.linspace(0.0, 14.0, 281)
    y = 0.2 + np.real(0.5j * np.exp(1j * w * t)) + np.real(0.05 * np.exp(2j * w * t))
    mean, harmonics = harmonic_fit(t, y, w)
    assert mean == pytest.approx(0.2, abs=1e-12)
    np.testing.assert_allclose(harmonics, [0.5j, 0.05, 0.0], atol=1e-12)
