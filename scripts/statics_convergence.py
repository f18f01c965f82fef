"""Convergence of the chain statics in N against the paper's arc-element shooting.

    .venv/bin/python scripts/statics_convergence.py [SCENARIO]

Prints the bag pressure of the case's mean bag volume for N = 8..64 straight elements and
for 400 arc elements (paper eq 1, shooting on the total tension), and the observed order of
convergence log2(e_N / e_2N) of each halving (second order expected: the chain's straight
elements cut the arcs' chords).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

from bagwec.config.scenario import load_scenario
from bagwec.statics import chain as statics
from bagwec.statics import paper_method

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        default=ROOT / "scenarios" / "case_M.toml")
    args = parser.parse_args(argv)
    sc = load_scenario(args.scenario)
    dev, volume = sc.device, sc.case.bag_volume
    ref = paper_method.paper_equilibrium(dev, volume, n_elements=400)
    p_ref = ref["pressure"] / dev.water.rho_g
    print(f"case {sc.case.name}, bag volume {volume * 1e3:.3f} L")
    print(f"{'N':>5} {'P [m]':>10} {'P - P_arcs [mm]':>16} {'z_bottom [m]':>13} "
          f"{'order':>6}")
    previous = None
    for n in (8, 16, 32, 64):
        d = dataclasses.replace(dev, bag=dataclasses.replace(dev.bag, n_elements=n))
        eq = statics.solve_volume(d, volume)
        error = eq.pressure_m - p_ref
        order = "" if previous is None else f"{math.log2(abs(previous / error)):6.2f}"
        previous = error
        print(f"{n:5d} {eq.pressure_m:10.5f} {error * 1e3:16.3f} {eq.z_bottom:13.5f} "
              f"{order:>6}")
    print(f"arcs  {p_ref:10.5f} {'(400 arc elements)':>16} {ref['z_bottom']:13.5f}")


if __name__ == "__main__":
    main()
