"""Capture-width bounds and the rigid-body reference (finite-depth linear wave theory).

Used by `bagwec.frequency.linear` to turn absorbed power into capture width and to draw the two
upper bounds and the reference curves of the paper's figures 10-13:

- incident power per unit crest width J = 1/2 rho g A^2 v_g (finite-depth linear theory);
- the lambda/2pi bound of an axisymmetric absorber (Budal & Falnes 1975, Newman 1976, Evans
  1976): P <= J / k, i.e. capture width <= lambda / (2 pi);
- the Budal bound for a design volume stroke 2 A S_w: d_a < 2 pi S_w / (T v_g);
- a rigid body of the same mean geometry heaving against a fixed reference with a linear
  damper (PTO damping equal to its radiation damping at resonance, or optimal at every
  period); its resonance is `bagwec.hydro.bem.rigid_heave_resonance`.

The wave number and group velocity are `bagwec.hydro.dispersion`'s.
"""

from __future__ import annotations

import math

import numpy as np

from bagwec.hydro.dispersion import group_velocity, wave_number

__all__ = [
    "incident_power_flux",
    "lambda_over_2pi_bound",
    "budal_bound",
    "rigid_heave_capture",
]


def _omega_array(omega) -> np.ndarray:
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"omega = {omega!r}: must be finite and > 0 [rad/s]")
    return w


def incident_power_flux(omega, depth: float, rho: float = 1000.0, g: float = 9.81,
                        amplitude: float = 1.0) -> np.ndarray:
    """Power per unit crest width of a regular wave, J = 1/2 rho g A^2 v_g [W/m]."""
    return 0.5 * rho * g * amplitude**2 * group_velocity(omega, depth, g)


def lambda_over_2pi_bound(omega, depth: float, g: float = 9.81) -> np.ndarray:
    """Capture-width bound of an axisymmetric heaving absorber, lambda / (2 pi) = 1 / k [m]."""
    return 1.0 / wave_number(omega, depth, g)


def budal_bound(omega, depth: float, waterplane_area: float, g: float = 9.81) -> np.ndarray:
    """Budal capture-width bound for a design volume stroke 2 A S_w (paper section 3d).

    Budal's bound P < (pi / 4) rho g H V_s / T with H = 2A and V_s = 2 A S_w gives
    P < pi rho g A^2 S_w / T, and with J = 1/2 rho g A^2 v_g

        d_a < 2 pi S_w / (T v_g).

    Parameters
    ----------
    waterplane_area : float
        S_w = pi R_w^2 [m2].

    Returns
    -------
    ndarray
        The bound [m].
    """
    w = _omega_array(omega)
    if not waterplane_area > 0:
        raise ValueError(f"waterplane_area = {waterplane_area!r}: must be > 0 [m2]")
    period = 2.0 * math.pi / w
    return 2.0 * math.pi * waterplane_area / (period * group_velocity(w, depth, g))


def rigid_heave_capture(omega, added_mass, damping, excitation, mass: float, stiffness: float,
                        pto_damping=None) -> dict:
    """Power of a rigid heaving body with a linear damper to a fixed reference.

    Equation of motion (e^{+i w t}), per unit wave amplitude:

        [C - w^2 (M + A) + i w (B + B_pto)] xi = X,
        P = 1/2 B_pto w^2 |xi|^2.

    With ``pto_damping=None`` the damper is optimal at every frequency,
    B_pto = sqrt(B^2 + ((C - w^2 (M + A)) / w)^2) (Falnes, resistive control).

    Parameters
    ----------
    omega, added_mass, damping, excitation : array_like, shape (n,)
        [rad/s], [kg], [kg/s], [N/m] (complex).
    mass, stiffness : float
        M [kg], C [N/m].
    pto_damping : float or array_like, optional
        B_pto [kg/s] (constant or per frequency).

    Returns
    -------
    dict
        ``heave`` (complex RAO [m/m]), ``power`` [W/m2] (per A^2), ``pto_damping`` [kg/s].
    """
    w = _omega_array(omega)
    a = np.asarray(added_mass, dtype=float)
    b = np.asarray(damping, dtype=float)
    x = np.asarray(excitation, dtype=complex)
    reactance = stiffness - w**2 * (mass + a)
    if pto_damping is None:
        bp = np.sqrt(b**2 + (reactance / w) ** 2)
    else:
        bp = np.broadcast_to(np.asarray(pto_damping, dtype=float), w.shape).copy()
        if np.any(bp < 0):
            raise ValueError(f"pto_damping = {pto_damping!r}: must be >= 0 [kg/s]")
    heave = x / (reactance + 1j * w * (b + bp))
    power = 0.5 * bp * w**2 * np.abs(heave) ** 2
    return {"heave": heave, "power": power, "pto_damping": bp}
