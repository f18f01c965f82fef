"""Exact linearisation of the nonlinear model (`bagwec.timedomain.model`), its response.

The Jacobians of the model's own expressions at the mean equilibrium (CasADi, exact), with
the frequency-dependent A(w), B(w) of the database in place of A_inf and the radiation
state space, give per unit incident amplitude (scaled coordinates x_q, dq = S x_q, and the
air volume a1 [L]):

    [-w^2 (M_m + T0^T A(w) T0) S + i w (T0^T B(w) T0 + zeta C_f) S - df/dx_q
     - lambda_0 dG/dx_q] x_q - df/da1 a1 - lambda G^T = T0^T X(w),
    G S x_q = 0,                                   (Baumgarte terms drop out: (2) is exact)
    i w a1 = -(dQ/dx_q x_q + dQ/da1 a1) / 1e-3,

with f the model's mechanical generalized force (chain potential, air pressure work;
`BagModel.parts`), M_m = M_f e_d e_d^T + M_c J J^T, Q the PTO volume flow. The top
tension adds the hydrodynamic part w_1^T (X - (-w^2 A + i w B) T0 S x_q). This response
(`linearised_response`) is the check against `bagwec.frequency.linear`, which is written
independently in node coordinates: the basis amplitudes are xi = T0 S x_q.
"""

from __future__ import annotations

import numpy as np

from bagwec.timedomain.model import BagModel

__all__ = ["linear_matrices", "linearised_response"]


def linear_matrices(model: BagModel, parameters: np.ndarray | None = None) -> dict:
    """Jacobians of the model at rest (CasADi, exact).

    Returns
    -------
    dict
        ``df_dxq`` (n_q, n_q), ``df_dxv`` (n_q, n_q), ``df_da`` (n_q,) of the mechanical force;
        ``g`` (n_q,) dR_{N+1}/dq; ``dflow_dxq``, ``dflow_da``; ``dp1_*``, ``dp2_*``; tension
        derivatives ``dt_dxq``, ``dt_dqdd``, ``dt_dlam``, ``dt_dfb1``; ``mass_mech``
        (n_q, n_q) and ``scale`` (n_q,).
    """
    import casadi as ca

    p = model.parameters() if parameters is None else np.asarray(parameters, dtype=float)
    n_q = model.n_q
    x = ca.SX.sym("x", model.n_x)
    qdd = ca.SX.sym("qdd", n_q)
    lam = ca.SX.sym("lam")
    fb1 = ca.SX.sym("fb1")
    force, flow, p1, p2, tension, g = model.parts(x, qdd, lam, fb1, p)
    eq = model.equilibrium
    lam0 = eq.horizontal_reaction
    point = [np.zeros(model.n_x), np.zeros(n_q), lam0, 0.0]
    syms = [x, qdd, lam, fb1]
    outs = {"force": force, "flow": flow, "p1": p1, "p2": p2, "tension": tension}
    jac = {}
    for name, expr in outs.items():
        fn = ca.Function("j", syms, [ca.jacobian(expr, x), ca.jacobian(expr, qdd),
                                     ca.jacobian(expr, lam), ca.jacobian(expr, fb1)])
        jac[name] = [np.array(v) for v in fn(*point)]
    g0 = np.array(ca.Function("g", syms, [g])(*point)).ravel()
    dg_dx = np.array(ca.Function("dg", syms, [ca.jacobian(g, x)])(*point))[:, :n_q]
    dev = model.device
    h = dev.bag.element_length
    scale = np.concatenate([[1.0], np.full(eq.n_elements, 1.0 / h)])
    j_c = np.concatenate([[-1.0], h * np.cos(eq.angles)])
    mass = dev.cylinder.mass * np.outer(j_c, j_c)
    mass[0, 0] += dev.float_body.mass
    iq, iv, ia = slice(0, n_q), slice(n_q, 2 * n_q), 2 * n_q
    return {
        "df_dxq": jac["force"][0][:, iq], "df_dxv": jac["force"][0][:, iv],
        "df_da": jac["force"][0][:, ia],
        "dflow_dxq": jac["flow"][0][0, iq], "dflow_da": float(jac["flow"][0][0, ia]),
        "dp1_dxq": jac["p1"][0][0, iq], "dp1_da": float(jac["p1"][0][0, ia]),
        "dp2_dxq": jac["p2"][0][0, iq], "dp2_da": float(jac["p2"][0][0, ia]),
        "dt_dxq": jac["tension"][0][0, iq], "dt_da": float(jac["tension"][0][0, ia]),
        "dt_dqdd": jac["tension"][1].ravel(), "dt_dlam": float(jac["tension"][2].item()),
        "dt_dfb1": float(jac["tension"][3].item()),
        "dflow_ddp": _flow_slope(model, p),
        "g": g0, "lam0": lam0, "dg_dxq": dg_dx, "mass_mech": mass, "scale": scale, "parameters": p,
    }


def _flow_slope(model, p):
    """dQ/d(p1 - p2) at zero pressure difference (the volume conductance g) [m3/(s Pa)]."""
    from bagwec.timedomain.model import PARAMETER_NAMES

    return float(p[PARAMETER_NAMES.index("pto_conductance")])


def linearised_response(model: BagModel, omegas, added_mass, damping, excitation,
                        parameters: np.ndarray | None = None) -> dict:
    """Response of the linearised nonlinear model, per unit incident wave amplitude.

    The exact CasADi linearisation of ``model`` at rest (`linear_matrices`) solved at each
    frequency with the given A(w), B(w), X(w) on the basis modes (in place of A_inf and the
    radiation state space). Not `bagwec.frequency.linear.solve`, the independently written
    linear model it is checked against.

    Parameters
    ----------
    model : BagModel
    omegas : array_like, shape (n_w,)
        [rad/s]
    added_mass, damping : ndarray, shape (n_w, 2N, 2N)
        A(w) [kg], B(w) [kg/s] on the basis modes.
    excitation : ndarray, complex, shape (n_w, 2N)
        X(w) [N/m], paper convention.
    parameters : ndarray, optional
        Model parameters (default `BagModel.parameters()`).

    Returns
    -------
    dict of ndarray
        Keys as `bagwec.frequency.linear.solve`: ``xi`` (n_w, 2N), ``p1``, ``p2`` [Pa/m],
        ``mass_flow`` [kg/s/m], ``power`` [W/m2], plus ``tension`` (n_w,) the top element
        [N/m], ``q`` (n_w, n_q) and ``lambda`` [N/m].
    """
    lin = linear_matrices(model, parameters)
    p = lin["parameters"]
    from bagwec.timedomain.model import PARAMETER_NAMES

    zeta = float(p[PARAMETER_NAMES.index("fabric_damping")])
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    t0 = model.basis_jacobian
    s = lin["scale"]
    t0s = t0 * s[None, :]
    n_q = model.n_q
    w1 = model.tension_basis
    damp_bag = zeta * model.fabric_damping_matrix * s[None, :]
    size = n_q + 2
    out = {k: [] for k in ("xq", "a", "lam")}
    for k, om in enumerate(w):
        a_q = t0.T @ added_mass[k] @ t0s
        b_q = t0.T @ damping[k] @ t0s
        y = np.zeros((size, size), dtype=complex)
        y[:n_q, :n_q] = (-om**2 * (lin["mass_mech"] * s[None, :] + a_q)
                         + 1j * om * (b_q + damp_bag) - lin["df_dxq"]
                         - 1j * om * lin["df_dxv"] - lin["lam0"] * lin["dg_dxq"])
        y[:n_q, n_q] = -lin["df_da"]
        y[:n_q, n_q + 1] = -lin["g"]
        y[n_q, :n_q] = lin["dflow_dxq"] / 1e-3
        y[n_q, n_q] = 1j * om + lin["dflow_da"] / 1e-3
        y[n_q + 1, :n_q] = lin["g"] * s
        rhs = np.zeros(size, dtype=complex)
        rhs[:n_q] = t0.T @ excitation[k]
        sol = np.linalg.solve(y, rhs)
        out["xq"].append(sol[:n_q])
        out["a"].append(sol[n_q])
        out["lam"].append(sol[n_q + 1])
    xq, a1, lam = np.array(out["xq"]), np.array(out["a"]), np.array(out["lam"])
    p1 = xq @ lin["dp1_dxq"] + a1 * lin["dp1_da"]
    p2 = xq @ lin["dp2_dxq"] + a1 * lin["dp2_da"]
    q = xq * s[None, :]
    xi = q @ t0.T
    qdd = -(w**2)[:, None] * q
    f_b = excitation - np.einsum("wij,wj->wi", -(w**2)[:, None, None] * added_mass
                                 + 1j * w[:, None, None] * damping, xi)
    fb1 = f_b @ w1
    tension = (xq @ lin["dt_dxq"] + a1 * lin["dt_da"] + qdd @ lin["dt_dqdd"]
               + lam * lin["dt_dlam"] + fb1 * lin["dt_dfb1"])
    dp = p1 - p2
    g_pto = lin["dflow_ddp"]
    return {"omega": w, "xi": xi, "q": q, "air_volume": a1 * 1e-3, "lambda": lam,
            "p1": p1, "p2": p2, "tension": tension,
            "mass_flow": model.air_density * g_pto * dp, "power": 0.5 * g_pto * np.abs(dp) ** 2}
