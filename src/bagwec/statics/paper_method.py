"""The paper's own static method: arc elements, shooting on the total tension.

Kept as an independent check of the discrete chain model of `bagwec.statics.chain` (both
converge to the same continuous solution, O(h^2) apart).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from bagwec.config.device import Device
from bagwec.statics.chain import Equilibrium, StaticsError, solve_volume

__all__ = ["paper_profile", "paper_equilibrium"]


# --------------------------------------------------------------------------------------------

def paper_profile(pressure: float, z_top: float, angle_top: float, tension: float,
                  tendon_length: float, r_top: float, n_elements: int, rho_g: float,
                  hydrostatic: bool = True, n_sub: int = 8) -> dict:
    """Tendon profile of N arc elements from the top (paper eq 1).

        2 pi h R_{n+1/2} (P + rho g Z_{n+1/2}) = T (A_n - A_{n+1}),  n = 1..N,

    each element an arc of length h with constant curvature, A_n the node angles and
    (R, Z)_{n+1/2} the arc midpoint; the implicit midpoint load is solved by fixed point.

    Parameters
    ----------
    pressure : float
        Bag gauge pressure P [Pa].
    z_top, angle_top : float
        Z_1 [m] and A_1 [rad] at the top node.
    tension : float
        Total tension T (sum over tendons) [N].
    hydrostatic : bool
        If False, the gradient rho g Z is dropped (uniform pressure, analytic check).
    n_sub : int
        Sub-points per arc for the volume integral.

    Returns
    -------
    dict
        ``r``, ``z``, ``angles`` at the N+1 nodes, ``volume`` of the closed bag [m3].
    """
    h = tendon_length / n_elements
    r = np.empty(n_elements + 1)
    z = np.empty(n_elements + 1)
    a = np.empty(n_elements + 1)
    r[0], z[0], a[0] = r_top, z_top, angle_top
    volume = 0.0
    grad = rho_g if hydrostatic else 0.0
    for k in range(n_elements):
        turn = 0.0
        for _ in range(60):
            half = 0.5 * h * np.sinc(turn / 4 / np.pi)
            rm = r[k] + half * math.cos(a[k] - turn / 4)
            zm = z[k] + half * math.sin(a[k] - turn / 4)
            new = 2 * math.pi * h * rm * (pressure + grad * zm) / tension
            if abs(new - turn) < 1e-15:
                turn = new
                break
            turn = new
        chord = h * np.sinc(turn / 2 / np.pi)
        a[k + 1] = a[k] - turn
        r[k + 1] = r[k] + chord * math.cos(a[k] - turn / 2)
        z[k + 1] = z[k] + chord * math.sin(a[k] - turn / 2)
        # volume under the arc, by points on the arc (exact arc geometry)
        s = np.linspace(0.0, 1.0, n_sub + 1)
        ang = a[k] - turn * s / 2
        ch = h * s * np.sinc(turn * s / 2 / np.pi)
        rs = r[k] + ch * np.cos(ang)
        zs = z[k] + ch * np.sin(ang)
        for i in range(n_sub):
            dz = zs[i + 1] - zs[i]
            volume += -math.pi * dz * (rs[i]**2 + rs[i] * rs[i + 1] + rs[i + 1]**2) / 3
    return dict(r=r, z=z, angles=a, volume=volume)


def paper_equilibrium(device: Device, bag_volume: float, n_elements: int = 400,
                      guess: Equilibrium | None = None) -> dict:
    """The paper's equilibrium (eqs 1, 3, 4) at a given bag volume, by shooting on T.

    Unknowns (P, Z_1, A_1, T); equations R_{N+1} = R_bot, float eq 3, cylinder eq 4 and the
    bag volume. Used as the independent check of the chain model (O(h^2) apart).

    Returns
    -------
    dict
        ``pressure`` [Pa], ``z_top``, ``z_bottom`` [m], ``angle_top`` [rad], ``tension`` [N],
        ``draught`` [m], ``profile`` (from `paper_profile`).
    """
    fb, bag, cyl, water = device.float_body, device.bag, device.cylinder, device.water
    rho_g = water.rho_g
    if guess is None:
        guess = solve_volume(device, bag_volume)
    w_cyl = (cyl.mass - water.rho * cyl.volume) * water.g
    scale = np.array([rho_g, 1.0, 1.0, fb.mass * water.g])
    x0 = np.array([guess.pressure, guess.z_top,
                   1.5 * guess.angles[0] - 0.5 * guess.angles[1], guess.tension]) / scale

    def equations(x):
        p, z1, a1, t = x * scale
        prof = paper_profile(p, z1, a1, t, bag.tendon_length, bag.r_top, n_elements, rho_g)
        draught = -z1 - fb.pipe_length
        v_float = fb.cone_volume(draught) + fb.pipe_volume
        float_eq = ((fb.mass - water.rho * v_float) * water.g - t * math.sin(a1)
                    - math.pi * bag.r_top**2 * (rho_g * z1 + p))
        cyl_eq = (w_cyl + t * math.sin(prof["angles"][-1])
                  + math.pi * bag.r_bottom**2 * (rho_g * prof["z"][-1] + p))
        return np.array([(prof["r"][-1] - bag.r_bottom) / bag.tendon_length,
                         float_eq / (fb.mass * water.g), cyl_eq / (fb.mass * water.g),
                         (prof["volume"] - bag_volume) / bag.tendon_length**3])

    sol = optimize.root(equations, x0, method="hybr", options=dict(xtol=1e-13))
    if not sol.success or np.max(np.abs(equations(sol.x))) > 1e-9:
        raise StaticsError(f"paper shooting did not converge at {bag_volume * 1e3:.3f} L: "
                           f"{sol.message}")
    p, z1, a1, t = sol.x * scale
    prof = paper_profile(p, z1, a1, t, bag.tendon_length, bag.r_top, n_elements, rho_g)
    return dict(pressure=p, z_top=z1, z_bottom=prof["z"][-1], angle_top=a1, tension=t,
                draught=-z1 - fb.pipe_length, profile=prof)
