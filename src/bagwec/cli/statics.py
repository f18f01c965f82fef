"""``bagwec statics SCENARIO [--json]``: the mean static equilibrium of a case."""

from __future__ import annotations

from bagwec.cli.common import add_scenario_argument, print_json

__all__ = ["register", "equilibrium_summary"]


def equilibrium_summary(eq) -> dict:
    """The equilibrium of a case as a flat dict with units in the key names."""
    from bagwec.statics.calibration import case_check

    rho_g = eq.device.water.rho_g
    case = eq.case
    stab = eq.stability()
    out = {
        "case": None if case is None else case.name,
        "pressure_m": eq.pressure_m,
        "pressure_Pa": eq.pressure,
        "bag_volume_L": eq.bag_volume * 1e3,
        "z_top_m": eq.z_top,
        "z_bottom_m": eq.z_bottom,
        "angle_top_rad": eq.angle_top,
        "tension_N": eq.tension,
        "vertical_force_per_tendon_N": eq.vertical_force_per_tendon,
        "branch": eq.branch,
        "draught_m": eq.draught,
        "waterplane_radius_m": eq.waterplane_radius,
        "stability_limit_N": stab["limit"],
        "stable": stab["stable"],
        "n_elements": eq.n_elements,
        "residual": eq.residual,
    }
    if case is not None and case.pressure_table is not None:
        out["pressure_table_m"] = case.pressure_table / rho_g
        out["pressure_error_m"] = case_check(eq.device, case)
        out["branch_expected"] = case.branch
    return out


def _run(args) -> int:
    from bagwec.config.scenario import load_scenario
    from bagwec.statics.trajectory import solve_case

    scenario = load_scenario(args.scenario)
    eq = solve_case(scenario.device, scenario.case)
    summary = equilibrium_summary(eq)
    if args.json:
        print_json(summary)
        return 0
    print(f"case {summary['case']}: {summary['branch']} section of the S trajectory")
    units = {"_m": "m", "_L": "L", "_N": "N", "_rad": "rad", "_Pa": "Pa"}
    for key, value in summary.items():
        if key in ("case", "branch"):
            continue
        unit = next((u for s, u in units.items() if key.endswith(s)), "")
        name = key
        for suffix in units:
            if key.endswith(suffix):
                name = key[: -len(suffix)]
        if isinstance(value, float):
            print(f"  {name:28s} {value:12.6g} {unit}")
        else:
            print(f"  {name:28s} {value!s:>12} {unit}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("statics", help="static equilibrium of a case",
                              description="Mean static equilibrium of the case (bag volume "
                              "fixes the amount of air; the tabulated pressure is a check).")
    add_scenario_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)
