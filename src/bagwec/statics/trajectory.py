"""The static S trajectory, its vertical tangents and the equilibria at one pressure.

Pressure is not monotone along the static trajectory (the S of the paper's figure 5), so it
is traced by continuation in the bag volume, which is monotone; its two vertical tangents
are the zeros of dP/dV (computed by implicit differentiation of the equilibrium equations,
J dy/dV = -dF/dV). Between their pressures there are three equilibria at one pressure
(`equilibria_at_pressure`); a case picks one by its mean bag volume (`solve_case`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import optimize

from bagwec.config.device import Case, Device
from bagwec.statics.chain import (
    BagVolumeError,
    Equilibrium,
    StaticsError,
    continue_state,
    deflated_equilibrium,
    dp_dv,
    equilibrium_from_state,
    length_ratio,
    solve_state,
    solve_volume,
)

__all__ = ["Trajectory", "trajectory", "turning_points", "solve_case", "equilibria_at_pressure",
           "BranchMismatchError", "branch_ranges", "volume_range"]


class BranchMismatchError(ValueError):
    """A case's declared ``branch`` is not the section of the S its mean bag volume is on."""


@dataclass(frozen=True)
class Trajectory:
    """The static S trajectory traced by continuation in bag volume.

    All arrays have the same length (points along the trajectory, volume increasing).
    """

    device: Device
    bag_volume: np.ndarray  # [m3]
    pressure: np.ndarray  # [Pa]
    z_top: np.ndarray  # [m]
    z_bottom: np.ndarray  # [m]
    draught: np.ndarray  # [m]
    angle_top: np.ndarray  # [rad]
    tension: np.ndarray  # [N]
    vertical_force_per_tendon: np.ndarray  # [N]
    dp_dv: np.ndarray  # [Pa/m3]
    states: np.ndarray = field(repr=False)  # (n_points, N+3) unknowns y = (q, P, H)
    turning_points: tuple = ()  # (Equilibrium, Equilibrium), lower then upper volume

    def branch_of(self, bag_volume: float) -> str:
        """Section of the S containing an equilibrium of this bag volume."""
        if len(self.turning_points) != 2:
            raise StaticsError(f"the trajectory has {len(self.turning_points)} vertical "
                               "tangents, not 2: branches are undefined")
        v_low = self.turning_points[0].bag_volume
        v_up = self.turning_points[1].bag_volume
        if bag_volume < v_low:
            return "lower"
        if bag_volume > v_up:
            return "upper"
        return "middle"



def trajectory(device: Device, n_points: int = 200, volume_min: float | None = None,
               pressure_max: float | None = None) -> Trajectory:
    """Trace the whole static trajectory by continuation in bag volume.

    Parameters
    ----------
    device : Device
    n_points : int
        Number of points (>= 10), equally spaced in volume.
    volume_min : float, optional
        Smallest bag volume [m3]; default 0.5 L (the lower section, tendons near vertical),
        times `bagwec.statics.chain.length_ratio` ** 3 for a device of another size.
    pressure_max : float, optional
        Stop at this bag pressure on the upper section [Pa]; default 0.05 m of water
        above the lower vertical tangent (times the length ratio), so every pressure with three
        equilibria is covered.

    Returns
    -------
    Trajectory
        With both vertical tangents located (zeros of dP/dV, refined by root finding).
    """
    if n_points < 10:
        raise ValueError(f"n_points = {n_points}: must be >= 10")
    return _trajectory_cached(device, int(n_points), volume_min, pressure_max)


@functools.lru_cache(maxsize=16)
def _trajectory_cached(device, n_points, volume_min, pressure_max):
    n = device.bag.n_elements
    rho_g = device.water.rho_g
    size = length_ratio(device)  # 1 for the tank model; the steps below scale with it
    v_min = 0.5e-3 * size**3 if volume_min is None else float(volume_min)
    # Coarse march up in volume until the pressure has risen well past the upper tangent:
    # the upper section is steep in P(V), so step in volume with an adaptive size.
    v = v_min
    y = solve_state(device, v)
    p_stop = None if pressure_max is None else float(pressure_max)
    coarse_v, coarse_y = [v], [y]
    dv = 0.5e-3 * size**3
    while p_stop is None or y[n + 1] < p_stop:
        y = continue_state(device, y, v, v + dv)
        v += dv
        coarse_v.append(v)
        coarse_y.append(y)
        if p_stop is None and len(coarse_y) > 2:
            p = [c[n + 1] for c in coarse_y]
            rising = p[-1] > p[-2]
            had_min = any(p[i] < p[i - 1] and p[i] < p[i + 1] for i in range(1, len(p) - 1))
            if had_min and rising:
                p_stop = max(p) + 0.05 * size * rho_g
        if len(coarse_v) > 4000:
            raise StaticsError("trajectory continuation did not reach the upper section")
    v_grid = np.linspace(coarse_v[0], coarse_v[-1], n_points)
    coarse_v = np.array(coarse_v)
    states = [coarse_y[0]]
    for v_prev, vv in zip(v_grid[:-1], v_grid[1:]):
        states.append(continue_state(device, states[-1], v_prev, vv))
    states = np.array(states)
    dp = np.array([dp_dv(device, s, vv)[0] for s, vv in zip(states, v_grid)])
    eqs = [equilibrium_from_state(device, s, vv) for s, vv in zip(states, v_grid)]
    # vertical tangents: sign changes of dP/dV, refined by root finding
    tangents = []
    for i in np.nonzero(np.sign(dp[:-1]) != np.sign(dp[1:]))[0]:
        def slope_at(vv, i=i):
            return dp_dv(device, continue_state(device, states[i], v_grid[i], vv), vv)[0]

        v_t = optimize.brentq(slope_at, v_grid[i], v_grid[i + 1], xtol=1e-12)
        y_t = continue_state(device, states[i], v_grid[i], v_t)
        tangents.append(equilibrium_from_state(device, y_t, v_t))
    traj = Trajectory(
        device=device, bag_volume=v_grid, pressure=states[:, n + 1],
        z_top=np.array([e.z_top for e in eqs]), z_bottom=np.array([e.z_bottom for e in eqs]),
        draught=states[:, 0], angle_top=states[:, 1],
        tension=np.array([e.tension for e in eqs]),
        vertical_force_per_tendon=np.array([e.vertical_force_per_tendon for e in eqs]),
        dp_dv=dp, states=states, turning_points=tuple(tangents))
    return traj


def _last_valid_volume(device: Device, y, v: float, target: float) -> float:
    """The volume nearest ``target`` reached from a valid state (y at volume v) [m3].

    The continuation runs towards ``target`` until it fails (`continue_state` halves its step
    down to 1e-9 m3 first); if the state there leaves the device (`solve_state`'s checks: a
    tendon crossing the axis, the float's water line off its cone, the cylinder on the
    seabed), the last valid volume is bisected between v and there, to 1/1024 of the gap.
    """
    try:
        continue_state(device, y, v, target)
        end = target
    except StaticsError as exc:
        end = v if exc.volume is None else exc.volume
    try:
        solve_state(device, end, guess=y, guess_volume=v)
        return end
    except StaticsError:
        pass
    for _ in range(10):
        v_mid = 0.5 * (v + end)
        try:
            y, v = solve_state(device, v_mid, guess=y, guess_volume=v), v_mid
        except StaticsError:
            end = v_mid
    return v


@functools.lru_cache(maxsize=16)
def volume_range(device: Device) -> tuple[float, float]:
    """The smallest and the largest bag volume with a static equilibrium [m3].

    The continuation of `trajectory` carried on past both ends of the traced S until there
    is no equilibrium any more (`_last_valid_volume`), the two ends rounded inwards to
    1e-6 m3 (0.001 L). 0, the deflated bag, is valid too (`deflated_equilibrium`). For the
    reference device 0.026..36.106 L.
    """
    traj = trajectory(device)
    low = _last_valid_volume(device, traj.states[0], float(traj.bag_volume[0]), 1e-9)
    high = _last_valid_volume(device, traj.states[-1], float(traj.bag_volume[-1]),
                              10 * float(traj.bag_volume[-1]))
    return math.ceil(low * 1e6) / 1e6, math.floor(high * 1e6) / 1e6


def turning_points(device: Device) -> tuple[Equilibrium, ...]:
    """The vertical tangents of the S trajectory (lower volume first)."""
    return trajectory(device).turning_points


def _label(traj: Trajectory, eq: Equilibrium) -> Equilibrium:
    return replace(eq, branch=traj.branch_of(eq.bag_volume))


def branch_ranges(traj: Trajectory) -> str:
    """The bag volumes of the three sections of the S, e.g. ``lower < 4.100 L, ...`` [L]."""
    if len(traj.turning_points) != 2:
        return (f"undefined ({len(traj.turning_points)} vertical tangents on the trajectory, "
                "not 2)")
    low, up = (tp.bag_volume * 1e3 for tp in traj.turning_points)
    return f"lower < {low:.3f} L, middle {low:.3f}..{up:.3f} L, upper > {up:.3f} L"


def solve_case(device: Device, case: Case, *, where: str | None = None) -> Equilibrium:
    """The mean equilibrium of an operating case, fixed by its mean bag volume.

    The branch label comes from the trajectory's vertical tangents (a deflated bag is on the
    lower section). The tabulated pressure of the case (if any) is only a check: compare
    ``eq.pressure`` with ``case.pressure_table``; the declared ``case.branch`` (if any) must
    be the equilibrium's.

    Parameters
    ----------
    device : Device
    case : Case
    where : str, optional
        Where the case comes from (the scenario file), the start of error messages.

    Raises
    ------
    BagVolumeError
        A bag volume outside `volume_range` (a `ValueError`), with the range.
    BranchMismatchError
        If ``case.branch`` is given and is not the section of the S that the case's mean
        bag volume lies on (the message names the declared and the actual section and the
        volume ranges of the sections).
    """
    if case.bag_volume == 0:
        eq = deflated_equilibrium(device, case)
        traj = None
    else:
        traj = trajectory(device)
        if not traj.bag_volume[0] <= case.bag_volume <= traj.bag_volume[-1]:
            v_min, v_max = volume_range(device)
            if not v_min <= case.bag_volume <= v_max:
                raise BagVolumeError(
                    f"case.bag_volume_L = {case.bag_volume * 1e3:g}: must be 0 (deflated) or "
                    f"in {v_min * 1e3:.3f}..{v_max * 1e3:.3f} L, the smallest and the largest "
                    "bag volume of this device (its static trajectory's continuation in "
                    "volume fails beyond them: no equilibrium)")
        i = int(np.argmin(np.abs(traj.bag_volume - case.bag_volume)))
        eq = _label(traj, solve_volume(device, case.bag_volume, guess=traj.states[i],
                                       guess_volume=traj.bag_volume[i], case=case))
    if case.branch is not None and case.branch != eq.branch:
        ranges = branch_ranges(trajectory(device) if traj is None else traj)
        raise BranchMismatchError(
            f"{where or f'case {case.name}'}: case.branch = {case.branch!r}: the mean bag "
            f"volume {case.bag_volume * 1e3:.3f} L lies on the {eq.branch} section of the S "
            f"trajectory, not the {case.branch} one (sections by bag volume: {ranges})")
    return eq


def equilibria_at_pressure(device: Device, pressure: float) -> list[Equilibrium]:
    """All equilibria of the device at one bag pressure (1 or 3), by increasing volume.

    Parameters
    ----------
    pressure : float
        Bag gauge pressure [Pa].
    """
    if not math.isfinite(pressure):
        raise ValueError(f"pressure = {pressure!r}: must be finite [Pa]")
    traj = trajectory(device)
    dp = traj.pressure - pressure
    out = []
    for i in np.nonzero(np.sign(dp[:-1]) != np.sign(dp[1:]))[0]:
        guess, v_guess = traj.states[i], traj.bag_volume[i]

        def p_at(vv, guess=guess, v_guess=v_guess):
            y = continue_state(device, guess, v_guess, vv)
            return y[device.bag.n_elements + 1] - pressure

        v = optimize.brentq(p_at, traj.bag_volume[i], traj.bag_volume[i + 1], xtol=1e-13)
        out.append(_label(traj, solve_volume(device, v, guess=guess, guess_volume=v_guess)))
    if not out:
        raise StaticsError(f"no equilibrium at pressure {pressure / device.water.rho_g:.4f} m "
                           f"of water within the traced range "
                           f"{traj.pressure.min() / device.water.rho_g:.4f}.."
                           f"{traj.pressure.max() / device.water.rho_g:.4f} m")
    return out


