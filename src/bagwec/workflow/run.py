"""``bagwec run``: the main job, from a scenario file to a validated run folder.

The case is assembled once (`bagwec.workflow.case.assemble`); the stages below ask it for
what they need, so each is computed once and timed (reported on stderr as it finishes):

1. statics: the case's mean equilibrium and the S trajectory;
2. hydrodynamics: the BEM database of that equilibrium (``[run] database``, else the cache,
   else the reference databases shipped in the package, else the BEM: minutes);
3. linear model: the frequency-domain model Y x = F and its RAOs;
4. radiation fit: the MIMO state space and the nonlinear CasADi model built on it;
5. time domain: one CVODES run of the nonlinear model per sea state, with the right-hand
   side compiled to C (`bagwec.timedomain.codegen`, cached by content hash);
6. FMU: export (`bagwec.workflow.export.export_case`) and a Co-Simulation run of the same
   seas with FMPy (the FMU draws the same JONSWAP realisation from the same seed);
7. validation and output: `bagwec.validation.analysis`, ``timeseries.nc``, PNG plots
   (`bagwec.plotting.run`), ``report.md`` (`bagwec.workflow.report`), ``summary.json``.

The irregular sea is the FMU's realisation (`bagwec.workflow.simulate.sea_wave`, the band
clipped to the excitation table as the FMU does) with a repeat period equal to the analysis
window, so that the linear prediction of the window's mean power is the spectral sum over
the components (`bagwec.validation.analysis`).
"""

from __future__ import annotations

import math
import shlex
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bagwec.config.jsonsafe import dumps
from bagwec.config.runspec import RunSettings, SeaState, run_settings, sea_states
from bagwec.config.scenario import load_scenario
from bagwec.fmu.export import ExportResult, model_identifier_for
from bagwec.timedomain.waves import WaveComponents
from bagwec.workflow.case import CaseAssembly, assemble, settings_database
from bagwec.workflow.export import export_case
from bagwec.workflow.folder import OutputFolder
from bagwec.workflow.simulate import simulate_case

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["RunOutcome", "SeaResult", "run", "fmu_run", "STAGES"]

STAGES = ("statics", "hydrodynamics", "linear model", "radiation fit",
          "time domain (compiled)", "FMU", "validation and output")


@dataclass
class SeaResult:
    """One sea state of a run: the runs, their status and the validation.

    Attributes
    ----------
    sea : SeaState
    nonlinear : xarray.Dataset or None
        The nonlinear model's time series.
    fmu : xarray.Dataset or None
        The FMU's time series on the same grid.
    status : str
        "ok", "limit" or "integration_failure" (the nonlinear run).
    limit, limit_time : str or None, float or None
        What stopped the run and when [s].
    fmu_status : str
        "ok", "not run" or "failed: ...".
    wall_time_s, fmu_wall_time_s : float
        Wall times of the two runs [s].
    analysis : dict
        Validation rows and mean powers (`bagwec.validation.analysis`); ``energy``: the
        `energy_budget` of the nonlinear run (PTO and fabric damping energy [J], share).
    components : WaveComponents or None
        The realisation of an irregular sea.
    """

    sea: SeaState
    nonlinear: xr.Dataset | None = None
    fmu: xr.Dataset | None = None
    status: str = "ok"
    limit: str | None = None
    limit_time: float | None = None
    fmu_status: str = "not run"
    wall_time_s: float = 0.0
    fmu_wall_time_s: float = 0.0
    analysis: dict = field(default_factory=dict)
    components: WaveComponents | None = None

    @property
    def passed(self) -> bool | None:
        """All graded rows pass (None if nothing was graded)."""
        flags = [f for row in self.analysis.get("rows", [])
                 for f in (row.passed_nonlinear, row.passed_fmu) if f is not None]
        if self.status != "ok":
            return False
        return all(flags) if flags else None

    def excursion(self) -> dict:
        """max |z_top|, max |z_bottom| [m], bag volume range [m3] of the nonlinear run."""
        ds = self.nonlinear
        return {"max_abs_z_top_m": float(np.max(np.abs(ds["z_top"].values))),
                "max_abs_z_bottom_m": float(np.max(np.abs(ds["z_bottom"].values))),
                "bag_volume_min_m3": float(np.min(ds["bag_volume"].values)),
                "bag_volume_max_m3": float(np.max(ds["bag_volume"].values))}


@dataclass
class RunOutcome:
    """What `run` produced: the assembled case, the per-sea results and the files.

    Attributes
    ----------
    case : CaseAssembly
        The case, with every stage the run computed (equilibrium, database, linear model,
        fit, nonlinear model).
    settings : RunSettings
    out : Path
        The run folder.
    seas : list of SeaResult
    fmu_export : ExportResult or None
    stage_times : dict
        Stage name -> wall time [s].
    files : dict
        What was written: name -> Path.
    notes : list of str
        Remarks for the report (skipped stages and why).
    command : str
        The ``bagwec run`` command line of the run (`command_line`).
    """

    case: CaseAssembly
    settings: RunSettings
    out: Path
    seas: list[SeaResult] = field(default_factory=list)
    fmu_export: ExportResult | None = None
    stage_times: dict[str, float] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    command: str = ""

    # the case's stages, by the names the report and the plots use
    @property
    def scenario(self):
        return self.case.scenario

    @property
    def equilibrium(self):
        return self.case.equilibrium

    @property
    def trajectory(self):
        return self.case.trajectory

    @property
    def linear(self):
        """`LinearCase` (model, coefficients) or None without a database."""
        return self.case.linear

    @property
    def response(self):
        return self.case.response

    @property
    def fit(self):
        return self.case.radiation_fit

    @property
    def model(self):
        """The nonlinear model, or None for a deflated bag."""
        return self.case.nonlinear if self.case.case.inflated else None

    @property
    def database_source(self) -> str:
        if self.case.database is not None:
            return self.case.database.description
        return {"strip": "strip estimate (no BEM; development only)",
                "synthetic": "synthetic memory model (no BEM; tests only)"}[self.case.hydro]

    @property
    def verdict(self) -> str:
        """"pass", "fail" or "not graded".

        "fail" if a sea state stopped early or a graded row failed; "not graded" if no row
        was graded at all (no sea state, or none graded against the linear model or the FMU);
        "pass" otherwise: at least one graded check ran and every graded check passed.
        """
        flags = [s.passed for s in self.seas]
        if any(f is False for f in flags):
            return "fail"
        if not any(f is True for f in flags):
            return "not graded"
        return "pass"

    @property
    def passed(self) -> bool:
        """At least one graded check ran and all passed (`verdict` == "pass")."""
        return self.verdict == "pass"

    def summary(self) -> dict:
        """Plain-type summary (summary.json, batch tables)."""
        seas = []
        for s in self.seas:
            item = {"sea": s.sea.label, "status": s.status, "limit": s.limit,
                    "fmu_status": s.fmu_status, "passed": s.passed,
                    "linear_graded": bool(s.analysis.get("graded", False)
                                          and s.analysis.get("rows")),
                    "mean_power_W": s.analysis.get("mean_power", {}).get("nonlinear"),
                    "mean_power_linear_W": s.analysis.get("mean_power", {}).get("linear"),
                    "mean_power_fmu_W": s.analysis.get("mean_power", {}).get("fmu")}
            if s.nonlinear is not None and s.nonlinear.sizes["time"]:
                item.update(s.excursion())
            energy = s.analysis.get("energy") or {}
            item.update({"energy_window_s": energy.get("window_s"),
                         "pto_energy_J": energy.get("pto_energy_J"),
                         "fabric_damping_energy_J": energy.get("fabric_damping_energy_J"),
                         "fabric_damping_share": energy.get("fabric_damping_share")})
            item.update(_worst_errors(s.analysis.get("rows", [])))
            seas.append(item)
        return {"scenario": str(self.scenario.path), "case": self.scenario.name,
                "out": str(self.out), "passed": self.passed, "verdict": self.verdict,
                "command": self.command, "database": self.database_source,
                "stage_times_s": self.stage_times, "seas": seas}


def _worst_errors(rows) -> dict:
    """Largest errors of a validation table by kind (None where there is no such row)."""
    out = {}
    for which in ("nonlinear", "fmu"):
        for kind in ("amplitude", "phase", "variance", "power", "rest"):
            errors = [getattr(r, f"error_{which}") for r in rows if r.kind == kind]
            errors = [e for e in errors if e is not None]
            out[f"max_error_{which}_{kind}"] = max(errors) if errors else None
    return out


class _Progress:
    """Per-stage progress lines with wall times on a stream."""

    def __init__(self, stream, total: int):
        self.stream, self.total, self.index = stream, total, 0
        self.times: dict = {}

    def stage(self, name: str):
        progress = self

        class _Stage:
            def __enter__(self):
                progress.index += 1
                self.start = time.perf_counter()
                if progress.stream is not None:
                    print(f"[{progress.index}/{progress.total}] {name} ...",
                          file=progress.stream, flush=True)
                return self

            def __exit__(self, exc_type, exc, tb):
                elapsed = time.perf_counter() - self.start
                progress.times[name] = round(elapsed, 3)
                if progress.stream is not None and exc_type is None:
                    print(f"      {name}: done in {elapsed:.1f} s", file=progress.stream,
                          flush=True)
                return False

        return _Stage()


def fmu_run(path, sea: SeaState, settings: RunSettings, window: float):
    """Co-Simulation run of an exported FMU with FMPy; an xarray Dataset on the run's grid.

    Regular: wave_mode 0 (amplitude, period, ramp). JONSWAP: wave_mode 1 with
    wave_duration = window / REPEAT_FACTOR (repeat period = window, the realisation of
    `bagwec.workflow.simulate.sea_wave` with repeat period = window). Calm: wave_mode 2.
    """
    import fmpy
    import xarray as xr

    from bagwec.fmu.description import OUTPUTS
    from bagwec.timedomain.waves import REPEAT_FACTOR

    start = {"step_size": settings.fmu_step, "ramp_time": sea.ramp}
    if sea.kind == "regular":
        start.update(wave_mode=0, wave_amplitude=sea.amplitude, wave_period=sea.period)
    elif sea.kind == "jonswap":
        start.update(wave_mode=1, hs=sea.hs, tp=sea.tp, gamma=sea.gamma, seed=sea.seed,
                     wave_duration=window / REPEAT_FACTOR)
    else:
        start.update(wave_mode=2)
    names = [name for name, _, _ in OUTPUTS]
    result = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=settings.duration,
                               output_interval=settings.dt, start_values=start, output=names)
    t = np.asarray(result["time"], dtype=float)
    grid = settings.dt * np.arange(int(round(settings.duration / settings.dt)) + 1)
    data = {}
    for name, unit, description in OUTPUTS:
        values = np.asarray(result[name], dtype=float)
        if t.size != grid.size or np.max(np.abs(t - grid[:t.size])) > 1e-9:
            values = np.interp(grid, t, values)
        data[name] = ("time", values[:grid.size], {"long_name": description, "units": unit})
    ds = xr.Dataset(data, coords={"time": ("time", grid, {"units": "s"})})
    if not all(np.all(np.isfinite(ds[v].values)) for v in ds.data_vars):
        raise RuntimeError("FMU run: non-finite output")
    return ds


def _settings_for(scenario, shorten: bool, overrides: dict | None):
    from dataclasses import replace

    settings = run_settings(scenario)
    seas = sea_states(scenario)
    if shorten:
        ramp = max([s.ramp for s in seas if s.kind != "calm"] or [0.0])
        root = scenario.length_scale ** 0.5  # a [scale] scenario: Froude-scaled times
        settings = settings.shortened(window=40.0 * root,
                                      transient=max(12.0 * root, ramp + 4.0 * root))
        if settings.transient < ramp:
            settings = replace(settings, transient=ramp)
    if overrides:
        settings = replace(settings, **overrides)
    return settings, seas


def run(scenario_path, out=None, *, shorten: bool = False, overrides: dict | None = None,
        max_seas: int | None = None, stream=sys.stderr, plots: bool = True) -> RunOutcome:
    """Run a scenario end to end and write its run folder.

    Parameters
    ----------
    scenario_path : path
        Case file with optional ``[sea]`` and ``[run]`` sections (`bagwec.config.runspec`).
    out : path, optional
        Run folder (default ``runs/<scenario stem>``).
    shorten : bool
        Short window and transient (tests, quick looks; `RunSettings.shortened`).
    overrides : dict, optional
        `RunSettings` fields replacing the file's (e.g. ``{"fmu": False}``).
    max_seas : int, optional
        Run only the first ``max_seas`` sea states of a sweep.
    stream : file or None
        Where the per-stage progress goes (None: silent).
    plots : bool
        Write the PNG plots.

    Returns
    -------
    RunOutcome
        Also written: ``timeseries.nc``, ``report.md``, ``summary.json``, PNGs.
    """
    if max_seas is not None and (isinstance(max_seas, bool) or int(max_seas) != max_seas
                                 or max_seas < 1):
        raise ValueError(f"--max-seas = {max_seas!r}: must be an integer >= 1")
    scenario = load_scenario(scenario_path)
    settings, seas = _settings_for(scenario, shorten, overrides)
    if max_seas is not None:
        seas = seas[:max_seas]
    database = settings_database(scenario, settings) if settings.hydro == "bem" else None
    case = assemble(scenario, hydro=settings.hydro, database=database,
                    progress=stream is not None)
    destination = Path(out) if out is not None else Path("runs") / Path(scenario_path).stem
    command = command_line(scenario_path, destination, shorten=shorten, overrides=overrides,
                           max_seas=max_seas)
    folder = OutputFolder(destination)  # checks the path before any work
    with folder as work:
        outcome = RunOutcome(case=case, settings=settings, out=work, command=command)
        prog = _Progress(stream, len(STAGES))
        if stream is not None:
            print(f"bagwec run {scenario_path}: case {scenario.name}, {len(seas)} sea "
                  f"state(s), {settings.duration:g} s each -> {destination}", file=stream,
                  flush=True)
        with prog.stage("statics"):
            _stage_statics(outcome)
        with prog.stage("hydrodynamics"):
            _stage_hydro(outcome)
        with prog.stage("linear model"):
            _stage_linear(outcome)
        with prog.stage("radiation fit"):
            _stage_fit(outcome)
        with prog.stage("time domain (compiled)"):
            if outcome.model is not None:
                for sea in seas:
                    outcome.seas.append(_stage_time_domain(outcome, sea, stream))
        with prog.stage("FMU"):
            _stage_fmu(outcome, stream)
        with prog.stage("validation and output"):
            _stage_validation(outcome)
            outcome.stage_times = dict(prog.times)
            _write_outputs(outcome, plots)
        outcome.stage_times = dict(prog.times)
        from bagwec.workflow.report import write_report

        outcome.files["report"] = write_report(outcome, work / "report.md")
        # from here on the outcome names the final folder; summary.json is written last
        outcome.files = {k: destination / Path(v).relative_to(work)
                         for k, v in outcome.files.items()}
        if outcome.fmu_export is not None:
            outcome.fmu_export = replace(outcome.fmu_export, path=outcome.files["fmu"])
        outcome.out = destination
        (work / "summary.json").write_text(dumps(outcome.summary()) + "\n")
        outcome.files["summary"] = destination / "summary.json"
        folder.commit()
    if stream is not None:
        print(f"validation: {outcome.verdict.upper()}; report {destination / 'report.md'}",
              file=stream, flush=True)
    return outcome


def command_line(scenario_path, out, *, shorten: bool = False, overrides: dict | None = None,
                 max_seas: int | None = None) -> str:
    """The ``bagwec run`` command equivalent to a `run` call (quoted for a POSIX shell).

    Overrides that have no command-line option are appended as a comment.
    """
    args = ["bagwec", "run", str(scenario_path), "--out", str(out)]
    rest = dict(overrides or {})
    if shorten:
        args.append("--short")
    if rest.get("fmu") is False:
        args.append("--no-fmu")
        rest.pop("fmu")
    if max_seas is not None:
        args += ["--max-seas", str(max_seas)]
    line = shlex.join(args)
    if rest:
        line += "  # library call with overrides " + ", ".join(f"{k}={v!r}"
                                                              for k, v in sorted(rest.items()))
    return line


def _stage_statics(outcome: RunOutcome) -> None:
    outcome.case.equilibrium
    outcome.case.trajectory


def _stage_hydro(outcome: RunOutcome) -> None:
    if outcome.case.database is None:
        outcome.notes.append(f"hydro = {outcome.case.hydro}: no BEM database, so no "
                             "frequency-domain model and no linear validation")


def _stage_linear(outcome: RunOutcome) -> None:
    outcome.case.response


def _stage_fit(outcome: RunOutcome) -> None:
    case = outcome.case
    case.radiation_fit
    if not case.case.inflated:
        outcome.notes.append(f"case {case.name}: deflated bag (no air, no PTO): the "
                             "nonlinear model, the time-domain runs and the FMU need an "
                             "inflated bag, so this run stops after the linear model (rigid "
                             "device RAOs)")
        return
    case.nonlinear


def _stage_time_domain(outcome: RunOutcome, sea: SeaState, stream) -> SeaResult:
    settings = outcome.settings
    sim = simulate_case(outcome.case, sea, duration=settings.duration, dt=settings.dt,
                        rtol=settings.rtol, atol=settings.atol, compiled=True,
                        repeat_period=settings.window)
    result = SeaResult(sea=sea, nonlinear=sim.dataset, status=sim.status, limit=sim.limit,
                       limit_time=sim.limit_time, wall_time_s=sim.wall_time_s,
                       components=sim.wave if sea.kind == "jonswap" else None)
    if stream is not None:
        extra = "" if sim.status == "ok" else f" STOPPED: {sim.limit} at {sim.limit_time:.3f} s"
        print(f"      {sea.label}: {settings.duration:g} s simulated in {sim.wall_time_s:.1f} s"
              f" ({settings.duration / max(sim.wall_time_s, 1e-9):.0f}x real time, compiled "
              f"right-hand side){extra}", file=stream, flush=True)
    return result


def _stage_fmu(outcome: RunOutcome, stream) -> None:
    if outcome.model is None:
        return
    if not outcome.settings.fmu:
        outcome.notes.append("FMU not run ([run] fmu = false, or --no-fmu)")
        return
    path = outcome.out / f"{model_identifier_for(outcome.case.name)}.fmu"
    # force: an unstable mean equilibrium is exported (with a warning) as before; the run
    # itself grades what the FMU does
    outcome.fmu_export = export_case(outcome.case, path, force=True)
    outcome.files["fmu"] = path
    for result in outcome.seas:
        start = time.perf_counter()
        try:
            result.fmu = fmu_run(path, result.sea, outcome.settings, outcome.settings.window)
            result.fmu_status = "ok"
        except Exception as exc:  # an FMU failure is a validation result, not a crash
            result.fmu_status = f"failed: {type(exc).__name__}: {exc}"
        result.fmu_wall_time_s = time.perf_counter() - start
        if stream is not None:
            print(f"      FMU {result.sea.label}: {result.fmu_status} in "
                  f"{result.fmu_wall_time_s:.1f} s", file=stream, flush=True)


def _stage_validation(outcome: RunOutcome) -> None:
    from bagwec.validation.analysis import (
        analyse_calm,
        analyse_irregular,
        analyse_regular,
        linear_transfer,
    )

    settings = outcome.settings
    for result in outcome.seas:
        energy = _energy(result, settings)
        if result.status != "ok":
            result.analysis = {"energy": energy} if energy is not None else {}
            continue
        runs = {"nonlinear": result.nonlinear, "fmu": result.fmu}
        sea = result.sea
        graded = sea.amplitude_scale <= settings.linear_check_max_amplitude
        has_linear = outcome.linear is not None and outcome.linear.model.has_air
        if sea.kind == "calm":
            result.analysis = analyse_calm(runs, settings)
        elif not has_linear:
            result.analysis = {"rows": [], "mean_power": {
                "nonlinear": float(np.mean(result.nonlinear["pto_power"].values))}}
        elif sea.kind == "jonswap":
            transfer = linear_transfer(outcome.linear, result.components.omega)
            result.analysis = analyse_irregular(result.components, transfer, runs,
                                                settings.window, settings, graded)
        else:
            transfer = linear_transfer(outcome.linear, [2 * math.pi / sea.period])
            result.analysis = analyse_regular(sea, transfer, runs, settings.window, settings,
                                              graded)
        result.analysis["graded"] = graded
        result.analysis["energy"] = energy


def _energy(result: SeaResult, settings: RunSettings) -> dict | None:
    """`energy_budget` of the nonlinear run over the analysis window (a run stopped at a
    validity limit: over what it reached past the transient; None if nothing)."""
    from bagwec.validation.analysis import energy_budget

    ds = result.nonlinear
    if ds is None or ds.sizes["time"] < 2:
        return None
    t = ds["time"].values
    window = settings.window if result.status == "ok" else float(t[-1]) - settings.transient
    if window < 2 * float(t[1] - t[0]):
        return None
    return energy_budget(t, ds["pto_power"].values, ds["damping_power"].values, window)


def _write_outputs(outcome: RunOutcome, plots: bool) -> None:
    from bagwec.plotting.run import write_plots

    path = outcome.out / "timeseries.nc"
    if path.exists():
        path.unlink()
    if not outcome.seas:
        if plots:
            outcome.files.update(write_plots(outcome))
        return
    many = len(outcome.seas) > 1
    for i, result in enumerate(outcome.seas):
        ds = result.nonlinear.drop_vars("state", errors="ignore")
        if result.fmu is not None:
            n = ds.sizes["time"]
            for name in result.fmu.data_vars:
                ds[f"fmu_{name}"] = ("time", result.fmu[name].values[:n],
                                     dict(result.fmu[name].attrs))
        ds.attrs.update(sea=result.sea.label, sea_kind=result.sea.kind,
                        fmu_status=result.fmu_status, scenario=str(outcome.scenario.path))
        ds.attrs = {k: (int(v) if isinstance(v, bool) else ("none" if v is None else v))
                    for k, v in ds.attrs.items()}
        if many:
            ds.to_netcdf(path, mode="a" if i else "w", group=f"sea_{i:02d}")
        else:
            ds.to_netcdf(path)
    outcome.files["timeseries"] = path
    if plots:
        outcome.files.update(write_plots(outcome))
