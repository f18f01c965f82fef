"""Numerical core of `bagwec.radiation`: vector fitting, section gains, truncation, passivity.

Private: the public entry point is `bagwec.radiation.fit_radiation` (whose docstring states
the model and why). Shapes: n_w frequencies, n modes, n_el = n (n + 1) / 2 upper-triangle
pairs, n_sec sections s / (s^2 + alpha s + beta).
"""

from __future__ import annotations

import numpy as np

#: Target of the enforcement at violating points: lambda_min >= PASSIVITY_FLOOR * max ||B||.
PASSIVITY_FLOOR = 1e-9
#: Eigenvalues within ZERO_EIG * max ||B|| of 0 are round-off zeros: a Hermitian part with
#: fewer rank-one components than modes has an exact null space that eigh returns as +-1e-16.
ZERO_EIG = 1e-12


def section_response(omega: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """G_k(iw) = iw / (beta_k - w^2 + i alpha_k w), shape (n_w, n_sec)."""
    w = np.asarray(omega, dtype=float)[:, None]
    return 1j * w / (beta[None, :] - w**2 + 1j * alpha[None, :] * w)


def section_impulse(t: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Inverse Laplace transform of s / (s^2 + alpha s + beta), shape (n_t, n_sec).

    With roots r1,2 = (-alpha +- sqrt(alpha^2 - 4 beta)) / 2:
    g(t) = (r1 e^{r1 t} - r2 e^{r2 t}) / (r1 - r2), or e^{r t} (1 + r t) for a double root.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
    disc = np.sqrt((alpha**2 - 4 * beta).astype(complex))
    r1, r2 = (-alpha + disc) / 2, (-alpha - disc) / 2
    double = np.abs(disc) < 1e-7 * np.sqrt(beta)
    d = np.where(double, 1.0, r1 - r2)
    g = (r1 * np.exp(r1 * t) - r2 * np.exp(r2 * t)) / d
    r = -alpha / 2
    g_double = np.exp(r * t) * (1 + r * t)
    return np.where(double[None, :], g_double, g.real).real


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


def _components(gamma: np.ndarray) -> list:
    """Eigen-components (k, lambda, v) of every section gain Gamma_k."""
    comps = []
    for k, g in enumerate(gamma):
        lam, vec = np.linalg.eigh(g)
        comps += [(k, float(lam[j]), vec[:, j].copy()) for j in range(lam.size)]
    return comps


def _component_design(g_sec, comps, iu, weight):
    """Real-stacked weighted design matrix of the components' unit gains, (2 n_w n_el, n_c)."""
    cols = []
    for k, _, v in comps:
        vv = np.outer(v, v)[iu]
        cols.append((weight[:, None] * g_sec[:, k][:, None] * vv[None, :]).ravel())
    m = np.column_stack(cols)
    return np.concatenate([m.real, m.imag])


def fit_order(omega, a, b, a_inf, n_sec, *, band, target, headroom, fit_a_inf):
    """One order: poles, gains, rank truncation, passivity; dict of the candidate or None."""
    n = a.shape[1]
    iu = np.triu_indices(n)
    k_data = b + 1j * omega[:, None, None] * (a - a_inf[None])  # (n_w, n, n)
    h = k_data[:, iu[0], iu[1]]  # (n_w, n_el)
    norm = np.linalg.norm(k_data.reshape(omega.size, -1), axis=1)
    in_band = (omega >= band[0] * (1 - 1e-9)) & (omega <= band[1] * (1 + 1e-9))
    floor = 0.05 * norm.max()
    weight = np.where(in_band, 1.0, 0.3) / np.maximum(norm, floor)
    # compress the columns (real combinations) for the pole identification
    hw = weight[:, None] * h
    u, sv, vt = np.linalg.svd(_real_stack(hw), full_matrices=False)
    keep = max(1, int(np.sum(sv > 1e-7 * sv[0])))
    keep = min(keep, 3 * n_sec + 2, h.shape[1])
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
    g_sec = section_response(omega, alpha, beta)  # (n_w, n_sec)
    design = np.column_stack([g_sec, 1j * omega]) if fit_a_inf else g_sec
    lhs = _real_stack(weight[:, None] * design)
    rhs = _real_stack(weight[:, None] * h)
    coef = np.linalg.lstsq(lhs, rhs, rcond=None)[0]  # (n_sec [+1], n_el)
    gamma = _triu_to_matrix(coef[:alpha.size], n)
    d_a_inf = _triu_to_matrix(coef[alpha.size], n) if fit_a_inf else np.zeros((n, n))
    a_inf_fit = a_inf + d_a_inf
    k_ref = b + 1j * omega[:, None, None] * (a - a_inf_fit[None])
    h_ref = k_ref[:, iu[0], iu[1]]
    comps = _components(gamma)
    comps = _truncate(comps, g_sec, h_ref, k_ref, iu, weight, in_band, headroom * target, n)
    scale_b = np.max(np.linalg.norm(b, ord=2, axis=(1, 2)))
    comps, enforced = _enforce_passivity(comps, alpha, beta, g_sec, iu, weight, omega,
                                         scale_b, n)
    k_fit = _k_from_components(comps, g_sec, n)
    err = _rel(k_fit[in_band], k_ref[in_band])
    margin = _min_eig(comps, alpha, beta, omega, n)[0] / scale_b
    margin = 0.0 if abs(margin) < ZERO_EIG else margin
    return {"alpha": alpha, "beta": beta, "components": comps, "a_inf": a_inf_fit,
            "max_rel_error": float(err.max()), "mean_rel_error": float(err.mean()),
            "passivity_margin": margin, "passive": margin >= 0,
            "passivity_enforced": enforced}


def _k_from_components(comps, g_sec, n):
    out = np.zeros((g_sec.shape[0], n, n), dtype=complex)
    for k, lam, v in comps:
        out += lam * g_sec[:, k][:, None, None] * np.outer(v, v)[None]
    return out


def _rel(k_fit, k_ref):
    num = np.linalg.norm((k_fit - k_ref).reshape(k_ref.shape[0], -1), axis=1)
    return num / np.linalg.norm(k_ref.reshape(k_ref.shape[0], -1), axis=1)


def _refit_gains(comps, g_sec, h_ref, iu, weight):
    """Least-squares gains lambda of fixed components (eigenvectors kept)."""
    if not comps:
        return comps
    design = _component_design(g_sec, comps, iu, weight)
    rhs = np.concatenate([(weight[:, None] * h_ref).real.ravel(),
                          (weight[:, None] * h_ref).imag.ravel()])
    lam = np.linalg.lstsq(design, rhs, rcond=None)[0]
    return [(k, float(lam_j), v) for (k, _, v), lam_j in zip(comps, lam, strict=True)]


def _truncate(comps, g_sec, h_ref, k_ref, iu, weight, in_band, allowed, n):
    """Fewest components (largest |lambda| / alpha first) whose refitted error <= allowed."""
    peak = np.array([abs(lam) * np.max(np.abs(g_sec[:, k])) for k, lam, _ in comps])
    order = np.argsort(peak)[::-1]
    ranked = [comps[i] for i in order]

    def error(m):
        sub = _refit_gains(ranked[:m], g_sec, h_ref, iu, weight)
        return _rel(_k_from_components(sub, g_sec, n)[in_band], k_ref[in_band]).max(), sub

    full_err, full = error(len(ranked))
    if full_err > allowed:
        return full
    lo, hi, best = 1, len(ranked), full
    while lo < hi:
        mid = (lo + hi) // 2
        err, sub = error(mid)
        if err <= allowed:
            hi, best = mid, sub
        else:
            lo = mid + 1
    if len(best) != lo:
        best = error(lo)[1]
    return best


def _h_matrix(alpha, beta, grid):
    """h_k(w) = Re G_k(iw) >= 0 on the grid plus the w -> 0 and w -> inf limits (scaled)."""
    h = section_response(grid, alpha, beta).real
    w0, w1 = grid[0], grid[-1]
    low = (alpha / beta**2) * w0**2  # h_k ~ alpha w^2 / beta^2 as w -> 0
    high = alpha / w1**2  # h_k ~ alpha / w^2 as w -> inf
    return np.vstack([low, h, high])


def _passivity_grid(omega):
    return np.geomspace(omega[0] / 20, omega[-1] * 20, 4000)


def _min_eig(comps, alpha, beta, omega, n):
    hm = _h_matrix(alpha, beta, _passivity_grid(omega))
    re = np.zeros((hm.shape[0], n, n))
    for k, lam, v in comps:
        re += lam * hm[:, k][:, None, None] * np.outer(v, v)[None]
    vals, vecs = np.linalg.eigh(re)
    return float(vals[:, 0].min()), vals[:, 0], vecs[:, :, 0], hm


def _enforce_passivity(comps, alpha, beta, g_sec, iu, weight, omega, scale_b, n,
                       max_iter: int = 20):
    """Perturb component gains so lambda_min(Re K_fit) >= floor on the dense grid.

    min 1/2 ||W sum_c delta_c G_k(c) v_c v_c^T||^2 subject to, at every violating grid point
    j with eigenvector z_j: sum_c h_k(c)(w_j) (z_j . v_c)^2 delta_c >= floor - lambda_min_j.
    Solved by SLSQP; constraints accumulate over the iterations. If it fails, components
    with negative gains are removed (all Gamma_k PSD is sufficient for passivity).
    """
    from scipy.optimize import minimize

    floor = PASSIVITY_FLOOR * scale_b
    zero = ZERO_EIG * scale_b
    lam_min, per, vecs, hm = _min_eig(comps, alpha, beta, omega, n)
    if lam_min >= -zero or not comps:
        return comps, False
    design = _component_design(g_sec, comps, iu, weight)
    gram = design.T @ design
    gram += 1e-12 * np.trace(gram) / gram.shape[0] * np.eye(gram.shape[0])
    vmat = np.array([v for _, _, v in comps])  # (n_c, n)
    kidx = np.array([k for k, _, _ in comps])
    lam0 = np.array([lam for _, lam, _ in comps])
    rows, rhs = [], []
    delta = np.zeros(lam0.size)
    for _ in range(max_iter):
        bad = np.nonzero(per < -zero)[0]
        if bad.size == 0:
            break
        # one constraint per violation region: the local minima of lambda_min(w)
        padded = np.concatenate([[np.inf], per, [np.inf]])
        local = (padded[1:-1] <= padded[:-2]) & (padded[1:-1] <= padded[2:])
        bad = bad[local[bad]]
        bad = bad[np.argsort(per[bad])][:50]
        proj = (vecs[bad] @ vmat.T) ** 2  # (n_bad, n_c)
        rows.append(hm[bad][:, kidx] * proj)
        rhs.append(2 * floor - per[bad] + (rows[-1] @ delta))
        m_con, r_con = np.vstack(rows), np.concatenate(rhs)
        res = minimize(lambda d: 0.5 * d @ gram @ d, delta, jac=lambda d: gram @ d,
                       constraints=[{"type": "ineq", "fun": lambda d: m_con @ d - r_con,
                                     "jac": lambda d: m_con}],
                       method="SLSQP", options={"maxiter": 300, "ftol": 1e-14})
        delta = res.x
        new = [(k, lam + dl, v) for (k, lam, v), dl in zip(comps, delta, strict=True)]
        lam_min, per, vecs, hm = _min_eig(new, alpha, beta, omega, n)
        if lam_min >= -zero:
            return new, True
    psd = [(k, lam, v) for k, lam, v in comps if lam > 0]
    return psd, True
