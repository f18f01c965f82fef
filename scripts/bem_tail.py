"""The radiation damping beyond the BEM list (14 rad/s): measured against a fine-mesh BEM.

The committed databases end at 14 rad/s, where the float-heave damping is still about 40 %
of its peak (the cone's flared waterline makes it decay algebraically, not exponentially).
Beyond the list, `bagwec.timedomain.radiation.impulse_response` continues B with the
asymptotic tail c2 / w^2 + c4 / w^4 fitted to the last 15 % of the points. This script
measures what lies there, for case M's float heave:

1. the BEM on a mesh fine enough for 25 rad/s (panel 0.012 m, 144 sectors, 6 panels per
   tendon element: 8 panels per wavelength at 25 rad/s, where lambda = 0.099 m), at 14-25
   rad/s, against the tail models extrapolated from the database: the asymptotic one of
   `impulse_response`, and a power law c w^-p fitted to the same last points;
2. K(0) = (2/pi) int_0^inf B dw with each continuation (the database up to 14 rad/s, then
   the tail; or the fine BEM to 25 rad/s, then the power law fitted there);
3. A_inf consistent with each continuation (Ogilvie: A_inf = A(w) + (1/w) int_0^inf K(t)
   sin(w t) dt, averaged over the wave band, with its scatter), against the deep-water
   A_inf of the database and the A_inf the radiation fit comes with (the one the models use);
4. the effect on the response the models compute: the float's heave RAO (rigid float on the
   float-heave entries, the case's mass and waterplane stiffness) at the wave band with each
   A_inf, relative to its peak.

    python scripts/bem_tail.py [--case M] [--omegas 14,16,18,20,22,25] [--quick]

About 5 minutes on 2 quiet cores (the fine mesh has 31 536 panels). ``--quick`` (a check
for tests): a mesh for 18 rad/s (panel 0.02 m, 96 sectors, 4 panels per tendon element:
about 10 panels per wavelength there) at 14 and 18 rad/s.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

import bagwec
from bagwec.hydro import bem
from bagwec.timedomain import radiation as rad

ROOT = Path(__file__).resolve().parents[1]
FINE = {"panel_size": 0.012, "n_sectors": 144, "panels_per_element": 6}
QUICK = {"panel_size": 0.02, "n_sectors": 96, "panels_per_element": 4}
BAND = rad.wave_band()  # periods 0.6-4 s [rad/s]


def _power_law(omega, b, fraction=0.15):
    """c, p of B ~ c w^-p, least squares in log-log on the last `fraction` of the points."""
    m = max(3, int(math.ceil(fraction * omega.size)))
    slope, intercept = np.polyfit(np.log(omega[-m:]), np.log(b[-m:]), 1)
    return math.exp(intercept), -slope


def _asymptotic(omega, b):
    c2, c4 = rad.tail_coefficients(omega, b[:, None, None])
    return float(c2[0, 0]), float(c4[0, 0])


def _kernel(omega, b, t, tail_omega, tail_b):
    """K(t) of B given on omega (linear, B(0) = 0) continued by samples (tail_omega, tail_b)
    up to 200 rad/s then w^-2 (its integral closed analytically at t = 0 only matters for K(0),
    taken separately)."""
    w = np.concatenate([[0.0], omega, tail_omega])
    bb = np.concatenate([[0.0], b, tail_b])
    return 2.0 / math.pi * rad.fourier_integral_linear(w, bb, t, "cos")


def _continuations(omega, b, fine_w, fine_b):
    """Three continuations of B beyond omega[-1] as dense samples to 400 rad/s plus the
    analytic remainder of int B dw beyond 400 rad/s."""
    w_hi = np.geomspace(omega[-1], 400.0, 400)[1:]
    c2, c4 = _asymptotic(omega, b)
    c, p = _power_law(omega, b)
    out = {"asymptotic c2/w^2 + c4/w^4 (the model's)": (
        w_hi, c2 / w_hi**2 + c4 / w_hi**4, c2 / 400.0 + c4 / (3 * 400.0**3))}
    out[f"power law w^-{p:.2f} from the database"] = (
        w_hi, c * w_hi**-p, c * 400.0 ** (1 - p) / (p - 1))
    cf, pf = _power_law(fine_w, fine_b, fraction=0.5)
    beyond = w_hi[w_hi > fine_w[-1]]
    out[f"fine BEM to {fine_w[-1]:g} rad/s, then w^-{pf:.2f}"] = (
        np.concatenate([fine_w[fine_w > omega[-1]], beyond]),
        np.concatenate([fine_b[fine_w > omega[-1]], cf * beyond**-pf]),
        cf * 400.0 ** (1 - pf) / (pf - 1))
    return out, (c2, c4), (c, p)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="M", help="scenarios/case_<CASE>.toml")
    parser.add_argument("--omegas", default="14,16,18,20,22,25",
                        help="fine-mesh frequencies [rad/s], comma separated")
    parser.add_argument("--quick", action="store_true",
                        help="a coarser fine mesh at 14 and 18 rad/s (tests)")
    args = parser.parse_args(argv)
    fine_omegas = np.array([14.0, 18.0] if args.quick
                           else [float(v) for v in args.omegas.split(",")])
    case = bagwec.assemble(ROOT / "scenarios" / f"case_{args.case}.toml")
    ds = case.database.dataset
    sel = dict(influenced_dof="float_heave", radiating_dof="float_heave")
    omega = ds["omega"].values
    b = ds["radiation_damping"].sel(**sel).values
    a = ds["added_mass"].sel(**sel).values
    a_inf_db = float(ds["added_mass_inf"].sel(**sel))

    start = time.perf_counter()
    fine = bem.to_paper_convention(bem.compute_database(case.equilibrium, omegas=fine_omegas,
                                                        progress=True,
                                                        **(QUICK if args.quick else FINE)))
    fine_b = fine["radiation_damping"].sel(**sel).values
    print(f"fine-mesh BEM: {fine.attrs['mesh_nb_faces']} panels, {fine_omegas.size} "
          f"frequencies, {time.perf_counter() - start:.0f} s")

    conts, (c2, c4), (c, p) = _continuations(omega, b, fine_omegas, fine_b)
    print(f"\n1. float-heave B beyond {omega[-1]:g} rad/s [kg/s] (database peak "
          f"{b.max():.1f} kg/s; B(14) of the database {b[-1]:.1f})")
    print("| omega [rad/s] | fine BEM | asymptotic tail | error | power law | error |")
    print("| --- | --- | --- | --- | --- | --- |")
    for w, bf in zip(fine_omegas, fine_b):
        ba, bp = c2 / w**2 + c4 / w**4, c * w**-p
        print(f"| {w:g} | {bf:.1f} | {ba:.1f} | {100 * (ba / bf - 1):+.1f} % | {bp:.1f} | "
              f"{100 * (bp / bf - 1):+.1f} % |")

    print("\n2.-3. K(0) and the A_inf consistent with each continuation (Ogilvie over the "
          f"band {BAND[0]:.2f}-{BAND[1]:.2f} rad/s)")
    t = np.arange(0.0, 60.0, 0.002)
    w_band = omega[(omega >= BAND[0]) & (omega <= BAND[1])]
    a_band = np.interp(w_band, omega, a)
    fit = case.radiation_fit
    print("| continuation | K(0) [kN/m] | A_inf Ogilvie [kg] | scatter over the band |")
    print("| --- | --- | --- | --- |")
    a_infs = {}
    for name, (w_t, b_t, remainder) in conts.items():
        k = _kernel(omega, b, t, w_t, b_t)
        k0 = float(k[0]) + 2.0 / math.pi * remainder
        # A(w) - A_inf = -(1/w) int_0^inf K(t) sin(w t) dt, K linear between the samples
        a_inf_w = a_band + rad.fourier_integral_linear(t, k, w_band, "sin") / w_band
        a_infs[name] = float(np.mean(a_inf_w))
        print(f"| {name} | {k0 / 1e3:.2f} | {a_infs[name]:.2f} | "
              f"{np.ptp(a_inf_w) / 2:.2f} |")
    names = list(fit.state_space.dofs)
    a_inf_fit = float(fit.state_space.added_mass_inf[names.index("float_heave"),
                                                     names.index("float_heave")])
    print(f"| deep-water BEM (database) | | {a_inf_db:.2f} | |")
    print(f"| radiation fit (what the models use) | | {a_inf_fit:.2f} | |")

    print("\n4. the effect on a response: heave RAO of the float alone (its diagonal mass and "
          "stiffness of the linear model, float-heave A, B, X), largest change over the band "
          "relative to the peak, when a direct convolution of K(t) with this continuation is "
          "paired with the database's deep-water A_inf (its in-band added mass is then off by "
          "A_inf,db - A_inf,Ogilvie); the radiation fit fits its own A_inf correction, so its "
          "in-band error is the fit error of `bagwec fit`")
    model = case.linear.model
    i = model.mode_names.index("float_heave")
    m_f, c_f = float(model.mass[i, i]), float(model.stiffness[i, i])
    x = ds["excitation_force"].sel(influenced_dof="float_heave").isel(wave_direction=0).values

    def rao(added_mass):
        return np.abs(x / (c_f - omega**2 * (m_f + added_mass) + 1j * omega * b))

    ref = rao(a)
    in_band = (omega >= BAND[0]) & (omega <= BAND[1])
    for name, value in a_infs.items():
        change = np.max(np.abs(rao(a + a_inf_db - value) - ref)[in_band]) / ref[in_band].max()
        print(f"  {name}: A_inf,db - A_inf,Ogilvie = {a_inf_db - value:+.2f} kg "
              f"({100 * (a_inf_db / value - 1):+.2f} %), RAO {100 * change:.2f} % of the peak")
    print(f"  the radiation fit: A_inf,fit - A_inf,db = {a_inf_fit - a_inf_db:+.2f} kg "
          f"({100 * (a_inf_fit / a_inf_db - 1):+.2f} %)")


if __name__ == "__main__":
    main()
