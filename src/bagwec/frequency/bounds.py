"""Linear wave theory in finite depth, capture-width bounds and the rigid-body reference.

Used by `bagwec.frequency.linear` to turn absorbed power into capture width and to draw the two
upper bounds and the reference curves of the paper's figures 10-13:

- incident power per unit crest width J = 1/2 rho g A^2 v_g (finite-depth linear theory);
- the lambda/2pi bound of an axisymmetric absorber (Budal & Falnes 1975, Newman 1976, Evans
  1976): P <= J / k, i.e. capture width <= lambda / (2 pi);
- the Budal bound for a design volume stroke 2 A S_w: d_a < 2 pi S_w / (T v_g);
- a rigid body of the same mean geometry heaving against a fixed reference with a linear
  damper (PTO damping equal to its radiation damping at resonance, or optimal at every
  period).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "wavenumber",
    "group_velocity",
    "incident_power_flux",
    "lambda_over_2pi_bound",
    "budal_bound",
    "rigid_heave_resonance",
    "rigid_heave_capture",
]


def _omega_array(omega) -> np.ndarray:
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"omega = {omega!r}: must be finite and > 0 [rad/s]")
    return w


def wavenumber(omega, depth: float, g: float = 9.81) -> np.ndarray:
    """Wavenumber of linear waves in finite depth from omega^2 = g k tanh(k h).

    Newton iterations on f(k) = g k tanh(k h) - omega^2 from the deep-water value
    (monotone convergence: f is convex in k).

    Parameters
    ----------
    omega : array_like
        Angular frequency [rad/s], > 0.
    depth : float
        Water depth h [m], > 0.
    g : float
        Gravity [m/s2].

    Returns
    -------
    ndarray
        k [rad/m], same shape as omega.
    """
    w = _omega_array(omega)
    if not depth > 0:
        raise ValueError(f"depth = {depth!r}: must be > 0 [m]")
    k = np.maximum(w**2 / g, w / math.sqrt(g * depth))
    for _ in range(60):
        th = np.tanh(k * depth)
        f = g * k * th - w**2
        df = g * th + g * k * depth * (1.0 - th**2)
        step = f / df
        k = k - step
        if np.all(np.abs(step) <= 1e-15 * k):
            break
    return k


def group_velocity(omega, depth: float, g: float = 9.81) -> np.ndarray:
    """Group velocity v_g = (omega / 2k) (1 + 2 k h / sinh(2 k h)) [m/s]."""
    w = _omega_array(omega)
    k = wavenumber(w, depth, g)
    kh2 = 2.0 * k * depth
    # 2kh/sinh(2kh) underflows harmlessly to 0 for large kh
    ratio = np.where(kh2 < 700.0, kh2 / np.sinh(np.minimum(kh2, 700.0)), 0.0)
    return w / (2.0 * k) * (1.0 + ratio)


def incident_power_flux(omega, depth: float, rho: float = 1000.0, g: float = 9.81,
                        amplitude: float = 1.0) -> np.ndarray:
    """Power per unit crest width of a regular wave, J = 1/2 rho g A^2 v_g [W/m]."""
    return 0.5 * rho * g * amplitude**2 * group_velocity(omega, depth, g)


def lambda_over_2pi_bound(omega, depth: float, g: float = 9.81) -> np.ndarray:
    """Capture-width bound of an axisymmetric heaving absorber, lambda / (2 pi) = 1 / k [m]."""
    return 1.0 / wavenumber(omega, depth, g)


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


def rigid_heave_resonance(omega_db, added_mass, mass: float, stiffness: float) -> float:
    """Undamped heave resonance of a rigid body: C - omega^2 (M + A(omega)) = 0 [rad/s].

    A(omega) is interpolated by a cubic spline on the database frequencies; the lowest root
    inside them is returned.

    Raises
    ------
    ValueError
        If there is no root inside the database frequencies.
    """
    from scipy.interpolate import CubicSpline
    from scipy.optimize import brentq

    w = np.asarray(omega_db, dtype=float)
    spline = CubicSpline(w, np.asarray(added_mass, dtype=float))

    def residual(x):
        return stiffness - x**2 * (mass + spline(x))

    values = residual(w)
    change = np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]
    if change.size == 0:
        raise ValueError(f"rigid heave resonance outside the database frequencies "
                         f"{w[0]:.3g}..{w[-1]:.3g} rad/s (M = {mass:g} kg, C = {stiffness:g} "
                         "N/m)")
    i = int(change[0])
    return float(brentq(residual, w[i], w[i + 1], xtol=1e-14))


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
