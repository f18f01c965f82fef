"""The fabric damping measured: largest valid amplitude and mean power of case M against it.

The nonlinear model damps the bag's fast shape modes (those of the linearised undamped
system above a cut-off w_cut) with the modal damping ratio zeta
(`bagwec.timedomain.model`, "Fabric damping"). Neither value comes from a measurement, so
this script shows what they decide: for zeta in (0, 0.02, 0.05, 0.1) and w_cut in
(40, 60, 100) rad/s (zeta = 0 is the undamped model, one row), case M in regular waves at
the period of its largest linear PTO power (the period of the README's amplitude sweep,
`scenarios/linear_vs_nonlinear.py`: 1.380 s), it runs that sweep's amplitudes from 1 cm
(30 periods, ramp 5 periods, mean power over the last 10 periods, compiled right-hand
side), stops at the first amplitude where a validity limit ends the run, and bisects the
largest valid amplitude to ``--resolution`` (default 1 mm). Printed per (zeta, w_cut): the
number of damped modes, the largest valid amplitude and the limit reached just above it,
the mean PTO power / A^2 at each amplitude, and the share of the energy the fabric
damping dissipates, E_fabric / E_PTO over the same 10 periods.

Run:  .venv/bin/python scripts/fabric_damping_sweep.py [--quick] [--resolution M]
(``--quick``: zeta 0.05 at w_cut 60 rad/s, amplitudes 5 and 10 mm, no bisection: a check
that the script runs; ``--zeta Z...`` and ``--cutoff W...`` run a subset, e.g. in two
processes). Uses the committed database src/bagwec/hydro/data/hydro_M.nc.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from bagwec.config.scenario import load_scenario
from bagwec.frequency import linear as frequency
from bagwec.hydro import bem as hydro
from bagwec.timedomain.integrate import simulate
from bagwec.timedomain.model import build_model
from bagwec.timedomain.waves import RegularWave
from bagwec.workflow.case import assemble

ROOT = Path(__file__).resolve().parents[1]
ZETAS = (0.0, 0.02, 0.05, 0.1)
CUTOFFS = (40.0, 60.0, 100.0)  # rad/s
#: The amplitudes of the power sweep [m] (those of scenarios/linear_vs_nonlinear.py from 1 cm)
AMPLITUDES = (0.01, 0.02, 0.05, 0.08, 0.1, 0.12, 0.15)
N_PERIODS = 30  # as scenarios/linear_vs_nonlinear.py: run length, analysis over the last 10


def peak_period(cm, database):
    """Period of the largest linear PTO power in 0.8-2.5 s (as linear_vs_nonlinear.py)."""
    eq = cm.equilibrium
    ds = hydro.load_database(database)
    lin = frequency.linear_model(eq, cm.case)
    coeffs = frequency.hydro_coefficients(ds, lin.mode_names, eq)
    omegas = np.linspace(2 * math.pi / 2.5, 2 * math.pi / 0.8, 200)
    sol = frequency.solve(lin, coeffs, omegas)
    k = int(np.argmax(sol["power"]))
    return 2 * math.pi / omegas[k], float(sol["power"][k])


def run(model, zeta, amplitude, period):
    """One regular-wave run: dict of power / A^2 [W/m2] and fabric share, or the limit."""
    wave = RegularWave(amplitude=amplitude, period=period, ramp_duration=5 * period)
    res = simulate(model, duration=N_PERIODS * period, dt=period / 40, wave=wave,
                   parameters={"fabric_damping": zeta}, rtol=1e-6, atol=1e-9, compiled=True)
    if res.status != "ok":
        return dict(ok=False, limit=res.limit, time=res.limit_time, steps=res.n_steps)
    ds = res.dataset
    t = ds["time"].values
    sel = t > t[-1] - 10 * period + 1e-9
    pto = float(ds["pto_power"].values[sel].mean())
    fabric = float(ds["damping_power"].values[sel].mean())
    return dict(ok=True, power=pto / amplitude**2, share=fabric / pto, steps=res.n_steps)


def sweep(model, zeta, period, amplitudes, resolution, bisect=True):
    """The amplitude sweep up to the first limit, then bisection of the largest valid one."""
    rows, stop = {}, None
    for amplitude in amplitudes:
        out = run(model, zeta, amplitude, period)
        if not out["ok"]:
            stop = (amplitude, out)
            break
        rows[amplitude] = out
    largest = max(rows) if rows else 0.0
    if bisect and stop is not None and rows:
        lo, hi = largest, stop[0]
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            out = run(model, zeta, mid, period)
            if out["ok"]:
                lo = mid
            else:
                hi, stop = mid, (mid, out)
        largest = lo
    return rows, largest, stop


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="zeta 0.05, cut-off 60 rad/s, amplitudes 5 and 10 mm, no bisection")
    ap.add_argument("--zeta", type=float, nargs="+", default=list(ZETAS), metavar="Z",
                    help=f"damping ratios (default {' '.join(map(str, ZETAS))}; 0: undamped)")
    ap.add_argument("--cutoff", type=float, nargs="+", default=list(CUTOFFS), metavar="W",
                    help=f"cut-offs [rad/s] (default {' '.join(f'{c:g}' for c in CUTOFFS)})")
    ap.add_argument("--resolution", type=float, default=1e-3,
                    help="bisection bracket of the largest valid amplitude [m] (default 1e-3)")
    args = ap.parse_args(argv)
    if not 0 < args.resolution < 0.1:
        ap.error(f"--resolution {args.resolution}: must be in (0, 0.1) [m]")
    for z in args.zeta:
        if not 0 <= z < 1:
            ap.error(f"--zeta {z}: must be in [0, 1)")
    for c in args.cutoff:
        if not 0 < c < 1e4:
            ap.error(f"--cutoff {c}: must be in (0, 1e4) [rad/s]")
    database = ROOT / "src" / "bagwec" / "hydro" / "data" / "hydro_M.nc"
    cm = assemble(load_scenario(ROOT / "scenarios" / "case_M.toml"), database=database)
    period, p_lin = peak_period(cm, database)
    if args.quick:
        combos, amplitudes = [(0.05, 60.0)], (0.005, 0.01)
    else:
        combos = ([(0.0, CUTOFFS[1])] if 0.0 in args.zeta else []) + [
            (z, c) for z in args.zeta if z > 0 for c in args.cutoff]
        amplitudes = AMPLITUDES
    print(f"case M, regular waves T = {period:.3f} s (peak of the linear PTO power, "
          f"{p_lin:.2f} W/m2), {N_PERIODS} periods, means over the last 10")
    models, results = {}, []
    start = time.perf_counter()
    for zeta, cutoff in combos:
        if cutoff not in models:
            models[cutoff] = build_model(cm.device, cm.case, cm.hydrodynamics,
                                         equilibrium=cm.equilibrium, cutoff_omega=cutoff)
        model = models[cutoff]
        n_damped = int(np.sum(model.mode_omegas > cutoff))
        rows, largest, stop = sweep(model, zeta, period, amplitudes, args.resolution,
                                    bisect=not args.quick)
        results.append((zeta, cutoff, n_damped, rows, largest, stop))
        lowest = float(model.mode_omegas[model.mode_omegas > cutoff].min())
        what = ("undamped" if zeta == 0 else f"{n_damped} damped modes (lowest {lowest:.1f} "
                "rad/s)")
        print(f"zeta {zeta:g}, w_cut {cutoff:g} rad/s: {what}; "
              f"{time.perf_counter() - start:.0f} s so far", flush=True)
        print("  " + table_row(results[-1], amplitudes), flush=True)
    print()
    print(table_head(amplitudes))
    for result in results:
        print(table_row(result, amplitudes))
    print(f"\nwall time {time.perf_counter() - start:.0f} s")


def table_head(amps) -> str:
    """The markdown head of the table (two lines)."""
    head = ["zeta", "w_cut [rad/s]", "largest valid A [mm]", "limit above it"]
    head += [f"P/A^2 at {a * 1e3:g} mm [W/m2]" for a in amps]
    head += [f"E_fabric/E_PTO at {a * 1e3:g} mm" for a in amps]
    return "| " + " | ".join(head) + " |\n|" + " --- |" * len(head)


def table_row(result, amps) -> str:
    """One markdown row: zeta, w_cut, largest valid amplitude, limit, powers, shares."""
    zeta, cutoff, _n_damped, rows, largest, stop = result
    if stop is None:
        valid, limit = f">= {amps[-1] * 1e3:g}", "none reached"
    else:
        amp, out = stop
        valid = f"{largest * 1e3:.1f}"
        limit = f"{out['limit']} at {amp * 1e3:.1f} mm, t = {out['time']:.1f} s"
    cutoff_text = "-" if zeta == 0 else f"{cutoff:g}"
    cells = [f"{zeta:g}", cutoff_text, valid, limit]
    cells += [f"{rows[a]['power']:.3f}" if a in rows else "-" for a in amps]
    cells += [f"{rows[a]['share']:.1e}" if a in rows else "-" for a in amps]
    return "| " + " | ".join(cells) + " |"


if __name__ == "__main__":
    main()
