"""``bagwec run``: the main job, from a scenario file to a validated run folder.

Stages (each timed and reported on stderr as it finishes):

1. statics: the case's mean equilibrium and the S trajectory (`bagwec.statics`,
   `bagwec.trajectory`);
2. hydrodynamics: the BEM database of that equilibrium: ``[run] database``, else the
   committed reference database ``tests/data/hydro_<case>.nc`` when its content hash
   matches, else the cache (computed if missing: minutes of BEM) (`bagwec.hydro`);
3. linear model: the frequency-domain model Y x = F and its RAOs (`bagwec.frequency`,
   `bagwec.response`);
4. radiation fit: the MIMO state space (`bagwec.radiation.fit_database`) and the nonlinear
   CasADi model built on it (`bagwec.model.build_model`);
5. time domain: one CVODES run of the nonlinear model per sea state (`bagwec.simulate`);
6. FMU: export (`bagwec.fmu.export_fmu`) and a Co-Simulation run of the same seas with
   FMPy (the FMU draws the same JONSWAP realisation from the same seed);
7. validation and output: `bagwec.validation`, ``timeseries.nc``, PNG plots
   (`bagwec.runplots`), ``report.md`` (`bagwec.report`), ``summary.json``.

The irregular sea is the FMU's realisation (`bagwec.fmu.fmu_sea`) with a repeat period equal
to the analysis window, so that the linear prediction of the window's mean power is the
spectral sum over the components (`bagwec.validation`).

Depends on: scenario, runspec, statics, trajectory, hydro, frequency, response, radiation,
model, simulate, waves, fmu, validation, runplots, report.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bagwec.config.runspec import RunSettings, SeaState, run_settings, sea_states

__all__ = ["RunOutcome", "SeaResult", "run", "resolve_database", "reference_database_dir",
           "reference_database",
           "fmu_run", "STAGES"]

STAGES = ("statics", "hydrodynamics", "linear model", "radiation fit", "time domain", "FMU",
          "validation and output")
_FMU_REPEAT_FACTOR = 1.05  # bagwec.fmu.fmu_sea: repeat period = 1.05 wave_duration


@dataclass
class SeaResult:
    """One sea state of a run: the runs, their status and the validation."""

    sea: SeaState
    nonlinear: object = None            # xarray Dataset
    fmu: object = None                  # xarray Dataset or None
    status: str = "ok"                  # ok, limit, integration_failure
    limit: str | None = None
    limit_time: float | None = None
    fmu_status: str = "not run"
    wall_time_s: float = 0.0
    fmu_wall_time_s: float = 0.0
    analysis: dict = field(default_factory=dict)
    components: object = None           # WaveComponents of an irregular sea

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
    """What `run` produced."""

    scenario: object
    settings: RunSettings
    out: Path
    equilibrium: object = None
    trajectory: object = None
    database: object = None
    database_source: str = ""
    linear: object = None               # (LinearModel, HydroCoefficients)
    response: object = None             # xarray Dataset of the RAOs
    fit: object = None                  # RadiationFit
    model: object = None                # BagModel
    excitation: object = None
    fmu_export: object = None
    seas: list = field(default_factory=list)
    stage_times: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Every sea state ran to the end and every graded row passes."""
        return all(s.passed is not False for s in self.seas)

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
            item.update(_worst_errors(s.analysis.get("rows", [])))
            seas.append(item)
        return {"scenario": str(self.scenario.path), "case": self.scenario.name,
                "out": str(self.out), "passed": self.passed, "database": self.database_source,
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


def reference_database_dir() -> Path:
    """``tests/data`` of the source checkout (the committed reference BEM databases)."""
    from bagwec.hydro.bem import reference_database_dirs

    return reference_database_dirs()[-1]


def reference_database(case_name: str, eq) -> Path | None:
    """``tests/data/hydro_<case>.nc`` if it exists and its content hash is ``eq``'s, else None.

    The hash (`bagwec.hydro.content_hash`) covers the equilibrium, the frequencies and the
    mesh resolution, so a stale reference database is never used.
    """
    from bagwec.hydro import bem as hydro

    path = reference_database_dir() / f"hydro_{case_name}.nc"
    if not path.is_file():
        return None
    key = hydro.content_hash(eq, hydro.default_omegas(), hydro._resolution(
        hydro.bmesh.DEFAULT_N_SECTORS, hydro.bmesh.DEFAULT_PANEL_SIZE,
        hydro.bmesh.DEFAULT_PANELS_PER_ELEMENT))
    with hydro.load_database(path) as ds:
        current = ds.attrs.get("content_hash") == key
    return path if current else None


def resolve_database(scenario, eq, settings: RunSettings, *, progress: bool = False):
    """The BEM database of a scenario's equilibrium and where it came from.

    Order: ``[run] database`` (relative to the scenario file); the committed reference
    database ``tests/data/hydro_<case>.nc`` if its content hash equals the equilibrium's;
    the cache (`bagwec.hydro.load_or_compute`, computed if missing).

    Returns
    -------
    (xarray.Dataset, str)
        Paper-convention database and a description of its source.
    """
    from bagwec.hydro import bem as hydro

    if settings.database is not None:
        path = Path(settings.database)
        if not path.is_absolute():
            path = Path(scenario.path).parent / path
        if not path.is_file():
            raise ValueError(f"{scenario.path}: run.database = {settings.database!r}: "
                             f"no such file {path}")
        ds = hydro.load_database(path)
        ds.attrs["database_path"] = str(path)
        return ds, f"file {path}"
    reference = reference_database(scenario.case.name, eq)
    if reference is not None:
        ds = hydro.load_database(reference)
        ds.attrs["database_path"] = str(reference)
        return ds, (f"reference database {reference.name} (content hash "
                    f"{ds.attrs['content_hash'][:12]})")
    ds = hydro.load_or_compute(eq, progress=progress)
    how = "cache" if ds.attrs.get("from_cache") else "computed now (BEM), cached"
    return ds, f"{how}: {ds.attrs.get('database_path')}"


def _irregular_sea(sea: SeaState, omega_db, window: float):
    """The FMU's JONSWAP realisation with repeat period = window (`bagwec.fmu.fmu_sea`)."""
    from bagwec.fmu.export import fmu_sea

    return fmu_sea(omega_db, hs=sea.hs, tp=sea.tp, gamma=sea.gamma, seed=sea.seed,
                   duration=window / _FMU_REPEAT_FACTOR)


def _nonlinear_run(model, excitation, sea: SeaState, components, settings: RunSettings):
    from bagwec.timedomain.integrate import simulate
    from bagwec.timedomain.waves import RegularWave

    if sea.kind == "regular":
        wave = RegularWave(amplitude=sea.amplitude, period=sea.period, ramp_duration=sea.ramp)
    else:
        wave = components
    return simulate(model, duration=settings.duration, dt=settings.dt, wave=wave,
                    excitation=excitation if wave is not None else None,
                    rtol=settings.rtol, atol=settings.atol,
                    ramp_duration=sea.ramp if sea.kind == "jonswap" else None)


def fmu_run(path, sea: SeaState, settings: RunSettings, window: float):
    """Co-Simulation run of an exported FMU with FMPy; an xarray Dataset on the run's grid.

    Regular: wave_mode 0 (amplitude, period, ramp). JONSWAP: wave_mode 1 with
    wave_duration = window / 1.05 (repeat period = window, the realisation of
    `_irregular_sea`). Calm: wave_mode 2 without inputs.
    """
    import fmpy
    import xarray as xr

    from bagwec.fmu.description import OUTPUTS

    start = {"step_size": settings.fmu_step, "ramp_time": sea.ramp}
    if sea.kind == "regular":
        start.update(wave_mode=0, wave_amplitude=sea.amplitude, wave_period=sea.period)
    elif sea.kind == "jonswap":
        start.update(wave_mode=1, hs=sea.hs, tp=sea.tp, gamma=sea.gamma, seed=sea.seed,
                     wave_duration=window / _FMU_REPEAT_FACTOR)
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
        settings = settings.shortened(transient=max(12.0, ramp + 4.0))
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
        Case file with optional ``[sea]`` and ``[run]`` sections (`bagwec.runspec`).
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
    from bagwec.config.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    settings, seas = _settings_for(scenario, shorten, overrides)
    if max_seas is not None:
        seas = seas[:max_seas]
    out = Path(out) if out is not None else Path("runs") / Path(scenario_path).stem
    out.mkdir(parents=True, exist_ok=True)
    outcome = RunOutcome(scenario=scenario, settings=settings, out=out)
    prog = _Progress(stream, len(STAGES))
    if stream is not None:
        print(f"bagwec run {scenario_path}: case {scenario.name}, {len(seas)} sea state(s), "
              f"{settings.duration:g} s each -> {out}", file=stream, flush=True)
    with prog.stage("statics"):
        _stage_statics(outcome)
    with prog.stage("hydrodynamics"):
        _stage_hydro(outcome, stream is not None)
    with prog.stage("linear model"):
        _stage_linear(outcome)
    with prog.stage("radiation fit"):
        _stage_fit(outcome)
    with prog.stage("time domain"):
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

    outcome.files["report"] = write_report(outcome, out / "report.md")
    (out / "summary.json").write_text(json.dumps(_jsonable(outcome.summary()), indent=2) + "\n")
    outcome.files["summary"] = out / "summary.json"
    if stream is not None:
        verdict = "PASS" if outcome.passed else "FAIL"
        print(f"validation: {verdict}; report {out / 'report.md'}", file=stream, flush=True)
    return outcome


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _stage_statics(outcome: RunOutcome) -> None:
    from bagwec.statics.chain import solve_case
    from bagwec.statics.trajectory import trajectory

    sc = outcome.scenario
    outcome.equilibrium = solve_case(sc.device, sc.case)
    outcome.trajectory = trajectory(sc.device)


def _stage_hydro(outcome: RunOutcome, progress: bool) -> None:
    if outcome.settings.hydro == "strip":
        outcome.database_source = "strip estimate (no BEM; development only)"
        outcome.notes.append("hydro = strip: no BEM database, so no frequency-domain model "
                             "and no linear validation")
        return
    outcome.database, outcome.database_source = resolve_database(
        outcome.scenario, outcome.equilibrium, outcome.settings, progress=progress)


def _stage_linear(outcome: RunOutcome) -> None:
    if outcome.database is None:
        return
    from bagwec.frequency.linear import hydro_coefficients, linear_model
    from bagwec.frequency.response import response

    eq = outcome.equilibrium
    model = linear_model(eq, outcome.scenario.case)
    coeffs = hydro_coefficients(outcome.database, model.mode_names, equilibrium=eq)
    outcome.linear = (model, coeffs)
    outcome.response = response(model, coeffs)


def _stage_fit(outcome: RunOutcome) -> None:
    from bagwec.timedomain.integrate import excitation_from_database
    from bagwec.timedomain.model import Hydrodynamics, build_model

    sc, eq = outcome.scenario, outcome.equilibrium
    if not sc.case.inflated:
        outcome.notes.append(f"case {sc.case.name}: deflated bag (no air, no PTO): the "
                             "nonlinear model, the time-domain runs and the FMU need an "
                             "inflated bag, so this run stops after the linear model (rigid "
                             "device RAOs)")
        if outcome.database is not None:
            from bagwec.timedomain.radiation import fit_database

            outcome.fit = fit_database(outcome.database)
        return
    if outcome.database is None:
        from bagwec.workflow.simulate import case_model

        cm = case_model(sc, hydro="strip")
        outcome.model, outcome.excitation = cm.model, cm.excitation
        return
    from bagwec.timedomain.radiation import fit_database

    outcome.fit = fit_database(outcome.database)
    hyd = Hydrodynamics.from_database(outcome.database, fit=outcome.fit)
    outcome.model = build_model(sc.device, sc.case, hyd, equilibrium=eq)
    outcome.excitation = excitation_from_database(outcome.model, outcome.database)


def _stage_time_domain(outcome: RunOutcome, sea: SeaState, stream) -> SeaResult:
    settings = outcome.settings
    result = SeaResult(sea=sea)
    if sea.kind == "jonswap":
        result.components = _irregular_sea(sea, outcome.excitation[0], settings.window)
    sim = _nonlinear_run(outcome.model, outcome.excitation, sea, result.components, settings)
    result.nonlinear = sim.dataset
    result.status, result.limit, result.limit_time = sim.status, sim.limit, sim.limit_time
    result.wall_time_s = sim.wall_time_s
    if stream is not None:
        extra = "" if sim.status == "ok" else f" STOPPED: {sim.limit} at {sim.limit_time:.3f} s"
        print(f"      {sea.label}: {settings.duration:g} s simulated in {sim.wall_time_s:.1f} s"
              f" ({settings.duration / max(sim.wall_time_s, 1e-9):.0f}x real time){extra}",
              file=stream, flush=True)
    return result


def _stage_fmu(outcome: RunOutcome, stream) -> None:
    if outcome.model is None:
        return
    if not outcome.settings.fmu:
        outcome.notes.append("FMU not run ([run] fmu = false, or --no-fmu)")
        return
    from bagwec.fmu.export import export_fmu, model_identifier_for

    identifier = model_identifier_for(outcome.scenario.name)
    path = outcome.out / f"{identifier}.fmu"
    outcome.fmu_export = export_fmu(outcome.model, outcome.excitation, path,
                                    model_identifier=identifier)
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
        if result.status != "ok":
            continue
        runs = {"nonlinear": result.nonlinear, "fmu": result.fmu}
        sea = result.sea
        graded = sea.amplitude_scale <= settings.linear_check_max_amplitude
        has_linear = outcome.linear is not None and outcome.linear[0].has_air
        if sea.kind == "calm":
            result.analysis = analyse_calm(runs, settings)
        elif not has_linear:
            result.analysis = {"rows": [], "mean_power": {
                "nonlinear": float(np.mean(result.nonlinear["pto_power"].values))}}
        elif sea.kind == "jonswap":
            transfer = linear_transfer(*outcome.linear, result.components.omega)
            result.analysis = analyse_irregular(result.components, transfer, runs,
                                                settings.window, settings, graded)
        else:
            transfer = linear_transfer(*outcome.linear, [2 * math.pi / sea.period])
            result.analysis = analyse_regular(sea, transfer, runs, settings.window, settings,
                                              graded)
        result.analysis["graded"] = graded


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
