"""Statics with the float held fixed: the bag top at a given depth (paper figure 8).

In the paper's figure-8 test the float is fixed in position so that the top of the bag is
``top_depth`` (1 m) below the mean free surface, and the bag is slowly deflated. The chain,
its functional and its CasADi functions are those of `bagwec.statics.chain` (one
discretisation everywhere); only the unknowns change. With the draught no longer free,

    d = top_depth - L_pipe          (so Z_1 = -d - L_pipe = -top_depth),              (e)

and the equilibrium of bag volume V0 is the stationary point of the same Lagrangian

    L(q, P, H) = U(q) - P (V_bag(q) - V0) - H (R_{N+1}(q) - R_bot)

with respect to (theta_1..theta_N, P, H) only: the rows dL/dtheta_n = 0, V_bag = V0 and
R_{N+1} = R_bot (the chain's residual with its first row and column removed). The float's
own force balance, the removed row, is taken by the support:

    F_support = dL/dd = -M_f g + rho g (V_cone(d) + V_pipe) + (tendon pull on the float)   (f)

is the downward force [N] the support must exert on the float (positive when the fixed float
is more buoyant than its load). The trajectory as the bag deflates is traced by
continuation in V0 (implicit differentiation dx/dV0 = -J^-1 dF/dV0, as for the free device).

The cylinder moved by the test's line (`cylinder_line_force`): with the bottom node held at
Z_{N+1} = Z_c and the air mass fixed (isentropic), the unknowns (theta, P, H, F) solve

    dL'/dtheta = 0,  R_{N+1} = R_bot,  Z_{N+1} = Z_c,
    (p_atm + P) (V_bag + V_rest)^gamma = (p_atm + P0) (V0 + V_rest)^gamma,

    L' = U(q) - P V_bag(q) - H (R_{N+1} - R_bot) - F (Z_{N+1} - Z_c),

where F is the upward force of the line on the cylinder [N] (0 at the equilibrium) and
V_rest the air connected to the bag besides itself (pipe, hose and the tanks). Its
derivative dF/dZ_c is the cylinder's static heave stiffness, an independent check of the
linear model's (`bagwec.frequency.fixed_float`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from bagwec.config.device import Device, FieldValueError
from bagwec.statics.chain import (
    Equilibrium,
    StaticsError,
    chain_equations,
    damped_newton,
    equilibrium_from_state,
    length_ratio,
    solve_volume,
)

__all__ = ["FixedFloatState", "FixedFloatTrajectory", "DEFAULT_TOP_DEPTH", "fixed_draught",
           "solve_fixed_float", "fixed_float_trajectory", "cylinder_line_force"]

#: Depth of the bag top below the mean water line in the paper's figure-8 test [m].
DEFAULT_TOP_DEPTH = 1.0


@dataclass(frozen=True)
class FixedFloatState:
    """One equilibrium of the device with the float fixed.

    Attributes
    ----------
    equilibrium : Equilibrium
        Nodes, angles, pressure, tensions; ``draught`` is the fixed draught (e).
    top_depth : float
        Depth of the bag top below the mean water line [m].
    support_force : float
        Downward force of the support on the float, eq (f) [N].
    state : ndarray
        Unknowns x = (theta_1..theta_N, P, H).
    """

    equilibrium: Equilibrium
    top_depth: float
    support_force: float
    state: np.ndarray = field(repr=False)

    @property
    def bag_volume(self) -> float:
        return self.equilibrium.bag_volume

    @property
    def pressure(self) -> float:
        return float(self.equilibrium.pressure)


@dataclass(frozen=True)
class FixedFloatTrajectory:
    """Fixed-float equilibria along a deflation (volume decreasing)."""

    states: tuple
    top_depth: float

    @property
    def bag_volume(self) -> np.ndarray:
        """[m3]"""
        return np.array([s.bag_volume for s in self.states])

    @property
    def pressure(self) -> np.ndarray:
        """[Pa]"""
        return np.array([s.pressure for s in self.states])

    @property
    def z_bottom(self) -> np.ndarray:
        """[m]"""
        return np.array([s.equilibrium.z_bottom for s in self.states])

    @property
    def support_force(self) -> np.ndarray:
        """[N]"""
        return np.array([s.support_force for s in self.states])


def fixed_draught(device: Device, top_depth: float) -> float:
    """The draught of the fixed float, d = top_depth - L_pipe (eq e) [m], checked.

    Raises
    ------
    FieldValueError
        (a ValueError) If the float would be out of the water (d <= 0), under it (d >=
        cone height), or the hanging bag and cylinder would reach the seabed with straight
        tendons (top_depth + tendon length + cylinder height >= depth).
    """
    fb = device.float_body
    lo = fb.pipe_length
    hi = fb.pipe_length + fb.cone_height
    floor = device.water.depth - device.bag.tendon_length - device.cylinder.height
    if not (isinstance(top_depth, (int, float)) and math.isfinite(top_depth)):
        raise FieldValueError("fixed_float", "top_depth", top_depth, "a finite number [m]")
    upper = min(hi, floor)
    if not lo < top_depth < upper:
        why = ("the float's cone must cut the water line: pipe length < top_depth < pipe "
               "length + cone height" if upper == hi else "the cylinder must stay off the "
               "seabed with the tendons straight: top_depth < depth - tendon length - "
               "cylinder height")
        raise FieldValueError("fixed_float", "top_depth", top_depth,
                              f"in ({lo:.4g}, {upper:.4g}) [m] ({why})")
    return float(top_depth - fb.pipe_length)


@functools.lru_cache(maxsize=16)
def _fixed_functions(device: Device):
    """CasADi functions of the line-force problem (the chain's expressions, d a parameter)."""
    import casadi as ca

    ex = chain_equations(device, symbolic=True)
    n = ex["n"]
    h0 = device.bag.tendon_length / n
    q, hvec = ex["q"], ex["h"]
    subs = lambda e: ca.substitute(e, hvec, ca.DM.ones(n) * h0)  # noqa: E731
    volume = subs(ex["volume"])
    potential = subs(ex["potential"])
    r_bot, z_bot = subs(ex["r"][-1]), subs(ex["z"][-1])
    d = ca.SX.sym("d")
    theta = ca.SX.sym("theta", n)
    pressure, horizontal, force = ca.SX.sym("P"), ca.SX.sym("H"), ca.SX.sym("F")
    z_c, v_rest, invariant = ca.SX.sym("Zc"), ca.SX.sym("Vr"), ca.SX.sym("C")
    qq = ca.vertcat(d, theta)
    vol, pot = ca.substitute(volume, q, qq), ca.substitute(potential, q, qq)
    rb, zb = ca.substitute(r_bot, q, qq), ca.substitute(z_bot, q, qq)
    lag = (pot - pressure * vol - horizontal * (rb - device.bag.r_bottom)
           - force * (zb - z_c))
    water = device.water
    air = (water.p_atm + pressure) * (vol + v_rest) ** water.gamma_air / invariant - 1.0
    x = ca.vertcat(theta, pressure, horizontal, force)
    res = ca.vertcat(ca.gradient(lag, theta), rb - device.bag.r_bottom, zb - z_c, air)
    params = [d, z_c, v_rest, invariant]
    return dict(residual=ca.Function("ff_res", [x] + params, [res]),
                jacobian=ca.Function("ff_jac", [x] + params, [ca.jacobian(res, x)]),
                z_bottom=ca.Function("ff_zb", [x, d], [zb]), n=n)


class _Reduced:
    """The chain's residual and Jacobian with the draught row and column removed."""

    def __init__(self, device: Device, draught: float):
        self.fns = chain_equations(device)
        self.n = self.fns["n"]
        self.d = draught
        self.scale = device.float_body.mass * device.water.g

    def y(self, x):
        return np.concatenate([[self.d], x])

    def residual(self, x, v0):
        return np.asarray(self.fns["residual"](self.y(x), v0)).ravel()[1:]

    def jacobian(self, x, v0):
        return np.asarray(self.fns["jacobian"](self.y(x), v0))[1:, 1:]

    def dx_dv(self, x, v0):
        rhs = -np.asarray(self.fns["dresidual_dv"](self.y(x), v0)).ravel()[1:]
        return np.linalg.solve(self.jacobian(x, v0), rhs)

    def newton(self, x0, v0):
        x, norm = damped_newton(lambda x: self.residual(x, v0),
                                lambda x: self.jacobian(x, v0), x0, scale=self.scale,
                                tol=1e-14, max_iter=50)
        ok = bool(norm < 1e-8 and np.all(np.abs(x[:self.n]) < 1.5 * math.pi))
        return x, ok

    def support(self, x, v0):
        return float(np.asarray(self.fns["residual"](self.y(x), v0)).ravel()[0])


def _state(device, red: _Reduced, x, v0, top_depth) -> FixedFloatState:
    res = float(np.max(np.abs(red.residual(x, v0))))
    eq = equilibrium_from_state(device, red.y(x), v0, residual=res)
    if eq.z_bottom - device.cylinder.height <= -device.water.depth:
        raise StaticsError(f"fixed float, bag volume {v0 * 1e3:.3f} L: the cylinder reaches "
                           "the seabed", volume=v0)
    if np.min(eq.nodes_r) < 0:
        raise StaticsError(f"fixed float, bag volume {v0 * 1e3:.3f} L: the tendon crosses "
                           "the axis", volume=v0)
    return FixedFloatState(equilibrium=eq, top_depth=float(top_depth),
                           support_force=red.support(x, v0), state=np.array(x))


def _continue(red: _Reduced, x, v, v1, max_step):
    """Continuation in bag volume from (v, x) to v1 (step halving on failure)."""
    step = min(max_step, abs(v1 - v)) or max_step
    while abs(v1 - v) > 0:
        dv = math.copysign(min(step, abs(v1 - v)), v1 - v)
        x_new, ok = red.newton(x + dv * red.dx_dv(x, v), v + dv)
        if not ok:
            step *= 0.5
            if step < 1e-6 * max_step:
                raise StaticsError(f"fixed float: continuation failed near bag volume "
                                   f"{v * 1e3:.4f} L", volume=v)
            continue
        x, v = x_new, v + dv
        step = min(step * 1.5, max_step)
    return x


def _seed(device: Device, top_depth: float):
    """A first fixed-float state: the free device's equilibrium at a moderate volume, moved
    to the fixed draught and re-solved (continued in draught if a plain Newton fails)."""
    v_seed = 0.05 * device.bag.tendon_length**3
    free = solve_volume(device, v_seed)
    d_fixed = fixed_draught(device, top_depth)
    x = np.concatenate([free.angles, [free.pressure, free.horizontal_reaction]])
    for d in np.linspace(free.draught, d_fixed, 9)[1:]:
        red = _Reduced(device, float(d))
        x, ok = red.newton(x, v_seed)
        if not ok:
            raise StaticsError(f"fixed float at top_depth {top_depth:g} m: no equilibrium "
                               f"found at the seed volume {v_seed * 1e3:.3f} L")
    return v_seed, x


def solve_fixed_float(device: Device, bag_volume: float,
                      top_depth: float = DEFAULT_TOP_DEPTH) -> FixedFloatState:
    """Equilibrium of bag volume V0 with the float fixed at ``top_depth`` (eqs e, f).

    Parameters
    ----------
    device : Device
    bag_volume : float
        V0 > 0 [m3].
    top_depth : float
        Depth of the bag top below the mean water line [m] (`fixed_draught` checks it).
    """
    if not (isinstance(bag_volume, (int, float)) and bag_volume > 0
            and math.isfinite(bag_volume)):
        raise FieldValueError("fixed_float", "bag_volume", bag_volume, "> 0 [m3]")
    red = _Reduced(device, fixed_draught(device, top_depth))
    v_seed, x = _seed(device, top_depth)
    x = _continue(red, x, v_seed, float(bag_volume), 1e-3 * length_ratio(device) ** 3)
    return _state(device, red, x, float(bag_volume), top_depth)


def fixed_float_trajectory(device: Device, top_depth: float = DEFAULT_TOP_DEPTH, *,
                           n_points: int = 16, volume_min: float | None = None,
                           volume_max: float | None = None) -> FixedFloatTrajectory:
    """Equilibria of the fixed-float device as the bag deflates, volume decreasing.

    The volumes are equally spaced from ``volume_max`` ("near full") down to
    ``volume_min`` ("near empty"). Defaults, the rules of the free trajectory
    (`bagwec.statics.trajectory.trajectory`): volume_min 0.5 L, and volume_max the volume
    on the high-volume (tight-bag) section where the pressure has risen 0.05 m of water
    above the largest pressure of the lower sections (both times `length_ratio` ** 3,
    resp. `length_ratio`, for a device of another size).

    Returns
    -------
    FixedFloatTrajectory
    """
    if isinstance(n_points, bool) or int(n_points) != n_points or n_points < 3:
        raise FieldValueError("fixed_float", "n_points", n_points, "an integer >= 3")
    size = length_ratio(device)
    v_min = 0.5e-3 * size**3 if volume_min is None else float(volume_min)
    if not v_min > 0:
        raise FieldValueError("fixed_float", "volume_min", volume_min, "> 0 [m3]")
    red = _Reduced(device, fixed_draught(device, top_depth))
    v_seed, x_seed = _seed(device, top_depth)
    max_step = 1e-3 * size**3
    if volume_max is None:
        volume_max = _full_volume(device, red, x_seed, v_seed, v_min, max_step)
    v_max = float(volume_max)
    if not v_max > v_min:
        raise FieldValueError("fixed_float", "volume_max", volume_max,
                              f"> volume_min = {v_min:g} [m3]")
    volumes = np.linspace(v_max, v_min, int(n_points))
    x = _continue(red, x_seed, v_seed, volumes[0], max_step)
    states = [_state(device, red, x, volumes[0], top_depth)]
    for v_prev, v in zip(volumes[:-1], volumes[1:]):
        x = _continue(red, x, v_prev, v, max_step)
        states.append(_state(device, red, x, v, top_depth))
    return FixedFloatTrajectory(states=tuple(states), top_depth=float(top_depth))


def _full_volume(device, red: _Reduced, x_seed, v_seed, v_min, max_step) -> float:
    """The "near full" volume of `fixed_float_trajectory` (see there) [m3]."""
    rho_g = device.water.rho_g
    size = length_ratio(device)
    n = red.n
    # the largest pressure between v_min and the seed (the lower sections)
    x, v, p_low = x_seed, v_seed, x_seed[n]
    for vv in np.linspace(v_seed, v_min, 25)[1:]:
        x = _continue(red, x, v, vv, max_step)
        v = vv
        p_low = max(p_low, x[n])
    target = p_low + 0.05 * size * rho_g
    x, v = x_seed, v_seed
    falling_seen = False
    p_prev = x[n]
    while True:
        x_new = _continue(red, x, v, v + max_step, max_step)
        p_new = x_new[n]
        falling_seen = falling_seen or p_new < p_prev
        if falling_seen and p_new >= target:
            lo, hi, x_lo = v, v + max_step, x
            for _ in range(40):  # bisection on P(V) = target
                mid = 0.5 * (lo + hi)
                x_mid = _continue(red, x_lo, lo, mid, max_step)
                if x_mid[n] < target:
                    lo, x_lo = mid, x_mid
                else:
                    hi = mid
            return 0.5 * (lo + hi)
        x, v, p_prev = x_new, v + max_step, p_new
        if v > 10 * device.bag.tendon_length**3:
            raise StaticsError("fixed float: the pressure never rose 0.05 m above the "
                               "lower sections' (no tight-bag section found)")


def cylinder_line_force(state: FixedFloatState, dz: float, v_rest: float) -> float:
    """Upward force of the test's line on the cylinder moved by ``dz`` [N] (air mass fixed).

    Solves the module docstring's line-force equations with Z_c = Z_{N+1} + dz, the air
    isentropic, ``v_rest`` [m3] the air volume connected to the bag besides itself.
    Zero (to round-off) at dz = 0.
    """
    device = state.equilibrium.device
    fns = _fixed_functions(device)
    eq = state.equilibrium
    p_abs = device.water.p_atm + eq.pressure
    invariant = p_abs * (eq.bag_volume + v_rest) ** device.water.gamma_air
    z_c = eq.z_bottom + float(dz)
    params = (eq.draught, z_c, float(v_rest), invariant)
    x0 = np.concatenate([state.state, [0.0]])
    scale = np.ones(x0.size) * device.float_body.mass * device.water.g
    scale[-3:-1] = device.bag.tendon_length
    scale[-1] = 1.0
    x, norm = damped_newton(lambda x: fns["residual"](x, *params),
                            lambda x: fns["jacobian"](x, *params), x0, scale=scale,
                            tol=1e-14, max_iter=50)
    if not norm < 1e-9:
        raise StaticsError(f"fixed float: no equilibrium with the cylinder moved by "
                           f"{dz:g} m (residual {norm:.3g})")
    return float(x[-1])
