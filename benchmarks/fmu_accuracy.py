"""Co-Simulation accuracy of the FMU against Model Exchange: the tables of fmu/c/README.md.

For each case (U, M, L: BEM database + radiation fit) and wave period, the largest regular
wave amplitude at which Model Exchange (fmpy CVode, rtol 1e-9) runs valid to the end
(no validity limit, no solver failure) is found by bisection (to --resolution, 2 mm);
Co-Simulation at the default ``step_size`` and communication step --comm (0.025 s) is then
compared with Model Exchange at 1 cm, at half and at 90 % of that amplitude, and under
three ``pto_control`` histories (a step up, a step down, latching-like switching between 0
and 1 twice per wave period). Ramp 5 s, run max(30 s, 5 s + 12 T), compared over the last
four periods:

- power: mean PTO power of CS relative to ME's, as the absorbed energy over the window
  (trapezoids over the communication points; at a ``pto_control`` switch the power jumps,
  and both runs give its values on either side of the switch);
- z_float, z_bottom, p1, p2, tension: largest error over the window as a fraction of the
  signal's amplitude (half its peak-to-peak range), on the communication points.

Targets (issue 12): power and heave within 1 %, p1, p2 and tension within 2 %; a row that
misses one is marked "MISS". For the histories, "sampling" is the error of that
trapezoidal energy of Model Exchange itself against a 1 ms sampling: the part of any
difference that is the quadrature, not the step.

    python benchmarks/fmu_accuracy.py [--cases U,M,L] [--periods 1.0,1.4,2.0]
        [--fmu-dir build/fmu_accuracy] [--comm 0.025] [--no-controls]

The FMUs are exported into --fmu-dir when missing (``--rebuild``: always); the largest
valid amplitudes are kept there in ``amax.json`` (keyed by the FMU's GUID) so that a second
run only repeats the comparisons.
"""

import argparse
import contextlib
import io
import json
import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

REPO = Path(__file__).resolve().parents[1]
NAMES = ["z_float", "z_bottom", "p1", "p2", "tension", "pto_power"]
TOL = {"power": 0.01, "z_float": 0.01, "z_bottom": 0.01, "p1": 0.02, "p2": 0.02,
       "tension": 0.02}
RAMP = 5.0


def fmu_path(folder: Path, case: str, rebuild: bool) -> Path:
    """The FMU of a case (BEM database, radiation fit), exported when missing."""
    path = folder / f"case_{case}.fmu"
    if rebuild or not path.exists():
        from bagwec.fmu.export import export_fmu, model_identifier_for
        from bagwec.workflow.case import assemble

        database = REPO / "src" / "bagwec" / "hydro" / "data" / f"hydro_{case}.nc"
        model = assemble(REPO / "scenarios" / f"case_{case}.toml", hydro="bem",
                         database=database).nonlinear
        folder.mkdir(parents=True, exist_ok=True)
        export_fmu(model, path, model_identifier=model_identifier_for(model.case.name))
        print(f"exported {path}", file=sys.stderr)
    return path


def duration(period: float) -> float:
    return max(30.0, RAMP + 12.0 * period)


def model_exchange(path, start, stop, dt, control=None, events=True, rtol=1e-9):
    """Model Exchange in fmpy (CVode, rtol `rtol`), outputs every dt; control: a
    piecewise-constant pto_control history [(t, value), ...] (fmpy stops the integrator at
    each step). None if it does not reach the stop time (validity limit or solver failure)."""
    kw = {}
    if control:
        rows = [(0.0, control[0][1])]
        for t, v in control[1:]:
            rows += [(t, rows[-1][1]), (t, v)]
        rows.append((stop, rows[-1][1]))
        kw["input"] = np.array(rows, dtype=[("time", float), ("pto_control", float)])
    try:
        # fmpy prints a warning for each input without a signal (the excitation inputs)
        with contextlib.redirect_stdout(io.StringIO()):
            res = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=stop,
                               output_interval=dt, start_values=start, output=NAMES,
                               relative_tolerance=rtol, record_events=events, **kw)
    except Exception:  # noqa: BLE001  (CVode failing: the amplitude is beyond the model)
        return None
    if res["time"][-1] < stop - 1e-9:
        return None
    return {k: np.asarray(res[k]) for k in ["time"] + NAMES}


def co_simulation(path, start, stop, dt, control=None):
    """Co-Simulation in fmpy's FMU2Slave: doStep(t, dt) from 0 to stop, outputs read after
    each step; at a pto_control change the outputs are read before and after setting it
    (two rows at that time, as Model Exchange records an event)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    folder = extract(str(path)) if Path(path).is_file() else str(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    kind = {v.name: v.type for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=stop)
    fmu.enterInitializationMode()
    for k, v in start.items():
        if kind[k] == "Integer":
            fmu.setInteger([vr[k]], [int(v)])
        else:
            fmu.setReal([vr[k]], [float(v)])
    fmu.exitInitializationMode()
    refs = [vr[k] for k in NAMES]
    changes = {round(t / dt): v for t, v in (control or [])}
    n = round(stop / dt)
    times, rows = [], []
    for i in range(n + 1):
        t = i * dt
        times.append(t)
        rows.append(fmu.getReal(refs))
        if i in changes:
            fmu.setReal([vr["pto_control"]], [changes[i]])
            if i > 0:
                times.append(t)
                rows.append(fmu.getReal(refs))
        if i < n:
            fmu.doStep(t, dt)
    fmu.terminate()
    fmu.freeInstance()
    out = np.array(rows)
    return {"time": np.array(times), **{k: out[:, j] for j, k in enumerate(NAMES)}}


def on_grid(res, grid):
    """Rows of res at the times of grid (the first row of a time that has two)."""
    idx = [int(np.flatnonzero(np.abs(res["time"] - g) < 1e-9)[0]) for g in grid]
    return {k: v[idx] for k, v in res.items()}


def energy(res, t0, t1):
    """Trapezoidal integral of pto_power over [t0, t1] on the rows of res (two rows at one
    time: the values either side of a jump, the interval between them has length 0)."""
    t, p = res["time"], res["pto_power"]
    keep = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    t, p = t[keep], p[keep]
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))


def compare(cs, me, t0, t1, dt):
    """Errors of CS against ME on the grid t0..t1 (every dt) and the energy ratio."""
    grid = np.arange(round(t0 / dt), round(t1 / dt) + 1) * dt
    a, b = on_grid(cs, grid), on_grid(me, grid)
    out = {"power": energy(cs, t0, t1) / energy(me, t0, t1) - 1}
    for k in NAMES[:5]:
        out[k] = float(np.max(np.abs(a[k] - b[k])) / (0.5 * np.ptp(b[k])))
    return out


def _down(a: float) -> float:
    """a rounded down to 0.1 mm"""
    return float(np.floor(a * 1e4) / 1e4)


def misses(err):
    return [k for k, tol in TOL.items() if abs(err[k]) > tol]


def largest_valid(path, period, resolution, cache, key):
    """Largest amplitude [m] at which Model Exchange reaches the end of the run (bisection
    between a valid and an invalid amplitude to `resolution`)."""
    if key in cache:
        return cache[key]
    stop = duration(period)

    def valid(a):
        return model_exchange(path, {"wave_amplitude": a, "wave_period": period,
                                     "ramp_time": RAMP}, stop, 0.05) is not None

    lo, hi = 0.0, 0.04
    while valid(hi):
        lo, hi = hi, 2 * hi
        if hi > 1.0:
            raise RuntimeError(f"{key}: valid up to 1 m")
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if valid(mid) else (lo, mid)
    cache[key] = lo
    return lo


def fmt(err):
    return " | ".join(f"{err[k]:+.2%}" if k == "power" else f"{err[k]:.2%}" for k in TOL)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", default="U,M,L")
    parser.add_argument("--periods", default="1.0,1.4,2.0")
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "build" / "fmu_accuracy")
    parser.add_argument("--rebuild", action="store_true")
    parser.add_argument("--comm", type=float, default=0.025,
                        help="communication step [s] (step_size stays at its default)")
    parser.add_argument("--resolution", type=float, default=0.002)
    parser.add_argument("--no-controls", action="store_true")
    args = parser.parse_args()
    cases = args.cases.split(",")
    periods = [float(p) for p in args.periods.split(",")]
    cache_file = args.fmu_dir / "amax.json"
    cache = json.loads(cache_file.read_text()) if cache_file.exists() else {}
    dt = args.comm
    print(f"Co-Simulation (default step_size, communication step {dt} s) against Model "
          "Exchange (CVode rtol 1e-9), regular waves, ramp 5 s, last four periods of "
          "max(30 s, 5 s + 12 T)\n")
    print("| case | T [s] | A [cm] | A / A_max | power | z_float | z_bottom | p1 | p2 | "
          "tension | |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    amax = {}
    failed = 0
    for case in cases:
        path = fmu_path(args.fmu_dir, case, args.rebuild)
        guid = read_model_description(str(path)).guid
        for period in periods:
            key = f"{case} {period} {guid}"
            a_max = largest_valid(path, period, args.resolution, cache, key)
            cache_file.parent.mkdir(parents=True, exist_ok=True)
            cache_file.write_text(json.dumps(cache, indent=1))
            amax[case, period] = a_max
            stop = duration(period)
            for a in sorted({0.01, _down(0.5 * a_max), _down(0.9 * a_max)}):
                start = {"wave_amplitude": a, "wave_period": period, "ramp_time": RAMP}
                me = model_exchange(path, start, stop, dt)
                cs = co_simulation(path, start, stop, dt)
                err = compare(cs, me, stop - 4 * period, stop, dt)
                bad = misses(err)
                failed += bool(bad)
                print(f"| {case} | {period} | {100 * a:.1f} | {a / a_max:.0%} | {fmt(err)} | "
                      f"{'MISS ' + ', '.join(bad) if bad else 'ok'} |", flush=True)
    print("\nLargest valid amplitude A_max (Model Exchange reaches the end of the run; "
          f"bisection to {1000 * args.resolution:.0f} mm): "
          + "; ".join(f"{c} T {p} s: {100 * a:.1f} cm" for (c, p), a in amax.items()))
    if not args.no_controls:
        failed += controls(args, cases, amax, dt)
    print(f"\n{failed} row(s) missing the target")


def histories(period: float, t_switch: float, stop: float, dt: float):
    """The pto_control histories: a step up (1 -> 3), a step down (1 -> 0.3), latching-like
    (0 and 1 alternating every half period from t_switch). The switching times are
    communication points, as the floats i dt of both runs (a switch a rounding error before
    a communication point makes Model Exchange record that point after the switch)."""
    half = round(0.5 * period / dt)
    first = round(t_switch / dt)
    latch = [(0.0, 1.0)] + [((first + k * half) * dt, float(k % 2))
                            for k in range(int((stop - t_switch) / (half * dt)))]
    t_switch = first * dt
    return {"step up 1 -> 3": [(0.0, 1.0), (t_switch, 3.0)],
            "step down 1 -> 0.3": [(0.0, 1.0), (t_switch, 0.3)],
            "latching 0/1 every T/2": latch}


def controls(args, cases, amax, dt) -> int:
    print("\n`pto_control` histories (switch from t = 8 T, aligned to the communication "
          "points), T 1.4 s, A = 1 cm, 50 % and 90 % of A_max at T 1.4 s (A_max: the "
          "largest valid amplitude of the nominal control); power: absorbed energy over "
          "the last four periods; "
          "sampling: ME's trapezoidal energy on the communication points against a 1 ms "
          "sampling\n")
    print("| case | history | A [cm] | power | z_float | z_bottom | p1 | p2 | tension | "
          "sampling | |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    failed = 0
    period = 1.4
    stop = duration(period)
    t_switch = round(8 * period / dt) * dt
    for case in cases:
        path = fmu_path(args.fmu_dir, case, False)
        a_max = amax.get((case, period))
        for name, hist in histories(period, t_switch, stop, dt).items():
            for a in sorted({0.01, _down(0.5 * a_max), _down(0.9 * a_max)}
                            if a_max else {0.01}):
                start = {"wave_amplitude": a, "wave_period": period, "ramp_time": RAMP}
                me = model_exchange(path, start, stop, dt, control=hist)
                if me is None:
                    print(f"| {case} | {name} | {100 * a:.1f} | Model Exchange leaves the "
                          "valid range | | | | | | | |")
                    continue
                fine = model_exchange(path, start, stop, 0.001, control=hist)
                cs = co_simulation(path, start, stop, dt, control=hist)
                t0 = stop - 4 * period
                err = compare(cs, me, t0, stop, dt)
                sampling = energy(me, t0, stop) / energy(fine, t0, stop) - 1
                bad = misses(err)
                failed += bool(bad)
                print(f"| {case} | {name} | {100 * a:.1f} | {fmt(err)} | {sampling:+.2%} | "
                      f"{'MISS ' + ', '.join(bad) if bad else 'ok'} |", flush=True)
    return failed


if __name__ == "__main__":
    main()
