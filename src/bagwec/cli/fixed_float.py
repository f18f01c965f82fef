"""``bagwec fixed-float SCENARIO [--top-depth 1.0] [--tanks 1+3] [--tubes 9] [--points N]``.

The cylinder's heave natural period as the bag deflates with the float fixed so that the
top of the bag is ``--top-depth`` below the mean water line (paper figure 8,
`bagwec.frequency.fixed_float.natural_period_curve`), for the device of the scenario (its
``[case]`` is validated as by every command, but not used: the sweep runs over bag
volumes). Each point solves the fixed-float
statics, a coarse BEM of that shape (cached by content hash; ``--mesh fine`` uses the
default mesh of the case databases; ``--band auto``, the default, 10 frequencies around
the point's period, ``--band fixed`` 29 over 1.2-24 rad/s) and the forced response of the
cylinder; a progress bar over the points is shown on stderr unless ``--quiet``.

Output: a table with units (bag volume [L], pressure [m of water], natural period [s], peak
|zeta_c / F| [mm/N], static stiffness [N/m]) and whether the period first rises and then
falls; ``--json`` one object whose keys carry their units (`JSON_KEYS`); ``--plot FILE``
the figure-8 layout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.cli.common import add_scenario_argument, plot_path, print_json

__all__ = ["register", "curve_summary", "JSON_KEYS", "MAX_POINTS"]

MAX_POINTS = 200
#: JSON key -> variable of the curve Dataset (arrays over the points, fullest bag first).
_ARRAYS = {"bag_volume_L": "bag_volume", "pressure_m": "pressure",
           "natural_period_s": "natural_period", "peak_response_m_per_N": "peak_response",
           "static_stiffness_N_per_m": "static_stiffness",
           "cylinder_added_mass_kg": "cylinder_added_mass", "z_bottom_m": "z_bottom",
           "support_force_N": "support_force"}
JSON_KEYS = ("scenario", "top_depth_m", "tanks", "tubes", "mesh", *_ARRAYS,
             "rises_then_falls", "max_period_s", "max_period_pressure_m",
             "max_period_bag_volume_L", "deflated_natural_period_s",
             "paper_deflated_period_measured_s", "bem")

_MESHES = ("coarse", "fine")


def curve_summary(ds, *, scenario=None, mesh: str = "coarse") -> dict:
    """The ``--json`` object of one curve (`JSON_KEYS`)."""
    out = {"scenario": None if scenario is None else str(scenario),
           "top_depth_m": float(ds.attrs["top_depth_m"]), "tanks": ds.attrs["tanks"],
           "tubes": int(ds.attrs["tubes"]), "mesh": mesh}
    for key, name in _ARRAYS.items():
        out[key] = np.asarray(ds[name].values)
    out["rises_then_falls"] = bool(ds.attrs["rises_then_falls"])
    for key in ("max_period_s", "max_period_pressure_m", "max_period_bag_volume_L",
                "paper_deflated_period_measured_s"):
        out[key] = float(ds.attrs[key])
    out["deflated_natural_period_s"] = (float(ds["deflated_natural_period"])
                                        if "deflated_natural_period" in ds else None)
    out["bem"] = {"band": ds.attrs["band"], "n_sectors": int(ds.attrs["bem_n_sectors"]),
                  "panel_size_m": float(ds.attrs["bem_panel_size"]),
                  "panels_per_element": int(ds.attrs["bem_panels_per_element"]),
                  "omega_min_rad_s": float(ds.attrs["omega_min_rad_s"]),
                  "omega_max_rad_s": float(ds.attrs["omega_max_rad_s"]),
                  "n_omegas": int(ds.attrs["n_omegas"])}
    # keep the key order of JSON_KEYS
    return {k: out[k] for k in JSON_KEYS}


def _run(args) -> int:
    from bagwec.config.paths import writable_file
    from bagwec.frequency.fixed_float import (
        COARSE_BEM,
        fixed_float_case,
        natural_period_curve,
    )
    from bagwec.hydro import mesh as bmesh
    from bagwec.statics.fixed_float import fixed_draught
    from bagwec.workflow.case import assemble

    if isinstance(args.points, bool) or not 3 <= args.points <= MAX_POINTS:
        raise ValueError(f"--points = {args.points}: must be in 3..{MAX_POINTS}")
    if args.tubes < 1:
        raise ValueError(f"--tubes = {args.tubes}: must be >= 1 (the PTO of the test is open)")
    plot = None if args.plot is None else plot_path(args.plot)
    if plot is not None:
        writable_file(plot, "--plot")
    case = assemble(args.scenario)  # [sea] and [run] checked
    case.equilibrium  # [case] branch checked against the statics, as by every command
    device = case.device
    try:
        fixed_draught(device, args.top_depth)
    except ValueError as exc:
        raise ValueError(f"--top-depth = {args.top_depth!r}: {exc}") from None
    fixed_float_case(device, 1e-3, args.tanks, args.tubes)  # --tanks checked
    bem = dict(COARSE_BEM) if args.mesh == "coarse" else dict(
        n_sectors=bmesh.DEFAULT_N_SECTORS, panel_size=bmesh.DEFAULT_PANEL_SIZE,
        panels_per_element=bmesh.DEFAULT_PANELS_PER_ELEMENT)
    ds = natural_period_curve(device, args.top_depth, args.tanks, args.tubes,
                              n_points=args.points, bem=bem, progress=not args.quiet,
                              omegas="auto" if args.band == "auto" else None)
    summary = curve_summary(ds, scenario=args.scenario, mesh=args.mesh)
    written = None
    if plot is not None:
        from bagwec.plotting.fixed_float import plot_fixed_float

        written = plot_fixed_float(ds, plot)
    if args.json:
        print_json(summary)
        return 0
    print(f"float fixed, bag top {summary['top_depth_m']:g} m below the water line; tanks "
          f"{summary['tanks']}, {summary['tubes']} tubes; {args.mesh} BEM mesh "
          f"({summary['bem']['n_sectors']} sectors, {summary['bem']['panel_size_m']:g} m "
          f"panels), {args.band} band ({summary['bem']['n_omegas']} frequencies within "
          f"{summary['bem']['omega_min_rad_s']:.3g}-{summary['bem']['omega_max_rad_s']:.3g} "
          "rad/s)")
    print("  bag volume [L]  pressure [m]  T_n [s]  peak |z/F| [mm/N]  k_static [N/m]")
    for v, p, t, h, k in zip(summary["bag_volume_L"], summary["pressure_m"],
                             summary["natural_period_s"], summary["peak_response_m_per_N"],
                             summary["static_stiffness_N_per_m"]):
        print(f"  {v:14.3f}  {p:12.5f}  {t:7.4f}  {h * 1e3:17.4f}  {k:14.1f}")
    verdict = "rises, then falls" if summary["rises_then_falls"] else \
        "does NOT first rise and then fall"
    print(f"as the bag deflates the natural period {verdict}: maximum "
          f"{summary['max_period_s']:.4f} s at P = {summary['max_period_pressure_m']:.5f} m "
          f"(V = {summary['max_period_bag_volume_L']:.3f} L)")
    deflated = summary["deflated_natural_period_s"]
    if deflated is not None:
        print(f"deflated free device: heave natural period {deflated:.4f} s (model, same "
              f"mesh); measured {summary['paper_deflated_period_measured_s']:.2f} s (paper)")
    if written is not None:
        print(f"figure: {written}")
    return 0


def register(subparsers) -> None:
    from bagwec.frequency.fixed_float import DEFAULT_TANKS, DEFAULT_TUBES
    from bagwec.statics.fixed_float import DEFAULT_TOP_DEPTH

    p = subparsers.add_parser(
        "fixed-float", help="cylinder heave natural period with the float fixed (figure 8)",
        description="Heave natural period of the bottom cylinder as the bag deflates, the "
        "float fixed so that the top of the bag is --top-depth below the water line, the "
        "cylinder forced in still water (paper figure 8). Uses the scenario's device.")
    add_scenario_argument(p)
    p.add_argument("--top-depth", type=float, default=DEFAULT_TOP_DEPTH, metavar="M",
                   help=f"depth of the bag top below the mean water line [m] (default "
                   f"{DEFAULT_TOP_DEPTH:g})")
    p.add_argument("--tanks", default=DEFAULT_TANKS, metavar="N1+N2",
                   help=f"V1+V2 tanks (default {DEFAULT_TANKS})")
    p.add_argument("--tubes", type=int, default=DEFAULT_TUBES, metavar="N",
                   help=f"open PTO tubes (default {DEFAULT_TUBES})")
    p.add_argument("--points", type=int, default=16, metavar="N",
                   help=f"bag volumes from near full to near empty, 3..{MAX_POINTS} (default 16)")
    p.add_argument("--mesh", choices=_MESHES, default="coarse",
                   help="BEM mesh: coarse (default) or fine (the case databases' mesh, about "
                   "3 times slower per point: benchmarks/bench_fixed_float.py)")
    p.add_argument("--band", choices=("auto", "fixed"), default="auto",
                   help="BEM frequencies: auto (default: 10 around each point's period, from "
                   "its static stiffness) or fixed (29 over 1.2-24 rad/s at every point)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (keys with units)")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="draw the paper's figure 8 layout into this file (.png added to a "
                   "name without a suffix; not an existing folder)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)
