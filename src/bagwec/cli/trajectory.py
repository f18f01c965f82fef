"""``bagwec trajectory SCENARIO [--json] [--plot FILE.png]``: the static S trajectory.

The scenario is validated as by every command (`bagwec.workflow.case.assemble`: ``[sea]``,
``[run]``, and ``[case] branch`` against the case's mean equilibrium).
"""

from __future__ import annotations

from pathlib import Path

from bagwec.cli.common import add_scenario_argument, plot_path, print_json

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.config.paths import writable_file
    from bagwec.statics.trajectory import trajectory
    from bagwec.workflow.case import assemble

    plot = None if args.plot is None else plot_path(args.plot)
    if plot is not None:
        writable_file(plot, "--plot")
    case = assemble(args.scenario)  # [sea] and [run] checked
    case.equilibrium  # [case] branch checked against the statics
    device = case.device
    traj = trajectory(device, n_points=args.points)
    rho_g = device.water.rho_g
    out = {
        "pressure_m": traj.pressure / rho_g,
        "bag_volume_L": traj.bag_volume * 1e3,
        "z_top_m": traj.z_top,
        "z_bottom_m": traj.z_bottom,
        "vertical_force_per_tendon_N": traj.vertical_force_per_tendon,
        "turning_points": [
            {"pressure_m": tp.pressure_m, "bag_volume_L": tp.bag_volume * 1e3,
             "z_top_m": tp.z_top, "z_bottom_m": tp.z_bottom} for tp in traj.turning_points],
    }
    if plot is not None:
        from bagwec.plotting.statics import plot_trajectory

        # the file's own case always; the paper's case files beside it, if there are any
        path = plot_trajectory(traj, plot, scenario_dir=Path(args.scenario).parent,
                               case=case.equilibrium)
        if not args.json:
            print(f"figure: {path}")
    if args.json:
        print_json(out)
        return 0
    print(f"{len(traj.bag_volume)} points, bag volume {out['bag_volume_L'][0]:.2f}.."
          f"{out['bag_volume_L'][-1]:.2f} L, pressure {out['pressure_m'].min():.4f}.."
          f"{out['pressure_m'].max():.4f} m of water")
    for name, tp in zip(("lower", "upper"), out["turning_points"]):
        print(f"  vertical tangent ({name} volume): P = {tp['pressure_m']:.5f} m, "
              f"V = {tp['bag_volume_L']:.3f} L, z_top = {tp['z_top_m']:.4f} m")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("trajectory", help="static S trajectory of the device",
                              description="Static trajectory traced by continuation in bag "
                              "volume from nearly deflated to tight, with both vertical tangents.")
    add_scenario_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="draw the paper's figure 5 into this file (.png added to a name "
                   "without a suffix; not an existing folder)")
    p.add_argument("--points", type=int, default=200, help="points along the trajectory")
    p.set_defaults(func=_run)
