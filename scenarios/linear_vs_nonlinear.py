"""Linear vs nonlinear: regular-wave amplitude sweep of cases U, M, L at their peak periods.

For each case the peak period is where the linear (frequency-domain) PTO power per unit
amplitude squared is largest in 0.8-2.5 s. The nonlinear model is run in regular waves of
growing amplitude (1 mm up), the first-harmonic amplitudes of the float (top of the bag),
the cylinder (bottom) and p1 and the mean PTO power are normalised by the amplitude (power
by its square) and plotted against the linear prediction. The sweep stops at the first
amplitude where the run leaves a validity limit (`bagwec.timedomain.model.LIMIT_NAMES`); the largest
valid amplitude is then bracketed by bisection and printed with the limit reached.

Run:  .venv/bin/python scenarios/linear_vs_nonlinear.py [OUT.png] [--quick]   (default
build/linear_vs_nonlinear.png; uses the committed databases src/bagwec/hydro/data/hydro_<case>.nc,
else the cache). ``--quick`` runs only the 1 and 2 mm amplitudes (linear range, no limit
reached: a check that the script runs, in seconds instead of minutes).
"""

import argparse
import math
from pathlib import Path

import numpy as np

from bagwec.config.scenario import load_scenario
from bagwec.frequency import linear as frequency
from bagwec.hydro import bem as hydro
from bagwec.plotting.save import pyplot, save_figure
from bagwec.timedomain.integrate import simulate
from bagwec.timedomain.waves import RegularWave
from bagwec.workflow.case import assemble

ROOT = Path(__file__).resolve().parents[1]
AMPLITUDES = (0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.12, 0.15)
QUICK_AMPLITUDES = (0.001, 0.002)  # --quick
N_PERIODS = 30  # run length [periods]; harmonics from the last 10


def _database(name):
    path = ROOT / "src" / "bagwec" / "hydro" / "data" / f"hydro_{name}.nc"
    return path if path.exists() else None


def peak_period(cm, scenario, database):
    """Period of the largest linear PTO power in 0.8-2.5 s and the linear responses there."""
    ds = hydro.load_database(database) if database else hydro.load_or_compute(
        cm.nonlinear.equilibrium, progress=False)
    lin = frequency.linear_model(cm.nonlinear.equilibrium, scenario.case)
    coeffs = frequency.hydro_coefficients(ds, lin.mode_names, cm.nonlinear.equilibrium)
    omegas = np.linspace(2 * math.pi / 2.5, 2 * math.pi / 0.8, 200)
    sol = frequency.solve(lin, coeffs, omegas)
    k = int(np.argmax(sol["power"]))
    linear = {"z_top": abs(sol["xi"][k, 0]), "z_bottom": abs(sol["xi"][k, 1]),
              "p1": abs(sol["p1"][k]), "power": float(sol["power"][k])}
    return 2 * math.pi / omegas[k], linear


def run(cm, amplitude, period):
    """One regular-wave run: (normalised responses or None, status, limit, limit time)."""
    omega = 2 * math.pi / period
    wave = RegularWave(amplitude=amplitude, period=period, ramp_duration=5 * period)
    res = simulate(cm.nonlinear, duration=N_PERIODS * period, dt=period / 40, wave=wave,
                   rtol=1e-6, atol=1e-9)
    if res.status != "ok":
        return None, res.status, res.limit, res.limit_time
    ds = res.dataset
    t = ds["time"].values
    sel = t > t[-1] - 10 * period + 1e-9
    phase = np.exp(-1j * omega * t[sel])
    out = {name: abs(2 * np.mean(ds[name].values[sel] * phase)) / amplitude
           for name in ("z_top", "z_bottom", "p1")}
    out["power"] = float(ds["pto_power"].values[sel].mean()) / amplitude**2
    return out, "ok", None, None


def sweep(name, amplitudes=AMPLITUDES):
    scenario = load_scenario(ROOT / "scenarios" / f"case_{name}.toml")
    database = _database(name)
    cm = assemble(scenario, database=database)
    period, linear = peak_period(cm, scenario, database)
    rows, stop = [], None
    for amplitude in amplitudes:
        out, status, limit, when = run(cm, amplitude, period)
        if out is None:
            stop = (amplitude, status, limit, when)
            break
        rows.append((amplitude, out))
    largest = rows[-1][0] if rows else 0.0
    if stop is not None and rows:
        lo, hi = largest, stop[0]
        for _ in range(4):  # bisection of the largest valid amplitude
            mid = 0.5 * (lo + hi)
            out, status, limit, when = run(cm, mid, period)
            if out is None:
                hi, stop = mid, (mid, status, limit, when)
            else:
                lo = mid
                rows.append((mid, out))
        largest = lo
    rows.sort(key=lambda r: r[0])
    return dict(name=name, period=period, linear=linear, rows=rows, largest=largest, stop=stop)


def plot(results, path):
    plt = pyplot()
    keys = (("z_top", "float / top |Z| / A [-]"), ("z_bottom", "cylinder / bottom |Z| / A [-]"),
            ("p1", "|p1| / A [Pa/m]"), ("power", "PTO power / A^2 [W/m2]"))
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True)
    for res, color in zip(results, ("C0", "C1", "C2")):
        amps = np.array([r[0] for r in res["rows"]]) * 1e3
        for ax, (key, label) in zip(axes.flat, keys):
            values = [r[1][key] for r in res["rows"]]
            ax.plot(amps, values, "o-", color=color,
                    label=f"case {res['name']} (T = {res['period']:.2f} s)")
            ax.axhline(res["linear"][key], color=color, ls="--", lw=1)
            if res["stop"] is not None:
                ax.axvline(res["largest"] * 1e3, color=color, ls=":", lw=1)
            ax.set_ylabel(label)
            ax.set_xscale("log")
    for ax in axes[1]:
        ax.set_xlabel("regular wave amplitude A [mm]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Nonlinear model (markers) vs linear frequency-domain model (dashed); "
                 "dotted: largest valid amplitude", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", type=Path, metavar="OUT.png",
                    default=ROOT / "build" / "linear_vs_nonlinear.png")
    ap.add_argument("--quick", action="store_true",
                    help="only the amplitudes 1 and 2 mm (a quick check, tests)")
    args = ap.parse_args(argv)
    amplitudes = QUICK_AMPLITUDES if args.quick else AMPLITUDES
    results = [sweep(name, amplitudes) for name in ("U", "M", "L")]
    for res in results:
        print(f"case {res['name']}: peak period {res['period']:.3f} s; linear power "
              f"{res['linear']['power']:.1f} W/m2")
        for amplitude, r in res["rows"]:
            print(f"  A = {amplitude * 1e3:6.2f} mm: float {r['z_top']:.3f} "
                  f"({r['z_top'] / res['linear']['z_top'] - 1:+.1%}), cylinder "
                  f"{r['z_bottom']:.3f} ({r['z_bottom'] / res['linear']['z_bottom'] - 1:+.1%}), "
                  f"power {r['power']:.1f} W/m2 ({r['power'] / res['linear']['power'] - 1:+.1%})")
        if res["stop"] is None:
            print(f"  valid up to the largest amplitude tried, {amplitudes[-1] * 1e3:.0f} mm")
        else:
            amp, status, limit, when = res["stop"]
            print(f"  largest valid amplitude about {res['largest'] * 1e3:.1f} mm; at "
                  f"{amp * 1e3:.1f} mm the run stops: {status} ({limit}) at t = {when:.2f} s")
    print(f"plot: {plot(results, args.out)}")


if __name__ == "__main__":
    main()
