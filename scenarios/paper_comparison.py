"""Compare the linear frequency-domain model with the paper's regular-wave results.

Prints a table (model vs paper, and the difference) and draws two figures:

1. cases U, M, L (Table 1): periods of the top and bottom RAO peaks, and of the top/bottom
   phase shift (the bottom of the bag passes from in phase to antiphase with the top; the
   paper: "happens at decreasing period from case U to L", "most clearly seen for case U at
   1.32 s", where the float hardly moves), in the paper's figure 10 layout;
2. case M with V1+V2 = 1+6 and 6+3 tanks, PTO optimised at every period: the peak capture
   width as a fraction of the waterplane diameter (paper: more than 40 %);
3. cases M1-M3 (Table 2) with the constant PTO of the case: the number of capture-width peaks
   (paper: "generally have two peaks when constant PTO dampings are used"), and with the
   PTO optimised at every period (paper: the envelope "generally has three peaks").

    .venv/bin/python scenarios/paper_comparison.py [--database-dir DIR] [--compute]
        [--plot build/paper_comparison.png] [--quick]

Databases: DIR/hydro_<case>.nc (default: the committed reference databases,
`bagwec.hydro.bem.reference_dir`); ``--compute`` falls back to the cached/computed database
of `bagwec.hydro.bem.load_or_compute` (a full BEM per case). ``--quick`` evaluates 60
periods instead of 400 (a check that the script runs; peak periods then on a 0.04 s grid).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from bagwec.frequency import response
from bagwec.hydro import bem as hydro
from bagwec.plotting.rao import plot_figure10
from bagwec.plotting.save import pyplot, save_figure
from bagwec.workflow.case import assemble

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PERIODS = np.linspace(0.6, 3.0, 400)  # [s]
QUICK_PERIODS = np.linspace(0.6, 3.0, 60)  # [s] --quick


def case_for(name: str, directory: Path, compute: bool):
    """Case ``name`` (`bagwec.workflow.case.assemble`) with ``directory/hydro_<name>.nc`` as
    its database, else (``compute``) its own (cache, shipped reference, or BEM)."""
    path = directory / f"hydro_{name}.nc"
    if not path.exists() and not compute:
        raise SystemExit(f"{path} missing: commit the database or pass --compute")
    scenario = HERE / ("deflated.toml" if name == "deflated" else f"case_{name}.toml")
    return assemble(scenario, database=path if path.exists() else None)


def peaks(period, values, rel_prominence: float = 0.05) -> list[float]:
    """Periods of the local maxima with a prominence above a fraction of the maximum."""
    from scipy.signal import find_peaks

    order = np.argsort(period)
    t, v = period[order], values[order]
    idx, _ = find_peaks(v, prominence=rel_prominence * float(np.max(v)))
    return [float(t[i]) for i in idx]


def minima(period, values) -> list[float]:
    """Periods of the interior local minima."""
    return peaks(period, -np.asarray(values) + float(np.max(values)), 0.02)


def phase_shift_period(ds) -> float | None:
    """Period where the bottom/top relative phase crosses pi/2 (in phase -> antiphase).

    None if there is no crossing in the range; then ``rel_phase_at_shortest`` tells whether
    the shift lies below the range (phase < pi/2 everywhere).
    """
    order = np.argsort(ds["period"].values)
    t = ds["period"].values[order]
    xi = ds["basis_amplitude"].values[order]
    rel = np.abs(np.angle(xi[:, 1] / xi[:, 0]))
    cross = np.nonzero((rel[:-1] - math.pi / 2) * (rel[1:] - math.pi / 2) < 0)[0]
    if cross.size == 0:
        return -float(t[0]) if rel[0] < math.pi / 2 else None  # negative: "below t[0]"
    i = cross[-1]  # the last one going to long periods, where the bodies move in phase
    f0, f1 = rel[i] - math.pi / 2, rel[i + 1] - math.pi / 2
    return float(t[i] + (t[i + 1] - t[i]) * f0 / (f0 - f1))


def _fmt(values) -> str:
    if values is None:
        return "-"
    if isinstance(values, float):
        return f"< {-values:.3f}" if values < 0 else f"{values:.3f}"
    return ", ".join(f"{v:.3f}" for v in values) if values else "none"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--database-dir", type=Path, default=hydro.reference_dir())
    parser.add_argument("--compute", action="store_true")
    parser.add_argument("--plot", type=Path, default=ROOT / "build" / "paper_comparison.png")
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_PERIODS.size} periods instead of {PERIODS.size} (tests)")
    args = parser.parse_args(argv)
    periods = QUICK_PERIODS if args.quick else PERIODS

    cases = {}

    def case(name):
        if name not in cases:
            cases[name] = case_for(name, args.database_dir, args.compute)
        return cases[name]

    def run(name, **kw):
        database = case(name).database.dataset
        w_db = database["omega"].values
        w = 2 * math.pi / periods
        w = w[(w >= w_db.min()) & (w <= w_db.max())]
        return response.scenario_response(case(name).scenario, database, w, **kw)

    rows = []
    print("1. Regular-wave response, cases U, M, L (case tanks and PTO tubes)")
    print(f"{'case':5s} {'top RAO peaks [s]':22s} {'bottom RAO peaks [s]':22s} "
          f"{'phase shift [s]':16s} {'top RAO min [s]':16s} {'peak CW/D':10s}")
    table1 = []
    for name in ("U", "M", "L"):
        ds = run(name)
        t = ds["period"].values
        top_min = minima(t, ds["top_rao"].values)
        shift = phase_shift_period(ds)
        cwd = float(ds["capture_width"].max() / ds["waterplane_diameter"])
        table1.append((name, ds, shift))
        print(f"{name:5s} {_fmt(peaks(t, ds['top_rao'].values)):22s} "
              f"{_fmt(peaks(t, ds['bottom_rao'].values)):22s} {_fmt(shift):16s} "
              f"{_fmt(top_min):16s} {cwd:<10.1%}")
    shifts = [abs(s) if s is not None else None for _, _, s in table1]
    ordered = all(a is not None and b is not None and a > b for a, b in zip(shifts, shifts[1:]))
    rows.append(("phase shift period decreases U -> M -> L", "yes",
                 "yes" if ordered else "no", ", ".join(_fmt(s) for _, _, s in table1) + " s"))
    if shifts[0] is not None:
        rows.append(("case U phase shift period [s]", "1.32", f"{shifts[0]:.3f}",
                     f"{shifts[0] - 1.32:+.3f} s ({(shifts[0] - 1.32) / 1.32:+.1%})"))
    u_min = minima(table1[0][1]["period"].values, table1[0][1]["top_rao"].values)
    if u_min:
        near = min(u_min, key=lambda x: abs(x - 1.32))
        rows.append(("case U: float hardly moves (top RAO min) [s]", "1.32", f"{near:.3f}",
                     f"{near - 1.32:+.3f} s"))
    deflated = args.database_dir / "hydro_deflated.nc"
    if deflated.exists():
        period = hydro.rigid_device_heave_period(case("deflated").equilibrium,
                                                 case("deflated").database.dataset)
        rows.append(("deflated heave natural period [s] (predicted)", "1.17", f"{period:.3f}",
                     f"{period - 1.17:+.3f} s; measured 1.19: {period - 1.19:+.3f} s"))

    print("\n2. Case M with larger air volumes, PTO optimised at every period")
    fig2 = []
    for tanks in ("1+3", "1+6", "6+3"):
        ds = run("M", tanks=tanks, optimal_pto=True)
        fig2.append(ds)
        frac = float(ds["capture_width"].max() / ds["waterplane_diameter"])
        tpk = float(ds["period"].values[np.argmax(ds["capture_width"].values)])
        rigid = float(ds["rigid_capture_width_optimal"].max() / ds["waterplane_diameter"])
        print(f"M {tanks}: peak capture width {float(ds['capture_width'].max()):.4f} m = "
              f"{frac:.1%} of D_w = {float(ds['waterplane_diameter']):.4f} m at T = {tpk:.3f} s"
              f"; peaks at {_fmt(peaks(ds['period'].values, ds['capture_width'].values))} s; "
              f"rigid body (optimal) peak {rigid:.1%} of D_w")
        if tanks != "1+3":
            rows.append((f"case M {tanks}, optimal PTO: peak CW / D_w", "> 40 %",
                         f"{frac:.1%}", "agrees" if frac > 0.40 else
                         f"{frac - 0.40:+.1%} below 40 %"))
        else:
            rows.append(("rigid body, optimal PTO: peak CW / D_w", "about 40 %", f"{rigid:.1%}",
                         f"{rigid - 0.40:+.1%}"))
        if tanks == "6+3":
            xi = ds["basis_amplitude"].values
            rel = float(np.max(np.abs(xi[:, 1] - xi[:, 0])))
            rows.append(("case M 6+3, optimal PTO: max |cylinder - float| / A", "up to 9",
                         f"{rel:.1f}", f"{rel - 9:+.1f} ({(rel - 9) / 9:+.0%})"))

    print("\n3. Cases M1-M3 (1+3 tanks): constant PTO of the case, and optimal PTO")
    fig3 = []
    for name in ("M1", "M2", "M3"):
        ds = run(name)
        opt = run(name, optimal_pto=True)
        fig3.append((ds, opt))
        p_const = peaks(ds["period"].values, ds["capture_width"].values)
        p_opt = peaks(opt["period"].values, opt["capture_width"].values)
        # relative to the bound, shoulders of the curves show up as separate resonances
        e_const = peaks(ds["period"].values, (ds["capture_width"] / ds["bound_lambda_2pi"]).values)
        e_opt = peaks(opt["period"].values,
                      (opt["capture_width"] / opt["bound_lambda_2pi"]).values)
        print(f"{name}: constant PTO ({ds.attrs['pto_tubes']} tubes) CW peaks at {_fmt(p_const)}"
              f" s (CW/(lambda/2pi) peaks at {_fmt(e_const)} s); optimal PTO CW peaks at "
              f"{_fmt(p_opt)} s (CW/(lambda/2pi) peaks at {_fmt(e_opt)} s); max CW/D_w "
              f"{float(opt['capture_width'].max() / opt['waterplane_diameter']):.1%}")
        rows.append((f"{name}: CW peaks (CW/bound peaks), constant PTO", "2",
                     f"{len(p_const)} ({len(e_const)})",
                     "agrees" if len(p_const) == 2 else f"{len(p_const) - 2:+d}"))
        rows.append((f"{name}: CW peaks (CW/bound peaks), optimal PTO", "3 (generally)",
                     f"{len(p_opt)} ({len(e_opt)})",
                     "agrees" if len(p_opt) == 3 else f"{len(p_opt) - 3:+d}"))

    print("\n   constant PTO dampings (open tubes; fewer tubes = more damping): CW peaks [s]")
    sweep = (3, 9, 17, 45, 100)
    for name in ("M1", "M2", "M3"):
        main_peak, n_two = [], 0
        line = []
        for tubes in sweep:
            ds = run(name, tubes=tubes)
            pk = peaks(ds["period"].values, ds["capture_width"].values, 0.02)
            n_two += len(pk) >= 2
            main_peak.append(float(ds["period"].values[np.argmax(ds["capture_width"].values)]))
            line.append(f"{tubes}: {_fmt(pk)}")
        print(f"   {name}: " + "; ".join(line))
        longer = all(b >= a for a, b in zip(main_peak, main_peak[1:]))
        rows.append((f"{name}: dampings {sweep} tubes with 2 CW peaks", "generally",
                     f"{n_two}/{len(sweep)}", ""))
        rows.append((f"{name}: main peak longer as damping falls", "yes",
                     "yes" if longer else "no", ", ".join(f"{t:.2f}" for t in main_peak) + " s"))

    print("\n   best power along the middle section (paper: between M2 and M3, where the bag "
          "exerts no mean vertical force on the float)")
    best = {}
    for name in ("M1", "M2", "M3", "M"):
        force = case(name).equilibrium.vertical_force
        const = float(run(name)["capture_width"].max())
        opt = float(run(name, optimal_pto=True)["capture_width"].max())
        best[name] = (const, opt)
        print(f"   {name}: bag's vertical force on the float {force:+8.2f} N; peak CW "
              f"{const:.3f} m (9 tubes), {opt:.3f} m (optimal PTO)")
    best_const = max(best, key=lambda k: best[k][0])
    best_opt = max(best, key=lambda k: best[k][1])
    rows.append(("case of highest peak CW, M1..M3 and M (9 tubes / optimal)", "M2-M3",
                 f"{best_const}/{best_opt}", ""))

    print("\nModel vs paper")
    print(f"{'quantity':52s} {'paper':>13s} {'model':>8s}  difference")
    for q, paper, model, diff in rows:
        print(f"{q:52s} {paper:>13s} {model:>8s}  {diff}")

    args.plot.parent.mkdir(parents=True, exist_ok=True)
    plot_figure10([ds for _, ds, _ in table1], args.plot)
    second = args.plot.with_name(args.plot.stem + "_capture" + args.plot.suffix)
    _plot_capture(fig2, fig3, second)
    print(f"\nfigures: {args.plot} (figure 10 layout, U M L), {second} (figures 11, 13)")


def _plot_capture(fig2, fig3, path: Path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ax = axes[0]
    for ds, style in zip(fig2, ("-", "--", "-.")):
        ax.plot(ds["period"], ds["capture_width"], "k" + style, label=f"M {ds.attrs['tanks']}")
    ds = fig2[0]
    ax.plot(ds["period"], ds["rigid_capture_width_resonance"], color="0.6", label="rigid B(res)")
    ax.plot(ds["period"], ds["rigid_capture_width_optimal"], "--", color="0.6",
            label="rigid optimal")
    ax.plot(ds["period"], ds["bound_lambda_2pi"], "k:", label=r"$\lambda/2\pi$")
    ax.plot(ds["period"], ds["bound_budal"], "k:", lw=0.7, label="Budal")
    ax.set_ylim(0, 1.3 * max(float(d["capture_width"].max()) for d in fig2))
    ax.set_title("case M, PTO optimal at every period")
    ax.set_xlabel("period [s]")
    ax.set_ylabel("capture width [m]")
    ax.legend(fontsize=7)
    ax = axes[1]
    for (ds, opt), style in zip(fig3, ("-", "--", "-.")):
        ax.plot(opt["period"], opt["capture_width"], "k" + style,
                label=f"{ds.attrs['case']} optimal")
        ax.plot(ds["period"], ds["capture_width"], style, color="tab:blue", lw=0.8,
                label=f"{ds.attrs['case']} {ds.attrs['pto_tubes']} tubes")
    opt = fig3[0][1]
    ax.plot(opt["period"], opt["rigid_capture_width_resonance"], color="0.6")
    ax.plot(opt["period"], opt["rigid_capture_width_optimal"], "--", color="0.6")
    ax.plot(opt["period"], opt["bound_lambda_2pi"], "k:")
    ax.set_ylim(0, 1.3 * max(float(o["capture_width"].max()) for _, o in fig3))
    ax.set_title("cases M1-M3 (1+3 tanks)")
    ax.set_xlabel("period [s]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


if __name__ == "__main__":
    main()
