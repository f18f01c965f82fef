"""Run the controlled-WEC SSP (`bagwec.fmu.ssp`) in three co-simulation engines.

- `run_ecospy`: Ecos (ecospy ``EcosSimulation(ssp_path=...)``, parameter set
  `bagwec.fmu.ssp.PARAMETER_SET` applied by ``init``);
- `run_libcosimpy`: the Open Simulation Platform's libcosim (libcosimpy
  ``CosimExecution.from_ssp_file`` with the fixed step; the first parameter set of each
  component is applied by libcosim itself);
- `run_fmpy`: a plain master loop over fmpy's ``FMU2Slave`` (`bagwec.fmu.ssp.read_ssp`
  gives the FMUs, the parameter values and the connections): at each communication point
  t_k = k dt read the WEC's p1, p2 and the controller's pto_control, set them as the
  connected inputs, then doStep both from t_k (Jacobi).

All three are Jacobi masters: every FMU steps from t_k with the outputs of t_k (libcosim's
``fixed_step_algorithm`` steps all simulators, then transfers the connections; Ecos the
same). The controller's output does not depend on its current inputs (a one-sample delay),
so the order of the doSteps does not matter within a Jacobi step; a Gauss-Seidel master
would feed the controller's u_k+1 back over [t_k, t_k+1) instead. `controller_consistent`
checks a run against the law: pto_control(t_k+1) must be the law's output for the recorded
p1(t_k) - p2(t_k).

Each returns the same `xarray.Dataset`: coordinate ``time`` [s] (t_0 .. t_N: the initialised
state, then after each step) and ``p1``, ``p2`` [Pa], ``pto_control`` [1], ``pto_power`` [W],
``z_float`` [m], with units.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from bagwec.fmu.ssp import CONTROLLER, PARAMETER_SET, WEC, read_ssp

__all__ = ["ENGINES", "RECORDED", "SAMPLING", "run_ecospy", "run_libcosimpy", "run_fmpy",
           "run_engine", "cosim_dataset", "mean_power", "controller_consistent"]

#: When the outputs at t_k are read: "left" after the doStep that ended at t_k, before the
#: inputs change (libcosim); "right" after the inputs of [t_k, t_k+1) are set (Ecos reads
#: its outputs again after every transfer). They differ only in outputs with direct
#: feedthrough of pto_control (pto_power, mass_flow) at the samples where it switched.
SAMPLING = {"left": "outputs at t_k with the input of [t_k-1, t_k) (left limit)",
            "right": "outputs at t_k with the input of [t_k, t_k+1) (right limit)"}
#: (component, variable, unit) recorded after every step, in Dataset order.
RECORDED = ((WEC, "p1", "Pa"), (WEC, "p2", "Pa"), (CONTROLLER, "pto_control", "1"),
            (WEC, "pto_power", "W"), (WEC, "z_float", "m"))


def _steps(system, duration):
    duration = system.stop_time if duration is None else float(duration)
    if duration is None or not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be > 0 [s] (or a stopTime in the "
                         "SSP)")
    n = int(round(duration / system.step_size))
    if n < 1:
        raise ValueError(f"duration = {duration!r} s: shorter than one communication step "
                         f"{system.step_size} s")
    return n


def cosim_dataset(rows, dt: float, engine: str, ssp_path, sampling: str):
    """The Dataset of the recorded rows (t_0 .. t_N, `RECORDED` order); ``sampling``
    (`SAMPLING`) is the attribute ``pto_power_sampling``."""
    import xarray as xr

    rows = np.asarray(rows, dtype=float)
    time = dt * np.arange(rows.shape[0])
    data = {name: ("time", rows[:, i], {"units": unit})
            for i, (_, name, unit) in enumerate(RECORDED)}
    ds = xr.Dataset(data, coords={"time": ("time", time, {"units": "s"})})
    ds.attrs.update(engine=engine, ssp=str(Path(ssp_path).name), communication_step_s=dt,
                    pto_power_sampling=sampling)
    return ds


def run_ecospy(ssp_path, duration: float | None = None):
    """The SSP in Ecos (ecospy): `cosim_dataset`."""
    from ecospy import EcosSimulation

    system = read_ssp(ssp_path)
    n = _steps(system, duration)
    sim = EcosSimulation(step_size=system.step_size, ssp_path=str(ssp_path))
    try:
        sim.init(parameter_set=PARAMETER_SET)
        _check_applied(system, lambda comp, name, kind: (
            sim.get_integer(f"{comp}::{name}") if kind == "Integer"
            else sim.get_real(f"{comp}::{name}")), "ecospy")
        rows = [[sim.get_real(f"{c}::{v}") for c, v, _ in RECORDED]]
        for _ in range(n):
            sim.step()
            rows.append([sim.get_real(f"{c}::{v}") for c, v, _ in RECORDED])
        if not math.isclose(sim.get_time(), n * system.step_size, rel_tol=1e-9):
            raise RuntimeError(f"ecospy: time {sim.get_time()} s after {n} steps of "
                               f"{system.step_size} s")
        sim.terminate()
    finally:
        sim.free()
    return cosim_dataset(rows, system.step_size, "ecospy", ssp_path, "right")


def _check_applied(system, get, engine: str):
    """Every parameter value of the SSP is the one the engine set (ValueError naming it):
    an engine that silently drops or misreads a value would run another sea."""
    for comp, values in system.parameters.items():
        for name, (kind, value) in values.items():
            got = get(comp, name, kind)
            if got != value:
                raise RuntimeError(f"{engine}: {comp}.{name} = {got!r} after initialisation, "
                                   f"the SSP sets {value!r}")


def run_libcosimpy(ssp_path, duration: float | None = None):
    """The SSP in libcosim (libcosimpy): `cosim_dataset`.

    Recorded by libcosim's time-series observer (from the initialised state, step 0);
    libcosimpy 0.0.6 drops the last sample of a read that starts at step 0 (it counts the
    step numbers equal to 0 as unfilled), so t_N comes from a last-value observer."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    system = read_ssp(ssp_path)
    n = _steps(system, duration)
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(ssp_path=str(ssp_path),
                                      step_size=int(round(system.step_size * 1e9)))
    series = CosimObserver.create_time_series(buffer_size=n + 16)
    last = CosimObserver.create_last_value()
    ex.add_observer(observer=series)
    ex.add_observer(observer=last)
    refs = {}
    for comp in (WEC, CONTROLLER):
        idx = ex.slave_index_from_instance_name(comp)
        refs[comp] = (idx, {v.name.decode(): v.reference for v in ex.slave_variables(idx)})
    for comp, var, _ in RECORDED:
        idx, vr = refs[comp]
        series.start_time_series(slave_index=idx, value_reference=vr[var],
                                 variable_type=CosimVariableType.REAL)
    if not ex.step(step_count=n):
        raise RuntimeError(f"libcosimpy: the {n} steps failed")

    def get(comp, name, kind):
        idx, vr = refs[comp]
        if kind == "Integer":
            return last.last_integer_values(slave_index=idx, variable_references=[vr[name]])[0]
        return last.last_real_values(slave_index=idx, variable_references=[vr[name]])[0]

    _check_applied(system, get, "libcosimpy")
    columns = []
    for comp, var, _ in RECORDED:
        idx, vr = refs[comp]
        times, steps, values = series.time_series_real_samples(
            slave_index=idx, value_reference=vr[var], from_step=0, sample_count=n + 1)
        if list(steps) != list(range(n)):
            raise RuntimeError(f"libcosimpy: time series of {comp}.{var}: steps "
                               f"{list(steps)[:3]}... ({len(steps)}), expected 0..{n - 1}")
        columns.append([*values, get(comp, var, "Real")])
    return cosim_dataset(np.array(columns).T, system.step_size, "libcosimpy", ssp_path, "left")


def run_fmpy(ssp_path, duration: float | None = None, *, sampling: str = "left"):
    """The SSP in a plain fmpy master loop (Jacobi, fixed step): `cosim_dataset`.

    ``sampling``: "left" records the outputs after each doStep, before the new inputs are
    set (libcosim's observers); "right" after the inputs of t_k are set (Ecos).
    """
    if sampling not in SAMPLING:
        raise ValueError(f"sampling = {sampling!r}: must be one of {', '.join(SAMPLING)}")
    import zipfile

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    system = read_ssp(ssp_path)
    n = _steps(system, duration)
    dt = system.step_size
    tmp = Path(tempfile.mkdtemp(prefix="bagwec_cosim_"))
    slaves = {}
    try:
        with zipfile.ZipFile(ssp_path) as zf:
            for comp, member in system.fmus.items():
                fmu = tmp / f"{comp}.fmu"
                fmu.write_bytes(zf.read(member))
                md = read_model_description(str(fmu))
                unzipped = extract(str(fmu), os.fspath(tmp / comp))
                vr = {v.name: v.valueReference for v in md.modelVariables}
                s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                              modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=comp)
                s.instantiate()
                slaves[comp] = (s, vr)
                s.setupExperiment(startTime=0.0)
                for name, (kind, value) in system.parameters.get(comp, {}).items():
                    if kind == "Integer":
                        s.setInteger([vr[name]], [value])
                    else:
                        s.setReal([vr[name]], [value])
                s.enterInitializationMode()
                s.exitInitializationMode()
        links = [(slaves[a][0], slaves[a][1][b], slaves[c][0], slaves[c][1][d])
                 for a, b, c, d in system.connections]
        def record():
            return [slaves[c][0].getReal([slaves[c][1][v]])[0] for c, v, _ in RECORDED]

        def transfer():
            values = [src.getReal([out])[0] for src, out, _, _ in links]  # all at t_k
            for (_, _, dst, inp), value in zip(links, values):
                dst.setReal([inp], [value])

        rows = []
        for k in range(n + 1):
            if sampling == "left":
                rows.append(record())
            if k == n:
                if sampling == "right":
                    transfer()
                    rows.append(record())
                break
            transfer()
            if sampling == "right":
                rows.append(record())
            for s, _ in slaves.values():
                s.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
        for s, _ in slaves.values():
            s.terminate()
    finally:
        for s, _ in slaves.values():
            s.freeInstance()
        shutil.rmtree(tmp, ignore_errors=True)
    return cosim_dataset(rows, dt, "fmpy", ssp_path, sampling)


#: engine name -> runner
ENGINES = {"ecospy": run_ecospy, "libcosimpy": run_libcosimpy, "fmpy": run_fmpy}


def run_engine(engine: str, ssp_path, duration: float | None = None):
    """`ENGINES`[engine](ssp_path, duration)."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINES)}")
    return ENGINES[engine](ssp_path, duration)


def mean_power(ds, period: float, *, n_periods: int | None = None) -> float:
    """Mean of ``pto_power`` [W] over the last whole wave periods of the run (all of them
    after the first quarter of the run, or the last ``n_periods``)."""
    t = ds["time"].values
    dt = float(t[1] - t[0])
    span = t[-1] - t[0]
    whole = int((0.75 * span) // period) if n_periods is None else int(n_periods)
    if whole < 1:
        raise ValueError(f"run of {span:g} s: shorter than one period {period:g} s")
    n = int(round(whole * period / dt))
    return float(np.mean(ds["pto_power"].values[-n:]))


def controller_consistent(ds, controller) -> int:
    """How many recorded pto_control(t_k+1) differ from the law fed with the recorded
    p1(t_k) - p2(t_k), k = 0 .. N-1 (0 for a Jacobi master with a one-sample delay).

    ``controller``: an object with ``reset()`` and ``sample(dp) -> next output`` in the
    units of pto_control (the law of `bagwec.fmu.controller`)."""
    dp = ds["p1"].values - ds["p2"].values
    u = ds["pto_control"].values
    controller.reset()
    expected = np.array([controller.sample(float(x)) for x in dp[:-1]])
    return int(np.count_nonzero(expected != u[1:]))
