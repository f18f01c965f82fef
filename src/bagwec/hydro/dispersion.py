"""Linear water waves in finite depth: the dispersion relation and the group velocity.

The one place bagwec solves w^2 = g k tanh(k h); the frequency-domain bounds and
responses (`bagwec.frequency`), the seas (`bagwec.timedomain.waves`) and the runs import it.
"""

from __future__ import annotations

import numpy as np

from bagwec.config.device import Water

__all__ = ["wave_number", "group_velocity"]


def _omega(omega) -> np.ndarray:
    w = np.asarray(omega, dtype=float)
    if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        shown = (f"omega = {w.tolist()!r}" if w.size <= 4 else
                 f"omega ({w.size} values, min {float(np.min(w))!r}, max {float(np.max(w))!r})")
        raise ValueError(f"{shown}: must be finite and > 0 [rad/s]")
    return w


def _depth_g(depth, g) -> tuple[float, float]:
    depth, g = float(depth), float(g)
    if not depth > 0:  # also rejects nan
        raise ValueError(f"depth = {depth!r}: must be > 0 [m] (numpy.inf for deep water)")
    if not (g > 0 and np.isfinite(g)):
        raise ValueError(f"g = {g!r}: must be finite and > 0 [m/s2]")
    return depth, g


def wave_number(omega, depth: float, g: float = Water.g) -> np.ndarray:
    """Wave number k of linear waves from the dispersion relation w^2 = g k tanh(k h).

    Newton iterations on k tanh(k h) - w^2 / g from the explicit approximation of Guo
    (2002), to a relative step of 1e-14.

    Parameters
    ----------
    omega : array_like
        Angular frequencies, finite and > 0 [rad/s].
    depth : float
        Water depth h, > 0, or numpy.inf for deep water (k = w^2 / g) [m].
    g : float
        Gravity [m/s2].

    Returns
    -------
    numpy.ndarray
        k [rad/m], the shape of ``omega``.
    """
    w = _omega(omega)
    depth, g = _depth_g(depth, g)
    k_deep = w**2 / g
    if np.isinf(depth):
        return k_deep
    k = k_deep / np.tanh((k_deep * depth) ** 0.75) ** (2.0 / 3.0)
    for _ in range(50):
        th = np.tanh(k * depth)
        step = (k * th - k_deep) / (th + k * depth * (1.0 - th**2))
        k = k - step
        if np.all(np.abs(step) <= 1e-14 * k):
            break
    return k


def group_velocity(omega, depth: float, g: float = Water.g) -> np.ndarray:
    """Group velocity v_g = (w / 2k) (1 + 2 k h / sinh(2 k h)) [m/s].

    Same parameters as `wave_number`; deep water (``depth = numpy.inf``) gives g / (2 w).
    """
    w = _omega(omega)
    k = wave_number(w, depth, g)
    if np.isinf(float(depth)):
        return w / (2.0 * k)
    kh2 = 2.0 * k * float(depth)
    # 2kh / sinh(2kh) underflows harmlessly to 0 for large kh
    ratio = np.where(kh2 < 700.0, kh2 / np.sinh(np.minimum(kh2, 700.0)), 0.0)
    return w / (2.0 * k) * (1.0 + ratio)
