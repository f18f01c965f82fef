"""Linear frequency-domain model Y x = F of the device (paper section 2b).

Why node coordinates
--------------------
The paper's unknowns were the radial displacements of the arc-element midpoints, the
cylinder heave xi3, the float-cylinder relative heave xi7 and one dynamic tension tau. Here
the bag is the chain of N straight inextensible elements of `bagwec.statics.chain` (one
discretisation everywhere, docs/architecture.md), and the unknowns are the amplitudes of
the BEM basis modes, which ARE node displacements:

    xi = (zeta_f, zeta_c, dR_2..dR_N, dZ_2..dZ_N)                (2N basis amplitudes)

(zeta_f the float heave = dZ_1, zeta_c the cylinder heave = dZ_{N+1}; dR_1 = dR_{N+1} = 0),
plus the dynamic element tensions tau_1..tau_N (sum over tendons) and the chamber gauge
pressures p1, p2. So the hydrodynamic coefficients of the database act on xi directly,
with no Jacobian, and the compatibility conditions at the bag ends of the paper (the top
moves with the float, the bottom with the cylinder, neither radially) are built into xi.

The equations (amplitudes of Re(. e^{+i w t}), per unit incident amplitude)
---------------------------------------------------------------------------
Forces on each node, written from the element loads (`bag_node_loads`) and the tensions
(`tension_node_forces`); the float adds its weight, buoyancy and inertia to the vertical
balance of node 1, the cylinder to that of node N+1. Expanded to first order about the
statics and the statics subtracted (`linear_model`):

    [-w^2 (M + A(w)) + i w B(w) + K] xi - v p1 + G^T tau = X(w)       (2N node balances)
    G xi = 0                                                           (N, inextensibility)
    -v^T xi - c1 p1 - (g / i w)(p1 - p2) = 0                           (chamber V1)
    (g / i w)(p1 - p2) - c2 p2 = 0                                      (chamber V2)

with M = diag(M_float, M_cyl, 0...) (massless bag), K the tangent stiffness (pressure
loads, geometric stiffness of the tensioned chain, cone waterplane), G the rows
t_n . (E_{n+1} - E_n) of the linearised inextensibility, v = dV_bag/dxi,
c_i = V_i / (gamma p_bar) the isentropic compliances and g = 1/R the PTO's volume
conductance (`solve`). Y is complex symmetric when A and B are (they are symmetrised,
reciprocity), which is what makes the energy balance exact.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from bagwec.config.device import Case
from bagwec.statics.chain import Equilibrium, basis_mode_names

__all__ = [
    "LinearModel",
    "HydroCoefficients",
    "bag_node_loads",
    "tension_node_forces",
    "static_node_residual",
    "linear_model",
    "hydro_coefficients",
    "solve",
    "optimal_pto_conductance",
    "response_sensitivity",
    "clamp_float",
]


# --------------------------------------------------------------------------------------------
# Element-level loads (exact integrals on the straight-element chain)
# --------------------------------------------------------------------------------------------

def bag_node_loads(nodes_r, nodes_z, pressure: float, rho_g: float):
    """Node loads of the net pressure on the bag, and their exact derivatives.

    On element n (nodes a = (r0, z0) -> b = (r1, z1), points X(s) = (1 - s) a + s b) the
    net outward pressure is q(s) = P + rho g z(s) (air gauge pressure P inside, water
    -rho g z outside), the outward normal times meridian length N = (-(z1 - z0), r1 - r0),
    and the element load is shared between its end nodes by the hat functions:

        F_a = 2 pi N int_0^1 (1 - s) r(s) q(s) ds,   F_b = 2 pi N int_0^1 s r(s) q(s) ds.

    With r q = a0 + a1 s + a2 s^2, a0 = r0 q0, a1 = r0 dq + dr q0, a2 = dr dq
    (dr = r1 - r0, dq = rho g (z1 - z0), q0 = P + rho g z0):

        F_a = 2 pi N (a0/2 + a1/6 + a2/12),   F_b = 2 pi N (a0/2 + a1/3 + a2/4).

    The end discs close the bag: +pi R_1^2 q(Z_1) e_z on the float (node 1), and
    -pi R_{N+1}^2 q(Z_{N+1}) e_z on the cylinder (node N+1). The loads are the exact
    gradient P dV_bag/dX + rho g dS_bag/dX of the statics functional (virtual work of the
    pressure on the piecewise-linear surface), so their Jacobian is symmetric.

    Parameters
    ----------
    nodes_r, nodes_z : array_like, shape (N+1,)
        Node radii and elevations [m].
    pressure : float
        Air gauge pressure P [Pa].
    rho_g : float
        rho g of the water [Pa/m] (0 drops the hydrostatic load).

    Returns
    -------
    loads : ndarray, shape (2(N+1),)
        Node forces (F_R1..F_R(N+1), F_Z1..F_Z(N+1)) [N].
    jacobian : ndarray, shape (2(N+1), 2(N+1))
        d loads / d X, X = (R_1..R_{N+1}, Z_1..Z_{N+1}) [N/m].
    d_pressure : ndarray, shape (2(N+1),)
        d loads / d P = dV_bag / dX [m2].
    """
    r = np.asarray(nodes_r, dtype=float)
    z = np.asarray(nodes_z, dtype=float)
    n_nodes = r.size
    r0, r1, z0, z1 = r[:-1], r[1:], z[:-1], z[1:]
    dr, dz = r1 - r0, z1 - z0
    q0 = pressure + rho_g * z0
    dq = rho_g * dz
    a0, a1, a2 = r0 * q0, r0 * dq + dr * q0, dr * dq
    wa = a0 / 2 + a1 / 6 + a2 / 12
    wb = a0 / 2 + a1 / 3 + a2 / 4
    # derivatives of a0, a1, a2 w.r.t. u = (r0, z0, r1, z1): arrays (4, N)
    zero = np.zeros_like(r0)
    da0 = np.array([q0, r0 * rho_g, zero, zero])
    da1 = np.array([dq - q0, (dr - r0) * rho_g, q0, r0 * np.full_like(r0, rho_g)])
    da2 = np.array([-dq, -dr * rho_g, dq, dr * rho_g])
    dwa = da0 / 2 + da1 / 6 + da2 / 12
    dwb = da0 / 2 + da1 / 3 + da2 / 4
    normal = np.array([-dz, dr])  # (2, N)
    # d normal / d u: N_r = -(z1 - z0), N_z = r1 - r0
    dnormal = np.array([[0.0, 1.0, 0.0, -1.0], [-1.0, 0.0, 1.0, 0.0]])  # (2, 4)
    two_pi = 2.0 * math.pi
    loads = np.zeros(2 * n_nodes)
    jac = np.zeros((2 * n_nodes, 2 * n_nodes))
    dpress = np.zeros(2 * n_nodes)
    for k in range(n_nodes - 1):
        idx = np.array([k, n_nodes + k, k + 1, n_nodes + k + 1])  # (r0, z0, r1, z1)
        for node, w, dw, dwp in ((k, wa[k], dwa[:, k], r0[k] / 2 + dr[k] / 6),
                                 (k + 1, wb[k], dwb[:, k], r0[k] / 2 + dr[k] / 3)):
            rows = np.array([node, n_nodes + node])
            loads[rows] += two_pi * w * normal[:, k]
            jac[np.ix_(rows, idx)] += two_pi * (np.outer(normal[:, k], dw) + w * dnormal)
            dpress[rows] += two_pi * dwp * normal[:, k]
    # end discs: top (outward normal +z, on the float) and bottom (-z, on the cylinder)
    for node, sign in ((0, 1.0), (n_nodes - 1, -1.0)):
        q = pressure + rho_g * z[node]
        area = math.pi * r[node] ** 2
        iz = n_nodes + node
        loads[iz] += sign * area * q
        jac[iz, iz] += sign * area * rho_g
        jac[iz, node] += sign * 2.0 * math.pi * r[node] * q
        dpress[iz] += sign * area
    return loads, jac, dpress


def tension_node_forces(nodes_r, nodes_z, tensions):
    """Forces of the element tensions on the nodes, and their derivative.

    Element n with tension T_n (sum over tendons) and unit tangent t_n = (X_{n+1} - X_n) / h
    pulls node n by +T_n t_n and node n+1 by -T_n t_n. With dt/dD = (I - t t^T) / |D| =
    n n^T / h (n the element normal), the first-order change at fixed T_n is

        d(T_n t_n) = (T_n / h) n n^T (dX_{n+1} - dX_n)                (geometric stiffness)

    and the dynamic tension tau_n adds tau_n t_n: the column -G^T tau of `linear_model`.

    Returns
    -------
    forces : ndarray, shape (2(N+1),)
        [N], same ordering as `bag_node_loads`.
    jacobian : ndarray, shape (2(N+1), 2(N+1))
        d forces / d X at fixed tensions [N/m].
    tangents : ndarray, shape (N, 2)
        Unit tangents t_n.
    """
    r = np.asarray(nodes_r, dtype=float)
    z = np.asarray(nodes_z, dtype=float)
    tens = np.asarray(tensions, dtype=float)
    n_nodes = r.size
    forces = np.zeros(2 * n_nodes)
    jac = np.zeros((2 * n_nodes, 2 * n_nodes))
    tangents = np.zeros((n_nodes - 1, 2))
    for k in range(n_nodes - 1):
        d = np.array([r[k + 1] - r[k], z[k + 1] - z[k]])
        length = math.hypot(*d)
        t = d / length
        tangents[k] = t
        proj = tens[k] / length * (np.eye(2) - np.outer(t, t))
        a = np.array([k, n_nodes + k])
        b = np.array([k + 1, n_nodes + k + 1])
        forces[a] += tens[k] * t
        forces[b] -= tens[k] * t
        jac[np.ix_(a, b)] += proj
        jac[np.ix_(a, a)] -= proj
        jac[np.ix_(b, b)] -= proj
        jac[np.ix_(b, a)] += proj
    return forces, jac, tangents


def _basis_selection(n_elements: int) -> np.ndarray:
    """E, shape (2(N+1), 2N): node displacements dX = E xi for the basis amplitudes xi."""
    n_nodes = n_elements + 1
    sel = np.zeros((2 * n_nodes, 2 * n_elements))
    sel[n_nodes + 0, 0] = 1.0  # float heave moves node 1 vertically
    sel[n_nodes + n_elements, 1] = 1.0  # cylinder heave moves node N+1 vertically
    for k in range(1, n_elements):  # interior nodes 2..N (0-based k)
        sel[k, 1 + k] = 1.0
        sel[n_nodes + k, n_elements + k] = 1.0
    return sel


def _bag_loaded(eq: Equilibrium) -> bool:
    return eq.pressure is not None and eq.bag_volume > 0


def static_node_residual(eq: Equilibrium) -> np.ndarray:
    """Force balance of every basis coordinate at the mean equilibrium [N].

    Node balances (pressure loads + tensions) in the basis coordinates, with the float's
    -(M_f - rho V_f) g on the float heave and the cylinder's -(M_c - rho V_c) g on the
    cylinder heave (paper eqs 3, 4; the interior nodes are eq 1 of the straight-element
    chain). Zero to round-off at a statics equilibrium: the hand-written loads and the
    lead's closed-volume functional describe the same discrete model.

    Returns
    -------
    ndarray, shape (2N,)
        Residual in the order of `bagwec.statics.chain.basis_mode_names` [N].
    """
    device = eq.device
    fb, cyl, water = device.float_body, device.cylinder, device.water
    n = eq.n_elements
    if _bag_loaded(eq):
        loads, _, _ = bag_node_loads(eq.nodes_r, eq.nodes_z, eq.pressure, water.rho_g)
    else:
        loads = np.zeros(2 * (n + 1))
    tens, _, _ = tension_node_forces(eq.nodes_r, eq.nodes_z, eq.tensions)
    res = _basis_selection(n).T @ (loads + tens)
    v_float = fb.cone_volume(eq.draught) + fb.pipe_volume
    res[0] -= (fb.mass - water.rho * v_float) * water.g
    res[1] -= (cyl.mass - water.rho * cyl.volume) * water.g
    return res


# --------------------------------------------------------------------------------------------
# The linear model
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LinearModel:
    """Frequency-independent matrices of Y x = F for one mean equilibrium and air system.

    Attributes
    ----------
    equilibrium : Equilibrium
    case : Case
        The air system and PTO (tanks, tubes) used.
    mode_names : list of str
        The 2N basis coordinates xi, database order.
    mass : ndarray (2N, 2N)
        diag(M_float, M_cyl, 0, ...) [kg].
    stiffness : ndarray (2N, 2N)
        Tangent stiffness K [N/m] (symmetric).
    constraints : ndarray (n_c, 2N)
        Rows of the linearised constraints (inextensibility; for the deflated bag also
        dR_n = 0) [-].
    volume_gradient : ndarray (2N,)
        v = dV_bag / dxi [m2] (zero for the deflated bag).
    compliance_v1, compliance_v2 : float
        c_i = V_i / (gamma p_bar) [m3/Pa].
    pto_resistance : float
        R [Pa s/m3] (inf: PTO closed).
    rho_air : float
        Mean air density rho_atm (p_bar / p_atm)^(1/gamma) [kg/m3].
    waterplane_radius : float
        R_w = tan(alpha) d [m].
    has_air : bool
        False for the deflated bag (no chamber unknowns).
    float_fixed : bool
        True if the float heave is clamped (`clamp_float`): ``float_heave`` is not among
        the coordinates.
    """

    equilibrium: Equilibrium = field(repr=False)
    case: Case
    mode_names: list
    mass: np.ndarray = field(repr=False)
    stiffness: np.ndarray = field(repr=False)
    constraints: np.ndarray = field(repr=False)
    volume_gradient: np.ndarray = field(repr=False)
    compliance_v1: float
    compliance_v2: float
    pto_resistance: float
    rho_air: float
    waterplane_radius: float
    has_air: bool
    float_fixed: bool = False

    @property
    def n_elements(self) -> int:
        return self.equilibrium.n_elements

    @property
    def pto_conductance(self) -> float:
        """Volume conductance g = 1/R = C / rho_air [m3/(Pa s)]."""
        return 0.0 if math.isinf(self.pto_resistance) else 1.0 / self.pto_resistance

    @property
    def total_mass(self) -> float:
        return float(np.trace(self.mass))

    @property
    def waterplane_area(self) -> float:
        return math.pi * self.waterplane_radius**2


def linear_model(eq: Equilibrium, case: Case | None = None) -> LinearModel:
    """Linearise the node force balances about a mean equilibrium.

    Node forces F(X, P, T) = loads(X, P) + tension forces(X, T) (`bag_node_loads`,
    `tension_node_forces`), the float and the cylinder on the vertical of nodes 1 and N+1.
    With X = X0 + E xi, P = P0 + p1, T = T0 + tau and the statics subtracted:

        dF = (J_loads + J_tension) E xi + (dV/dX) p1 - G_X^T tau,

    and on the float -(M_f - rho V_f(d)) g changes by -rho g pi R_w^2 zeta_f (the cone's
    waterplane; the submerged pipe adds nothing), the cylinder's net weight is constant.
    So K = -E^T (J_loads + J_tension) E + rho g pi R_w^2 e_f e_f^T, v = E^T dV/dX and
    G = G_X E with G_X rows t_n . (dX_{n+1} - dX_n).

    Air chambers, linearised isentropic (p_bar = p_atm + P0 absolute, rho_air the mean
    density): p1 = (gamma p_bar / V1)(-dV_bag + dm1 / rho_air),
    p2 = (gamma p_bar / V2) dm2 / rho_air, with the PTO i w m2 = -i w m1 = C (p1 - p2),
    C = rho_air / R; hence the compliances c_i = V_i / (gamma p_bar).

    Deflated bag (zero volume, no air): no pressure loads on the collapsed fabric, no
    chambers; the straight vertical tendons under the cylinder's net weight keep all node
    heaves equal, and the collapsed fabric (zero volume, nothing to breathe) holds the nodes
    at the pipe radius, dR_n = 0, so the device heaves as one rigid body.

    Parameters
    ----------
    eq : Equilibrium
        Mean equilibrium (`statics.trajectory.solve_case`).
    case : Case, optional
        Air system and PTO; default ``eq.case`` (same mean bag volume expected).

    Returns
    -------
    LinearModel
    """
    case = eq.case if case is None else case
    if case is None:
        raise ValueError("case = None: the equilibrium carries no case; pass one")
    if abs(case.bag_volume - eq.bag_volume) > 1e-9 + 1e-6 * eq.bag_volume:
        raise ValueError(f"case.bag_volume = {case.bag_volume!r} m3: must equal the "
                         f"equilibrium's bag volume {eq.bag_volume!r} m3")
    device = eq.device
    water, fb = device.water, device.float_body
    n = eq.n_elements
    names = basis_mode_names(n)
    sel = _basis_selection(n)
    loaded = _bag_loaded(eq)
    if loaded:
        _, j_loads, dv_dx = bag_node_loads(eq.nodes_r, eq.nodes_z, eq.pressure, water.rho_g)
    else:
        j_loads, dv_dx = np.zeros((2 * (n + 1),) * 2), np.zeros(2 * (n + 1))
    _, j_tens, tangents = tension_node_forces(eq.nodes_r, eq.nodes_z, eq.tensions)
    r_w = fb.tan_alpha * eq.draught
    stiffness = -sel.T @ (j_loads + j_tens) @ sel
    stiffness[0, 0] += water.rho_g * math.pi * r_w**2
    stiffness = 0.5 * (stiffness + stiffness.T)  # symmetric to round-off already
    g_x = np.zeros((n, 2 * (n + 1)))
    for k in range(n):
        g_x[k, [k, n + 1 + k]] = -tangents[k]
        g_x[k, [k + 1, n + 1 + k + 1]] = tangents[k]
    constraints = g_x @ sel
    if not loaded:
        radial = np.zeros((n - 1, 2 * n))
        radial[np.arange(n - 1), 2 + np.arange(n - 1)] = 1.0
        constraints = np.vstack([constraints, radial])
    mass = np.zeros((2 * n, 2 * n))
    mass[0, 0] = fb.mass
    mass[1, 1] = device.cylinder.mass
    if loaded:
        p_bar = water.p_atm + eq.pressure
        gamma = water.gamma_air
        c1 = case.v1_mean(device) / (gamma * p_bar)
        c2 = case.v2_mean(device) / (gamma * p_bar)
        rho_air = water.rho_air_atm * (p_bar / water.p_atm) ** (1.0 / gamma)
        resistance = case.pto_resistance(device)
    else:
        c1 = c2 = 0.0
        rho_air = water.rho_air_atm
        resistance = math.inf
    return LinearModel(equilibrium=eq, case=case, mode_names=names, mass=mass,
                       stiffness=stiffness, constraints=constraints,
                       volume_gradient=sel.T @ dv_dx, compliance_v1=c1, compliance_v2=c2,
                       pto_resistance=resistance, rho_air=rho_air, waterplane_radius=r_w,
                       has_air=loaded)


def clamp_float(model: LinearModel) -> LinearModel:
    """The linear model with the float held fixed: float heave removed (paper figure 8).

    zeta_f = 0 is imposed by deleting the float-heave row and column of M, K (its
    waterplane stiffness goes with it), of the constraint columns G and of v, so with
    xi' = (zeta_c, dR_2..dR_N, dZ_2..dZ_N) the system is

        [-w^2 (M' + A'(w)) + i w B'(w) + K'] xi' - v' p1 + G'^T tau = F'
        G' xi' = 0,   chamber rows as in `linear_model`,

    the primes marking the deletion; the support's reaction is the deleted row (not an
    unknown). The bag node 1 is then fixed too (it hangs from the pipe). The hydrodynamic
    coefficients must be those of the database's remaining modes (`hydro_coefficients` with
    ``model.mode_names``): the float is still there as a fixed body in the BEM.
    """
    if model.float_fixed:
        return model
    if model.mode_names[0] != "float_heave":
        raise ValueError(f"mode_names[0] = {model.mode_names[0]!r}: must be 'float_heave'")
    keep = np.arange(1, len(model.mode_names))
    sub = np.ix_(keep, keep)
    constraints = model.constraints[:, keep]
    return dataclasses.replace(
        model, mode_names=list(model.mode_names[1:]), mass=model.mass[sub],
        stiffness=model.stiffness[sub], constraints=constraints,
        volume_gradient=model.volume_gradient[keep], float_fixed=True)


# --------------------------------------------------------------------------------------------
# Hydrodynamic coefficients from a database
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class HydroCoefficients:
    """A(w), B(w), X(w) of the basis modes (paper convention), symmetrised, on a grid.

    Attributes
    ----------
    omega : ndarray (n_db,)  [rad/s]
    added_mass, damping : ndarray (n_db, 2N, 2N)  [kg], [kg/s]; (A + A^T)/2, (B + B^T)/2
    excitation : ndarray (n_db, 2N)  [N/m], e^{+i w t}, wave direction 0
    mode_names : list of str
    """

    omega: np.ndarray = field(repr=False)
    added_mass: np.ndarray = field(repr=False)
    damping: np.ndarray = field(repr=False)
    excitation: np.ndarray = field(repr=False)
    mode_names: list

    def at(self, omegas) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A, B, X at ``omegas`` by cubic splines in omega (exact at the database points).

        Raises
        ------
        ValueError
            If an omega lies outside the database frequencies (no extrapolation).
        """
        from scipy.interpolate import CubicSpline

        w = np.atleast_1d(np.asarray(omegas, dtype=float))
        lo, hi = self.omega[0], self.omega[-1]
        if not np.all(np.isfinite(w)) or w.min() < lo * (1 - 1e-12) or w.max() > hi * (
                1 + 1e-12):
            raise ValueError(f"omega range {w.min():.4g}..{w.max():.4g} rad/s: must be within "
                             f"the database frequencies {lo:.4g}..{hi:.4g} rad/s (periods "
                             f"{2 * math.pi / hi:.4g}..{2 * math.pi / lo:.4g} s)")
        if np.array_equal(w, self.omega):
            return self.added_mass, self.damping, self.excitation
        w = np.clip(w, lo, hi)
        a = CubicSpline(self.omega, self.added_mass, axis=0)(w)
        b = CubicSpline(self.omega, self.damping, axis=0)(w)
        x = CubicSpline(self.omega, self.excitation, axis=0)(w)
        return a, b, x


def hydro_coefficients(ds, mode_names=None, equilibrium: Equilibrium | None = None
                       ) -> HydroCoefficients:
    """Extract the basis-mode coefficients of a database in the paper's convention.

    Parameters
    ----------
    ds : xarray.Dataset
        From `bagwec.hydro.bem.load_database` (attribute time_convention must be the paper's).
    mode_names : list of str, optional
        Order of the model's coordinates; default the database order.
    equilibrium : Equilibrium, optional
        If given, the database's bag nodes must be this equilibrium's (to 1e-7 m): a
        database of another mean shape is refused.
    """
    convention = ds.attrs.get("time_convention", "")
    if "+i" not in convention:
        raise ValueError(f"database time_convention = {convention!r}: must be the paper's "
                         "exp(+i omega t) (use bagwec.hydro.load_database)")
    names = [str(x) for x in ds["radiating_dof"].values] if mode_names is None else list(
        mode_names)
    missing = [m for m in names if m not in [str(x) for x in ds["radiating_dof"].values]]
    if missing:
        raise ValueError(f"database lacks basis modes {missing[:4]}...: it has "
                         f"{ds.sizes['radiating_dof']} dofs, the model needs {len(names)}")
    if equilibrium is not None and "bag_node_r" in ds:
        dr = np.max(np.abs(ds["bag_node_r"].values - equilibrium.nodes_r))
        dz = np.max(np.abs(ds["bag_node_z"].values - equilibrium.nodes_z))
        if max(dr, dz) > 1e-7:
            raise ValueError(f"database bag nodes differ from the equilibrium by "
                             f"{max(dr, dz):.3g} m (> 1e-7 m): recompute the database")
    sel = dict(radiating_dof=names, influenced_dof=names)
    a = ds["added_mass"].sel(**sel).transpose("omega", "influenced_dof", "radiating_dof").values
    b = ds["radiation_damping"].sel(**sel).transpose("omega", "influenced_dof",
                                                     "radiating_dof").values
    fex = ds["excitation_force"].sel(influenced_dof=names)
    if "wave_direction" in fex.dims:
        fex = fex.isel(wave_direction=0)
    x = fex.transpose("omega", "influenced_dof").values.astype(complex)
    a = 0.5 * (a + np.swapaxes(a, 1, 2))
    b = 0.5 * (b + np.swapaxes(b, 1, 2))
    return HydroCoefficients(omega=ds["omega"].values.astype(float), added_mass=a, damping=b,
                             excitation=x, mode_names=names)


# --------------------------------------------------------------------------------------------
# Solving Y x = F
# --------------------------------------------------------------------------------------------

def _assemble(model: LinearModel, omegas, a, b, x, conductance):
    """Y (n_w, n, n) and F (n_w, n) with unknowns (xi, tau, p1/s, p2/s), s = rho g [Pa/m]."""
    w = np.asarray(omegas, dtype=float)
    nw = w.size
    n_xi = model.mass.shape[0]
    g_c = model.constraints
    n_c = g_c.shape[0]
    n_air = 2 if model.has_air else 0
    size = n_xi + n_c + n_air
    y = np.zeros((nw, size, size), dtype=complex)
    w2 = (w**2)[:, None, None]
    y[:, :n_xi, :n_xi] = -w2 * (model.mass + a) + 1j * w[:, None, None] * b + model.stiffness
    y[:, :n_xi, n_xi:n_xi + n_c] = g_c.T
    y[:, n_xi:n_xi + n_c, :n_xi] = g_c
    f = np.zeros((nw, size), dtype=complex)
    f[:, :n_xi] = x
    if n_air:
        s = model.equilibrium.device.water.rho_g  # pressure unknowns in metres of water
        i1, i2 = n_xi + n_c, n_xi + n_c + 1
        v = model.volume_gradient * s
        y[:, :n_xi, i1] = -v
        y[:, i1, :n_xi] = -v
        gw = np.broadcast_to(np.asarray(conductance, dtype=float), w.shape) / (1j * w) * s**2
        y[:, i1, i1] = -model.compliance_v1 * s**2 - gw
        y[:, i1, i2] = gw
        y[:, i2, i1] = gw
        y[:, i2, i2] = -model.compliance_v2 * s**2 - gw
    return y, f


def solve(model: LinearModel, coeffs: HydroCoefficients, omegas, conductance=None, *,
          force=None) -> dict:
    """The linear model's response: solve the linear system Y x = F at given frequencies.

    Per unit incident wave amplitude, as a dict of arrays (the Dataset of RAOs, power and
    capture width over omega is `bagwec.frequency.response.response_dataset`; the response
    of the linearised nonlinear model is `bagwec.timedomain.linearise.linearised_response`).
    Unknowns x = (xi, tau, p1, p2); with Z(w) = -w^2 (M + A) + i w B + K:

        | Z     G^T  -v              0            | |xi |   |X|
        | G     0     0              0            | |tau| = |0|
        | -v^T  0    -c1 - g/(i w)   g/(i w)      | |p1 |   |0|
        | 0     0     g/(i w)       -c2 - g/(i w) | |p2 |   |0|

    (pressure rows and columns scaled by rho g for conditioning). The chamber rows are the
    isentropic laws c1 p1 = -v^T xi + dm1/rho_air, c2 p2 = dm2/rho_air with
    i w dm2 = -i w dm1 = C (p1 - p2), g = C/rho_air, times -1 so that Y is symmetric.

    Parameters
    ----------
    model : LinearModel
    coeffs : HydroCoefficients
        Same mode order as the model.
    omegas : array_like (n_w,)
        [rad/s], within the database frequencies.
    conductance : float or array_like (n_w,), optional
        PTO volume conductance g = 1/R [m3/(Pa s)]; default the model's.
    force : array_like (n_xi,) or (n_w, n_xi), optional
        A generalized force on the coordinates [N] that replaces the wave excitation X(w)
        on the right-hand side (no waves: e.g. a unit force on the cylinder heave, the
        forced test of paper figure 8); the outputs are then per unit of that force
        (``xi`` in m/N, the pressures in Pa/N, ...).

    Returns
    -------
    dict of ndarray
        ``xi`` (n_w, 2N) [m/m]; ``tension`` (n_w, N) dynamic tensions tau [N/m];
        ``p1``, ``p2`` (n_w,) [Pa/m]; ``mass_flow`` C (p1 - p2) [kg/s/m] from V1 to V2;
        ``power`` C / (2 rho_air) |p1 - p2|^2 [W/m2]; ``conductance`` [m3/(Pa s)];
        ``excitation_power`` 1/2 Re(X^T conj(i w xi)) and ``radiated_power``
        1/2 (i w xi)^H B (i w xi) [W/m2].
    """
    if list(coeffs.mode_names) != list(model.mode_names):
        raise ValueError("coeffs.mode_names: must be the model's basis modes, in order")
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    g = model.pto_conductance if conductance is None else conductance
    g = np.broadcast_to(np.asarray(g, dtype=float), w.shape)
    if np.any(g < 0) or not np.all(np.isfinite(g)):
        raise ValueError(f"conductance = {conductance!r}: must be finite and >= 0 [m3/(Pa s)]")
    a, b, x = coeffs.at(w)
    if force is not None:
        x = np.broadcast_to(np.asarray(force, dtype=complex), x.shape).copy()
        if not np.all(np.isfinite(x)):
            raise ValueError("force: must be finite [N]")
    y, f = _assemble(model, w, a, b, x, g)
    sol = np.linalg.solve(y, f[..., None])[..., 0]
    n_xi, n_c = model.mass.shape[0], model.constraints.shape[0]
    n = model.n_elements
    xi = sol[:, :n_xi]
    if model.has_air:
        s = model.equilibrium.device.water.rho_g
        p1, p2 = sol[:, n_xi + n_c] * s, sol[:, n_xi + n_c + 1] * s
    else:
        p1 = p2 = np.zeros(w.size, dtype=complex)
    velocity = 1j * w[:, None] * xi
    excitation_power = 0.5 * np.real(np.einsum("wi,wi->w", x, velocity.conj()))
    radiated_power = 0.5 * np.real(np.einsum("wi,wij,wj->w", velocity.conj(), b, velocity))
    dp = p1 - p2
    return {
        "omega": w,
        "xi": xi,
        "tension": sol[:, n_xi:n_xi + n],
        "p1": p1,
        "p2": p2,
        "mass_flow": model.rho_air * g * dp,
        "power": 0.5 * g * np.abs(dp) ** 2,
        "conductance": np.array(g, dtype=float),
        "excitation_power": excitation_power,
        "radiated_power": radiated_power,
    }


def optimal_pto_conductance(model: LinearModel, coeffs: HydroCoefficients, omegas
                            ) -> np.ndarray:
    """PTO conductance that maximises the absorbed power at every frequency [m3/(Pa s)].

    The PTO is a conductance g between the two chambers of an otherwise linear system, so
    (Thevenin) p1 - p2 = D0 / (1 + g Z) with D0 the pressure difference with the PTO closed
    and Z the impedance seen by the PTO, and the power g |D0|^2 / (2 |1 + g Z|^2) is largest
    at g = 1 / |Z|. Z follows from a second solve at a trial conductance g_t:
    Z = (D0 / D_t - 1) / g_t.
    """
    if not model.has_air:
        raise ValueError("optimal_pto_conductance: the deflated bag has no PTO")
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    closed = solve(model, coeffs, w, conductance=0.0)
    d0 = closed["p1"] - closed["p2"]
    g_t = model.pto_conductance or 1.0 / model.equilibrium.device.pto.tube_resistance
    trial = solve(model, coeffs, w, conductance=g_t)
    dt = trial["p1"] - trial["p2"]
    if np.any(np.abs(dt) == 0) or np.any(np.abs(d0) == 0):
        raise ValueError("optimal_pto_conductance: the PTO sees no pressure difference")
    z = (d0 / dt - 1.0) / g_t
    return 1.0 / np.abs(z)


def response_sensitivity(model: LinearModel, coeffs: HydroCoefficients, omegas,
                         conductances=None, *, power_weight: float = 2.0 / 3.0):
    """First-order change of every output when the radiation kernel K(iw) changes.

    With Y x = F (`solve`) and K(iw) = B(w) + i w (A(w) - A_inf), the xi block of Y is
    -w^2 (M + A_inf) + i w K(iw) + K_s, so a change dK changes Y by i w dK there and, Y being
    complex symmetric, the solution by dx = -Y^-1 dY x. An output y_o = c_o^T x then moves by

        dy_o(w) = -i w lambda_o^T dK(iw) xi,     lambda_o = (Y^-1 c_o) restricted to xi,

    (the adjoint lambda_o of the output, xi the basis-mode response). Each row returned is
    that pair scaled by the output's own peak over ``omegas``: left = -i w lambda_o / peak_o,
    right = xi, so left^T dK right is the change relative to the peak. Outputs: ``z_top``,
    ``z_bottom`` (xi_0, xi_1), ``p1``, ``p2``, every element tension, and the power through
    dp = p1 - p2 (dP = g Re(conj(dp) d dp), bounded by g |dp| |d dp|, scaled by
    ``power_weight`` / peak_P: with the default 2/3 one tolerance means 0.2 % of the peak for
    the outputs and 0.3 % for power). Outputs whose peak is 0 (p2 with the PTO shut) are left
    out.

    Parameters
    ----------
    model, coeffs : LinearModel, HydroCoefficients
    omegas : array_like (n_w,)
        [rad/s], within the database frequencies.
    conductances : sequence, optional
        PTO conductances [m3/(Pa s)], each a float or an array (n_w,) (e.g.
        `optimal_pto_conductance`); default the model's, the optimal one and 0 (shut,
        latched), which span what `bagwec rao`, `simulate` and `control` use.
    power_weight : float
        Scale of the power rows relative to the others [-].

    Returns
    -------
    omega : ndarray (n_w,)
    left, right : ndarray (n_w, n_rows, 2N) complex
    labels : list of str
        ``output@setting`` per row.
    """
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    if conductances is None:
        conductances = ([model.pto_conductance, optimal_pto_conductance(model, coeffs, w), 0.0]
                        if model.has_air else [0.0])
    a, b, x = coeffs.at(w)
    n_xi, n_c = model.mass.shape[0], model.constraints.shape[0]
    lefts, rights, labels = [], [], []
    for k, g in enumerate(conductances):
        g = np.broadcast_to(np.asarray(g, dtype=float), w.shape)
        y, f = _assemble(model, w, a, b, x, g)
        sol = np.linalg.solve(y, f[..., None])[..., 0]
        xi = sol[:, :n_xi]
        size = y.shape[1]
        selectors = [("z_top", {0: 1.0}), ("z_bottom", {1: 1.0})]
        if model.has_air:
            i1, i2 = n_xi + n_c, n_xi + n_c + 1
            selectors += [("p1", {i1: 1.0}), ("p2", {i2: 1.0})]
        selectors += [(f"tension_{n + 1:02d}", {n_xi + n: 1.0})
                      for n in range(model.n_elements)]
        if model.has_air:
            selectors.append(("power", {i1: 1.0, i2: -1.0}))
        for name, sel in selectors:
            c = np.zeros((w.size, size), dtype=complex)
            for i, v in sel.items():
                c[:, i] = v
            value = np.einsum("wi,wi->w", c, sol)
            if name == "power":
                p = 0.5 * g * np.abs(value) ** 2
                peak = float(np.max(p))
                scale = power_weight * g * np.abs(value) / peak if peak > 0 else None
            else:
                peak = float(np.max(np.abs(value)))
                scale = np.full(w.size, 1.0 / peak) if peak > 0 else None
            if scale is None:
                continue
            lam = np.linalg.solve(y, c[..., None])[..., 0][:, :n_xi]
            lefts.append(-1j * w[:, None] * lam * scale[:, None])
            rights.append(xi)
            labels.append(f"{name}@{k}")
    return w, np.stack(lefts, axis=1), np.stack(rights, axis=1), labels
