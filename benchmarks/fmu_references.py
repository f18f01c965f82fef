"""How good are the references of the Co-Simulation misses? (fmu/c/README.md, "Not met")

For a regular wave and a ``pto_control`` history (those of benchmarks/fmu_accuracy.py), the
runs of the same model:

- ``ME 1e-9`` / ``ME 1e-11``: Model Exchange of the FMU in fmpy (CVode) at rtol 1e-9 (the
  reference of fmu_accuracy.py) and 1e-11;
- ``CVODES``: `bagwec.timedomain` 's CasADi model integrated by CasADi's CVODES (an independent
  integrator and right-hand side: the Python model, not the FMU's C), rtol --rtol, atol
  --atol, largest step --max-step; each ``pto_control`` switch ends one integrator call and
  starts the next from the state reached (a restart, as Model Exchange's event);
- ``CS``: Co-Simulation of the FMU at the default step (and at --cs-steps).

Each is compared with CVODES by the metric of fmu_accuracy.py (power as the absorbed
energy, the others as the largest error over the last four periods divided by half the
signal's range, on the 0.025 s communication points). The validity margins along the
CVODES run (the `LIMIT_NAMES` functions of `bagwec.timedomain.integrate.limit_functions`,
sampled every 1 ms over the whole run, >= 0 valid) are printed as their smallest value over
the run, relative to their value at the equilibrium.

    python benchmarks/fmu_references.py --case M --period 1.4 --amplitude 0.0787
        [--history "latching 0/1 every T/2"] [--cs-steps 0.00625,0.001]
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fmu_accuracy as acc  # noqa: E402  (the metric and the runs of the accuracy tables)

REPO = Path(__file__).resolve().parents[1]


def cvodes_reference(model, amplitude, period, stop, dt, control, rtol, atol, max_step):
    """The CasADi model under CVODES from the equilibrium, outputs every dt; control: the
    piecewise-constant pto_control history [(t, value), ...] (restart at each switch).
    Returns (the rows as fmu_accuracy's runs, plus the states "_state" and parameter vectors
    "_p" of the rows; the limit functions on them, their times, the wall time [s]); at a
    switch two rows, before and after it."""
    import casadi as ca

    from bagwec.timedomain.integrate import limit_functions, regular_wave_parameters
    from bagwec.timedomain.model import OUTPUT_NAMES, PARAMETER_NAMES
    from bagwec.timedomain.waves import RegularWave

    wave = RegularWave(amplitude=amplitude, period=period, ramp_duration=acc.RAMP)
    p_base = model.parameters(**regular_wave_parameters(model, wave))
    i_g, i_t = PARAMETER_NAMES.index("pto_conductance"), PARAMETER_NAMES.index("t_offset")
    g_nominal = p_base[i_g]
    switches = list(control or [(0.0, 1.0)])
    col = {k: i for i, k in enumerate(OUTPUT_NAMES)}
    u = model.zero_input()
    x = model.initial_state()
    times, rows, limits, states, params = [], [], [], [], []
    wall = time.perf_counter()
    for j, (t0, value) in enumerate(switches):
        t1 = switches[j + 1][0] if j + 1 < len(switches) else stop
        n = round((t1 - t0) / dt)
        p = p_base.copy()
        p[i_g] = g_nominal * value
        p[i_t] = t0
        opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 10 ** 7,
                "max_step_size": max_step, "disable_internal_warnings": True}
        grid = dt * np.arange(n + 1)
        integ = ca.integrator("ref", "cvodes", model.dae, 0.0, grid[1:], opts)
        xs = np.array(integ(x0=x, p=p, u=u)["xf"]).T
        xs = np.vstack([x, xs])
        tt = t0 + grid
        p_out = p.copy()
        p_out[i_t] = 0.0  # the outputs at the absolute times
        m = len(tt)
        y = np.array(model.outputs.map(m)(tt[None, :], xs.T, np.tile(u[:, None], (1, m)),
                                           np.tile(p_out[:, None], (1, m)))).T
        times.append(tt)
        rows.append(y)
        limits.append(limit_functions(model, y))
        states.append(xs)
        params.append(np.tile(p_out, (m, 1)))
        x = xs[-1]
    wall = time.perf_counter() - wall
    t = np.concatenate(times)
    y = np.vstack(rows)
    out = {"time": t}
    for k in acc.NAMES:
        v = y[:, col[k]]
        if k in ("p1", "p2"):
            v = v - model.equilibrium.pressure
        out[k] = v
    out["_state"], out["_p"] = np.vstack(states), np.vstack(params)
    return out, np.vstack(limits), t, wall


def communication_points(res, dt):
    """The rows of res at multiples of dt (both rows at a switch): the energy of
    fmu_accuracy.compare is a trapezoidal sum over the rows, so the reference must have those
    of the runs it is compared with (1 ms rows moved the energy by up to 0.4 %)."""
    k = np.round(res["time"] / dt)
    keep = np.abs(res["time"] - k * dt) < 1e-9
    return {name: v[keep] for name, v in res.items() if not name.startswith("_")}


def jacobian_spectrum(model, ref, t0, every=5):
    """Largest |eigenvalue| and largest real part of J(x) = d(ode)/dx along the reference
    from t0 (every `every`-th row), and the same at the equilibrium with the conductance in
    use at t0: how far the linearisation L of the step is from the local one."""
    import casadi as ca

    d = model.dae
    jac = ca.Function("J", [d["t"], d["x"], d["u"], d["p"]], [ca.jacobian(d["ode"], d["x"])])
    u = model.zero_input()
    rows = np.flatnonzero(ref["time"] >= t0 - 1e-9)[::every]
    mag, real = [], []
    for i in rows:
        lam = np.linalg.eigvals(np.array(jac(ref["time"][i], ref["_state"][i], u,
                                              ref["_p"][i])))
        mag.append(np.abs(lam).max())
        real.append(lam.real.max())
    lam0 = np.linalg.eigvals(np.array(jac(0.0, model.initial_state(), u, ref["_p"][rows[0]])))
    return (np.abs(lam0).max(), lam0.real.max(), np.array(mag), np.array(real),
            ref["time"][rows])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--case", default="M")
    parser.add_argument("--period", type=float, default=1.4)
    parser.add_argument("--amplitude", type=float, required=True, help="[m]")
    parser.add_argument("--history", default="none",
                        help="none or a pto_control history of fmu_accuracy.histories")
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "build" / "fmu_accuracy")
    parser.add_argument("--rtol", type=float, default=1e-10)
    parser.add_argument("--atol", type=float, default=1e-10)
    parser.add_argument("--max-step", type=float, default=0.0,
                        help="CVODES largest step [s] (0: none)")
    parser.add_argument("--me-rtols", default="1e-9,1e-11")
    parser.add_argument("--jacobian", action="store_true",
                        help="eigenvalues of the Jacobian along the reference")
    parser.add_argument("--cs-steps", default="",
                        help="step_size values [s] of further Co-Simulation runs")
    args = parser.parse_args()
    from bagwec.workflow.case import assemble

    dt, period = 0.025, args.period
    stop = acc.duration(period)
    control = None
    if args.history != "none":
        control = acc.histories(period, round(8 * period / dt) * dt, stop, dt)[args.history]
    database = REPO / "src" / "bagwec" / "hydro" / "data" / f"hydro_{args.case}.nc"
    model = assemble(REPO / "scenarios" / f"case_{args.case}.toml", hydro="bem",
                     database=database).nonlinear
    path = acc.fmu_path(args.fmu_dir, args.case, False)
    print(f"case {args.case}, T {period} s, A {100 * args.amplitude:.2f} cm, "
          f"pto_control {args.history}; errors against CVODES (rtol {args.rtol:g}, atol "
          f"{args.atol:g}, max step {args.max_step or 'none'}) over the last four periods:")
    ref, lim, t_lim, wall = cvodes_reference(model, args.amplitude, period, stop, 0.001,
                                             control, args.rtol, args.atol, args.max_step)
    print(f"  CVODES: {wall:.1f} s wall")
    full, ref = ref, communication_points(ref, dt)
    start = {"wave_amplitude": args.amplitude, "wave_period": period, "ramp_time": acc.RAMP}
    t0 = stop - 4 * period
    runs = {}
    for rtol in (float(r) for r in args.me_rtols.split(",") if r):
        runs[f"ME rtol {rtol:g}"] = acc.model_exchange(path, start, stop, dt, control=control,
                                                       rtol=rtol)
    runs["CS default step"] = acc.co_simulation(path, start, stop, dt, control=control)
    for h in (float(s) for s in args.cs_steps.split(",") if s):
        runs[f"CS step_size {h:g}"] = acc.co_simulation(path, {**start, "step_size": h}, stop,
                                                        dt, control=control)
    for name, run in runs.items():
        if run is None:
            print(f"  {name}: does not reach the end (validity limit or solver failure)")
            continue
        err = acc.compare(run, ref, t0, stop, dt)
        print(f"  {name}: " + ", ".join(
            f"{k} {v:+.2%}" if k == "power" else f"{k} {v:.2%}" for k, v in err.items()))
    me = runs.get("ME rtol 1e-09")
    if me is not None:
        err = acc.compare(runs["CS default step"], me, t0, stop, dt)
        print("  CS default step against ME rtol 1e-9 (the table's figure): " + ", ".join(
            f"{k} {v:+.2%}" if k == "power" else f"{k} {v:.2%}" for k, v in err.items()))
    from bagwec.timedomain.model import LIMIT_NAMES

    if args.jacobian:
        mag0, real0, mag, real, tj = jacobian_spectrum(model, full, t0)
        print(f"  Jacobian along the last four periods (every 5 ms): largest |eigenvalue| "
              f"{mag.max():.0f} rad/s at {tj[np.argmax(mag)]:.3f} s (median {np.median(mag):.0f};"
              f" at the equilibrium {mag0:.0f}), above twice the equilibrium's "
              f"{np.mean(mag > 2 * mag0):.1%} of the time; largest real part "
              f"{real.max():+.1f} 1/s (equilibrium {real0:+.2f})")

    eq = lim[0]
    print("  validity margins along the CVODES run (smallest value / value at the "
          "equilibrium, at time):")
    for j, name in enumerate(LIMIT_NAMES):
        i = int(np.argmin(lim[:, j]))
        print(f"    {name}: {lim[i, j] / eq[j]:.4f} at {t_lim[i]:.3f} s "
              f"(equilibrium {eq[j]:.4g})")


if __name__ == "__main__":
    main()
