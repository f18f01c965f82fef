"""``bagwec scale SCENARIO --factor S [--water sea|fresh] [--air-volumes eq6|cube] --out FILE``.

Writes the Froude-scaled prototype of a model-scale scenario as a self-contained scenario
file with every value at full scale and a comment saying where they came from, and its
Froude-scaled BEM database next to it (`bagwec.workflow.scale.write_scaled_scenario`).
The same prototype, without writing it out: a ``[scale]`` section in the scenario
(`bagwec.config.scaling`). ``--json`` prints ``scenario``, ``database``, ``case`` and
``p_prototype_m``.
"""

from __future__ import annotations

from pathlib import Path

from bagwec.cli.common import add_scenario_argument, print_json
from bagwec.config.scaling import AIR_VOLUME_RULES, MAX_FACTOR, WATER_DENSITIES

__all__ = ["register"]


def _run(args) -> int:
    from bagwec.workflow.scale import write_scaled_scenario

    summary = write_scaled_scenario(args.scenario, args.out, factor=args.factor,
                                    water=args.water, air_volumes=args.air_volumes)
    if args.json:
        print_json(summary)
        return 0
    print(f"prototype {summary['case']} (1:{args.factor:g}, {args.water} water): "
          f"{summary['scenario']}, database {summary['database']}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("scale", help="write the Froude-scaled prototype of a scenario",
                              description="Froude scaling (paper eq. 6 for the air volumes) "
                              "of a model-scale scenario, written out as a scenario file "
                              "with its scaled BEM database.")
    add_scenario_argument(p)
    p.add_argument("--factor", type=float, required=True, metavar="S",
                   help=f"length scale prototype / model, in [1, {MAX_FACTOR:g}]")
    p.add_argument("--water", default="sea", choices=tuple(WATER_DENSITIES),
                   help="water of the prototype (default sea, 1025 kg/m3)")
    p.add_argument("--air-volumes", default="eq6", choices=AIR_VOLUME_RULES,
                   help="air-volume rule: eq6 (paper eq. 6, default) or cube (S^3 alone)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.toml",
                   help="the scenario file to write (the database goes next to it)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)
