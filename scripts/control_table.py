"""The README's control table: mean power of causal PTO strategies across wave periods.

For the cases U, M and L, in regular waves of amplitude ``--amplitude`` (default 1 cm, inside
every case's valid range: the validity status of every run is printed) at the periods
``--periods`` (default 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5 s), one
`bagwec.workflow.control.control_case` per strategy (constant at the best constant
conductance of the linear model, latching and declutching tuned on the linearised model),
each run on the nonlinear model: mean power, the linear model's prediction, the gain over
the best constant conductance, and the lambda/2pi bound times the incident energy flux
(an axisymmetric heaving absorber). The optimal bound column is
`bagwec.timedomain.optimal.optimal_periodic` (what ``bagwec control --strategy optimal``
solves) on the same case, wave and g_max: ``--optimal`` adds it to rows written before
(``--merge`` files), one case per process if run in parallel::

    python scripts/control_table.py --optimal --merge runs/control_U/control_table.json \
        --out runs/control_U_opt

Writes ``OUT/control_table.json`` and the figure (``--figure``, default
docs/figures/control_power.png: power vs period per case, the three strategies and the
bound); prints the markdown table. ``--quick``: case M at T = 2 s, short runs and a
coarse tuning (the test of the script). ``--merge A.json B.json``: the table and figure of
runs made before (one process per case: ``--cases U --out runs/control_U``).

Usage::

    python scripts/control_table.py --out runs/control_table
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import bagwec
from bagwec.config.jsonsafe import dumps
from bagwec.config.runspec import SeaState
from bagwec.frequency.bounds import incident_power_flux, lambda_over_2pi_bound
from bagwec.plotting.save import pyplot, save_figure
from bagwec.workflow.control import control_case

REPO = Path(__file__).resolve().parents[1]
CASES = ("U", "M", "L")
PERIODS = (0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5)
STRATEGIES = ("constant", "latching", "declutching")
_STYLE = {"constant": ("k", "o"), "latching": ("tab:blue", "s"),
          "declutching": ("tab:orange", "^")}


def bound_power(case, period: float, amplitude: float) -> float:
    """lambda/2pi bound times the incident flux J = rho g A^2 v_g / 2 [W]."""
    water = case.device.water
    omega = 2 * math.pi / period
    flux = incident_power_flux(omega, water.depth, water.rho, water.g, amplitude)
    return float(flux * lambda_over_2pi_bound(omega, water.depth, water.g))


def run(cases, periods, amplitude, quick: bool):
    rows = []
    tuning = (dict(n_settle=6, n_window=4, refine=1, g_grid_size=4,
                   hold_grid=(0.0, 0.1, 0.2, 0.3, 0.4)) if quick else None)
    for name in cases:
        case = bagwec.assemble(REPO / "scenarios" / f"case_{name}.toml")
        for period in periods:
            sea = SeaState(kind="regular", amplitude=amplitude, period=period,
                           ramp=2 * period if quick else 5 * period)
            duration = sea.ramp + (8 if quick else 25) * period
            row = {"case": name, "period_s": period, "amplitude_m": amplitude,
                   "bound_W": bound_power(case, period, amplitude)}
            for strategy in STRATEGIES:
                start = time.perf_counter()
                res = control_case(case, sea, strategy, duration=duration, tuning=tuning)
                res.pop("dataset")
                res.pop("reference_dataset")
                row[strategy] = {k: res[k] for k in (
                    "mean_power_W", "reference_power_W", "gain", "status", "reference_status",
                    "linear_mean_power_W", "linear_reference_power_W", "g_on_m3_per_s_Pa",
                    "g_max_m3_per_s_Pa", "reference_g_m3_per_s_Pa", "control_interval_s",
                    "tuned", "window_s") if k in res}
                for k in ("hold_s", "free_s", "limit", "reference_limit"):
                    if k in res:
                        row[strategy][k] = res[k]
                row[strategy]["wall_time_s"] = time.perf_counter() - start
                print(f"  case {name} T {period:g} s {strategy:11s} P {res['mean_power_W']:.5g} W"
                      f" (linear {res['linear_mean_power_W']:.5g} W) gain {res['gain']:.3f} "
                      f"status {res['status']} ({row[strategy]['wall_time_s']:.0f} s)",
                      flush=True)
            rows.append(row)
    return rows


def add_optimal(rows, n_intervals: int) -> None:
    """Fill ``row["optimal"]`` (mean power, status, gain over the best constant conductance,
    energy-balance residual, solve time) with `optimal_periodic` at g_max of the row."""
    from bagwec.timedomain.optimal import optimal_periodic
    from bagwec.timedomain.waves import RegularWave

    cases = {}
    for row in rows:
        name = row["case"]
        if name not in cases:
            cases[name] = bagwec.assemble(REPO / "scenarios" / f"case_{name}.toml")
        case = cases[name]
        c = row["constant"]
        wave = RegularWave(amplitude=row["amplitude_m"], period=row["period_s"])
        start = time.perf_counter()
        res = optimal_periodic(case.nonlinear, wave, g_max=c["g_max_m3_per_s_Pa"],
                               n_intervals=n_intervals, linear=case.linear)
        row["optimal"] = {"mean_power_W": float(res.mean_power_W), "status": str(res.status),
                          "message": str(res.message), "n_intervals": n_intervals,
                          "gain": float(res.mean_power_W) / c["reference_power_W"],
                          "energy_relative_residual":
                              float(res.energy_balance["relative_residual"]),
                          "wall_time_s": time.perf_counter() - start}
        print(f"  case {name} T {row['period_s']:g} s optimal     P "
              f"{res.mean_power_W:.5g} W gain {row['optimal']['gain']:.3f} status {res.status}"
              f" ({row['optimal']['wall_time_s']:.0f} s)", flush=True)


def _optimal_cell(row) -> str:
    opt = row.get("optimal")
    if opt is None:
        return "not computed"
    if opt["status"] != "ok":
        return f"{opt['status']} ({opt['message']})"
    return f"{opt['mean_power_W']:.4g} ({opt['gain']:.3f})"


def table(rows) -> str:
    head = ("| case | T [s] | P constant [W] | P latching [W] | gain latching | "
            "hold [s] | P declutching [W] | gain declutching | free [s] | "
            "P optimal [W] (gain) | lambda/2pi bound [W] | validity |")
    lines = [head, "| " + " | ".join(["---"] * 12) + " |"]
    for r in rows:
        c, lt, dc = r["constant"], r["latching"], r["declutching"]
        status = {c["status"], lt["status"], dc["status"], c["reference_status"]}
        lines.append(
            f"| {r['case']} | {r['period_s']:g} | {c['mean_power_W']:.4g} | "
            f"{lt['mean_power_W']:.4g} | {lt['gain']:.3f} | {lt.get('hold_s', 0):.2f} | "
            f"{dc['mean_power_W']:.4g} | {dc['gain']:.3f} | {dc.get('free_s', 0):.2f} | "
            f"{_optimal_cell(r)} | {r['bound_W']:.4g} | {', '.join(sorted(status))} |")
    return "\n".join(lines)


def figure(rows, path: Path) -> Path:
    plt = pyplot()
    cases = list(dict.fromkeys(r["case"] for r in rows))
    fig, axes = plt.subplots(1, len(cases), figsize=(4.2 * len(cases), 3.8), squeeze=False)
    for ax, name in zip(axes[0], cases):
        sub = [r for r in rows if r["case"] == name]
        t = [r["period_s"] for r in sub]
        for strategy in STRATEGIES:
            color, marker = _STYLE[strategy]
            ax.plot(t, [r[strategy]["mean_power_W"] for r in sub], marker=marker, color=color,
                    label=f"{strategy} (nonlinear)")
            ax.plot(t, [r[strategy]["linear_mean_power_W"] for r in sub], ls=":", color=color,
                    lw=1)
        opt = [(r["period_s"], r["optimal"]["mean_power_W"]) for r in sub
               if r.get("optimal", {}).get("status") == "ok"]
        if opt:
            ax.plot(*zip(*opt), marker="*", color="tab:green", label="optimal g(t) (bound)")
        ax.plot(t, [r["bound_W"] for r in sub], "--", color="0.5", label="lambda/2pi bound")
        ax.set_yscale("log")
        ax.set_xlabel("wave period [s]")
        ax.set_title(f"case {name}, A = {sub[0]['amplitude_m'] * 100:g} cm", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("mean PTO power [W]")
    axes[0][0].legend(fontsize=7, title="dotted: linear model", title_fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/control_table"))
    ap.add_argument("--figure", type=Path, default=REPO / "docs" / "figures" /
                    "control_power.png")
    ap.add_argument("--amplitude", type=float, default=0.01, help="wave amplitude [m]")
    ap.add_argument("--periods", type=str, default=None,
                    help="comma-separated periods [s] (default 0.8..2.5, 8 periods)")
    ap.add_argument("--cases", type=str, default=None, help="comma-separated, default U,M,L")
    ap.add_argument("--merge", type=Path, nargs="+", default=None, metavar="JSON",
                    help="no runs: the table and figure of control_table.json files written "
                    "before (e.g. one per case, run in parallel)")
    ap.add_argument("--optimal", action="store_true",
                    help="add the optimal bound (optimal_periodic) to the rows")
    ap.add_argument("--optimal-intervals", type=int, default=40,
                    help="control intervals per period of the optimal problem (default 40, "
                    "as bagwec control)")
    ap.add_argument("--quick", action="store_true",
                    help="case M at T = 2 s, short runs, a coarse tuning grid (the script's "
                    "test)")
    args = ap.parse_args(argv)
    cases = CASES if args.cases is None else tuple(args.cases.split(","))
    periods = PERIODS if args.periods is None else tuple(float(v) for v in
                                                         args.periods.split(","))
    if args.quick:
        cases = ("M",) if args.cases is None else cases
        periods = (2.0,) if args.periods is None else periods
    start = time.perf_counter()
    if args.merge:
        parts = [json.loads(Path(f).read_text()) for f in args.merge]
        rows = [r for part in parts for r in part["rows"]]
        wall = sum(part["wall_time_s"] for part in parts)
    else:
        rows = run(cases, periods, args.amplitude, args.quick)
        wall = time.perf_counter() - start
    if args.optimal:
        opt_start = time.perf_counter()
        add_optimal(rows, args.optimal_intervals)
        wall += time.perf_counter() - opt_start
    args.out.mkdir(parents=True, exist_ok=True)
    data = {"amplitude_m": rows[0]["amplitude_m"], "quick": args.quick, "rows": rows,
            "wall_time_s": wall}
    (args.out / "control_table.json").write_text(dumps(data, indent=2))
    fig = figure(rows, args.figure)
    print(table(rows))
    print(f"wrote {args.out / 'control_table.json'} and {fig} in "
          f"{data['wall_time_s']:.0f} s")
    gains = [r[s]["gain"] for r in rows for s in ("latching", "declutching")]
    diff = max(abs(r[s]["linear_mean_power_W"] / r[s]["mean_power_W"] - 1) for r in rows
               for s in STRATEGIES)
    print(f"gain range {min(gains):.3f} .. {max(gains):.3f}; linear vs nonlinear mean power, "
          f"largest relative difference {diff:.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
