"""FMU benchmark: export cost and a 3-hour JONSWAP run of case M through Co-Simulation in fmpy.

Prints the generated C size, the gcc compile time, the FMU size, the state count, and for
the CS run the wall time and real-time factor (issue 12 target >= 2000) at the default internal step
and a finer one; then the cost of every fmi2DoStep of the 3-hour sea (a ctypes loop calling
fmi2DoStep alone, each call timed: initialisation, first, median, 99.99th percentile and
worst step) and the accuracy of Co-Simulation at the default step against Model Exchange
(fmpy CVode, rtol 1e-9) over the first --accuracy-window seconds.
Hydrodynamics: the case's BEM database (bagwec/hydro/data/hydro_M.nc when present,
else the cache) with its radiation fit (``--radiation-fit``, default the scenario's:
spectral-factor); ``--hydro synthetic`` avoids BEM.

    python benchmarks/bench_fmu.py [--hydro bem|strip|synthetic] [--duration 10800]
        [--radiation-fit spectral-factor|common-pole]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

from bagwec.config.runspec import RADIATION_FITS
from bagwec.fmu.export import export_fmu, model_identifier_for
from bagwec.workflow.case import assemble

REPO = Path(__file__).resolve().parents[1]


def export_only(path: Path) -> None:
    """Export case M (BEM) to path (for --fmu runs)."""
    database = REPO / "src" / "bagwec" / "hydro" / "data" / "hydro_M.nc"
    model = assemble(REPO / "scenarios" / "case_M.toml", hydro="bem", database=database).nonlinear
    export_fmu(model, path, model_identifier=model_identifier_for(model.case.name))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hydro", default="bem", choices=("bem", "strip", "synthetic"))
    parser.add_argument("--duration", type=float, default=10800.0)
    parser.add_argument("--output-interval", type=float, default=0.1)
    parser.add_argument("--accuracy-window", type=float, default=300.0)
    parser.add_argument("--radiation-fit", default=None, choices=RADIATION_FITS)
    parser.add_argument("--steps", default="0.025,0.01",
                        help="largest internal ETD2RK steps [s], comma separated")
    args = parser.parse_args()
    database = REPO / "src" / "bagwec" / "hydro" / "data" / "hydro_M.nc"
    t0 = time.perf_counter()
    case = assemble(REPO / "scenarios" / "case_M.toml", hydro=args.hydro,
                    database=database if args.hydro == "bem" and database.exists() else None,
                    radiation_method=args.radiation_fit)
    model = case.nonlinear
    fit = "" if args.hydro != "bem" else f", {case.radiation_fit.report.method} fit"
    print(f"model build ({args.hydro} hydrodynamics{fit}): {time.perf_counter() - t0:.1f} s, "
          f"{model.n_x} states ({model.n_r} radiation)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case_M.fmu"
        t0 = time.perf_counter()
        res = export_fmu(model, path, model_identifier=model_identifier_for(model.case.name))
        print(f"export: {time.perf_counter() - t0:.1f} s in all; generated C "
              f"{res.generated_c_bytes / 1e6:.2f} MB; gcc -O2 compile time "
              f"{res.compile_time_s:.1f} s; FMU size {res.fmu_bytes / 1e6:.2f} MB")
        for step in (float(s) for s in args.steps.split(",")):
            start = {"wave_mode": 1, "hs": 0.04, "tp": 1.6, "gamma": 3.3, "seed": 1,
                     "ramp_time": 10.0, "wave_duration": args.duration, "step_size": step}
            t0 = time.perf_counter()
            out = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=args.duration,
                               output_interval=args.output_interval, start_values=start,
                               output=["eta", "z_float", "pto_power"])
            wall = time.perf_counter() - t0
            done = out["time"][-1]
            print(f"CS JONSWAP Hs 0.04 m Tp 1.6 s, {done:.0f} s simulated, step {step} s, "
                  f"output every {args.output_interval} s: wall {wall:.1f} s, real-time "
                  f"factor {done / wall:.0f}; mean PTO power {np.mean(out['pto_power']):.4g} W,"
                  f" Hs(eta) {4 * np.std(out['eta']):.4f} m")
        start = {"wave_mode": 1, "hs": 0.04, "tp": 1.6, "gamma": 3.3, "seed": 1,
                 "ramp_time": 10.0, "wave_duration": args.duration}
        step_costs(path, start, args.duration, args.output_interval)
        accuracy(path, start, args.accuracy_window, args.output_interval)


def step_costs(path: Path, start: dict, duration: float, h: float) -> None:
    """Each fmi2DoStep of a Co-Simulation run timed alone (perf_counter_ns around the
    ctypes call, no output read): the real-time budget of one communication step."""
    import ctypes

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    folder = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    vr = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0, stopTime=duration)
    fmu.enterInitializationMode()
    for k, v in start.items():
        ref, kind = vr[k]
        if kind == "Integer":
            fmu.setInteger([ref], [int(v)])
        else:
            fmu.setReal([ref], [float(v)])
    t0 = time.perf_counter_ns()
    fmu.exitInitializationMode()
    init_ms = (time.perf_counter_ns() - t0) / 1e6
    n = round(duration / h)
    cost, cpu = np.empty(n), np.empty(n)
    do_step, comp = fmu.fmi2DoStep, fmu.component
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    for i in range(n):
        c0 = cpu_clock()
        t0 = clock()
        status = do_step(comp, ctypes.c_double(i * h), ctypes.c_double(h), 1)
        cost[i] = clock() - t0
        cpu[i] = cpu_clock() - c0
        if status != 0:
            raise RuntimeError(f"fmi2DoStep returned {status} at t = {i * h} s")
    fmu.terminate()
    fmu.freeInstance()
    us = cost / 1e3
    print(f"fmi2DoStep costs, JONSWAP {duration:.0f} s, communication step {h} s, "
          f"{n} calls: fmi2ExitInitializationMode {init_ms:.0f} ms; first {us[0]:.0f} us, "
          f"median {np.median(us):.1f} us, 99.99th percentile {np.percentile(us, 99.99):.0f} "
          f"us, worst {us.max():.0f} us (at t = {np.argmax(us) * h:.1f} s); sum "
          f"{us.sum() / 1e6:.2f} s = real-time factor {duration / (us.sum() / 1e6):.0f}")
    us = cpu / 1e3  # CPU time of the thread: without the waits of a busy machine
    print(f"  the same, CPU time of the thread per call: first {us[0]:.0f} us, median "
          f"{np.median(us):.1f} us, 99.99th percentile {np.percentile(us, 99.99):.0f} us, "
          f"worst {us.max():.0f} us (at t = {np.argmax(us) * h:.1f} s); sum "
          f"{us.sum() / 1e6:.3f} s (the sum least moved by other load on the machine)")


def accuracy(path: Path, start: dict, window: float, h: float) -> None:
    """Co-Simulation at the default step against Model Exchange at rtol 1e-9."""
    names = ["z_float", "z_bottom", "p1", "p2", "tension", "pto_power"]
    kw = {"start_values": {**start, "wave_duration": start["wave_duration"]},
          "stop_time": window, "output_interval": h, "output": names}
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", **kw)
    me = simulate_fmu(str(path), fmi_type="ModelExchange", relative_tolerance=1e-9, **kw)
    n = min(len(cs), len(me))
    parts = []
    for k in names:
        ref = me[k][:n]
        scale = np.max(np.abs(ref - ref[0])) if k == "tension" else np.max(np.abs(ref))
        parts.append(f"{k} {np.max(np.abs(cs[k][:n] - ref)) / scale:.2%}")
    p_cs, p_me = np.mean(cs["pto_power"][:n]), np.mean(me["pto_power"][:n])
    print(f"CS (default step) vs ME rtol 1e-9, first {window:.0f} s: max error / range: "
          + ", ".join(parts) + f"; mean power {p_cs:.5g} W vs {p_me:.5g} W "
          f"({p_cs / p_me - 1:+.2%})")


if __name__ == "__main__":
    main()
