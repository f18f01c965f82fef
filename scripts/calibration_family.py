"""The calibration family: the paper-comparison quantities over every device that fits.

    .venv/bin/python scripts/calibration_family.py [--members 20] [--seed 13] [--quick]
        [--out scenarios/calibration_family.json]
        [--plot docs/figures/calibration_family_capture.png] [--replot] [--fixed-float]

Samples the dimensions the paper does not give (`bagwec.statics.calibration.
ASSUMED_DIMENSIONS`, scrambled Sobol, seeded), refits cone half-angle, pipe length and
cylinder height to Tables 1-2 per sample, keeps the samples within 1 mm of water of all six
table pressures whose deflated heave natural period is within 0.02 s of the measured 1.19 s
and whose cases keep their declared branch, and evaluates the paper-comparison quantities
(`bagwec.workflow.comparison.paper_comparison`) for each on coarse BEM databases
(`bagwec.workflow.family.COARSE_BEM`, cached under the bagwec cache). Member 0 is the
reference device, also evaluated on the committed reference databases (the coarse BEM's
error). Writes the family file (JSON: every member's dimensions, fit residuals, period,
quantities and whole device; `bagwec.workflow.family.load_family` reads it) and the
capture-width figure (paper figures 11 and 13 layout: the family's min-max band and the
reference device), and prints a table of each quantity's range and whether the paper
comparison's conclusion holds for every member.

``--quick``: 2 samples, 8 BEM frequencies on a very coarse mesh, 60 periods (a check that
the pipeline runs, for tests); ``--replot``: redraw the figure and the table from the file;
``--fixed-float``: also judge every member by paper figure 8 (the float fixed, the
cylinder's heave natural period rising then falling as the bag deflates:
`bagwec.workflow.family.add_fixed_float`, about 25 s per member) and write it into the file
(with ``--replot``: into the existing file).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from bagwec.config.jsonsafe import dumps
from bagwec.plotting.save import pyplot, save_figure
from bagwec.statics.calibration import PARAMETERS as _SECTION
from bagwec.workflow import family as fam

ROOT = Path(__file__).resolve().parents[1]

#: The conclusions of the README's paper-comparison table, as tests on one member's
#: quantities: (row, quantity keys, test of the conclusion the reference device shows).
CONCLUSIONS = (
    ("case U phase-shift period [s] (paper 1.32 s; within 0.05 s)",
     ["U_phase_shift_period_s"], lambda q: abs(q["U_phase_shift_period_s"] - 1.32) <= 0.05),
    ("phase-shift period decreases U -> M -> L", ["phase_shift_decreases_U_M_L"],
     lambda q: q["phase_shift_decreases_U_M_L"]),
    ("deflated heave natural period [s] (coarse BEM)", ["deflated_period_s"], None),
    ("rigid body, optimal PTO: peak CW / D_w (about 40 %)", ["rigid_optimal_peak_cw_over_dw"],
     lambda q: 0.35 <= q["rigid_optimal_peak_cw_over_dw"] <= 0.45),
    ("case M 1+6, optimal PTO: peak CW / D_w (> 40 %)", ["M_1+6_optimal_peak_cw_over_dw"],
     lambda q: q["M_1+6_optimal_peak_cw_over_dw"] > 0.40),
    ("case M 6+3, optimal PTO: peak CW / D_w (> 40 %)", ["M_6+3_optimal_peak_cw_over_dw"],
     lambda q: q["M_6+3_optimal_peak_cw_over_dw"] > 0.40),
    ("case M 6+3: max |cylinder - float| / A (paper up to 9)",
     ["M_6+3_optimal_max_relative_excursion_over_A"],
     lambda q: q["M_6+3_optimal_max_relative_excursion_over_A"] > 9),
    ("M1-M3, constant PTO: CW peaks (paper 2)",
     [f"{n}_constant_cw_peaks" for n in ("M1", "M2", "M3")],
     lambda q: all(q[f"{n}_constant_cw_peaks"] < 2 for n in ("M1", "M2", "M3"))),
    ("M1-M3, optimal PTO: CW peaks (paper generally 3)",
     [f"{n}_optimal_cw_peaks" for n in ("M1", "M2", "M3")],
     lambda q: all(q[f"{n}_optimal_cw_peaks"] < 3 for n in ("M1", "M2", "M3"))),
    ("M1-M3: sweep dampings with 2 CW peaks (of 5; paper generally)",
     [f"{n}_sweep_two_peaks" for n in ("M1", "M2", "M3")],
     lambda q: all(q[f"{n}_sweep_two_peaks"] <= 2 for n in ("M1", "M2", "M3"))),
    ("main peak longer as damping falls (M1-M3)",
     [f"{n}_main_peak_longer_as_damping_falls" for n in ("M1", "M2", "M3")],
     lambda q: all(q[f"{n}_main_peak_longer_as_damping_falls"] for n in ("M1", "M2", "M3"))),
    ("best case, 9 tubes / optimal PTO (paper M2-M3)",
     ["best_case_constant", "best_case_optimal"],
     lambda q: (q["best_case_constant"], q["best_case_optimal"])),
    ("fixed float (paper figure 8): cylinder T_n rises, then falls",
     ["fixed_float_rises_then_falls"], lambda q: q["fixed_float_rises_then_falls"]),
    ("fixed float: largest cylinder T_n [s]", ["fixed_float_max_period_s"], None),
    ("M1 above the upper tangent pressure [mm of water]", ["M1_tangent_distance_pressure_mm"],
     None),
    ("M1 below the upper tangent volume [L]", ["M1_tangent_distance_volume_L"], None),
)


def _range(values) -> str:
    vals = [v for v in values if v is not None]
    if not vals:
        return "-"
    if all(isinstance(v, (bool, str)) for v in vals):
        counts = {}
        for v in vals:
            counts[str(v)] = counts.get(str(v), 0) + 1
        return ", ".join(f"{k} x{c}" for k, c in sorted(counts.items()))
    if all(isinstance(v, int) for v in vals):
        return f"{min(vals)}-{max(vals)}" if min(vals) != max(vals) else f"{vals[0]}"
    lo, hi = float(min(vals)), float(max(vals))
    if lo < 0 and hi < 0 and lo == hi:  # a phase shift below the periods evaluated
        return f"< {-lo:.3f}"
    return f"{lo:.4g}" if lo == hi else f"{lo:.4g} .. {hi:.4g}"


def summary(data: dict) -> list[str]:
    """The table of ranges over the family and robust / sensitive per conclusion."""
    members = [m["quantities"] for m in data["members"]]
    lines = ["members' fitted parameters and criteria (reference; range over the family):"]
    for key, scale, unit in (("cone_half_angle", 180 / np.pi, "deg"), ("pipe_length", 1, "m"),
                             ("cylinder_height", 1, "m")):
        v = [m["fitted"][key] * scale for m in data["members"]]
        lines.append(f"  {key} [{unit}]: {v[0]:.4g}; {min(v):.4g} .. {max(v):.4g}")
    v = [max(abs(r) for r in m["residuals_mm"]) for m in data["members"]]
    lines.append(f"  max |P_model - P_table| [mm of water]: {v[0]:.3f}; {min(v):.3f} .. "
                 f"{max(v):.3f}")
    v = [m["deflated_period_s"] for m in data["members"]]
    lines.append(f"  deflated heave natural period (screening BEM) [s]: {v[0]:.4f}; "
                 f"{min(v):.4f} .. {max(v):.4f}")
    for dim in data["assumed_dimensions"]:
        v = [m["device"][_SECTION[dim["name"]][0]][_SECTION[dim["name"]][1]]
             for m in data["members"]]
        lines.append(f"  {dim['name']} [{dim['unit']}] (range {dim['low']:g}-{dim['high']:g}):"
                     f" {v[0]:.4g}; {min(v):.4g} .. {max(v):.4g}")
    lines.append("")
    lines += [f"{'quantity':62s} {'reference (coarse)':26s} {'range over the family':40s} "
             "conclusion"]
    for row, keys, test in CONCLUSIONS:
        if any(k not in q for q in members for k in keys):
            continue  # not evaluated (e.g. the fixed float without --fixed-float)
        ref = "; ".join(_range([members[0][k]]) for k in keys)
        rng = "; ".join(_range([q[k] for q in members]) for k in keys)
        if test is None:
            verdict = ""
        else:
            held = [test(q) == test(members[0]) for q in members]
            verdict = ("robust" if all(held) else
                       f"sensitive ({sum(held)}/{len(held)} members as the reference)")
        lines.append(f"{row:62s} {ref:26s} {rng:40s} {verdict}")
    return lines


def plot(data: dict, path: Path) -> None:
    """Capture widths of paper figures 11 and 13: the family band and the reference."""
    plt = pyplot()
    bands = data["capture_bands"]
    t = np.asarray(bands["period_s"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    colours = ("tab:blue", "tab:orange", "tab:green")
    panels = ((axes[0], ("M 1+3 optimal", "M 1+6 optimal", "M 6+3 optimal"), "-"),
              (axes[1], ("M1 optimal", "M2 optimal", "M3 optimal"), "-"),
              (axes[1], ("M1 constant", "M2 constant", "M3 constant"), "--"))
    for ax, names, style in panels:
        for name, colour in zip(names, colours):
            c = bands["curves"][name]
            ax.fill_between(t, c["min_m"], c["max_m"], color=colour, alpha=0.25, lw=0)
            ax.plot(t, c["default_m"], style, color=colour, lw=1.2, label=name)
    n = len(data["members"])
    axes[0].set_title(f"case M, PTO optimal ({n} members: band min-max)")
    axes[1].set_title("cases M1-M3 (1+3 tanks): optimal and 9 tubes")
    for ax in axes:
        ax.set_xlabel("period [s]")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("capture width [m]")
    fig.tight_layout()
    save_figure(fig, path)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=20,
                    help="accepted sampled members wanted (the reference comes on top)")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--max-samples", type=int, default=None,
                    help="give up after this many samples (default 5 x members)")
    ap.add_argument("--quick", action="store_true",
                    help="2 samples, 8 frequencies, very coarse mesh, 60 periods (tests)")
    ap.add_argument("--out", type=Path, default=ROOT / "scenarios" / "calibration_family.json")
    ap.add_argument("--plot", type=Path,
                    default=ROOT / "docs" / "figures" / "calibration_family_capture.png")
    ap.add_argument("--replot", action="store_true",
                    help="redraw the figure and the table from --out, no computation")
    ap.add_argument("--fixed-float", action="store_true",
                    help="also judge every member by paper figure 8 (about 25 s a member)")
    args = ap.parse_args(argv)
    if args.members < 1:
        ap.error(f"--members {args.members}: must be >= 1")
    if args.replot:
        data = json.loads(args.out.read_text())
    else:
        members, max_samples = args.members, args.max_samples
        if args.quick:
            members, max_samples = min(members, 2), 2
        data = fam.run_family(members, args.seed, ROOT / "scenarios", quick=args.quick,
                              max_samples=max_samples, stream=sys.stderr)
    if args.fixed_float:
        fam.add_fixed_float(data, n_points=fam.FIXED_FLOAT_POINTS,
                            stream=sys.stderr)
    if args.fixed_float or not args.replot:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        partial = args.out.with_name(args.out.name + ".partial")  # no half-written file
        partial.write_text(dumps(data, indent=None) + "\n")  # one line: 210 kB, not 380
        partial.replace(args.out)
    print(f"family: {data['samples']} samples, {data['members_accepted']} accepted, "
          f"{data['samples_rejected']} rejected ({data['rejected_by_reason']}); "
          f"wall {data['wall_time_s']:.0f} s")
    for r in data["rejected"]:
        print(f"  rejected sample {r['index']}: {r['reason']}: {r['message']}")
    print("\ncoarse minus full BEM, reference device:")
    for k, v in data["default"]["coarse_minus_full"].items():
        print(f"  {k:48s} {v}")
    print()
    for line in summary(data):
        print(line)
    plot(data, args.plot)
    print(f"\nwrote {args.out} and {args.plot}")


if __name__ == "__main__":
    main()
