"""Static equilibrium of the float - tendon bag - cylinder device (paper eqs 1-5).

The discrete model (used everywhere in bagwec)
-----------------------------------------------
Each of the ``n_tendons`` meridional tendons is a chain of N straight, inextensible
elements of length h = L/N between nodes (R_n, Z_n), n = 1..N+1. Node 1 is fixed to the
bottom of the float's pipe at radius R_top, node N+1 to the top face of the cylinder at
radius R_bot. The generalized coordinates are

    q = (d, theta_1, ..., theta_N),

d the draught of the cone apex below the waterline [m] and theta_n the angle of element n
above the horizontal (its direction is (cos theta_n, sin theta_n)), so that

    R_1 = R_top,  Z_1 = -d - L_pipe,
    R_{n+1} = R_n + h cos theta_n,  Z_{n+1} = Z_n + h sin theta_n.                    (a)

The bag is the closed body of revolution of this polyline and the two end discs; its volume
and the first moment of its volume are exact frustum integrals:

    V_bag = sum_n pi/3 (R_n^2 + R_n R_{n+1} + R_{n+1}^2) (Z_n - Z_{n+1}),
    S_bag = int_bag z dV = -pi sum_n dZ_n int_0^1 r(s)^2 z(s) ds.                   (b)

The potential energy of gravity and hydrostatics (weightless tendons, no hoop stress, as in
the paper) is

    U(q) = -M_f g d + rho g [pi tan^2(alpha) d^4 / 12 + V_pipe (d + L_pipe/2)]
           - rho g S_bag + (M_c - rho V_c) g (Z_{N+1} - H_c/2),                       (c)

and an equilibrium with bag volume V0 is a stationary point of the Lagrangian

    L(q, P, H) = U(q) - P (V_bag(q) - V0) - H (R_{N+1}(q) - R_bot).                  (d)

The multiplier P is the bag's gauge pressure [Pa] and H the horizontal reaction at the
bottom node (sum over tendons) [N]. The element tensions (sum over tendons) are the
multipliers of the inextensibility constraints, T_n = -dL/dh_n at fixed angles. The end
disc terms of the paper's eqs 3-4 come out of the closed volume by themselves. Because L
holds virtual work of the exact hydrostatic pressure on the piecewise-linear surface, these
equations are the rest state of the nonlinear model (one discretisation everywhere).

In the continuous limit (h -> 0) equations (d) reduce to the paper's eq 1 for every element,
``T dA/ds = -2 pi R (P + rho g Z)`` with uniform T, and to eqs 2-4 for the bodies. The
paper's own method (arc elements, shooting on T, `bagwec.statics.paper_method`) is kept as an
independent O(h^2) check.

The S trajectory (continuation in volume, vertical tangents, the three equilibria at one
pressure) and the mean equilibrium of an operating case (`solve_case`, which needs the
trajectory's branch labels) are in `bagwec.statics.trajectory`, built on this module's state
solvers (`solve_state`, `continue_state`, `dp_dv`, `equilibrium_from_state`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from bagwec.config.device import Case, Device

__all__ = [
    "damped_newton",
    "Equilibrium",
    "StaticsError",
    "BagVolumeError",
    "chain_equations",
    "solve_volume",
    "solve_state",
    "continue_state",
    "dp_dv",
    "equilibrium_from_state",
    "deflated_equilibrium",
    "stability_limit",
]


class StaticsError(RuntimeError):
    """The static equations have no solution for the request (with the reason).

    Attributes
    ----------
    volume : float or None
        The bag volume where a continuation in volume stopped [m3], if that is what failed.
    """

    def __init__(self, message: str, volume: float | None = None):
        super().__init__(message)
        self.volume = volume


class BagVolumeError(StaticsError, ValueError):
    """A case's bag volume outside the volumes of the device's static trajectory.

    Bad input rather than a numerical failure, so also a `ValueError`.
    """


# --------------------------------------------------------------------------------------------
# Symbolic chain equations (CasADi, built once per device)
# --------------------------------------------------------------------------------------------

def _frustum_integrals(ca, r0, z0, r1, z1):
    """Volume and first moment of the region swept between a segment and the axis.

    Going downwards (z1 < z0) counts positive; r(s), z(s) linear in s in [0, 1].
    Returns (dV, dS) with dV = -pi dz int r^2 ds and dS = -pi dz int r^2 z ds.
    """
    dr = r1 - r0
    dz = z1 - z0
    i_r2 = r0**2 + r0 * dr + dr**2 / 3.0
    # int_0^1 (r0 + s dr)^2 (z0 + s dz) ds
    i_r2z = z0 * i_r2 + dz * (r0**2 / 2.0 + 2.0 * r0 * dr / 3.0 + dr**2 / 4.0)
    return -math.pi * dz * i_r2, -math.pi * dz * i_r2z


def chain_equations(device: Device, symbolic: bool = False):
    """Build the discrete chain functions of one device (CasADi SX).

    Parameters
    ----------
    device : Device
        The device.
    symbolic : bool
        If True, also return the SX expressions (for the nonlinear model).

    Returns
    -------
    dict
        ``geometry(q, h) -> (R, Z)`` nodes; ``volume(q) -> V_bag`` [m3];
        ``potential(q) -> U`` [J]; ``residual(y, V0) -> F``, ``jacobian(y, V0) -> dF/dy``
        for the unknowns y = (q, P, H) of eqs (d); ``residual_p(x, P)`` and
        ``jacobian_p(x, P)`` for x = (q, H) at fixed pressure; ``tensions(y) -> T_n`` [N].
    """
    return _chain_functions(device) if not symbolic else _chain_functions_sym(device)


def _chain_expressions(device: Device):
    import casadi as ca

    fb, bag, cyl, water = device.float_body, device.bag, device.cylinder, device.water
    n = bag.n_elements
    rho_g = water.rho * water.g
    q = ca.SX.sym("q", n + 1)
    hvec = ca.SX.sym("h", n)
    draught = q[0]
    theta = q[1:]
    r_nodes = [ca.SX(bag.r_top)]
    z_nodes = [-draught - fb.pipe_length]
    for k in range(n):
        r_nodes.append(r_nodes[-1] + hvec[k] * ca.cos(theta[k]))
        z_nodes.append(z_nodes[-1] + hvec[k] * ca.sin(theta[k]))
    volume = 0
    moment = 0
    for k in range(n):
        dv, ds = _frustum_integrals(ca, r_nodes[k], z_nodes[k], r_nodes[k + 1], z_nodes[k + 1])
        volume += dv
        moment += ds
    tan2 = fb.tan_alpha**2
    v_pipe = math.pi * fb.pipe_radius**2 * fb.pipe_length
    potential = (-fb.mass * water.g * draught
                 + rho_g * (math.pi * tan2 * draught**4 / 12.0
                            + v_pipe * (draught + fb.pipe_length / 2.0))
                 - rho_g * moment
                 + (cyl.mass - water.rho * cyl.volume) * water.g
                 * (z_nodes[-1] - cyl.height / 2.0))
    return dict(ca=ca, q=q, h=hvec, r=ca.vertcat(*r_nodes), z=ca.vertcat(*z_nodes),
                volume=volume, potential=potential, n=n)


@functools.lru_cache(maxsize=32)
def _chain_functions_sym(device: Device):
    return _chain_expressions(device)


@functools.lru_cache(maxsize=32)
def _chain_functions(device: Device):
    ex = _chain_expressions(device)
    ca, q, hvec, n = ex["ca"], ex["q"], ex["h"], ex["n"]
    h0 = device.bag.tendon_length / n
    pressure = ca.SX.sym("P")
    horizontal = ca.SX.sym("H")
    v_target = ca.SX.sym("V0")
    lagrangian = (ex["potential"] - pressure * (ex["volume"] - v_target)
                  - horizontal * (ex["r"][-1] - device.bag.r_bottom))
    y = ca.vertcat(q, pressure, horizontal)
    resid = ca.gradient(lagrangian, y)
    resid_h = ca.substitute(resid, hvec, ca.DM.ones(n) * h0)
    tensions = -ca.gradient(lagrangian, hvec)
    x = ca.vertcat(q, horizontal)
    resid_p = ca.vertcat(resid_h[: n + 1], resid_h[n + 2])
    fns = dict(
        geometry=ca.Function("geometry", [q, hvec], [ex["r"], ex["z"]]),
        volume=ca.Function("volume", [q], [ca.substitute(ex["volume"], hvec,
                                                          ca.DM.ones(n) * h0)]),
        potential=ca.Function("potential", [q], [ca.substitute(ex["potential"], hvec,
                                                                ca.DM.ones(n) * h0)]),
        residual=ca.Function("residual", [y, v_target], [resid_h]),
        jacobian=ca.Function("jacobian", [y, v_target], [ca.jacobian(resid_h, y)]),
        dresidual_dv=ca.Function("dres_dv", [y, v_target], [ca.jacobian(resid_h, v_target)]),
        residual_p=ca.Function("residual_p", [x, pressure], [resid_p]),
        jacobian_p=ca.Function("jacobian_p", [x, pressure], [ca.jacobian(resid_p, x)]),
        tensions=ca.Function("tensions", [y, v_target, hvec], [tensions]),
        h0=h0,
        n=n,
    )
    return fns


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Equilibrium:
    """One static equilibrium of the discrete device.

    Attributes
    ----------
    device : Device
    case : Case or None
    draught : float
        Depth of the cone apex below the waterline [m].
    angles : ndarray, shape (N,)
        Element angles above the horizontal [rad].
    nodes_r, nodes_z : ndarray, shape (N+1,)
        Node radii and elevations [m] (z = 0 at the waterline).
    pressure : float or None
        Bag gauge pressure P [Pa] (None for the deflated bag, where it is not defined).
    bag_volume : float
        Bag volume closed by the end discs [m3] (0 for the deflated bag).
    tensions : ndarray, shape (N,)
        Element tensions, sum over all tendons [N].
    horizontal_reaction : float
        Horizontal component of the total tension at the bottom node [N].
    branch : str or None
        Section of the S trajectory ("upper", "middle", "lower").
    residual : float
        Max-norm of the equilibrium equations at the solution [N or m3].
    """

    device: Device
    case: Case | None = None
    draught: float
    angles: np.ndarray = field(repr=False)
    nodes_r: np.ndarray = field(repr=False)
    nodes_z: np.ndarray = field(repr=False)
    pressure: float | None
    bag_volume: float
    tensions: np.ndarray = field(repr=False)
    horizontal_reaction: float
    branch: str | None = None
    residual: float = 0.0

    @property
    def n_elements(self) -> int:
        return len(self.angles)

    @property
    def z_top(self) -> float:
        """Elevation of the top of the bag (node 1) [m]."""
        return float(self.nodes_z[0])

    @property
    def z_bottom(self) -> float:
        """Elevation of the bottom of the bag (node N+1) [m]."""
        return float(self.nodes_z[-1])

    @property
    def angle_top(self) -> float:
        """Angle of the first element above the horizontal, A_1 [rad]."""
        return float(self.angles[0])

    @property
    def tension(self) -> float:
        """Total tension in the top element, sum over tendons [N]."""
        return float(self.tensions[0])

    @property
    def vertical_force(self) -> float:
        """Vertical force of all tendons on the float, T sin A_1 (up positive) [N]."""
        return float(self.tensions[0] * math.sin(self.angles[0]))

    @property
    def vertical_force_per_tendon(self) -> float:
        """Vertical force of one tendon on the float (paper figure 7) [N]."""
        return self.vertical_force / self.device.bag.n_tendons

    @property
    def pressure_m(self) -> float | None:
        """Bag gauge pressure in metres of water [m]."""
        if self.pressure is None:
            return None
        return self.pressure / self.device.water.rho_g

    @property
    def waterplane_radius(self) -> float:
        """Radius of the float's waterplane [m]."""
        return self.device.float_body.tan_alpha * self.draught

    @property
    def q(self) -> np.ndarray:
        """Generalized coordinates (d, theta_1..theta_N) of the chain model."""
        return np.concatenate([[self.draught], self.angles])

    def stability(self) -> dict:
        """Static stability criterion of the paper (eq 5) at this equilibrium.

        Returns
        -------
        dict
            ``vertical_force`` T sin A_1 [N], ``limit`` the right-hand side of eq 5 [N],
            ``stable`` (bool), ``margin`` = limit - vertical force [N].
        """
        fb = self.device.float_body
        limit = stability_limit(self.waterplane_radius, fb.cg_above_apex, fb.pipe_length,
                                self.device.water.rho, self.device.water.g)
        tv = self.vertical_force
        return dict(vertical_force=tv, limit=limit, stable=bool(tv < limit), margin=limit - tv)

    def basis_jacobian(self) -> tuple[np.ndarray, list[str]]:
        """Jacobian of the BEM basis-mode amplitudes with respect to q (docs/architecture.md).

        Returns
        -------
        T : ndarray, shape (2N, N+1)
            Rows: float_heave, cylinder_heave, bag_r_02..bag_r_N, bag_z_02..bag_z_N;
            columns: q = (d, theta_1..theta_N). Heave is up positive, so the float heave
            is -d.
        names : list of str
            The basis-mode names, in row order.
        """
        n = self.n_elements
        h = self.device.bag.tendon_length / n
        dr = np.zeros((n + 1, n + 1))  # (node, q)
        dz = np.zeros((n + 1, n + 1))
        dz[:, 0] = -1.0
        for k in range(n):
            dr[k + 1:, k + 1] = -h * math.sin(self.angles[k])
            dz[k + 1:, k + 1] = h * math.cos(self.angles[k])
        rows = [dz[0], dz[n]] + [dr[i] for i in range(1, n)] + [dz[i] for i in range(1, n)]
        return np.array(rows), basis_mode_names(n)


def basis_mode_names(n_elements: int) -> list[str]:
    """Names of the 2N BEM basis modes for N bag elements, in database order.

    ``float_heave, cylinder_heave, bag_r_02..bag_r_NN, bag_z_02..bag_z_NN``: the one list
    of the basis (defined in `bagwec.hydro.modes` and docs/architecture.md), used by the
    BEM database, both models and the FMU. It lives here, below hydro, because
    `Equilibrium.basis_jacobian` names its rows with it.
    """
    if isinstance(n_elements, bool) or int(n_elements) != n_elements or n_elements < 1:
        raise ValueError(f"n_elements = {n_elements!r}: must be an integer >= 1")
    inner = range(2, int(n_elements) + 1)
    return (["float_heave", "cylinder_heave"] + [f"bag_r_{i:02d}" for i in inner]
            + [f"bag_z_{i:02d}" for i in inner])


__all__.append("basis_mode_names")


# --------------------------------------------------------------------------------------------
# Solvers
# --------------------------------------------------------------------------------------------

def damped_newton(fun, jac, y0, args=(), *, scale=1.0, tol=1e-10, max_iter=40):
    """Damped Newton on F(y) = 0 with a backtracking line search on |F / scale|_inf.

    Returns (y, |F(y) / scale|_inf); the caller judges convergence by the norm (a singular
    Jacobian or a line search that cannot reduce |F| stops the iteration)."""
    y = np.array(y0, dtype=float)
    f = np.asarray(fun(y, *args)).ravel()
    norm = np.max(np.abs(f / scale))
    for _ in range(max_iter):
        if norm < tol:
            return y, norm
        try:
            step = np.linalg.solve(np.asarray(jac(y, *args)), -f)
        except np.linalg.LinAlgError:
            break
        lam = 1.0
        while lam > 1e-4:
            y_new = y + lam * step
            f_new = np.asarray(fun(y_new, *args)).ravel()
            norm_new = np.max(np.abs(f_new / scale))
            if np.isfinite(norm_new) and norm_new < (1 - 1e-4 * lam) * norm:
                break
            lam *= 0.5
        else:
            break
        y, f, norm = y_new, f_new, norm_new
    return y, norm


#: Tendon length of the tank model [m]: the volume steps of the continuation (and of the
#: trajectory, `bagwec.statics.trajectory`) were tuned on it and are scaled by
#: `length_ratio` ** 3 for any other size (exactly 1 for the tank model, a Froude-scaled
#: prototype gets the same steps in model units).
REFERENCE_TENDON_LENGTH = 0.58


def length_ratio(device: Device) -> float:
    """The device's size relative to the tank model, tendon_length / 0.58 m [-]."""
    return device.bag.tendon_length / REFERENCE_TENDON_LENGTH


def _scale(device: Device) -> np.ndarray:
    """Residual scaling: forces by the device weight, volume by the tendon length cubed."""
    return device.float_body.mass * device.water.g


def _arc_guess(device: Device, bag_volume: float) -> np.ndarray:
    """Initial guess for y = (q, P, H) from a circular-arc bag of the right volume."""
    fns = _chain_functions(device)
    n, h0 = fns["n"], fns["h0"]
    bag, fb = device.bag, device.float_body
    length = bag.tendon_length

    def angles_for(phi):
        # symmetric circular arc of half-angle phi bulging outwards, sampled at N+1 points
        psi = np.linspace(phi, -phi, n + 1)
        if phi < 1e-9:
            return np.full(n, -math.pi / 2)
        rad = length / (2 * phi)
        r = bag.r_top - rad * math.cos(phi) + rad * np.cos(psi)
        z = rad * np.sin(psi)
        return np.arctan2(np.diff(z), np.diff(r))

    def volume_for(phi):
        return float(fns["volume"](np.concatenate([[0.5], angles_for(phi)])))

    v_min = volume_for(1e-6)
    v_max = volume_for(0.95 * math.pi)
    if bag_volume <= v_min:
        phi = 1e-6
    elif bag_volume >= v_max:
        phi = 0.95 * math.pi
    else:
        phi = optimize.brentq(lambda p: volume_for(p) - bag_volume, 1e-6, 0.95 * math.pi)
    theta = angles_for(phi)
    total = device.float_body.mass + device.cylinder.mass
    cone_v = total / device.water.rho - bag_volume - device.cylinder.volume - fb.pipe_volume
    if cone_v <= 0:
        raise StaticsError("the float cannot carry the device: displaced volume needed "
                           f"{cone_v:.4g} m3 <= 0")
    draught = (3 * cone_v / (math.pi * fb.tan_alpha**2)) ** (1 / 3)
    q = np.concatenate([[draught], theta])
    # least-squares multipliers for the stationarity equations at this shape
    y0 = np.concatenate([q, [0.0, 0.0]])
    res0 = np.asarray(fns["residual"](y0, bag_volume)).ravel()[: n + 1]
    jac = np.asarray(fns["jacobian"](y0, bag_volume))[: n + 1, n + 1:]
    mult, *_ = np.linalg.lstsq(jac, -res0, rcond=None)
    del h0
    return np.concatenate([q, mult])


def equilibrium_from_state(device, y, bag_volume, case=None, branch=None, residual=0.0):
    """The `Equilibrium` (nodes, tensions, multipliers) of unknowns y = (q, P, H)."""
    fns = _chain_functions(device)
    n, h0 = fns["n"], fns["h0"]
    q = y[: n + 1]
    r, z = fns["geometry"](q, np.full(n, h0))
    tens = np.asarray(fns["tensions"](y, bag_volume, np.full(n, h0))).ravel()
    return Equilibrium(device=device, case=case, draught=float(q[0]), angles=q[1:].copy(),
                       nodes_r=np.asarray(r).ravel(), nodes_z=np.asarray(z).ravel(),
                       pressure=float(y[n + 1]), bag_volume=float(bag_volume), tensions=tens,
                       horizontal_reaction=float(y[n + 2]), branch=branch, residual=residual)


def _check_state(device: Device, y: np.ndarray, what: str) -> None:
    fb = device.float_body
    n = device.bag.n_elements
    draught = y[0]
    if not 0 < draught < fb.cone_height:
        raise StaticsError(f"{what}: the float draught {draught:.4f} m leaves the cone "
                           f"(0 < draught < {fb.cone_height:.4f} m)")
    fns = _chain_functions(device)
    r, z = fns["geometry"](y[: n + 1], np.full(n, fns["h0"]))
    r = np.asarray(r).ravel()
    z = np.asarray(z).ravel()
    if np.min(r) < 0:
        raise StaticsError(f"{what}: the tendon crosses the axis (min radius {r.min():.4f} m)")
    if z[-1] - device.cylinder.height < -device.water.depth:
        raise StaticsError(f"{what}: the cylinder reaches the seabed")


def solve_volume(device: Device, bag_volume: float, guess: np.ndarray | None = None,
                 guess_volume: float | None = None, case: Case | None = None) -> Equilibrium:
    """Equilibrium of the discrete device for a given bag volume (eqs (d)).

    Parameters
    ----------
    device : Device
    bag_volume : float
        Bag volume closed by the end discs [m3], > 0.
    guess : ndarray, optional
        Initial unknowns y = (q, P, H); default: continuation from a seed equilibrium
        (circular-arc guess at a moderate volume).
    guess_volume : float, optional
        Bag volume of ``guess``; if given, continue from it instead of a plain Newton.

    Returns
    -------
    Equilibrium
    """
    if not (bag_volume > 0 and math.isfinite(bag_volume)):
        raise ValueError(f"bag_volume = {bag_volume!r}: must be > 0 [m3] "
                         "(use deflated_equilibrium for an empty bag)")
    y = solve_state(device, bag_volume, guess, guess_volume)
    fns = _chain_functions(device)
    res = float(np.max(np.abs(np.asarray(fns["residual"](y, bag_volume)).ravel())))
    return equilibrium_from_state(device, y, bag_volume, case=case, residual=res)


def _newton_state(device, bag_volume, y0):
    """Newton on eqs (d) at one volume; returns (y, converged)."""
    fns = _chain_functions(device)
    scale = _scale(device)
    n = fns["n"]
    y, norm = damped_newton(fns["residual"], fns["jacobian"], y0, (bag_volume,),
                            tol=1e-14 * scale)
    ok = bool(norm < 1e-8 * scale and np.all(np.abs(y[1:n + 1]) < 1.5 * math.pi))
    return y, ok


def continue_state(device, y0, v0, v1, max_step=None):
    """Predictor-corrector continuation in bag volume from (v0, y0) to v1 [m3].

    ``max_step`` defaults to 1 L times `length_ratio` ** 3; the step is halved down to
    1e-9 m3 times the same factor before the continuation gives up.
    """
    volume_ratio = length_ratio(device) ** 3
    if max_step is None:
        max_step = 1.0e-3 * volume_ratio
    y, v = np.array(y0, dtype=float), float(v0)
    step = min(max_step, abs(v1 - v)) or max_step
    while abs(v1 - v) > 0:
        dv = math.copysign(min(step, abs(v1 - v)), v1 - v)
        y_new, ok = _newton_state(device, v + dv, y + dv * dp_dv(device, y, v)[1])
        if not ok:
            step *= 0.5
            if step < 1e-9 * volume_ratio:
                raise StaticsError(f"continuation failed near bag volume {v * 1e3:.4f} L",
                                   volume=v)
            continue
        y, v = y_new, v + dv
        step = min(step * 1.5, max_step)
    return y


@functools.lru_cache(maxsize=32)
def _seed_state(device):
    """A first equilibrium at a moderate volume, from a circular-arc guess."""
    v_seed = 0.05 * device.bag.tendon_length**3
    y, ok = _newton_state(device, v_seed, _arc_guess(device, v_seed))
    if not ok:
        raise StaticsError(f"no equilibrium found for the seed bag volume {v_seed * 1e3:.3f} L "
                           "(check the device: can the float carry it?)")
    return v_seed, y


def solve_state(device, bag_volume, guess=None, guess_volume=None):
    """Unknowns y = (q, P, H) at one volume, by Newton or continuation from a known state."""
    y = None
    if guess is not None:
        if guess_volume is not None:
            y = continue_state(device, guess, guess_volume, bag_volume)
        else:
            y_try, ok = _newton_state(device, bag_volume, guess)
            y = y_try if ok else None
    if y is None:
        v_seed, y_seed = _seed_state(device)
        y = continue_state(device, y_seed, v_seed, bag_volume)
    _check_state(device, y, f"bag volume {bag_volume * 1e3:.3f} L")
    return y


def deflated_equilibrium(device: Device, case: Case | None = None) -> Equilibrium:
    """Equilibrium with the bag fully deflated: tendons straight and vertical, no air.

    The fabric lies on the tendons and displaces no water, so eq 2 reads
    M_float + M_cyl = rho (V_float + V_cyl); the tension is the cylinder's net weight.
    The pressure is not defined (any pressure below the collapse level).
    """
    fb, cyl, water, bag = device.float_body, device.cylinder, device.water, device.bag
    n = bag.n_elements
    cone_v = (fb.mass + cyl.mass) / water.rho - cyl.volume - fb.pipe_volume
    if cone_v <= 0:
        raise StaticsError("the float cannot carry the device with a deflated bag")
    draught = (3 * cone_v / (math.pi * fb.tan_alpha**2)) ** (1 / 3)
    if draught >= fb.cone_height:
        raise StaticsError(f"deflated: the float sinks past its top (draught {draught:.3f} m "
                           f">= cone height {fb.cone_height:.3f} m)")
    z_top = -draught - fb.pipe_length
    nodes_z = z_top - np.linspace(0.0, bag.tendon_length, n + 1)
    nodes_r = bag.r_top + (bag.r_bottom - bag.r_top) * np.linspace(0.0, 1.0, n + 1)
    angles = np.arctan2(np.diff(nodes_z), np.diff(nodes_r))
    weight = (cyl.mass - water.rho * cyl.volume) * water.g
    tensions = np.full(n, weight)
    return Equilibrium(device=device, case=case, draught=draught, angles=angles,
                       nodes_r=nodes_r, nodes_z=nodes_z, pressure=None, bag_volume=0.0,
                       tensions=tensions, horizontal_reaction=0.0, branch="lower")


def dp_dv(device, y, bag_volume):
    """(dP/dV [Pa/m3], dy/dV) at unknowns y, by implicit differentiation J dy/dV = -dF/dV."""
    fns = _chain_functions(device)
    n = fns["n"]
    jac = np.asarray(fns["jacobian"](y, bag_volume))
    rhs = -np.asarray(fns["dresidual_dv"](y, bag_volume)).ravel()
    dy = np.linalg.solve(jac, rhs)
    return float(dy[n + 1]), dy


def stability_limit(waterplane_radius: float, cg_above_apex: float, top_to_apex: float,
                    rho: float = 1000.0, g: float = 9.81) -> float:
    """Largest vertical tendon force on the float for static stability (paper eq 5).

        T_v = T sin A_1 < rho g pi R_w^4 / (d_G + d_T) * (17/36 - d_G / (3 R_w)),

    derived for a 45-degree cone of waterplane radius R_w (centre of buoyancy R_w/3 below the
    waterline), the pipe neglected, 0 <= d_G <= R_w.

    Parameters
    ----------
    waterplane_radius : float
        R_w [m].
    cg_above_apex : float
        d_G, the float's centre of gravity above the apex [m].
    top_to_apex : float
        d_T, the distance from the top of the bag up to the apex [m].

    Returns
    -------
    float
        The limit [N] (sum over tendons).
    """
    if waterplane_radius <= 0:
        raise ValueError(f"waterplane_radius = {waterplane_radius!r}: must be > 0 [m]")
    if not 0 <= cg_above_apex <= waterplane_radius:
        raise ValueError(f"cg_above_apex = {cg_above_apex!r}: must be in 0..R_w = "
                         f"{waterplane_radius:g} [m] (validity of eq 5)")
    if cg_above_apex + top_to_apex <= 0:
        raise ValueError("cg_above_apex + top_to_apex must be > 0 [m]")
    r_w = waterplane_radius
    return (rho * g * math.pi * r_w**4 / (cg_above_apex + top_to_apex)
            * (17.0 / 36.0 - cg_above_apex / (3.0 * r_w)))


