"""Print the README's eq. 6 vs S^3 comparison: the prototype of a case against its model.

For each air-volume rule (paper eq. 6 and S^3 alone) the prototype's air volumes, its
linear frequency-domain response in Froude-invariant form (heave per wave amplitude,
p / (rho g A), power / (rho g^1.5 L^3.5 (A/L)^2)) against the model's at Froude-scaled
periods, the period of peak power and the peak power, as a markdown table.

Usage (from the repository root; about 10 s, no BEM: the scaled reference database)::

    python scripts/scale_comparison.py [SCENARIO] [--factor 20] [--water sea] [--nonlinear]

``--nonlinear`` also runs the nonlinear model (CVODES, as ``bagwec simulate``) of the model
and of the eq. 6 prototype in regular waves of A = 2 and 5 mm, T = 1.4 s at model scale
(Froude-scaled for the prototype) and prints the relative differences of the
non-dimensional first harmonics and mean power over the last 10 of 25 periods (about 40 s).

SCENARIO defaults to ``scenarios/case_M.toml``; its model-scale statics pressure is used in
eq. 6 (``p_prototype_m``), so eq. 6 is exact.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np

import bagwec
from bagwec.config.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

def _nondimensional(case) -> dict:
    r = case.response
    w = case.device.water
    length = case.device.bag.tendon_length
    return {
        "top heave": r["top_rao"].values * np.exp(1j * r["top_phase"].values),
        "bottom heave": r["bottom_rao"].values * np.exp(1j * r["bottom_phase"].values),
        "p1": r["p1"].values / w.rho_g, "p2": r["p2"].values / w.rho_g,
        "power": r["power"].values / (w.rho * w.g**1.5 * length**1.5),
    }


def _prototype(source: Path, folder: Path, factor: float, water: str, rule: str,
               p_prototype_m: float) -> Path:
    """A copy of the scenario (and its device file) with a [scale] section."""
    text = source.read_text()
    for line in text.splitlines():
        if line.strip().startswith("device"):
            device = line.split("=", 1)[1].strip().strip('"')
            shutil.copy(source.parent / device, folder / Path(device).name)
    path = folder / f"{source.stem}_{rule}.toml"
    path.write_text(text + f'\n[scale]\nfactor = {factor!r}\nwater = "{water}"\n'
                    f'air_volumes = "{rule}"\np_prototype_m = {p_prototype_m!r}\n')
    return path


def _harmonics(case, amplitude: float, period: float) -> dict:
    """Non-dimensional first harmonics and mean power of a regular-wave run."""
    from bagwec.config.runspec import SeaState

    size = case.scenario.length_scale
    sea = SeaState(kind="regular", amplitude=amplitude, period=period, ramp=5 * period,
                   length_scale=size)
    res = bagwec.simulate_case(case, sea, duration=25 * period, dt=period / 28, rtol=1e-8,
                               atol=1e-10)
    t = res.dataset["time"].values
    sel = t > t[-1] - 10 * period + 1e-9
    w = 2 * np.pi / period
    water, length = case.device.water, case.device.bag.tendon_length
    out = {}
    for name in ("z_top", "z_bottom", "p1", "p2"):
        c = 2 * np.mean(res.dataset[name].values[sel] * np.exp(-1j * w * t[sel]))
        out[name] = c / (amplitude if name.startswith("z") else water.rho_g * amplitude)
    out["pto_power"] = float(np.mean(res.dataset["pto_power"].values[sel])) / (
        water.rho * water.g**1.5 * length**3.5 * (amplitude / length) ** 2)
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        default=ROOT / "scenarios" / "case_M.toml")
    parser.add_argument("--factor", type=float, default=20.0)
    parser.add_argument("--water", default="sea", choices=("sea", "fresh"))
    parser.add_argument("--nonlinear", action="store_true",
                        help="also compare the nonlinear models in small regular waves")
    args = parser.parse_args(argv)
    if load_scenario(args.scenario).scale is not None:
        raise SystemExit(f"{args.scenario}: give the model-scale scenario (no [scale])")
    model = bagwec.assemble(args.scenario)
    eq = model.equilibrium
    p_m = eq.pressure / model.device.water.rho_g * args.factor  # metres of water x S
    nd_model = _nondimensional(model)
    omega_model = model.response["omega"].values
    i_peak = int(np.argmax(nd_model["power"]))
    s = args.factor
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for rule in ("eq6", "cube"):
            path = _prototype(args.scenario, Path(tmp), s, args.water, rule, p_m)
            proto = bagwec.assemble(path)
            nd = _nondimensional(proto)
            dev = {k: float(np.max(np.abs(nd[k] - nd_model[k])) / np.max(np.abs(nd_model[k])))
                   for k in nd}
            j = int(np.argmax(nd["power"]))
            omega = proto.response["omega"].values
            rows.append((rule, proto, dev, 2 * np.pi / omega[j],
                         float(proto.response["power"].values[j]), nd["power"][j]))
            if rule == "eq6" and args.nonlinear:
                nonlinear = []
                for amplitude in (0.002, 0.005):
                    a = _harmonics(model, amplitude, 1.4)
                    b = _harmonics(proto, amplitude * s, 1.4 * s**0.5)
                    nonlinear.append((amplitude, {k: abs(b[k] - a[k]) / abs(a[k]) for k in a}))
    c, d = model.case, model.device
    print(f"case {model.name} ({args.scenario}) at 1:{s:g} in {args.water} water; eq. 6 with "
          f"P_prototype = {p_m:.4f} m of water (S x the model's statics pressure)\n")
    print(f"model: V1 = {c.v1_mean(d) * 1e3:.1f} L, V2 = {c.v2_mean(d) * 1e3:.1f} L, peak "
          f"power at T = {2 * np.pi / omega_model[i_peak]:.3f} s "
          f"(x sqrt(S) = {2 * np.pi / omega_model[i_peak] * s**0.5:.3f} s)\n")
    keys = list(nd_model)
    print("| air volumes | V1 [m3] | V2 [m3] | " + " | ".join(f"max dev. {k}" for k in keys)
          + " | T of peak power [s] | peak power [kW/m2] | peak power / eq. 6 |")
    print("| --- " * (len(keys) + 6) + "|")
    base = rows[0][5]
    for rule, proto, dev, t_peak, p_peak, nd_peak in rows:
        pc, pd = proto.case, proto.device
        print(f"| {'paper eq. 6' if rule == 'eq6' else 'S^3 alone'} | {pc.v1_mean(pd):.1f} | "
              f"{pc.v2_mean(pd):.1f} | " + " | ".join(f"{100 * dev[k]:.3g} %" for k in keys)
              + f" | {t_peak:.2f} | {p_peak / 1e3:.1f} | {nd_peak / base:.3f} |")
    print("\nmax dev.: max over the database frequencies of |prototype - model| in "
          "Froude-invariant form, over the entry's largest model value")
    if args.nonlinear:
        print(f"\nnonlinear model, eq. 6 prototype vs model, regular wave T = 1.4 s "
              f"(x sqrt(S) = {1.4 * s**0.5:.3f} s): relative difference of the "
              "non-dimensional first harmonics and mean power\n")
        names = list(nonlinear[0][1])
        print("| A model [mm] | A prototype [m] | " + " | ".join(names) + " |")
        print("| --- " * (len(names) + 2) + "|")
        for amplitude, dev in nonlinear:
            print(f"| {amplitude * 1e3:g} | {amplitude * s:g} | "
                  + " | ".join(f"{dev[k]:.2e}" for k in names) + " |")


if __name__ == "__main__":
    main()
