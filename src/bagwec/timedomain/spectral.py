"""A radiation fit that is passive, symmetric and causal by construction: a spectral factor.

The damping of these axisymmetric bodies is rank one (one propagating wave; the second
singular value of B(w) is below 5e-5 of the first, `tests/hydro/test_bem.py`). So fit a
stable n x 1 vector

    g(s) = C (sI - A_g)^-1 b_g,        A_g block-diagonal, one second-order section
                                       s^2 + alpha_k s + beta_k per pole pair,

and let the kernel be

    K_fit(s) = Z(s) + Z(s)^T,          Z(s) = C (sI - A_g)^-1 P C^T,
    A_g P + P A_g^T + b_g b_g^T = 0    (P: the controllability Gramian of g).

Then (the positive-real lemma's identity, with R = (iwI - A_g)^-1):

    Z(iw) + Z(iw)^H = C (R P + P R^H) C^T = C R b_g b_g^T R^H C^T = g(iw) g(iw)^H,
    Re K_fit(iw) = Re(g g^H) >= 0 at every frequency, K_fit(s) = K_fit(s)^T,

and K_fit has only the stable poles of g: it is passive, symmetric and causal for any C,
without cutting planes. In coordinates where P = I (x = L z, P = L L^T), K_fit(iw) =
C M(w) C^T with M = R + R^T, quadratic in C: C is found by Levenberg-Marquardt on

    sum_w wt(w)^2 sum_(i<=j) |(K_fit,ij + i w A_inf,ij - B_ij - i w A_ij) / (tol size_ij)|^2
    + sum_rows |left^T (K_fit + i w A_inf - B - i w A) right / row_scale|^2,

first on the entries alone, then with the response rows (`ResponseWeights`); A_inf (every
entry, symmetric) is fitted with C. size_ij is the entry's own size (`EntryJudgement`),
the retained entries carry weight 1 and the others 0.2. g(0) = 0 (so B_fit(0) = 0, the
kernel integrates to zero) is imposed by elimination: every row of C is orthogonal to
A_g^-1 b_g.

The poles are those of a vector fit of one row of the data's causal kernel (B + i w
(A - c), c the Ogilvie A_inf), the row of the mode whose entries move the outputs most
(float heave): K_fit's poles are g's. The data are continued causally beyond the BEM's last
frequency to ``extend`` times it (K(t) from B, `impulse_response`, then A and B at the new
frequencies), so that the fitted B does not wander where no data are: by causality, A in
the band depends on B at every frequency. The data outside the band (the BEM's and the
continuation's) carry weight ``outside_weight``: the entries are judged in the band
(case U, 6 sections: 4.2 % with 0.3, 7.4 % with weight 1 on all the BEM data).

Every pole pair is held to a damping ratio of at least `MIN_POLE_DAMPING` (0.2: its
natural frequency |p| kept, Re p = -0.2 |p|). The kernel of a body radiating into open
water decays without ringing (the common-pole fit's least damped pole has zeta = 0.54, case
M), but the vector fit, free outside the band where the weight is low, put a pair at
11.2 rad/s with zeta = 0.0096 in case M: K_fit(t) of float heave rang at 0.16 % of its
peak 5-10 s after an impulse, where the BEM's K(t) is below 0.03 %, and B_fit had a notch
there. With the bound (measured on the six cases, worst retained entry, states): U 4.35 %,
20; M 2.80 %, 24; L 4.14 %, 20; M1 4.36 %, 20; M2 3.94 %, 20; M3 4.82 %, 20; without it
U 4.24 %, 24; M 3.76 %, 24; L 4.39 %, 20; M1 5.26 %, 24 and M3 5.34 %, 20 missed the 5 %
goal at every order (zeta 0.1 met it with 24-32 states; 0.3 failed M: 11.5 %).

Realisation, 4 states per section (2 N, N = 2 sections): x' = A_g x + C^T q',
z' = A_g^T z + C^T q', mu = C x + C z (Z and Z^T; P = I).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import zipfile
from dataclasses import dataclass, replace
from dataclasses import fields as dataclass_fields
from pathlib import Path

import numpy as np
from scipy.linalg import null_space, solve_continuous_lyapunov
from threadpoolctl import threadpool_limits

from bagwec.timedomain import radiation
from bagwec.timedomain import vectorfit as vf
from bagwec.timedomain.radiation import (
    ENTRY_TOLERANCE,
    FitReport,
    RadiationFit,
    StateSpace,
    added_mass_from_impulse_response,
    causality_deviation,
    damping_from_impulse_response,
    froude_scale_fit,
    impulse_response,
    judge_entries,
    passivity_check,
    relative_error,
)

__all__ = ["SpectralFactor", "fit_spectral_factor", "spectral_factor_fit", "fit_database",
           "damped_poles"]

#: Orders tried past the best one before `spectral_factor_fit` gives up improving it.
PATIENCE = 2

#: Smallest damping ratio -Re p / |p| of a pole pair of g (see the module docstring).
MIN_POLE_DAMPING = 0.2

#: Weight of an entry left out of the judgement, relative to a retained one: it keeps them
#: bounded (a left-out entry still enters the model) without letting them steer the fit.
LEFT_OUT_WEIGHT = 0.2


@dataclass(frozen=True)
class SpectralFactor:
    """g(s) = c (sI - a)^-1 b (n x 1) in the coordinates where its Gramian is I.

    Attributes
    ----------
    a : numpy.ndarray, shape (N, N)
    b : numpy.ndarray, shape (N,)
    c : numpy.ndarray, shape (n, N)
    alpha, beta : numpy.ndarray, shape (N / 2,)
        Section denominators s^2 + alpha s + beta [rad/s, rad^2/s^2].
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray

    def response(self, omega) -> np.ndarray:
        """g(iw), shape (n_w, n)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        eye = np.eye(self.a.shape[0])
        return np.array([self.c @ np.linalg.solve(1j * om * eye - self.a, self.b) for om in w])

    def kernel_state_space(self, added_mass_inf, dofs) -> StateSpace:
        """K = Z + Z^T realised with 2 N states (module docstring)."""
        n_x = self.a.shape[0]
        a = np.zeros((2 * n_x, 2 * n_x))
        a[:n_x, :n_x] = self.a
        a[n_x:, n_x:] = self.a.T
        return StateSpace(a=a, b=np.vstack([self.c.T, self.c.T]),
                          c=np.hstack([self.c, self.c]),
                          added_mass_inf=np.asarray(added_mass_inf, dtype=float),
                          dofs=tuple(dofs))


def _sections_matrix(alpha, beta):
    """A_g, b_g of the sections: x1' = x2, x2' = -beta x1 - alpha x2 + u."""
    m = alpha.size
    a = np.zeros((2 * m, 2 * m))
    b = np.zeros(2 * m)
    for k in range(m):
        i = 2 * k
        a[i, i + 1] = 1.0
        a[i + 1, i] = -beta[k]
        a[i + 1, i + 1] = -alpha[k]
        b[i + 1] = 1.0
    return a, b


def _real_rows(m):
    return np.concatenate([np.real(m), np.imag(m)], axis=0)


def _continue(omega, a, b, c, extend):
    """Data continued causally to extend x omega[-1] (8 points per omega[-1] of range)."""
    if extend <= 1.0:
        return omega, a, b, np.zeros(omega.size, bool)
    t_end, dt = 4 * np.pi / omega[0], 0.14 / omega[-1] / extend
    t = np.linspace(0.0, t_end, int(np.ceil(t_end / dt)) + 1)
    kernel, _ = impulse_response(omega, b, t)
    wx = np.linspace(omega[-1], omega[-1] * extend, int(8 * extend) + 1)[1:]
    bx = damping_from_impulse_response(t, kernel, wx)
    ax = added_mass_from_impulse_response(t, kernel, wx) + c
    return (np.concatenate([omega, wx]), np.concatenate([a, ax]), np.concatenate([b, bx]),
            np.concatenate([np.zeros(omega.size, bool), np.ones(wx.size, bool)]))


def _weighted_gram(w2, x, y):
    """Re sum_w w2[w, e] conj(x[w, e, a]) y[w, e, b], shape (e, a, b), as batched matmuls."""
    xt = np.conj(x).transpose(1, 2, 0) * w2.T[:, None, :]
    return np.real(xt @ y.transpose(1, 0, 2))


def _entry_normal_equations(u, r_e, w_e, omega, ii, jj, n):
    """J^T J and J^T r of the entry residuals r_e = w_e (y_i^T M y_j + i w A_inf,e - data).

    Per entry e = (i, j) and frequency the Jacobian is w_e u_j on y_i, w_e u_i on y_j (2
    w_e u_i on the diagonal, i = j) and i w w_e on A_inf,e (u_k = M y_k); the real-stacked
    products are Re sum_w conj(X) Y. Returns (jtj, jtr) over x = (vec Y, A_inf upper).
    """
    n_w, _, nr = u.shape
    n_e = ii.size
    n_c = n * nr
    off = ii != jj
    two = np.where(off, 1.0, 2.0)
    w2 = w_e**2
    ui, uj = u[:, ii, :], u[:, jj, :]                      # (n_w, n_e, nr)
    s = 1j * omega[:, None]                                # d/dA_inf of K
    h = np.zeros((n, n, nr, nr))
    # d/dy_i: two w_e u_j ; d/dy_j (i != j): w_e u_i
    g_ii = _weighted_gram(w2, uj, uj) * (two**2)[:, None, None]
    np.add.at(h, (ii, ii), g_ii)
    g_jj = _weighted_gram(w2[:, off], ui[:, off], ui[:, off])
    np.add.at(h, (jj[off], jj[off]), g_jj)
    g_ij = _weighted_gram(w2[:, off], uj[:, off], ui[:, off])
    np.add.at(h, (ii[off], jj[off]), g_ij)
    np.add.at(h, (jj[off], ii[off]), np.swapaxes(g_ij, 1, 2))
    jtj = np.zeros((n_c + n_e, n_c + n_e))
    jtj[:n_c, :n_c] = h.transpose(0, 2, 1, 3).reshape(n_c, n_c)
    cross = np.zeros((n, nr, n_e))
    ar = np.arange(n_e)
    c_i = np.real(np.einsum("we,wea,w->ea", w2, np.conj(uj), s[:, 0])) * two[:, None]
    np.add.at(cross, (ii, slice(None), ar), c_i)
    c_j = np.real(np.einsum("we,wea,w->ea", w2[:, off], np.conj(ui[:, off]), s[:, 0]))
    np.add.at(cross, (jj[off], slice(None), ar[off]), c_j)
    jtj[:n_c, n_c:] = cross.reshape(n_c, n_e)
    jtj[n_c:, :n_c] = jtj[:n_c, n_c:].T
    jtj[n_c + ar, n_c + ar] = np.sum(w2 * omega[:, None] ** 2, axis=0)
    jtr = np.zeros(n_c + n_e)
    gy = np.zeros((n, nr))
    wr = w_e * r_e
    np.add.at(gy, ii, np.real(np.einsum("we,wea->ea", wr, np.conj(uj))) * two[:, None])
    np.add.at(gy, jj[off], np.real(np.einsum("we,wea->ea", wr[:, off], np.conj(ui[:, off]))))
    jtr[:n_c] = gy.reshape(-1)
    jtr[n_c:] = np.real(np.sum(np.conj(s) * wr, axis=0))
    return jtj, jtr


def _levenberg_marquardt(y, q, a_inf, m_w, omega, a, b, we, rows, n_iter):
    """Minimise the module docstring's sum over C = Y Q^T and A_inf (upper triangle)."""
    n, nr = y.shape
    iu = np.triu_indices(n)
    ii, jj = iu
    n_c = n * nr
    mq = np.einsum("ak,wab,bl->wkl", q, m_w, q)  # Q^T M Q: K = Y (Q^T M Q) Y^T
    target = b + 1j * omega[:, None, None] * a
    if rows is not None:
        at, left, right, scale = rows
        mult = np.where(ii != jj, 1.0, 0.0)
        pair = left[:, :, ii] * right[:, :, jj] + mult * left[:, :, jj] * right[:, :, ii]

    def sym(v):
        out = np.zeros((n, n))
        out[iu] = v
        out[(jj, ii)] = v
        return out

    def residuals(yy, av):
        u = np.einsum("wab,jb->wja", mq, yy)
        k = np.einsum("wia,ja->wij", u, yy) + 1j * omega[:, None, None] * sym(av)[None]
        dk = k - target
        r_e = we[:, ii, jj] * dk[:, ii, jj]
        r_r = None
        if rows is not None:
            r_r = np.einsum("woi,wij,woj->wo", left, dk[at], right) / scale
        return u, r_e, r_r

    def cost(yy, av):
        _, r_e, r_r = residuals(yy, av)
        return float(np.sum(np.abs(r_e) ** 2) + (0 if r_r is None else np.sum(np.abs(r_r) ** 2)))

    x = np.concatenate([y.reshape(-1), a_inf[iu]])
    unpack = lambda v: (v[:n_c].reshape(n, nr), v[n_c:])  # noqa: E731
    c0, lam = cost(*unpack(x)), 1e-3
    for _ in range(n_iter):
        yy, av = unpack(x)
        u, r_e, r_r = residuals(yy, av)
        jtj, jtr = _entry_normal_equations(u, r_e, we[:, ii, jj], omega, ii, jj, n)
        if rows is not None:
            p = np.einsum("ia,woi->woa", yy, left)
            qq = np.einsum("ia,woi->woa", yy, right)
            mr = mq[at]
            d_c = (np.einsum("woi,woa->woia", left, np.einsum("wab,wob->woa", mr, qq))
                   + np.einsum("woi,woa->woia", right, np.einsum("wab,wob->woa", mr, p)))
            d_c = d_c.reshape(*left.shape[:2], n_c)
            d_a = 1j * omega[at][:, None, None] * pair
            jac = _real_rows(np.concatenate([d_c, d_a], axis=2).reshape(-1, x.size) / scale)
            res = _real_rows(r_r.reshape(-1))
            jtj += jac.T @ jac
            jtr += jac.T @ res
        diag = np.diag(jtj).copy()
        diag[diag <= 0] = 1.0
        while lam <= 1e8:
            trial = x + np.linalg.solve(jtj + lam * np.diag(diag), -jtr)
            c1 = cost(*unpack(trial))
            if c1 < c0:
                x, c0, lam = trial, c1, max(lam / 3, 1e-10)
                break
            lam *= 4
        if lam > 1e8:
            break
    yy, av = unpack(x)
    return yy, sym(av)


def fit_spectral_factor(omega, added_mass, damping, *, band, response, n_sections: int,
                        extend: float = 2.0, outside_weight: float = 0.3,
                        max_response_error: float = 1.5e-3, n_iter: int = 60):
    """Fit K_fit = Z + Z^T from a spectral factor g with ``n_sections`` pole pairs.

    Parameters
    ----------
    omega : (n_w,) BEM frequencies [rad/s]
    added_mass, damping : (n_w, n, n) A(w), B(w) on the fitted modes
    band : (float, float) the judgement band [rad/s]
    response : `ResponseWeights` on the same modes (its frequencies among ``omega``)
    n_sections : int >= 1, pole pairs of g (K_fit: 4 n_sections states)
    extend : the data are continued causally to extend x omega[-1] (module docstring)
    outside_weight : weight of the data outside the band (the BEM's and the continuation's)
    max_response_error : the rows' target; their residuals are scaled by it
    n_iter : Levenberg-Marquardt iterations per stage

    Returns
    -------
    (SpectralFactor, A_inf_fit (n, n), EntryJudgement)
    """
    if int(n_sections) < 1:
        raise ValueError(f"n_sections = {n_sections}: must be an integer >= 1")
    if not (np.isfinite(extend) and extend >= 1.0):
        raise ValueError(f"extend = {extend}: must be >= 1 (1: no continuation)")
    with threadpool_limits(1):  # bit-reproducible: see `spectral_factor_fit`
        prepared = _prepare(omega, added_mass, damping, band, response, extend,
                            outside_weight)
        return _fit_prepared(prepared, int(n_sections), max_response_error, n_iter)


def _prepare(omega, added_mass, damping, band, response, extend, outside_weight) -> dict:
    """What every order of `fit_spectral_factor` shares: the judgement, the continued data,
    the weights and the lead row."""
    omega = np.asarray(omega, dtype=float)
    a = np.asarray(added_mass, dtype=float)
    b = np.asarray(damping, dtype=float)
    judgement, size, c = judge_entries(omega, a, b, band, response)
    retained = judgement.retained
    om_x, a_x, b_x, beyond = _continue(omega, a, b, c, extend)
    in_band = (om_x >= band[0] * (1 - 1e-9)) & (om_x <= band[1] * (1 + 1e-9)) & ~beyond
    wt = np.where(in_band, 1.0, outside_weight)
    scale = np.where(size > 0, size, 1.0) * ENTRY_TOLERANCE
    we = (np.where(retained, 1.0, LEFT_OUT_WEIGHT) / scale)[None] * wt[:, None, None]
    k_c = b_x + 1j * om_x[:, None, None] * (a_x - c)
    # poles: the row of the mode whose entries move the outputs most
    lead = int(np.argmax(np.max(judgement.whole, axis=1)))
    cols = np.nonzero(retained[lead])[0]
    row = k_c[:, lead, cols] / np.where(size[lead, cols] > 0, size[lead, cols], 1.0)
    return {"judgement": judgement, "c": c, "om_x": om_x, "a_x": a_x, "b_x": b_x, "wt": wt,
            "we": we, "k_c": k_c, "lead": lead, "row": row, "response": response,
            "idx": np.searchsorted(omega, np.asarray(response.omega) * (1 - 1e-9))}


def damped_poles(poles, zeta_min: float) -> np.ndarray:
    """``poles`` (stable, one entry per pair) with every damping ratio zeta = -Re p / |p|
    raised to at least ``zeta_min``, the natural frequency |p| kept:
    p -> |p| (-zeta_min + i sqrt(1 - zeta_min^2)). Real poles (zeta = 1) are unchanged."""
    p = np.asarray(poles, dtype=complex)
    if not (0.0 <= zeta_min < 1.0):
        raise ValueError(f"zeta_min = {zeta_min}: must be in [0, 1)")
    if np.any(p.real >= 0):
        raise ValueError(f"poles {p[p.real >= 0]}: must be stable (Re p < 0)")
    r = np.abs(p)
    light = -p.real / r < zeta_min
    return np.where(light, r * (-zeta_min + 1j * np.sqrt(1.0 - zeta_min ** 2)), p)


def _fit_prepared(prepared: dict, n_sections: int, max_response_error: float, n_iter: int):
    """`fit_spectral_factor` of one order on `_prepare`'s data."""
    judgement, c, lead = prepared["judgement"], prepared["c"], prepared["lead"]
    om_x, a_x, b_x, wt = prepared["om_x"], prepared["a_x"], prepared["b_x"], prepared["wt"]
    we, k_c, response, idx = (prepared["we"], prepared["k_c"], prepared["response"],
                              prepared["idx"])
    retained = judgement.retained
    poles = damped_poles(vf.identify_poles(om_x, prepared["row"], wt, n_sections,
                                           fit_e=False), MIN_POLE_DAMPING)
    alpha, beta = vf.poles_to_sections(poles)
    a_g, b_g = _sections_matrix(alpha, beta)
    gram = solve_continuous_lyapunov(a_g, -np.outer(b_g, b_g))
    chol = np.linalg.cholesky(gram)
    a_g = np.linalg.solve(chol, a_g @ chol)
    b_g = np.linalg.solve(chol, b_g)
    n_x = a_g.shape[0]
    res = np.array([np.linalg.solve(1j * w * np.eye(n_x) - a_g, np.eye(n_x)) for w in om_x])
    m_w = res + np.swapaxes(res, 1, 2)
    # g(0) = 0: rows of C orthogonal to A_g^-1 b_g
    q = null_space(np.linalg.solve(a_g, b_g)[None, :])
    # start: g fitted to the rank-one factor of B with the phase of sqrt(K_lead,lead)
    lam, vec = np.linalg.eigh(b_x)
    beta_vec = np.sqrt(np.maximum(lam[:, -1], 0.0))[:, None] * vec[:, :, -1]
    beta_vec *= np.where(beta_vec[:, lead:lead + 1] < 0, -1.0, 1.0)
    phase = np.exp(0.5j * np.unwrap(np.angle(k_c[:, lead, lead])))
    basis = np.array([np.linalg.solve(1j * w * np.eye(n_x) - a_g, b_g) for w in om_x]) @ q
    y0 = np.linalg.lstsq(_real_rows(basis * wt[:, None]),
                         _real_rows(beta_vec * phase[:, None] * wt[:, None]), rcond=None)[0].T
    we_kept = np.where(retained, 1.0, 0.0)[None] * we
    y, a_inf = _levenberg_marquardt(y0, q, c.copy(), m_w, om_x, a_x, b_x, we_kept, None, n_iter)
    rows = (idx, response.left, response.right, max_response_error)
    y, a_inf = _levenberg_marquardt(y, q, a_inf, m_w, om_x, a_x, b_x, we, rows, n_iter)
    factor = SpectralFactor(a=a_g, b=b_g, c=y @ q.T, alpha=alpha, beta=beta)
    return factor, a_inf, judgement


def spectral_factor_fit(fit: RadiationFit, *, max_sections: int = 10, min_sections: int = 4,
                        max_response_error: float | None = None,
                        tolerance: float = ENTRY_TOLERANCE, extend: float = 2.0,
                        outside_weight: float = 0.3, n_iter: int = 60) -> RadiationFit:
    """The spectral-factor fit of the data and rows of ``fit``, order chosen automatically.

    Orders ``min_sections``, ... ``max_sections`` are tried; the first whose retained
    entries are all within ``tolerance`` of their own size and whose rows are within
    ``max_response_error`` (default: the target ``fit`` was made to, 1.5e-3) is returned.
    Failing that, the best so far: one that meets the rows (what the responses see) before
    one that does not, then the smallest worst retained entry; the search stops after
    `PATIENCE` orders in a row that do not improve on it (past the best order, more sections
    did not help: case M3 before `MIN_POLE_DAMPING`, 5.3 % at 5 sections, 5.5-5.9 % at 6-9,
    and 4.8 % at 10 with rows of 3.1e-3, twice the target, which the former rule chose).
    The result is a `RadiationFit` with the same data, rows and band, a `StateSpace` of 4
    states per section and its `FitReport` (``subspace_rank`` = n: the factor spans every
    mode; ``a_inf_correction`` against the Ogilvie A_inf of the data, the value consistent
    with its A and B).
    """
    if fit.response is None:
        raise ValueError("spectral_factor_fit: the fit has no ResponseWeights to judge on")
    if not (1 <= int(min_sections) <= int(max_sections)):
        raise ValueError(f"min_sections = {min_sections}, max_sections = {max_sections}: "
                         "need 1 <= min_sections <= max_sections")
    if not (np.isfinite(extend) and extend >= 1.0):
        raise ValueError(f"extend = {extend}: must be >= 1 (1: no continuation)")
    target = 1.5e-3 if max_response_error is None else float(max_response_error)
    dofs = tuple(fit.state_space.dofs)
    # One BLAS thread: the Levenberg-Marquardt path amplifies the last bit of a threaded
    # product's reduction order (measured on case M: rows 6.2224679e-4 with 1 thread and
    # 6.2224680e-4 with 2), so a fit must not depend on the caller's thread count.
    with threadpool_limits(1):
        prepared = _prepare(fit.omega, fit.added_mass, fit.damping, fit.report.band,
                            fit.response, extend, outside_weight)
        best = None
        for m in range(int(min_sections), int(max_sections) + 1):
            factor, a_inf, _ = _fit_prepared(prepared, m, target, n_iter)
            ss = factor.kernel_state_space(a_inf, dofs)
            cand = RadiationFit(state_space=ss, report=fit.report, omega=fit.omega,
                                added_mass=fit.added_mass, damping=fit.damping,
                                dropped=fit.dropped, response=fit.response)
            judged = cand.entry_errors()
            worst = float(np.max(judged["error"][judged["retained"]], initial=0.0))
            rows = _row_error(cand)
            score = (worst > tolerance or rows > target, rows > target, worst)
            if best is None or score < best[0]:
                best, stale = (score, cand, factor, rows, worst), 0
            else:
                stale += 1
            if not score[0] or stale >= PATIENCE:
                break
        _, cand, factor, rows, _ = best
        return replace(cand, report=_report(cand, factor, rows))


def fit_database(ds, *, response, max_response_error: float = 1.5e-3, cache: bool = True,
                 **kwargs) -> RadiationFit:
    """The spectral-factor fit of a database: `spectral_factor_fit` of the common-pole fit
    `bagwec.timedomain.radiation.fit_database` makes of it (its modes, data, rows, band).

    A Froude-scaled database (its attributes ``froude_length_ratio`` S and
    ``froude_density_ratio`` r) is fitted in the model's units and the fit scaled back
    (`froude_scale_fit`, exact), as the common-pole fit is: the prototype's time-domain model
    is then the Froude image of the model's. Fits are kept in this process, one per
    common-pole fit, and on disk under ``bagwec.config.paths.cache_dir("radiation")``
    (`_disk_key`: a hash of the data, the rows, the target and this code), so another
    process (a CLI call, a pool worker, the next test tier) reads in milliseconds what
    costs 20-40 s to fit. ``cache=False``: fit again, e.g. to time it (the result is still
    written). ``kwargs`` go to `radiation.fit_database` (not ``transform``: the rows are
    on the basis modes).
    """
    if response is None:
        raise ValueError("spectral-factor fit: response = None: it is fitted on the response "
                         "rows (`ResponseWeights`)")
    if kwargs.get("transform") is not None:
        raise ValueError("spectral-factor fit: the response rows are on the basis modes: "
                         "not with a transform")
    common = radiation.fit_database(ds, response=response, cache=cache,
                                    max_response_error=max_response_error, **kwargs)
    held = _FITS.get(id(common))
    if cache and held is not None and held[0] is common:
        return held[1]
    s_len = float(ds.attrs.get("froude_length_ratio", 1.0))
    r_rho = float(ds.attrs.get("froude_density_ratio", 1.0))
    model = common
    if s_len != 1.0 or r_rho != 1.0:
        model = replace(froude_scale_fit(common, length_ratio=1.0 / s_len,
                                         density_ratio=1.0 / r_rho),
                        response=common.response.froude_to_model(s_len, r_rho))
    fit = _stored_fit(model, max_response_error, read=cache)
    if s_len != 1.0 or r_rho != 1.0:
        fit = replace(froude_scale_fit(fit, length_ratio=s_len, density_ratio=r_rho),
                      response=common.response)
    if len(_FITS) >= 32:
        _FITS.pop(next(iter(_FITS)))
    _FITS[id(common)] = (common, fit)
    return fit


def _stored_fit(model: RadiationFit, max_response_error: float, *, read: bool):
    """`spectral_factor_fit` of ``model``, read from the disk cache when it holds it (and
    ``read``), else fitted and written there (atomic rename: a file is whole or absent; an
    unreadable one is fitted again and replaced)."""
    from bagwec.config import paths

    folder = paths.cache_dir("radiation")
    path = folder / f"spectral_{_disk_key(model, max_response_error)[:24]}.npz"
    if read and path.exists():
        try:
            with np.load(path, allow_pickle=False) as held:
                ss = StateSpace(a=held["a"], b=held["b"], c=held["c"],
                                added_mass_inf=held["added_mass_inf"],
                                dofs=tuple(model.state_space.dofs))
                fields = json.loads(str(held["report"]))
            fields["band"], fields["dofs"] = tuple(fields["band"]), tuple(fields["dofs"])
            return replace(model, state_space=ss, report=FitReport(**fields))
        except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile):
            pass  # fitted again below, and the file replaced
    fit = spectral_factor_fit(model, max_response_error=max_response_error)
    paths.writable_cache_dir(folder)
    ss, report = fit.state_space, fit.report
    fields = {f.name: getattr(report, f.name) for f in dataclass_fields(FitReport)}
    with tempfile.NamedTemporaryFile(dir=folder, suffix=".npz", delete=False) as tmp:
        np.savez(tmp, a=ss.a, b=ss.b, c=ss.c, added_mass_inf=ss.added_mass_inf,
                 report=np.array(json.dumps(fields)))
    os.replace(tmp.name, path)
    return fit


def _disk_key(model: RadiationFit, max_response_error: float) -> str:
    """sha256 of everything a spectral-factor fit depends on: the data and rows of
    ``model``, its band and modes, the target, the source of the fitting modules and the
    numpy / scipy versions (a changed fit code is a new key, never a stale fit)."""
    import scipy

    from bagwec.timedomain import vectorfit

    h = hashlib.sha256()
    rw = model.response
    for arr in (model.omega, model.added_mass, model.damping, rw.omega, rw.left, rw.right):
        h.update(np.ascontiguousarray(arr).tobytes())
    h.update(repr((tuple(model.report.band), tuple(model.state_space.dofs), rw.dofs,
                   rw.labels, float(max_response_error), np.__version__,
                   scipy.__version__)).encode())
    for module in (sys.modules[__name__], radiation, vectorfit):
        h.update(Path(module.__file__).read_bytes())
    return h.hexdigest()


#: id(common-pole fit) -> (that fit, its spectral-factor fit): the common-pole fits are
#: themselves kept by a hash of their inputs (`radiation.fit_database`), so the same inputs
#: give the same object and find its spectral fit here.
_FITS: dict = {}


def _row_error(fit: RadiationFit) -> float:
    rw = fit.response
    idx = np.searchsorted(fit.omega, np.asarray(rw.omega) * (1 - 1e-9))
    w = fit.omega[idx]
    a_inf = np.asarray(fit.state_space.added_mass_inf)
    dk = fit.state_space.transfer(w) - (fit.damping[idx]
                                        + 1j * w[:, None, None] * (fit.added_mass[idx] - a_inf))
    return float(np.max(np.abs(rw.effect(dk))))


def _report(fit: RadiationFit, factor: SpectralFactor, rows: float) -> FitReport:
    """The `FitReport` of a spectral-factor fit (a_inf_correction against the Ogilvie A_inf)."""
    ss = fit.state_space
    lo, hi = fit.report.band
    sel = (fit.omega >= lo * (1 - 1e-9)) & (fit.omega <= hi * (1 + 1e-9))
    w = fit.omega[sel]
    a_inf = np.asarray(ss.added_mass_inf)
    k_ref = fit.damping[sel] + 1j * w[:, None, None] * (fit.added_mass[sel] - a_inf)
    rel = relative_error(ss.transfer(w), k_ref)
    min_eig, _ = passivity_check(ss, vf.passivity_grid(fit.omega))
    scale_b = float(np.max(np.linalg.norm(fit.damping, ord=2, axis=(1, 2))))
    margin = min_eig / scale_b
    _, c = causality_deviation(fit.omega, fit.added_mass, fit.damping, (lo, hi))
    n = len(ss.dofs)
    return FitReport(order=int(factor.alpha.size), n_states=ss.n_states,
                     max_rel_error=float(rel.max()), mean_rel_error=float(rel.mean()),
                     passivity_margin=0.0 if abs(margin) < vf.ZERO_EIG else float(margin),
                     stable=bool(np.all(ss.poles().real < 0)), passivity_enforced=False,
                     states_per_mode=ss.n_states / max(n, 1), subspace_rank=n,
                     band=(lo, hi),
                     a_inf_correction=float(np.linalg.norm(a_inf - c) / np.linalg.norm(c)),
                     dofs=tuple(ss.dofs), response_error=rows, method="spectral-factor")
