"""Which of the BEM's damping and excitation is converged: the evidence for
`bagwec.hydro.bem.haskind_excitation`.

For case M at a few frequencies, solves the BEM on the default mesh and on two refined ones
(panel size x 0.5 and x 0.3, sectors x 2 and x 3, bag panels per element x 2 and x 3) and
prints, for float heave and as the median over the bag modes, the damping B_ii and the
Haskind damping of the BEM excitation c |X_i|^2 (c = k / (4 rho g v_g)). The quantity that
moves less under refinement is the converged one; the other is taken from it.

    python scripts/haskind_convergence.py [--omegas 7,10] [--case M] [--quick]

About 100 s on 2 cores for two frequencies (the finest mesh has 31 536 panels).
``--quick``: the default mesh and the first refinement only (a check for tests).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import bagwec
from bagwec.hydro import bem, mesh
from bagwec.hydro.dispersion import group_velocity, wave_number

ROOT = Path(__file__).resolve().parents[1]
LEVELS = ((1.0, 1, 1), (0.5, 2, 2), (0.3, 3, 3))  # panel size, sectors, bag panels factors


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--omegas", default="7,10", help="frequencies [rad/s], comma separated")
    parser.add_argument("--case", default="M", help="scenarios/case_<CASE>.toml")
    parser.add_argument("--quick", action="store_true",
                        help="the default mesh and the first refinement only (tests)")
    args = parser.parse_args(argv)
    omegas = np.array([float(v) for v in args.omegas.split(",")])
    case = bagwec.assemble(ROOT / "scenarios" / f"case_{args.case}.toml")
    eq = case.equilibrium
    water = eq.device.water
    c = (wave_number(omegas, water.depth, water.g)
         / (4 * water.rho * water.g * group_velocity(omegas, water.depth, water.g)))
    rows = []
    for size, sectors, per_element in LEVELS[:2] if args.quick else LEVELS:
        start = time.perf_counter()
        ds = bem.to_paper_convention(bem.compute_database(
            eq, omegas=omegas, panel_size=mesh.DEFAULT_PANEL_SIZE * size,
            n_sectors=mesh.DEFAULT_N_SECTORS * sectors,
            panels_per_element=mesh.DEFAULT_PANELS_PER_ELEMENT * per_element, progress=False))
        names = [str(n) for n in ds["radiating_dof"].values]
        b = np.einsum("wii->wi", ds["radiation_damping"].sel(
            influenced_dof=names, radiating_dof=names).transpose(
            "omega", "influenced_dof", "radiating_dof").values)
        x = ds["excitation_force"].sel(wave_direction=0.0, influenced_dof=names).transpose(
            "omega", "influenced_dof").values
        rows.append((int(ds.attrs["mesh_nb_faces"]), b, c[:, None] * np.abs(x) ** 2, names))
        print(f"mesh {len(rows)}: {rows[-1][0]} panels, {time.perf_counter() - start:.0f} s",
              flush=True)
    names = rows[0][3]
    fh = names.index("float_heave")
    bag = [i for i, n in enumerate(names) if n.startswith("bag_")]
    print("\nfloat heave [kg/s]; bag: median over the bag modes of the change from the "
          "finest mesh [%]")
    print("| omega [rad/s] | panels | B float | c|X|^2 float | B bag change | "
          "c|X|^2 bag change |")
    print("| --- | --- | --- | --- | --- | --- |")
    fine_b, fine_h = rows[-1][1], rows[-1][2]
    for i, w in enumerate(omegas):
        for faces, b, h, _ in rows:
            db = 100 * np.median(np.abs(b[i, bag] / fine_b[i, bag] - 1))
            dh = 100 * np.median(np.abs(h[i, bag] / fine_h[i, bag] - 1))
            print(f"| {w:g} | {faces} | {b[i, fh]:.1f} | {h[i, fh]:.1f} | {db:.2f} | "
                  f"{dh:.2f} |")


if __name__ == "__main__":
    main()
