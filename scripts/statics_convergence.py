"""Convergence of the chain statics in N against the paper's arc-element shooting.

    .venv/bin/python scripts/statics_convergence.py [SCENARIO]

Prints the bag pressure of the case's mean bag volume for N = 8..64 straight elements and
for 400 arc elements (paper eq 1, shooting on the total tension).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from bagwec.config.scenario import load_scenario
from bagwec.statics import chain as statics
from bagwec.statics import paper_method

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenarios" / "case_M.toml"
    sc = load_scenario(path)
    dev, volume = sc.device, sc.case.bag_volume
    ref = paper_method.paper_equilibrium(dev, volume, n_elements=400)
    p_ref = ref["pressure"] / dev.water.rho_g
    print(f"case {sc.case.name}, bag volume {volume * 1e3:.3f} L")
    print(f"{'N':>5} {'P [m]':>10} {'P - P_arcs [mm]':>16} {'z_bottom [m]':>13}")
    for n in (8, 16, 32, 64):
        d = dataclasses.replace(dev, bag=dataclasses.replace(dev.bag, n_elements=n))
        eq = statics.solve_volume(d, volume)
        print(f"{n:5d} {eq.pressure_m:10.5f} {(eq.pressure_m - p_ref) * 1e3:16.3f} "
              f"{eq.z_bottom:13.5f}")
    print(f"arcs  {p_ref:10.5f} {'(400 arc elements)':>16} {ref['z_bottom']:13.5f}")


if __name__ == "__main__":
    main()
