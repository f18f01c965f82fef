"""Nonlinear time-domain model of the device in CasADi (float, tendon bag, cylinder, air, PTO).

Generalized coordinates and constraint
--------------------------------------
The coordinates are those of `bagwec.statics.chain`, q = (d, theta_1..theta_N): d the draught of
the cone apex [m], theta_n the angle of tendon element n above the horizontal [rad]. The
node positions follow from the chain recursion (statics eq (a)); the bottom node must stay on
the cylinder's ring, a holonomic constraint

    R_{N+1}(q) = R_bot,            G(q) = dR_{N+1}/dq.                                  (1)

It is kept with a Lagrange multiplier lambda (the horizontal reaction H of the statics) and
Baumgarte stabilisation of the acceleration-level constraint,

    G qdd + qd^T (d2R_{N+1}/dq2) qd = -2 w_c G qd - w_c^2 (R_{N+1} - R_bot),           (2)

so a constraint error decays like e^{-w_c t} and, linearised, is neither excited by the
waves nor seen in the response (the transfer functions of the physical outputs are exact).

Equations of motion (Lagrange with a multiplier)
-------------------------------------------------
Kinetic energy: the float M_f (heave -d), the cylinder M_c (heave Z_{N+1}(q), exact
kinematics), the massless bag, and the hydrodynamic inertia A_inf on the BEM basis modes
b = T0 (q - q0) (T0 = `Equilibrium.basis_jacobian()` at the mean equilibrium, constant, so
the hydrodynamics stay linear in the basis amplitudes as in the frequency-domain model):

    M(q) = M_f e_d e_d^T + M_c J J^T + T0^T A_inf T0,   J = dZ_{N+1}/dq.              (3)

The potential is the chain potential U(q) of the statics (float buoyancy from the
instantaneous cone draught, pipe, exact hydrostatics on the closed bag, cylinder net
weight); the air does the work p1 dV_bag. With the radiation memory (Cummins) replaced by
the fitted state space x_r' = A_r x_r + B_r T0 qd, the equations are

    M qdd - lambda G^T = -dU/dq + p1 dV_bag/dq - M_c J (qd^T d2Z_{N+1}/dq2 qd)
                          + T0^T (X(t) - C_r x_r) - zeta C_f qd,                        (4)

with X(t) the wave excitation on the basis modes and zeta C_f qd a fabric damping.

Fabric damping (why, and why it leaves the wave-frequency physics alone): the massless bag
carries only the small added mass of its nodes, so the chain has shape modes at 50-100 Hz
that no wave excites linearly (the BEM range ends at 14 rad/s) and that have no radiation
damping there (a deep bag makes no waves at 500 rad/s). Undamped, the nonlinear coupling
pumps them at large amplitude: in a 0.1 m regular wave (case M, T = 1.38 s) the undamped
model stops at 8 s on a spurious tendon-slack spike, the damped one runs on (it does not
change the CVODES step count of ordinary runs). A real fabric dissipates; the model gives the
modes of the linearised undamped system above w_cut (build option, default 60 rad/s) the
modal damping ratio zeta (parameter ``fabric_damping``), C_f = M Phi_f diag(2 w_i)
Phi_f^T M with the M-normalised fast modes Phi_f (constraint G dq = 0 built in). By
M-orthogonality C_f phi = 0 for every slow mode, so the heave and breathing modes are
untouched; the forced response at w picks up a relative damping force of order
2 zeta w / w_i < 0.5 % in the fast-mode components only. zeta = 0 recovers the undamped
model (the linearisation check runs both). Neither zeta nor w_cut is a measured fabric
property: what they decide (largest valid amplitude, power at amplitude, the share of the
energy they dissipate, also in every run report) is measured by
``scripts/fabric_damping_sweep.py`` (README, Nonlinear time-domain model). At rest with
p1 = P and lambda = H the right-hand side is exactly the stationarity of the static
Lagrangian (statics eq (d)), so the static equilibrium is a fixed point to round-off.

The linear system (4), (2) is solved in closed form: M0 = M_f e_d e_d^T + T0^T A_inf T0 is
constant and SPD, so its numeric Cholesky factor enters the expressions as constants
(backward-stable triangular solves, no symbolic factorisation of an ill-conditioned matrix:
cond(M) reaches 1e7-1e9), the cylinder's rank-one term by Sherman-Morrison (denominator
>= 1) and the multiplier by the Schur complement G M^-1 G^T > 0.

Air chambers and PTO
--------------------
Chamber 1 (bag + pipe and hose + n1 tanks, V1 = V_bag(q) + v1_extra) and chamber 2 (V2) hold
the air masses m1 and m_tot - m1 (the total is a constant, so no numerical leak of air can
accumulate along the zero eigenvalue). The state is the air volume a1 that has left chamber
2 for chamber 1, at the mean density rho_0: m1 = rho_0 (V1_0 + a1), m2 = rho_0 (V2 - a1).
Isentropic law in each chamber:

    p_i = (p_atm + P) (rho_i / rho_0)^gamma - p_atm,
    p1 = (p_atm + P) ((V1_0 + a1) / V1)^gamma - p_atm,
    p2 = (p_atm + P) ((V2 - a1) / V2)^gamma - p_atm.

PTO volume flow Q from V1 to V2 (mass flow rho_0 Q, C = rho_0 / R for the capillary PTO):

    R Q + K Q |Q| = p1 - p2   ->   Q = 2 g (p1 - p2) / (1 + sqrt(1 + 4 K g^2 |p1 - p2|)),

g = 1/R the volume conductance (K = 0: linear law Q = g (p1 - p2)), a1' = -Q. The PTO power
is (p1 - p2) Q. rho_0 = rho_atm ((p_atm + P)/p_atm)^(1/gamma) is the mean density (as in
`bagwec.frequency.linear`); it cancels from the motion (only the reported mass flow uses it).

Dynamic tension
---------------
The tension in element n (sum over tendons) is the multiplier of its inextensibility, the
dynamic version of the statics' T_n = -dL/dh_n: the element length h_n is varied at fixed
angles, which moves the nodes below by (cos theta_n, sin theta_n) dh_n:

    T_n = -d(U - p1 V_bag - lambda R_{N+1})/dh_n - M_c a_c sin theta_n + w_n^T F_b,      (5)

a_c the cylinder's acceleration, F_b = X - C_r x_r - A_inf T0 qdd (- bag damping) the
hydrodynamic force on the basis modes and w_n = d b/dh_n at the mean. The model reports the
top element, T_1 (the tendon force on the float); its excitation part w_1^T X is the extra
last component of the excitation vector (see `BagModel.excitation_vector`).

Scaled states (CasADi's CVODES has one scalar absolute tolerance)
-------------------------------------------------------------------
x = (dd, h dtheta_1..h dtheta_N, dd', h dtheta_1'..h dtheta_N', a1 [L], x_r scaled): every
position in metres, velocities in m/s, the air volume in litres, the radiation states
scaled to the size of the displacement that drives them
(`bagwec.timedomain.hydrodynamics.radiation_matrices`).

Related modules: `bagwec.timedomain.hydrodynamics` (A_inf and memory model on the basis
modes), `bagwec.timedomain.linearise` (exact linearisation, frequency response: the check
against `bagwec.frequency.linear`), `bagwec.timedomain.codegen` (cached C build),
`bagwec.timedomain.integrate` (CVODES runs, limits, datasets), `bagwec.workflow.simulate`
(scenario-level runs, the CLI's library call).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bagwec.config.device import Case, Device
from bagwec.statics.chain import Equilibrium, basis_mode_names, chain_equations
from bagwec.timedomain.excitation import ExcitationTable
from bagwec.timedomain.hydrodynamics import Hydrodynamics, radiation_matrices
from bagwec.timedomain.radiation import StateSpace

__all__ = ["Hydrodynamics", "StateSpace", "BagModel", "build_model", "PARAMETER_NAMES",
           "OUTPUT_NAMES", "OUTPUT_UNITS", "LIMIT_NAMES"]

#: Scalar parameters of the model, in order (the excitation vectors follow them).
PARAMETER_NAMES = ("pto_conductance", "pto_quadratic", "v1_extra", "v2", "wave_amplitude",
                   "wave_omega", "wave_phase", "ramp_duration", "t_offset", "fabric_damping",
                   "constraint_rate")
PARAMETER_UNITS = ("m3/(s Pa)", "Pa s2/m6", "m3", "m3", "m", "rad/s", "rad", "s", "s", "1",
                   "rad/s")
#: Outputs of `BagModel.outputs`, with their units (`OUTPUT_UNITS`).
OUTPUT_NAMES = ("z_float", "z_cylinder", "z_top", "z_bottom", "bag_volume", "p1", "p2",
                "mass_flow", "pto_power", "tension", "draught", "excitation_power",
                "radiation_power", "damping_power", "constraint_error", "chord_ratio",
                "min_node_radius", "air_volume_transfer")
OUTPUT_UNITS = ("m", "m", "m", "m", "m3", "Pa", "Pa", "kg/s", "W", "N", "m", "W", "W", "W", "m",
                "1", "m", "m3")
#: Validity limits, each a function >= 0 while the state is valid (`BagModel.limits`).
LIMIT_NAMES = ("float_leaves_water", "float_submerged", "bag_volume_zero", "tendon_crosses_axis",
               "tendon_stretched", "tendon_slack")
_LITRE = 1e-3


@dataclass(eq=False)
class BagModel:
    """The built model: CasADi functions, sizes, scalings and default parameters.

    Attributes
    ----------
    device, case, equilibrium, hydro
        What it was built from.
    n_q : int
        Generalized coordinates (N+1).
    n_r : int
        Radiation states.
    n_x : int
        States: 2 n_q + 1 + n_r.
    n_exc : int
        Excitation components: n_q generalized forces and w_1^T X for the top tension.
    ode : casadi.Function
        (t, x, u, p) -> dx/dt, the right-hand side; u = 6 n_exc + 1: the coefficients
        c_0..c_5 (each n_exc) of the excitation polynomial in the local time tau = t - u[-1]
        (`bagwec.timedomain.integrate.irregular_input`).
    outputs : casadi.Function
        (t, x, u, p) -> the `OUTPUT_NAMES` values.
    limits : casadi.Function
        (t, x, u, p) -> the `LIMIT_NAMES` functions (>= 0 valid).
    mechanics : casadi.Function
        (t, x, u, p) -> generalized force without hydrodynamics, multiplier, accelerations,
        p1, p2, PTO flow, top tension (for checks and the linearisation).
    parts : casadi.Function
        (x, qdd, lam, fb1, p) -> the same force, flow, p1, p2, top tension with free
        accelerations, multiplier and hydrodynamic part fb1 = w_1^T F_b, and G = dR/dq
        (`bagwec.timedomain.linearise`).
    dae : dict
        The SX expressions (t, x, u, p, ode) for `casadi.integrator`.
    state_scale : ndarray
        Physical deviation = state_scale * x (per coordinate, for q and qd) [m -> rad].
    """

    device: Device
    case: Case
    equilibrium: Equilibrium
    hydro: Hydrodynamics
    n_q: int
    n_r: int
    n_x: int
    n_exc: int
    n_u: int
    ode: object
    outputs: object
    limits: object
    mechanics: object
    parts: object
    dae: dict = field(repr=False)
    basis_jacobian: np.ndarray = field(repr=False)
    tension_basis: np.ndarray = field(repr=False)
    defaults: dict = field(default_factory=dict)
    fabric_damping_matrix: np.ndarray = field(default=None, repr=False)
    mode_omegas: np.ndarray = field(default=None, repr=False)
    pto_law: str = "linear"
    air_density: float = 0.0
    stretch_tolerance: float = 1e-3
    excitation: ExcitationTable | None = field(default=None, repr=False)

    @property
    def n_p(self) -> int:
        return len(PARAMETER_NAMES) + 2 * self.n_exc

    def excitation_vector(self, x_basis) -> np.ndarray:
        """Map basis-mode excitation (..., 2N) to the model's n_exc components [N]."""
        x_basis = np.asarray(x_basis)
        return np.concatenate([x_basis @ self.basis_jacobian,
                               (x_basis @ self.tension_basis)[..., None]], axis=-1)

    def parameters(self, *, excitation=None, **values) -> np.ndarray:
        """Parameter vector: `PARAMETER_NAMES` (defaults overridden by ``values``), then the
        real and imaginary parts of the regular-wave excitation per unit amplitude
        (``excitation``: complex, shape (n_exc,), see `excitation_vector`) [N/m]."""
        unknown = set(values) - set(PARAMETER_NAMES)
        if unknown:
            raise ValueError(f"parameters: unknown {sorted(unknown)}; allowed {PARAMETER_NAMES}")
        merged = dict(self.defaults, **values)
        for name in PARAMETER_NAMES:
            v = float(merged[name])
            if not math.isfinite(v):
                raise ValueError(f"parameter {name} = {v!r}: must be finite")
            merged[name] = v
        for name in ("pto_conductance", "pto_quadratic", "fabric_damping", "ramp_duration",
                     "wave_amplitude"):
            if merged[name] < 0:
                raise ValueError(f"parameter {name} = {merged[name]!r}: must be >= 0")
        for name in ("v1_extra", "v2", "constraint_rate"):
            if merged[name] <= 0:
                raise ValueError(f"parameter {name} = {merged[name]!r}: must be > 0")
        exc = np.zeros(self.n_exc, complex) if excitation is None else np.asarray(excitation)
        if exc.shape != (self.n_exc,):
            raise ValueError(f"excitation shape {exc.shape}: must be ({self.n_exc},)")
        return np.concatenate([[merged[n] for n in PARAMETER_NAMES], exc.real, exc.imag])

    def zero_input(self) -> np.ndarray:
        """Input vector with no excitation."""
        return np.zeros(self.n_u)

    def initial_state(self) -> np.ndarray:
        """The mean equilibrium (all deviations zero)."""
        return np.zeros(self.n_x)


# --------------------------------------------------------------------------------------------
# Building the symbolic model
# --------------------------------------------------------------------------------------------

def _chol_solve(ca, chol, rhs):
    """Solve L L^T y = rhs for constant lower-triangular L (numeric) and SX rhs."""
    n = chol.shape[0]
    v = [rhs[i] for i in range(n)]
    w = [None] * n
    for i in range(n):
        acc = v[i]
        for j in range(i):
            if chol[i, j] != 0.0:
                acc = acc - chol[i, j] * w[j]
        w[i] = acc / chol[i, i]
    y = [None] * n
    for i in reversed(range(n)):
        acc = w[i]
        for j in range(i + 1, n):
            if chol[j, i] != 0.0:
                acc = acc - chol[j, i] * y[j]
        y[i] = acc / chol[i, i]
    return ca.vertcat(*y)


def _fabric_damping_matrix(ca, x, n_q, scale, f_mech, g_c, lam0, p, p_value, m0, m_c, j_c,
                           cutoff):
    """C_f = M Phi_f diag(2 w_i) Phi_f^T M of the modes above ``cutoff`` (module docstring).

    Tangent stiffness K = -df/dq - lambda_0 dG/dq at rest (PTO closed: a1 fixed; the case's
    default air system ``p_value``), mass
    M = M0 + M_c J J^T, both restricted to the null space Z of G (the constraint).

    Returns
    -------
    c_f : ndarray (n_q, n_q)
        [N s/m per unit zeta, generalized]
    omegas : ndarray
        All undamped natural frequencies of the restricted problem [rad/s].
    """
    from scipy.linalg import eigh, null_space

    xq = x[:n_q]
    dfun = ca.Function("k", [x, p], [ca.jacobian(f_mech, xq), ca.jacobian(g_c, xq), g_c, j_c])
    df, dg, g0, j0 = (np.array(v) for v in dfun(np.zeros(x.shape[0]), p_value))
    inv_s = 1.0 / scale
    stiff = -(df + lam0 * dg) * inv_s[None, :]
    stiff = 0.5 * (stiff + stiff.T)
    mass = m0 + m_c * np.outer(j0.ravel(), j0.ravel())
    z = null_space(g0.ravel()[None, :])
    w2, v = eigh(z.T @ stiff @ z, z.T @ mass @ z)
    omegas = np.sqrt(np.clip(w2, 0.0, None))
    phi = z @ v[:, omegas > cutoff]
    mp = mass @ phi
    return mp @ np.diag(2 * omegas[omegas > cutoff]) @ mp.T, omegas


def build_model(device: Device, case: Case, hydro: Hydrodynamics | None = None, *,
                equilibrium: Equilibrium | None = None, pto_law: str | None = None,
                pto_quadratic: float = 0.0, constraint_rate: float | None = None,
                fabric_damping: float = 0.05, cutoff_omega: float | None = None,
                stretch_tolerance: float = 1e-3) -> BagModel:
    """Build the nonlinear model of one case (equations (1)-(5) of the module docstring).

    Parameters
    ----------
    device, case : Device, Case
        The device and the operating case (inflated: tanks and PTO tubes >= 1).
    hydro : Hydrodynamics, optional
        Basis-mode hydrodynamics; default `Hydrodynamics.strip_estimate` (no BEM, tests).
    equilibrium : Equilibrium, optional
        The mean equilibrium (default `statics.trajectory.solve_case`).
    pto_law : {"linear", "quadratic"}, optional
        Default ``device.pto.law``. "quadratic" uses ``pto_quadratic`` K [Pa s2/m6]
        (R Q + K Q|Q| = dp); it is a parameter, so it can also be set per run.
    constraint_rate : float, optional
        Baumgarte rate w_c of eq (2) [rad/s] (default parameter value): default 20 rad/s for
        the tank model, Froude-scaled, 20 / sqrt(`bagwec.statics.chain.length_ratio`).
    fabric_damping : float
        Modal damping ratio zeta of the bag's fast shape modes (default parameter value) [-].
    cutoff_omega : float, optional
        Modes of the linearised undamped model above this get the fabric damping [rad/s];
        default 60 rad/s for the tank model, Froude-scaled like ``constraint_rate``.
    stretch_tolerance : float
        The tendon counts as fully stretched when its chord exceeds (1 - tol) L [-].
    """
    import casadi as ca

    from bagwec.statics.chain import length_ratio
    from bagwec.statics.trajectory import solve_case

    if not case.inflated:
        raise ValueError(f"case {case.name}: bag_volume = 0: the model needs an inflated bag")
    froude_rate = length_ratio(device) ** -0.5  # 1 for the tank model
    if constraint_rate is None:
        constraint_rate = 20.0 * froude_rate
    if cutoff_omega is None:
        cutoff_omega = 60.0 * froude_rate
    law = device.pto.law if pto_law is None else pto_law
    if law not in ("linear", "quadratic"):
        raise ValueError(f"pto_law = {law!r}: must be 'linear' or 'quadratic'")
    if law == "quadratic" and not pto_quadratic > 0:
        raise ValueError(f"pto_quadratic = {pto_quadratic!r}: must be > 0 [Pa s2/m6] for the "
                         "quadratic law")
    if not 0 < stretch_tolerance < 0.5:
        raise ValueError(f"stretch_tolerance = {stretch_tolerance!r}: must be in (0, 0.5)")
    eq = solve_case(device, case) if equilibrium is None else equilibrium
    if eq.pressure is None:
        raise ValueError("equilibrium: pressure is None (deflated bag): not supported")
    hydro = Hydrodynamics.strip_estimate(eq) if hydro is None else hydro
    fb, bag, water, air = device.float_body, device.bag, device.water, device.air
    n = bag.n_elements
    n_q = n + 1
    h0 = bag.element_length
    names = basis_mode_names(n)
    t0, _ = eq.basis_jacobian()  # (2N, n_q)
    a_inf = np.asarray(hydro.added_mass_inf, dtype=float)
    if a_inf.shape != (2 * n, 2 * n):
        raise ValueError(f"hydro.added_mass_inf shape {a_inf.shape}: must be ({2 * n}, {2 * n})")
    # w_1 = d(basis amplitudes)/dh_1 at the mean: nodes 2..N+1 move by (cos th1, sin th1)
    c1, s1 = math.cos(eq.angles[0]), math.sin(eq.angles[0])
    w1 = np.zeros(2 * n)
    w1[1] = s1
    w1[2:n + 1] = c1
    w1[n + 1:] = s1

    # ---- chain expressions (statics), coordinates and scaling
    ex = chain_equations(device, symbolic=True)
    q_sym, h_sym = ex["q"], ex["h"]
    q0 = eq.q
    scale = np.concatenate([[1.0], np.full(n, 1.0 / h0)])  # dq = scale * state
    t = ca.SX.sym("t")
    p_scalar = {name: ca.SX.sym(name) for name in PARAMETER_NAMES}
    n_exc = n_q + 1
    exc_re, exc_im = ca.SX.sym("exc_re", n_exc), ca.SX.sym("exc_im", n_exc)
    a_r, b_q, c_b = radiation_matrices(hydro, names, t0)
    c_q = t0.T @ c_b
    n_r = a_r.shape[0]
    x = ca.SX.sym("x", 2 * n_q + 1 + n_r)
    u = ca.SX.sym("u", 6 * n_exc + 1)
    p = ca.vertcat(*[p_scalar[k] for k in PARAMETER_NAMES], exc_re, exc_im)

    q = q0 + scale * x[:n_q]
    qd = scale * x[n_q:2 * n_q]
    a1 = _LITRE * x[2 * n_q]
    x_r = x[2 * n_q + 1:]
    h_num = ca.DM.ones(n) * h0

    def at_h0(expr):
        return ca.substitute(ca.substitute(expr, h_sym, h_num), q_sym, q)

    potential, volume = ex["potential"], ex["volume"]
    r_end, z_end = ex["r"][-1], ex["z"][-1]
    du_dq = at_h0(ca.gradient(potential, q_sym))
    dv_dq = at_h0(ca.gradient(volume, q_sym))
    du_dh1 = at_h0(ca.gradient(potential, h_sym)[0])
    dv_dh1 = at_h0(ca.gradient(volume, h_sym)[0])
    dr_dh1 = at_h0(ca.gradient(r_end, h_sym)[0])
    v_bag = at_h0(volume)
    nodes_r, nodes_z = at_h0(ex["r"]), at_h0(ex["z"])
    j_c = at_h0(ca.gradient(z_end, q_sym))  # dZ_{N+1}/dq
    g_c = at_h0(ca.gradient(r_end, q_sym))  # dR_{N+1}/dq
    jdot_qd = ca.jtimes(ca.dot(j_c, qd), x[:n_q], qd / scale)  # qd^T d2Z/dq2 qd
    gdot_qd = ca.jtimes(ca.dot(g_c, qd), x[:n_q], qd / scale)
    r_err = nodes_r[-1] - bag.r_bottom

    # ---- air chambers and PTO
    p_abs0 = water.p_atm + eq.pressure
    gamma = water.gamma_air
    rho_air0 = water.rho_air_atm * (p_abs0 / water.p_atm) ** (1.0 / gamma)
    v10 = eq.bag_volume + p_scalar["v1_extra"]
    v1 = v_bag + p_scalar["v1_extra"]
    v2 = p_scalar["v2"]
    p1 = p_abs0 * ((v10 + a1) / v1) ** gamma - water.p_atm
    p2 = p_abs0 * ((v2 - a1) / v2) ** gamma - water.p_atm
    dp = p1 - p2
    g_pto, k_pto = p_scalar["pto_conductance"], p_scalar["pto_quadratic"]
    flow = 2 * g_pto * dp / (1 + ca.sqrt(1 + 4 * k_pto * g_pto**2 * ca.fabs(dp)))

    # ---- excitation: regular wave (parameters) + cubic input in local time
    tt = t + p_scalar["t_offset"]
    ramp_t = p_scalar["ramp_duration"]
    ramp = 0.5 * (1 - ca.cos(math.pi * ca.fmin(tt / ca.fmax(ramp_t, 1e-9), 1.0)))
    ramp = ca.if_else(tt <= 0, 0, ramp)
    phase = p_scalar["wave_omega"] * tt + p_scalar["wave_phase"]
    exc = ramp * p_scalar["wave_amplitude"] * (exc_re * ca.cos(phase) - exc_im * ca.sin(phase))
    tau = tt - u[-1]
    cf = u[:-1].reshape((n_exc, 6))
    poly = cf[:, 5]
    for j in (4, 3, 2, 1, 0):
        poly = cf[:, j] + tau * poly
    exc = exc + poly
    exc_q, exc_t1 = exc[:n_q], exc[n_q]

    # ---- mass matrix pieces and generalized forces (eqs 3, 4)
    m0 = t0.T @ a_inf @ t0
    m0[0, 0] += fb.mass
    m0 = 0.5 * (m0 + m0.T)
    chol = np.linalg.cholesky(m0)
    f_rad = ca.mtimes(ca.DM(c_q), x_r) if n_r else ca.SX.zeros(n_q)
    f_mech = -du_dq + p1 * dv_dq - device.cylinder.mass * j_c * jdot_qd
    defaults = dict(
        pto_conductance=0.0 if math.isinf(case.pto_resistance(device))
        else 1.0 / case.pto_resistance(device),
        pto_quadratic=float(pto_quadratic) if law == "quadratic" else 0.0,
        v1_extra=air.pipe_air_volume + case.tanks_v1 * air.v1_tank,
        v2=case.v2_mean(device), wave_amplitude=0.0, wave_omega=2 * math.pi, wave_phase=0.0,
        ramp_duration=0.0, t_offset=0.0, fabric_damping=fabric_damping,
        constraint_rate=constraint_rate)
    p_default = np.concatenate([[defaults[k] for k in PARAMETER_NAMES], np.zeros(2 * n_exc)])
    c_fabric, mode_omegas = _fabric_damping_matrix(ca, x, n_q, scale, f_mech, g_c,
                                                   eq.horizontal_reaction, p, p_default, m0,
                                                   device.cylinder.mass, j_c, cutoff_omega)
    f_damp = p_scalar["fabric_damping"] * ca.mtimes(ca.DM(c_fabric), qd)
    f = f_mech + exc_q - f_rad - f_damp
    m_c = device.cylinder.mass

    def minv(v):
        y0 = _chol_solve(ca, chol, v)
        yj = _chol_solve(ca, chol, j_c)
        return y0 - yj * (m_c * ca.dot(j_c, y0) / (1 + m_c * ca.dot(j_c, yj)))

    minv_f, minv_g = minv(f), minv(g_c)
    w_c = p_scalar["constraint_rate"]
    c_rhs = -gdot_qd - 2 * w_c * ca.dot(g_c, qd) - w_c**2 * r_err
    lam = (c_rhs - ca.dot(g_c, minv_f)) / ca.dot(g_c, minv_g)
    qdd = minv_f + lam * minv_g
    xr_dot = (ca.mtimes(ca.DM(a_r), x_r) + ca.mtimes(ca.DM(b_q), qd)) if n_r else ca.SX(0, 1)
    xdot = ca.vertcat(x[n_q:2 * n_q], qdd / scale, -flow / _LITRE, xr_dot)

    # ---- outputs
    f_mem_t1 = ca.dot(ca.DM(w1 @ c_b), x_r) if n_r else 0
    f_basis_t1 = exc_t1 - ca.dot(ca.DM(w1 @ a_inf @ t0), qdd) - f_mem_t1
    qdd_free, lam_free, fb1_free = ca.SX.sym("qdd", n_q), ca.SX.sym("lam"), ca.SX.sym("fb1")

    def tension_of(qdd_, lam_, fb1_):
        a_c_ = ca.dot(j_c, qdd_) + jdot_qd
        return -(du_dh1 - p1 * dv_dh1 - lam_ * dr_dh1) - m_c * a_c_ * ca.sin(q[1]) + fb1_

    tension = tension_of(qdd, lam, f_basis_t1)
    length = bag.tendon_length
    chord = ca.sqrt((nodes_r[-1] - nodes_r[0]) ** 2 + (nodes_z[0] - nodes_z[-1]) ** 2) / length
    min_r = ca.mmin(nodes_r[1:-1])
    out = ca.vertcat(
        -(q[0] - q0[0]), nodes_z[-1] - eq.nodes_z[-1], nodes_z[0] - eq.nodes_z[0],
        nodes_z[-1] - eq.nodes_z[-1], v_bag, p1, p2, rho_air0 * flow, dp * flow, tension, q[0],
        ca.dot(qd, exc_q), ca.dot(qd, f_rad), ca.dot(qd, f_damp), r_err, chord, min_r, a1)
    lim = ca.vertcat(q[0], fb.cone_height - q[0], v_bag / eq.bag_volume, min_r,
                     (1 - stretch_tolerance) - chord, tension)
    args, arg_names = [t, x, u, p], ["t", "x", "u", "p"]
    ode = ca.Function("bag_ode", args, [xdot], arg_names, ["ode"])
    outputs = ca.Function("bag_outputs", args, [out], arg_names, ["y"])
    limits = ca.Function("bag_limits", args, [lim], arg_names, ["g"])
    # mechanics residual (for the linearisation): forces without hydro and inertia of A_inf
    mech = ca.Function("bag_mechanics", args, [f_mech, lam, qdd, p1, p2,
                                               flow, tension],
                       arg_names, ["force", "lam", "qdd", "p1", "p2", "flow", "tension"])
    # the same pieces with free accelerations, multiplier and hydrodynamic tension part
    parts = ca.Function("bag_parts", [x, qdd_free, lam_free, fb1_free, p],
                        [f_mech, flow, p1, p2,
                         tension_of(qdd_free, lam_free, fb1_free), g_c],
                        ["x", "qdd", "lam", "fb1", "p"],
                        ["force", "flow", "p1", "p2", "tension", "g"])
    model = BagModel(device=device, case=case, equilibrium=eq, hydro=hydro, n_q=n_q, n_r=n_r,
                    n_x=2 * n_q + 1 + n_r, n_exc=n_exc, n_u=6 * n_exc + 1, ode=ode,
                    outputs=outputs, limits=limits, mechanics=mech, parts=parts,
                    dae=dict(t=t, x=x, u=u, p=p, ode=xdot), basis_jacobian=t0,
                    tension_basis=w1, defaults=defaults, fabric_damping_matrix=c_fabric,
                    mode_omegas=mode_omegas, pto_law=law, air_density=rho_air0,
                    stretch_tolerance=stretch_tolerance)
    if hydro.excitation is not None:
        model.excitation = model_excitation(model, hydro.excitation)
    return model


def model_excitation(model: BagModel, basis: ExcitationTable) -> ExcitationTable:
    """A basis-mode excitation table in the model's n_exc components (`excitation_vector`).

    Components: d, theta_1..theta_N (generalized forces on q) and top_tension (w_1^T X).
    """
    names = basis_mode_names(model.equilibrium.n_elements)
    if tuple(basis.components) != tuple(names):
        raise ValueError(f"excitation components {basis.components[:3]}...: must be the "
                         f"{len(names)} basis modes of N = {model.equilibrium.n_elements}")
    matrix = np.concatenate([model.basis_jacobian, model.tension_basis[:, None]], axis=1)
    components = ("d", *(f"theta_{k:02d}" for k in range(1, model.n_q)), "top_tension")
    return basis.mapped(matrix, components)
