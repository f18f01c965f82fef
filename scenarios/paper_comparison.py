"""Compare the linear frequency-domain model with the paper's regular-wave results.

Prints a table (model vs paper, and the difference) and draws two figures. The quantities
come from `bagwec.workflow.comparison.paper_comparison` (shared with the calibration family,
`scripts/calibration_family.py`):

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
from pathlib import Path

from bagwec.hydro import bem as hydro
from bagwec.plotting.rao import plot_figure10
from bagwec.plotting.save import pyplot, save_figure
from bagwec.workflow.case import assemble
from bagwec.workflow.comparison import PERIODS, QUICK_PERIODS, paper_comparison, print_table

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def case_for(name: str, directory: Path, compute: bool):
    """Case ``name`` (`bagwec.workflow.case.assemble`) with ``directory/hydro_<name>.nc`` as
    its database, else (``compute``) its own (cache, shipped reference, or BEM)."""
    path = directory / f"hydro_{name}.nc"
    if not path.exists() and not compute:
        raise SystemExit(f"{path} missing: commit the database or pass --compute")
    scenario = HERE / ("deflated.toml" if name == "deflated" else f"case_{name}.toml")
    return assemble(scenario, database=path if path.exists() else None)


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
        if name == "deflated" and not (args.database_dir / "hydro_deflated.nc").exists():
            return None
        if name not in cases:
            cases[name] = case_for(name, args.database_dir, args.compute)
        return cases[name]

    result = paper_comparison(case, periods)
    print_table(result.rows)

    args.plot.parent.mkdir(parents=True, exist_ok=True)
    plot_figure10([ds for _, ds, _ in result.table1], args.plot)
    second = args.plot.with_name(args.plot.stem + "_capture" + args.plot.suffix)
    _plot_capture(result.fig2, result.fig3, second)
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
