"""Core of `bagwec.timedomain.radiation`: vector fitting, mode subspace, sections, passivity.

Private: the public entry point is `bagwec.timedomain.radiation.fit_radiation` (whose
docstring states the model and why). Shapes: n_w frequencies, n modes, n_el = n (n + 1) / 2
upper-triangle pairs, n_sec sections (Gamma s + beta M) / (s^2 + alpha s + beta).
"""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np

#: Target of the enforcement at violating points: lambda_min >= PASSIVITY_FLOOR * max ||B||.
PASSIVITY_FLOOR = 1e-9
#: Eigenvalues within ZERO_EIG * max ||B|| of 0 are round-off zeros: a Hermitian part with
#: rank below its size has an exact null space that eigh returns as +-1e-16.
ZERO_EIG = 1e-12


def section_response(omega: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """G_k(iw) = iw / (beta_k - w^2 + i alpha_k w), shape (n_w, n_sec)."""
    w = np.asarray(omega, dtype=float)[:, None]
    return 1j * w / (beta[None, :] - w**2 + 1j * alpha[None, :] * w)


def section_response_dc(omega: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """P_k(iw) = beta_k / (beta_k - w^2 + i alpha_k w) (P_k(0) = 1), shape (n_w, n_sec)."""
    w = np.asarray(omega, dtype=float)[:, None]
    return beta[None, :] / (beta[None, :] - w**2 + 1j * alpha[None, :] * w)


def section_impulse(t: np.ndarray, alpha: np.ndarray, beta: np.ndarray):
    """Inverse Laplace transforms of s / d(s) and beta / d(s), d = s^2 + alpha s + beta.

    With roots r1,2 = (-alpha +- sqrt(alpha^2 - 4 beta)) / 2:
    s/d -> (r1 e^{r1 t} - r2 e^{r2 t}) / (r1 - r2)  (e^{rt} (1 + r t) for a double root),
    1/d -> (e^{r1 t} - e^{r2 t}) / (r1 - r2)          (t e^{rt} for a double root).

    Returns
    -------
    g_s, g_b : numpy.ndarray, shape (n_t, n_sec)
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
    disc = np.sqrt((alpha**2 - 4 * beta).astype(complex))
    r1, r2 = (-alpha + disc) / 2, (-alpha - disc) / 2
    double = np.abs(disc) < 1e-7 * np.sqrt(beta)
    d = np.where(double, 1.0, r1 - r2)
    e1, e2 = np.exp(r1 * t), np.exp(r2 * t)
    r = -alpha / 2
    g_s = np.where(double[None, :], np.exp(r * t) * (1 + r * t), ((r1 * e1 - r2 * e2) / d).real)
    g_1 = np.where(double[None, :], t * np.exp(r * t), ((e1 - e2) / d).real)
    return g_s.real, (beta * g_1).real


def _real_stack(m: np.ndarray) -> np.ndarray:
    return np.concatenate([m.real, m.imag], axis=0)


def _pole_basis(s: np.ndarray, poles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real-coefficient partial-fraction basis and the real (A, b) of sigma's state space.

    Real pole p: 1/(s-p). Complex pair q (Im q > 0): 1/(s-q) + 1/(s-q*), i/(s-q) - i/(s-q*).
    """
    cols, blocks, bvec = [], [], []
    for q in poles:
        if q.imag == 0:
            cols.append(1 / (s - q.real))
            blocks.append(np.array([[q.real]]))
            bvec.append([1.0])
        else:
            cols += [1 / (s - q) + 1 / (s - q.conjugate()), 1j / (s - q) - 1j / (s - q.conjugate())]
            blocks.append(np.array([[q.real, q.imag], [-q.imag, q.real]]))
            bvec.append([2.0, 0.0])
    n = sum(bk.shape[0] for bk in blocks)
    a = np.zeros((n, n))
    i = 0
    for bk in blocks:
        m = bk.shape[0]
        a[i:i + m, i:i + m] = bk
        i += m
    return np.column_stack(cols), a, np.concatenate(bvec)


def _clean_poles(z: np.ndarray, scale: float) -> np.ndarray:
    """Stable poles, one entry per complex pair (Im > 0), real poles with Im = 0."""
    z = np.where(z.real > 0, -z.real + 1j * z.imag, z)  # reflect unstable poles
    z = np.where(np.abs(z.real) < 1e-6 * scale, -1e-6 * scale + 1j * z.imag, z)
    real = z[np.abs(z.imag) <= 1e-8 * np.maximum(np.abs(z), scale)].real
    cplx = z[z.imag > 1e-8 * np.maximum(np.abs(z), scale)]
    return np.concatenate([real.astype(complex), cplx])


def identify_poles(omega, responses, weight, n_sec, *, fit_e: bool, n_iter: int = 12):
    """Relaxed vector fitting (fast, QR-compressed) of common poles for all columns.

    Parameters
    ----------
    omega : (n_w,) frequencies [rad/s]
    responses : (n_w, n_col) complex responses
    weight : (n_w,) row weights
    n_sec : number of pole pairs
    fit_e : include a term s E in the numerator basis

    Returns
    -------
    poles : (m,) complex, stable, pairs as one entry with Im > 0
    """
    s = 1j * omega
    w_lo, w_hi = omega[0], omega[-1]
    im = np.linspace(w_lo, w_hi, n_sec) if n_sec > 1 else np.array([np.sqrt(w_lo * w_hi)])
    poles = -im / 50 + 1j * im
    scale = w_hi
    for _ in range(n_iter):
        phi, a_sig, b_sig = _pole_basis(s, poles)
        n_b = phi.shape[1]
        # sigma * (s E) has a constant part: the numerator needs 1 and s when E is fitted
        num = np.column_stack([phi, np.ones_like(s), s]) if fit_e else phi
        den = np.column_stack([phi, np.ones_like(s)])
        rows = []
        for col in range(responses.shape[1]):
            h = responses[:, col]
            blk = np.column_stack([num, -h[:, None] * den]) * weight[:, None]
            r = np.linalg.qr(_real_stack(blk), mode="r")
            n_num = num.shape[1]
            rows.append(r[n_num:n_num + den.shape[1], n_num:])
        big = np.vstack(rows)
        norm_h = np.linalg.norm(weight[:, None] * responses) / omega.size
        relax = norm_h * np.real(np.sum(den, axis=0))[None, :]
        lhs = np.vstack([big, relax])
        rhs = np.zeros(lhs.shape[0])
        rhs[-1] = norm_h * omega.size
        sol = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        c_sig, d_sig = sol[:n_b], sol[n_b]
        if abs(d_sig) < 1e-8:
            d_sig = 1e-8 if d_sig >= 0 else -1e-8
        zeros = np.linalg.eigvals(a_sig - np.outer(b_sig, c_sig) / d_sig)
        new = _clean_poles(zeros, scale)
        converged = new.size == poles.size and np.allclose(np.sort_complex(new),
                                                           np.sort_complex(poles), rtol=1e-6)
        poles = new
        if converged:
            break
    return poles


def poles_to_sections(poles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(alpha, beta) of s / (s^2 + alpha s + beta): complex pairs, and real poles paired."""
    cplx = poles[poles.imag > 0]
    real = np.sort(poles[poles.imag == 0].real)
    alpha = list(-2 * cplx.real)
    beta = list(np.abs(cplx) ** 2)
    if real.size % 2:
        real = np.append(real, real[-1])  # a double real pole
    for p1, p2 in zip(real[0::2], real[1::2], strict=True):
        alpha.append(-(p1 + p2))
        beta.append(p1 * p2)
    return np.array(alpha), np.array(beta)


def _triu_to_matrix(vals: np.ndarray, n: int) -> np.ndarray:
    """(..., n_el) upper-triangle values -> (..., n, n) symmetric."""
    iu = np.triu_indices(n)
    out = np.zeros(vals.shape[:-1] + (n, n), dtype=vals.dtype)
    out[..., iu[0], iu[1]] = vals
    out[..., iu[1], iu[0]] = vals
    return out


def fit_weights(omega, k_data, band):
    """Row weights of the fit and the in-band mask: (weight (n_w,), in_band (n_w,) bool).

    weight ~ 1 / ||K(w)||_F (a relative-error fit), floored at 5 % of the largest norm;
    rows outside ``band`` = (w_lo, w_hi) [rad/s] are weighted x 0.3. The passivity
    enforcement uses the same weights as the fit.
    """
    norm = np.linalg.norm(k_data.reshape(omega.size, -1), axis=1)
    in_band = (omega >= band[0] * (1 - 1e-9)) & (omega <= band[1] * (1 + 1e-9))
    return np.where(in_band, 1.0, 0.3) / np.maximum(norm, 0.05 * norm.max()), in_band


def output_subspace(omega, k_data, band, allowed):
    """Smallest orthonormal V (n, r) with max_band ||K - V V^T K V V^T||_F / ||K||_F <= allowed.

    V spans the leading left singular vectors of the weighted in-band K(iw) matrices
    (a proper orthogonal decomposition of the kernel's mode space).
    """
    n = k_data.shape[1]
    weight, in_band = fit_weights(omega, k_data, band)
    kw = k_data * weight[:, None, None]
    stacked = np.concatenate([m for w_k in kw for m in (w_k.real, w_k.imag)], axis=1)
    u = np.linalg.svd(stacked, full_matrices=False)[0]
    kb = k_data[in_band]
    den = np.linalg.norm(kb.reshape(kb.shape[0], -1), axis=1)
    for r in range(1, n + 1):
        v = u[:, :r]
        proj = np.einsum("ia,wij,jb->wab", v, kb, v)
        back = np.einsum("ia,wab,jb->wij", v, proj, v)
        err = np.linalg.norm((kb - back).reshape(kb.shape[0], -1), axis=1) / den
        if err.max() <= allowed:
            return v
    return u[:, :n]


def _poles_and_design(omega, k_data, n_sec, band, fit_a_inf):
    """Common poles of one order (vector fitting of the compressed weighted kernel) and the
    least-squares design: columns G_k (Gamma_k), P_k - P_last (M_k, k < last: sum M = 0) and
    i w (dA, with ``fit_a_inf``). Returns (alpha, beta, design, weight, h) with h the upper
    triangle of k_data (n_w, n_el), or None if vector fitting fails."""
    r = k_data.shape[1]
    iu = np.triu_indices(r)
    h = k_data[:, iu[0], iu[1]]  # (n_w, n_el)
    weight, _ = fit_weights(omega, k_data, band)
    hw = weight[:, None] * h
    u, sv, _ = np.linalg.svd(_real_stack(hw), full_matrices=False)
    keep = max(1, min(int(np.sum(sv > 1e-7 * sv[0])), 3 * n_sec + 2, h.shape[1]))
    comp = u[:, :keep] * sv[:keep]
    nw = omega.size
    columns = (comp[:nw] + 1j * comp[nw:]) / weight[:, None]
    try:
        poles = identify_poles(omega, columns, weight, n_sec, fit_e=fit_a_inf)
    except np.linalg.LinAlgError:
        return None
    alpha, beta = poles_to_sections(poles)
    if not (np.all(alpha > 0) and np.all(beta > 0)):
        return None
    g_s = section_response(omega, alpha, beta)
    g_p = section_response_dc(omega, alpha, beta)
    cols = [g_s, g_p[:, :-1] - g_p[:, -1:]]  # sum M = 0: M_last = -sum of the others
    if fit_a_inf:
        cols.append(1j * omega[:, None])
    return alpha, beta, np.column_stack(cols), weight, h


def _sections(coef, m, r, fit_a_inf):
    """gamma, dc (sum 0), d_a_inf (r, r each) from the coefficient rows (n_co, n_el)."""
    gamma = _triu_to_matrix(coef[:m], r)
    dc = _triu_to_matrix(coef[m:2 * m - 1], r)
    dc = np.concatenate([dc, -dc.sum(axis=0, keepdims=True)])
    d_a_inf = _triu_to_matrix(coef[2 * m - 1], r) if fit_a_inf else np.zeros((r, r))
    return gamma, dc, d_a_inf


def fit_order(omega, k_data, n_sec, *, band, fit_a_inf):
    """Sections of one order fitted to k_data (n_w, r, r); dict or None if VF fails.

    K(s) = sum_k (Gamma_k s + beta_k M_k) / (s^2 + alpha_k s + beta_k) [+ s dA], with
    sum_k M_k = 0 (K(0) = 0) imposed by eliminating M_last.
    """
    found = _poles_and_design(omega, k_data, n_sec, band, fit_a_inf)
    if found is None:
        return None
    alpha, beta, design, weight, h = found
    coef = np.linalg.lstsq(_real_stack(weight[:, None] * design),
                           _real_stack(weight[:, None] * h), rcond=None)[0]
    gamma, dc, d_a_inf = _sections(coef, alpha.size, k_data.shape[1], fit_a_inf)
    return {"alpha": alpha, "beta": beta, "gamma": gamma, "dc": dc, "d_a_inf": d_a_inf}


def transfer(omega, alpha, beta, gamma, dc):
    """K(iw) of the section model, shape (n_w, r, r)."""
    return (np.einsum("wk,kij->wij", section_response(omega, alpha, beta), gamma)
            + np.einsum("wk,kij->wij", section_response_dc(omega, alpha, beta), dc))


def rel_error(k_fit, k_ref):
    """||K_fit - K||_F / ||K||_F per frequency."""
    num = np.linalg.norm((k_fit - k_ref).reshape(k_ref.shape[0], -1), axis=1)
    return num / np.linalg.norm(k_ref.reshape(k_ref.shape[0], -1), axis=1)


def passivity_grid(omega):
    """Dense check grid: 4000 points, geometric, from omega_min / 20 to 20 omega_max."""
    return np.geomspace(omega[0] / 20, omega[-1] * 20, 4000)


def hermitian_parts(alpha, beta, gamma, dc, grid):
    """Re K(iw) on the grid with the w -> 0 and w -> inf limits scaled to the grid ends.

    Re K = sum_k h_k Gamma_k + g_k M_k, h_k = alpha w^2 / |d|^2 >= 0, g_k = beta (beta - w^2)
    / |d|^2; w -> 0: w^2 sum (alpha Gamma + (beta - alpha^2) M) / beta^2;
    w -> inf: sum (alpha Gamma - beta M) / w^2.
    Returns (fixed (n_g, r, r), h (n_g, n_sec)) with Re K = fixed + sum_k h_k Gamma_k.
    """
    w0, w1 = grid[0], grid[-1]
    h = np.vstack([(alpha / beta**2) * w0**2, section_response(grid, alpha, beta).real,
                   alpha / w1**2])
    g = np.vstack([(beta - alpha**2) / beta**2 * w0**2,
                   section_response_dc(grid, alpha, beta).real, -beta / w1**2])
    return np.einsum("gk,kij->gij", g, dc), h


def enforce_passivity(alpha, beta, gamma, dc, omega, weight, scale_b, max_iter: int = 20):
    """Perturb the eigenvalues of Gamma_k so lambda_min(Re K_fit(iw)) >= 0 on the dense grid.

    Only the s / d_k parts change (the DC part, hence K(0) = 0, is untouched). With
    Gamma_k = sum_j lambda_kj v_kj v_kj^T and eigenvectors fixed, Re K_fit is linear in the
    lambda_kj; minimise 1/2 ||W sum delta_kj G_k v v^T||^2 over the fit rows subject to, at
    each local minimum w_j of a violation with eigenvector z_j,
    sum delta_kj h_k(w_j) (z_j . v_kj)^2 >= floor - lambda_min(w_j), by SLSQP, iterated.
    Returns (gamma, enforced, min_eig).
    """
    from scipy.optimize import minimize

    r = gamma.shape[1]
    floor, zero = PASSIVITY_FLOOR * scale_b, ZERO_EIG * scale_b
    grid = passivity_grid(omega)
    fixed, hm = hermitian_parts(alpha, beta, gamma, dc, grid)

    def eig(gam):
        re = fixed + np.einsum("gk,kij->gij", hm, gam)
        vals, vecs = np.linalg.eigh(re)
        return vals[:, 0], vecs[:, :, 0]

    per, vecs = eig(gamma)
    if per.min() >= -zero:
        return gamma, False, float(per.min())
    lam, vec = np.linalg.eigh(gamma)  # (m, r), (m, r, r)
    kidx = np.repeat(np.arange(alpha.size), r)
    vmat = np.transpose(vec, (0, 2, 1)).reshape(-1, r)  # rows: eigenvectors
    lam0 = lam.ravel()
    g_s = section_response(omega, alpha, beta)
    iu = np.triu_indices(r)
    design = np.stack([(weight * g_s[:, k])[:, None] * np.outer(v, v)[iu][None, :]
                       for k, v in zip(kidx, vmat, strict=True)], axis=-1)
    design = _real_stack(design.reshape(-1, lam0.size))
    gram = design.T @ design
    gram += 1e-12 * np.trace(gram) / gram.shape[0] * np.eye(gram.shape[0])
    rows, rhs = [], []
    delta = np.zeros(lam0.size)

    def rebuild(d):
        out = np.zeros_like(gamma)
        for k, lv, v in zip(kidx, lam0 + d, vmat, strict=True):
            out[k] += lv * np.outer(v, v)
        return out

    for _ in range(max_iter):
        bad = np.nonzero(per < -zero)[0]
        padded = np.concatenate([[np.inf], per, [np.inf]])
        local = (padded[1:-1] <= padded[:-2]) & (padded[1:-1] <= padded[2:])
        bad = bad[local[bad]]
        bad = bad[np.argsort(per[bad])][:50]
        rows.append(hm[bad][:, kidx] * (vecs[bad] @ vmat.T) ** 2)
        rhs.append(2 * floor - per[bad] + rows[-1] @ delta)
        m_con, r_con = np.vstack(rows), np.concatenate(rhs)
        res = minimize(lambda d: 0.5 * d @ gram @ d, delta, jac=lambda d: gram @ d,
                       constraints=[{"type": "ineq", "fun": lambda d: m_con @ d - r_con,
                                     "jac": lambda d: m_con}],
                       method="SLSQP", options={"maxiter": 300, "ftol": 1e-14})
        delta = res.x
        per, vecs = eig(rebuild(delta))
        if per.min() >= -zero:
            break
    return rebuild(delta), True, float(per.min())


# --------------------------------------------------------------------------------------------
# The fit judged on the responses (rows left^T dK right, `radiation.ResponseWeights`)
# --------------------------------------------------------------------------------------------

#: Weight of the entry rows (the kernel's own least squares) against the response rows.
ENTRY_WEIGHT = 0.1
#: Re-weighting passes of the response rows towards their largest error (a minimax fit).
IRLS_PASSES = 4


def response_effect(left, right, k):
    """left^T K right per row: (n_w, n_o) from left, right (n_w, n_o, r), k (n_w, r, r)."""
    return np.einsum("woa,wab,wob->wo", left, k, right)


def subspace_by_response(omega, k_data, band, left, right, rows_at, allowed):
    """Smallest POD subspace V (`output_subspace` order) whose projection error moves no
    response row by more than ``allowed``: max |left^T (K - P K P) right|, P = V V^T."""
    n = k_data.shape[1]
    u = output_subspace(omega, k_data, band, 0.0)
    kb = k_data[rows_at]
    for r in range(1, n + 1):
        p = u[:, :r] @ u[:, :r].T
        proj = np.einsum("ij,wjk,kl->wil", p, kb, p)
        if np.max(np.abs(response_effect(left, right, kb - proj))) <= allowed:
            return u[:, :r]
    return u


def _limits_design(grid, alpha, beta, n_cols):
    """Re of the design columns on the passivity grid (ends: the w -> 0, inf limits)."""
    w0, w1 = grid[0], grid[-1]
    h = np.vstack([(alpha / beta**2) * w0**2, section_response(grid, alpha, beta).real,
                   alpha / w1**2])
    g = np.vstack([(beta - alpha**2) / beta**2 * w0**2,
                   section_response_dc(grid, alpha, beta).real, -beta / w1**2])
    cols = [h, g[:, :-1] - g[:, -1:]]
    extra = n_cols - h.shape[1] - (g.shape[1] - 1)
    if extra:
        cols.append(np.zeros((h.shape[0], extra)))  # s dA: no real part
    return np.column_stack(cols)


def fit_order_response(omega, k_sub, n_sec, *, band, fit_a_inf, left, right, rhs, rows_at,
                       scale_b, screen: float | None = None, max_iter: int = 40):
    """Sections of one order fitted to what the responses see, passive by construction.

    Poles: as `fit_order` (vector fitting of the compressed kernel). Coefficients theta
    (Gamma_k, M_k with sum M_k = 0, dA; upper triangles) minimise

        ENTRY_WEIGHT^2 ||W (K_fit - K)||^2 / ||W K||^2 + sum_rows |left^T (K_fit - K) right|^2
        / ||rhs||^2,

    the first term the kernel's own weighted least squares (it keeps the entries the
    responses do not see bounded), the second the first-order change of every output
    (`bagwec.frequency.linear.response_sensitivity`), re-weighted IRLS_PASSES times per row
    towards the worst one; then, subject to z_j^T Re K_fit(i w_j) z_j >= floor at the local
    minima w_j of the smallest eigenvalue (eigenvector z_j) on the dense passivity grid, the
    same quadratic is minimised again (`_convex_qp`: qpOASES, exact), adding cuts until no
    eigenvalue on the grid
    is below -ZERO_EIG max ||B|| (Re K_fit >= 0 is convex in theta: the cuts converge).

    Returns a dict as `fit_order` plus ``passivity_margin`` (min eigenvalue / scale_b),
    ``passivity_enforced`` and ``response_error`` (max over rows and frequencies of the
    first-order change), or None if vector fitting fails, or if ``screen`` is given and the
    fit before the passivity cuts already misses it (the cuts only add error).
    """
    found = _poles_and_design(omega, k_sub, n_sec, band, fit_a_inf)
    if found is None:
        return None
    alpha, beta, design, weight, h = found
    r = k_sub.shape[1]
    iu = np.triu_indices(r)
    n_el = iu[0].size
    m = alpha.size
    hw = weight[:, None] * h
    n_co = design.shape[1]
    # theta flattened as theta[c * n_el + e]; entry e of K_fit = sum_c design[:, c] theta[c, e]
    ent = np.kron(weight[:, None] * design, np.eye(n_el))
    ent_rhs = hw.reshape(-1)
    mult = np.where(iu[0] != iu[1], 1.0, 0.0)
    pair = (left[:, :, iu[0]] * right[:, :, iu[1]]
            + mult * left[:, :, iu[1]] * right[:, :, iu[0]])  # (n_w, n_o, n_el)
    resp = np.einsum("wc,woe->woce", design[rows_at], pair).reshape(-1, n_co * n_el)
    resp_rhs = rhs.reshape(-1)
    n_ent, n_resp = np.linalg.norm(ent_rhs), np.linalg.norm(resp_rhs)
    ent_r = _real_stack(ENTRY_WEIGHT * ent / n_ent)
    ent_b = _real_stack(ENTRY_WEIGHT * ent_rhs / n_ent)
    resp_r, resp_b = _real_stack(resp / n_resp), _real_stack(resp_rhs / n_resp)
    n_rows = rhs.shape[1]
    row_w = np.ones(n_rows)

    def normal(row_w):
        ww = np.tile(np.tile(row_w, rhs.shape[0]), 2)
        mat = np.vstack([ent_r, resp_r * ww[:, None]])
        vec = np.concatenate([ent_b, resp_b * ww])
        gram = mat.T @ mat
        gram += 1e-14 * np.trace(gram) / gram.shape[0] * np.eye(gram.shape[0])
        return gram, mat.T @ vec

    def row_errors(th):
        return np.abs(resp @ th - resp_rhs).reshape(rhs.shape)

    for k in range(IRLS_PASSES + 1):
        gram, lin = normal(row_w)
        theta = np.linalg.solve(gram, lin)
        if k < IRLS_PASSES:
            err = row_errors(theta).max(axis=0)
            row_w = row_w * np.sqrt(err / max(float(np.median(err)), 1e-300))
    if screen is not None and row_errors(theta).max() > screen:
        return None
    # passivity: cutting planes on the dense grid
    grid = passivity_grid(omega)
    dg = _limits_design(grid, alpha, beta, n_co)
    floor, zero = PASSIVITY_FLOOR * scale_b, ZERO_EIG * scale_b
    two = np.where(iu[0] != iu[1], 2.0, 1.0)

    def smallest(th):
        vals, vecs = np.linalg.eigh(_triu_to_matrix(dg @ th.reshape(n_co, n_el), r))
        return vals[:, 0], vecs[:, :, 0]

    per, vecs = smallest(theta)
    enforced = bool(per.min() < -zero)
    cuts = []
    for _ in range(max_iter):
        bad = np.nonzero(per < -zero)[0]
        if bad.size == 0:
            break
        padded = np.concatenate([[np.inf], per, [np.inf]])
        local = (padded[1:-1] <= padded[:-2]) & (padded[1:-1] <= padded[2:])
        bad = bad[local[bad]]
        bad = bad[np.argsort(per[bad])][:50]
        for j in bad:
            z = vecs[j]
            cuts.append(np.kron(dg[j], two * z[iu[0]] * z[iu[1]]))
        theta = _convex_qp(gram, lin, np.array(cuts), 2 * floor)
        if theta is None:
            return None  # the QP failed at this order: the caller tries the next one
        per, vecs = smallest(theta)
    gamma, dc, d_a_inf = _sections(theta.reshape(n_co, n_el), m, r, fit_a_inf)
    margin = float(per.min()) / scale_b
    return {"alpha": alpha, "beta": beta, "gamma": gamma, "dc": dc, "d_a_inf": d_a_inf,
            "passivity_enforced": enforced,
            "passivity_margin": 0.0 if abs(margin) < ZERO_EIG else margin,
            "response_error": float(row_errors(theta).max())}


def _convex_qp(gram, lin, con, lower):
    """argmin 1/2 t^T gram t - lin^T t subject to con t >= lower: qpOASES (CasADi), an
    active-set method exact to round-off (a strictly convex QP has one solution, so the fit
    does not depend on the solver's path or on the BLAS threads). The Hessian is scaled to
    a unit largest diagonal. High orders reach condition numbers of 2e14, where qpOASES can
    run out of working-set changes: then the QP is solved again with a ridge of 1e-12, and
    then with qpOASES's own regularisation as well. Returns None if all three fail."""
    import casadi as ca

    n = gram.shape[0]
    scale = float(np.max(np.abs(np.diag(gram))))
    a = ca.DM(con)
    for ridge, regularise in ((0.0, False), (1e-12, False), (1e-12, True)):
        h = ca.DM(0.5 * (gram + gram.T) / scale + ridge * np.eye(n))
        with _stdout_silenced():  # qpOASES prints its licence notice on every construction
            solver = ca.conic("fit_qp", "qpoases", {"h": h.sparsity(), "a": a.sparsity()},
                              {"printLevel": "none", "error_on_fail": False,
                               "enableRegularisation": regularise,
                               "terminationTolerance": 1e-12})
            sol = solver(h=h, g=ca.DM(-lin / scale), a=a,
                         lba=ca.DM.ones(con.shape[0]) * lower, uba=ca.DM.inf(con.shape[0]),
                         lbx=-ca.DM.inf(n), ubx=ca.DM.inf(n))
        if solver.stats()["success"]:
            return np.asarray(sol["x"]).ravel()
    return None


@contextlib.contextmanager
def _stdout_silenced():
    """Python's sys.stdout (where CasADi sends its plugins' messages) and file descriptor 1
    to the null device for the block: printed there, they would break ``--json`` output.
    Where fd 1 cannot be duplicated only sys.stdout is redirected."""
    import io

    sys.stdout.flush()
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            saved = os.dup(1)
        except OSError:
            yield
            return
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)
