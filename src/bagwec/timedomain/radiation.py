"""Radiation impulse responses and the MIMO state-space model of the Cummins equation.

Cummins' equation for generalized coordinates q (n modes):
  (M + A_inf) q'' + int_0^t K(t - tau) q'(tau) dtau + C q = F_exc(t),
with the retardation kernel and its transfer function (Ogilvie 1964)
  K(t) = (2 / pi) int_0^inf B(w) cos(w t) dw,
  K(iw) = int_0^inf K(t) e^{-iwt} dt = B(w) + i w (A(w) - A_inf),
  A(w) - A_inf = -(1 / w) int_0^inf K(t) sin(w t) dt,   B(w) = int_0^inf K(t) cos(w t) dt.

The memory integral is replaced by x' = a x + b q', mu = c x (mu ~ int K q'; the radiation
force is -A_inf q'' - mu).  The fit (`fit_radiation`) is a common-pole MIMO rational model

  K_fit(s) = V [ sum_k (Gamma_k s + beta_k M_k) / (s^2 + alpha_k s + beta_k) ] V^T,
  alpha_k, beta_k > 0,  sum_k M_k = 0,

with real symmetric r x r matrices Gamma_k, M_k and an orthonormal V (n x r).  Why this form:
- V spans the dominant mode-space directions of the kernel over the band (a POD of the
  weighted K(iw) matrices; r is the smallest meeting a quarter of the error target): for the
  axisymmetric device B(w) has rank ~1 (one propagating wave mode) and K is nearly low rank,
  so this is the MIMO state reduction (2 r states per section instead of 2 n);
- common poles for all pairs (vector fitting, Gustavsen & Semlyen 1999, relaxed form of
  Gustavsen 2006, QR-compressed over the leading singular responses; unstable poles are
  reflected, real poles are paired into overdamped sections) keep K_ij = K_ji exactly
  (symmetric Gamma_k, M_k) and the state count low;
- alpha_k, beta_k > 0: every pole is stable; relative degree 1 per section: D = 0;
  sum_k M_k = 0 imposed in the least squares (by elimination): K_fit(0) = 0 exactly;
- Re K_fit(iw) = V [sum_k h_k(w) Gamma_k + g_k(w) M_k] V^T with h_k = alpha_k w^2 / |d_k|^2
  >= 0, so passivity (Hermitian part PSD, checked on a dense grid and at w -> 0, inf) is
  enforced by perturbing the eigenvalues of Gamma_k (eigenvectors kept, M_k untouched so
  K(0) = 0 holds) with the smallest weighted change of K_fit: a small quadratic programme.
  A pure s / d_k form (M_k = 0) would make passivity trivial but cannot fit the float kernel
  (5 % error at any order, against 0.5 % with M_k).
The fit is judged in the frequency domain, not by R^2 on K(t). On the kernel alone
(``response=None``): rel(w) = ||K_fit(iw) - K(iw)||_F / ||K(iw)||_F over the wave band
(default periods 0.6-4 s). With `ResponseWeights` (what `bagwec.workflow.case` uses): on
what the device's outputs see of K, the first-order changes left^T dK right of every output
of the linear model (`bagwec.frequency.linear.response_sensitivity`, Y x = F's adjoint):
the Frobenius error is dominated by float heave, and a fit within 1 % of it moved the
outputs by up to 0.68 % of their peaks and the power by 1.17 %; on the rows they are within
0.17 % and 0.08 % (README, Radiation). The subspace, the coefficients (with the kernel's
least squares as a regulariser, passive by cutting planes, `vectorfit.fit_order_response`)
and the order are then chosen on the rows.

A_inf: by default (``fit_added_mass_inf=True``) a correction dA to the database's A_inf is
fitted with the poles (a term s dA), because A_inf from a different solve (deep water, or
capytaine's randomised finite-depth Prony) adds i w dA to K and breaks strict properness.
The state space comes with the A_inf it was fitted with (`RadiationStateSpace.added_mass_inf`):
use that one in the mass matrix.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from bagwec.timedomain import vectorfit as vf

__all__ = [
    "fourier_integral_linear", "impulse_response", "damping_from_impulse_response",
    "added_mass_from_impulse_response", "StateSpace", "RadiationStateSpace", "FitReport",
    "RadiationFit", "fit_radiation", "fit_database", "froude_scale_fit", "relative_error",
    "passivity_check", "wave_band", "tail_coefficients", "ResponseWeights",
    "EntryJudgement", "causality_deviation", "ENTRY_TOLERANCE", "NEGLIGIBLE_EFFECT",
    "judge_entries",
]

#: The goal for every entry of K a fit retains: max_band |K_fit,ij - K_ij| <=
#: ENTRY_TOLERANCE max_band |K_ij|, its own size (`EntryJudgement`; reported, not enforced).
ENTRY_TOLERANCE = 0.05
#: An entry whose whole value moves no output row by more than this (relative to the
#: output's peak) is left out of that judgement: even a 100 % error of it would stay 20
#: times below the 0.2 % the responses are accepted at.
NEGLIGIBLE_EFFECT = 1e-4


def wave_band(period_min: float = 0.6, period_max: float = 4.0) -> tuple[float, float]:
    """Angular-frequency band [2 pi / period_max, 2 pi / period_min] [rad/s]."""
    if not 0 < period_min < period_max:
        raise ValueError(f"need 0 < period_min < period_max, got {period_min}, {period_max}")
    return 2 * np.pi / period_max, 2 * np.pi / period_min


def _q_odd(y: np.ndarray) -> np.ndarray:
    """(sin y - y cos y) / y^2, stable near 0 (series y/3 - y^3/30)."""
    small = np.abs(y) < 1e-2
    ys = np.where(small, 1.0, y)
    return np.where(small, y / 3 - y**3 / 30, (np.sin(ys) - ys * np.cos(ys)) / ys**2)


def fourier_integral_linear(x, f, t, kind: str = "cos") -> np.ndarray:
    """Exact integral of a piecewise-linear f against cos(t x) or sin(t x) (Filon type).

    I(t) = int_{x_0}^{x_N} f(x) cos(t x) dx  (or sin), f linear between the samples. On a
    segment of centre c and half width h, with mean f_c and slope s:
      cos: 2 h f_c cos(ct) sinc(ht) - 2 s sin(ct) h^2 q(ht),
      sin: 2 h f_c sin(ct) sinc(ht) + 2 s cos(ct) h^2 q(ht),  q(y) = (sin y - y cos y)/y^2,
    exact for every t (no aliasing however coarse the grid is against 1/t).

    Parameters
    ----------
    x : array_like, shape (n_x,)
        Increasing abscissae [rad/s or s].
    f : array_like, shape (n_x, ...)
        Samples (any trailing shape).
    t : array_like, shape (n_t,)
        Conjugate variable [s or rad/s].
    kind : {"cos", "sin"}

    Returns
    -------
    numpy.ndarray, shape (n_t, ...)
    """
    if kind not in ("cos", "sin"):
        raise ValueError(f"kind must be 'cos' or 'sin', got {kind!r}")
    x = np.asarray(x, dtype=float)
    f = np.asarray(f, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if x.ndim != 1 or x.size < 2 or np.any(np.diff(x) <= 0):
        raise ValueError("x must be 1-D, increasing, with at least 2 points")
    if f.shape[0] != x.size:
        raise ValueError(f"f has {f.shape[0]} samples along axis 0, x has {x.size}")
    c = 0.5 * (x[1:] + x[:-1])
    h = 0.5 * np.diff(x)
    f2 = f.reshape(x.size, -1)
    f_mean = 0.5 * (f2[1:] + f2[:-1])
    slope = np.diff(f2, axis=0) / (2 * h)[:, None]
    ht = np.outer(t, h)  # (n_t, n_seg)
    ct = np.outer(t, c)
    sinc = np.sinc(ht / np.pi)
    if kind == "cos":
        w_mean = 2 * h * np.cos(ct) * sinc
        w_slope = -2 * h**2 * np.sin(ct) * _q_odd(ht)
    else:
        w_mean = 2 * h * np.sin(ct) * sinc
        w_slope = 2 * h**2 * np.cos(ct) * _q_odd(ht)
    out = w_mean @ f_mean + w_slope @ slope
    return out.reshape((t.size,) + f.shape[1:])


def tail_coefficients(omega: np.ndarray, damping: np.ndarray, fraction: float = 0.15):
    """c2, c4 of B(w) ~ c2 / w^2 + c4 / w^4, least squares on the last `fraction` of points."""
    m = max(3, int(np.ceil(fraction * omega.size)))
    w = omega[-m:]
    design = np.column_stack([w**-2.0, w**-4.0])
    coef = np.linalg.lstsq(design, damping[-m:].reshape(m, -1), rcond=None)[0]
    return coef[0].reshape(damping.shape[1:]), coef[1].reshape(damping.shape[1:])


def _tail_integral(w_end: float, power: float, t: np.ndarray) -> np.ndarray:
    """int_W^inf w^-p cos(w t) dw for t >= 0 (QAWF Fourier quadrature; W^(1-p)/(p-1) at 0)."""
    from scipy.integrate import quad

    out = np.empty(t.size)
    for i, ti in enumerate(np.abs(t)):
        if ti == 0:
            out[i] = w_end ** (1 - power) / (power - 1)
        else:
            out[i] = quad(lambda w: w**-power, w_end, np.inf, weight="cos", wvar=ti,
                          limlst=200)[0]
    return out


def impulse_response(omega, damping, t, *, tail: str = "asymptotic"):
    """Radiation impulse responses K(t) = (2 / pi) int_0^inf B(w) cos(w t) dw, all mode pairs.

    B is linear between the database points, B(0) = 0 (radiated power vanishes as w -> 0) is
    prepended when omega[0] > 0, and beyond the last frequency W the tail
    B(w) = c2 / w^2 + c4 / w^4 (the asymptotic expansion of a strictly proper rational kernel,
    Re K(iw) ~ -K'(0+) / w^2; c2, c4 fitted per mode pair to the last 15 % of the points) is
    integrated with Fourier quadrature, so K(0+) = (2/pi) int B dw is not biased by the
    truncation (the tail adds (2/pi) (c2 / W + c4 / (3 W^3)) at t = 0).

    Parameters
    ----------
    omega : array_like, shape (n_w,)
        Increasing frequencies, > 0 [rad/s].
    damping : array_like, shape (n_w, n, n)
        Radiation damping B(w) [kg/s or generalized].
    t : array_like, shape (n_t,)
        Times >= 0 [s].
    tail : {"asymptotic", "none"}
        High-frequency tail model.

    Returns
    -------
    K : numpy.ndarray, shape (n_t, n, n)
        K(t) [N/m/s = kg/s^2 or generalized].
    tail_fraction : float
        Share of the tail in ||K(0+)||_F [-] (0 when ``tail="none"``).
    """
    omega = np.asarray(omega, dtype=float)
    damping = np.asarray(damping, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if damping.shape[0] != omega.size:
        raise ValueError(f"damping has {damping.shape[0]} frequencies, omega has {omega.size}")
    if np.any(omega <= 0):
        raise ValueError(f"omega must be > 0, got min {omega.min()}")
    if tail not in ("asymptotic", "none"):
        raise ValueError(f"tail must be 'asymptotic' or 'none', got {tail!r}")
    w = np.concatenate([[0.0], omega])
    b = np.concatenate([np.zeros((1,) + damping.shape[1:]), damping])
    k = fourier_integral_linear(w, b, t, "cos")
    share = 0.0
    if tail == "asymptotic":
        c2, c4 = tail_coefficients(omega, damping)
        tail_k = (np.multiply.outer(_tail_integral(omega[-1], 2.0, t), c2)
                  + np.multiply.outer(_tail_integral(omega[-1], 4.0, t), c4))
        share = float(np.linalg.norm(tail_k[0]) / max(np.linalg.norm(k[0] + tail_k[0]), 1e-300))
        k = k + tail_k
    return 2.0 / np.pi * k, share


def damping_from_impulse_response(t, kernel, omega) -> np.ndarray:
    """Ogilvie: B(w) = int_0^inf K(t) cos(w t) dt (K linear between samples, 0 after t_end).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Times from 0 [s].
    kernel : array_like, shape (n_t, ...)
        K(t).
    omega : array_like, shape (n_w,)
        Frequencies [rad/s].

    Returns
    -------
    numpy.ndarray, shape (n_w, ...)
    """
    return fourier_integral_linear(t, kernel, omega, "cos")


def added_mass_from_impulse_response(t, kernel, omega) -> np.ndarray:
    """Ogilvie: A(w) - A_inf = -(1 / w) int_0^inf K(t) sin(w t) dt, shape (n_w, ...)."""
    omega = np.asarray(omega, dtype=float)
    if np.any(omega <= 0):
        raise ValueError("omega must be > 0")
    s = fourier_integral_linear(t, kernel, omega, "sin")
    return -s / omega.reshape((-1,) + (1,) * (s.ndim - 1))


def causality_deviation(omega, added_mass, damping, band) -> tuple[np.ndarray, np.ndarray]:
    """How far each entry's BEM data is from any causal kernel (Kramers-Kronig, Ogilvie).

    A causal K(t) ties A(w) to B(w): with K(t) = (2/pi) int B cos (`impulse_response`, the
    w^-2, w^-4 tail beyond the data) and a(w) = -(1/w) int K(t) sin(w t) dt
    (`added_mass_from_impulse_response`), A(w) - a(w) must be a constant, A_inf. With c_ij
    the mean of A_ij - a_ij over the band (the Ogilvie A_inf), the deviation is

        dev_ij = max_band w |A_ij(w) - a_ij(w) - c_ij|   [kg/s, as K],

    the part of K_ij(iw) = B + i w (A - A_inf) no causal kernel (of any order, with any
    A_inf) has: a fit cannot match the entry better than about this. K(t) is sampled over
    4 pi / omega[0] with steps 0.14 / omega[-1] (case M: the same figures to 1e-3 with twice
    the length or half the step).

    Returns (dev, c): (n, n) each, c the Ogilvie A_inf.
    """
    omega = np.asarray(omega, dtype=float)
    a = np.asarray(added_mass, dtype=float)
    b = np.asarray(damping, dtype=float)
    t_end, dt = 4 * np.pi / omega[0], 0.14 / omega[-1]
    t = np.linspace(0.0, t_end, int(np.ceil(t_end / dt)) + 1)
    kernel, _ = impulse_response(omega, b, t)
    a_kk = added_mass_from_impulse_response(t, kernel, omega)
    sel = (omega >= band[0] * (1 - 1e-9)) & (omega <= band[1] * (1 + 1e-9))
    shift = a[sel] - a_kk[sel]
    c = shift.mean(axis=0)
    return np.max(np.abs(omega[sel][:, None, None] * (shift - c)), axis=0), c


@dataclass(frozen=True)
class EntryJudgement:
    """Which entries of K the ENTRY_TOLERANCE goal applies to, and why the others are left out.

    Each entry's size is that of the data's causal kernel, size_ij = max_band |B_ij + i w
    (A_ij - c_ij)| with c the Ogilvie A_inf (`causality_deviation`): a property of the
    data, not of the A_inf a fit chose (the database's deep-water A_inf makes the entries
    of the deep cylinder up to 6 times larger than that, all of it i w dA_inf). Entry
    (i, j) (K is symmetric) is left out when
    - its data is not causal to the tolerance: ``deviation`` > tolerance x size; no causal
      fit can come within it; or
    - its whole value moves no output row by more than ``negligible`` of the output's peak
      (``whole``: max over the rows' frequencies and outputs of |(l_i r_j + l_j r_i) K_ij|,
      `ResponseWeights`): even a 100 % error of it is 20 times below the response target.
    The other entries are retained and reported against ``tolerance`` (`bagwec fit`). The
    fit is not made on them: weighted by them as well (case M, subspace 4), the
    unconstrained fit meets them (5 sections: within 2.9 %, rows 7.4e-4), but the passive
    fit closest to it by the cutting planes of `vectorfit.fit_order_response` is 42-77 %
    off (4-8 sections). B(w) of these axisymmetric bodies is nearly rank 1 (one propagating
    wave), on the edge of the positive semi-definite cone: a passive fit must keep
    Re K_fit >= 0 in every direction off b(w), and the unconstrained fits dip below by 1e-5
    to 4e-4 of the largest B within the data, as much as the whole entries of the weakly
    radiating modes. The variants that came closer (4.6-8.5 % with 32-48 states, erratic)
    are in the README (Radiation).
    """

    size: np.ndarray = field(repr=False)
    whole: np.ndarray = field(repr=False)
    deviation: np.ndarray = field(repr=False)
    tolerance: float = ENTRY_TOLERANCE
    negligible: float = NEGLIGIBLE_EFFECT

    @property
    def causality(self) -> np.ndarray:
        """deviation / size [-] (0 where the size is 0)."""
        return np.divide(self.deviation, self.size, out=np.zeros_like(self.size),
                         where=self.size > 0)

    @property
    def retained(self) -> np.ndarray:
        """(n, n) bool, symmetric."""
        return (self.whole > self.negligible) & (self.causality <= self.tolerance)

    def reason(self, i: int, j: int) -> str | None:
        """Why entry (i, j) is left out, or None if it is retained."""
        res = self.causality[i, j]
        if res > self.tolerance:
            return (f"not causal to {self.tolerance:.0%}: its A(w) and the A(w) "
                    f"Kramers-Kronig gives from its B(w) differ by {res:.1%} of its size, "
                    "so no causal fit can come within the tolerance")
        if self.whole[i, j] <= self.negligible:
            return (f"negligible: its whole value moves no output by more than "
                    f"{self.whole[i, j]:.2g} of the output's peak (limit "
                    f"{self.negligible:g})")
        return None


@dataclass(frozen=True)
class ResponseWeights:
    """What the device's responses see of the kernel: rows left^T dK(iw) right.

    Row o at frequency w is the first-order change of one output (relative to its own peak)
    when K(iw) changes by dK (`bagwec.frequency.linear.response_sensitivity`): the radiation
    fit is made and judged on these rows (`fit_radiation`).

    Attributes
    ----------
    omega : numpy.ndarray, shape (n_w,)
        [rad/s]; every one a frequency of the data the fit is made on.
    left, right : numpy.ndarray, shape (n_w, n_o, n)
        [1/(kg/s)] and [-] so that left^T dK right is dimensionless.
    dofs : tuple of str
        The n modes of the columns.
    labels : tuple of str
        Name of each row (``output@setting``).
    """

    omega: np.ndarray = field(repr=False)
    left: np.ndarray = field(repr=False)
    right: np.ndarray = field(repr=False)
    dofs: tuple = ()
    labels: tuple = ()

    def __post_init__(self):
        n_w, n_o, n = np.shape(self.left)
        if np.shape(self.right) != (n_w, n_o, n) or np.shape(self.omega) != (n_w,):
            raise ValueError(f"ResponseWeights: left {np.shape(self.left)}, right "
                             f"{np.shape(self.right)} and omega {np.shape(self.omega)} do not "
                             "match")
        if len(self.dofs) != n:
            raise ValueError(f"ResponseWeights: {len(self.dofs)} dofs for {n} columns")
        if not (np.all(np.isfinite(self.left)) and np.all(np.isfinite(self.right))):
            raise ValueError("ResponseWeights: non-finite sensitivities")

    def on(self, dofs) -> ResponseWeights:
        """The rows restricted to ``dofs`` (modes the fit keeps)."""
        names = list(self.dofs)
        missing = [d for d in dofs if d not in names]
        if missing:
            raise ValueError(f"ResponseWeights: no sensitivity for modes {missing}")
        idx = [names.index(d) for d in dofs]
        return replace(self, left=self.left[:, :, idx], right=self.right[:, :, idx],
                       dofs=tuple(dofs))

    def froude_to_model(self, length_ratio: float, density_ratio: float) -> ResponseWeights:
        """The same rows for the model-scale kernel: w_m = w S^0.5, K_p = r S^2.5 K_m."""
        s, r = float(length_ratio), float(density_ratio)
        return replace(self, omega=self.omega * s**0.5, left=self.left * r * s**2.5)

    def effect(self, delta_k) -> np.ndarray:
        """left^T dK right, shape (n_w, n_o), for dK (n_w, n, n) at ``omega``."""
        return vf.response_effect(self.left, self.right, delta_k)


@dataclass(frozen=True)
class StateSpace:
    """A radiation memory model x' = a x + b q', mu = c x on named modes.

    The one state-space type of the radiation memory: the nonlinear model
    (`bagwec.timedomain.hydrodynamics`) takes any `StateSpace`; a fitted one is a
    `RadiationStateSpace`, which adds the sections it was realised from.

    Attributes
    ----------
    a : numpy.ndarray, shape (n_x, n_x)
        State matrix [1/s, 1/s^2].
    b : numpy.ndarray, shape (n_x, n)
        Input matrix (input: generalized velocities q').
    c : numpy.ndarray, shape (n, n_x)
        Output matrix (output: memory force mu; the radiation force is -A_inf q'' - mu).
    added_mass_inf : numpy.ndarray, shape (n, n)
        A_inf that goes with the memory model [kg or generalized]: use it in the mass matrix.
    dofs : tuple of str
        Mode names of the n inputs / outputs.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    added_mass_inf: np.ndarray
    dofs: tuple = ()

    @property
    def n_states(self) -> int:
        """Number of states."""
        return self.a.shape[0]

    def realised_transfer(self, omega) -> np.ndarray:
        """K(iw) = c (iw - a)^-1 b of the matrices, shape (n_w, n, n)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        a, b, c = (np.asarray(m, dtype=float) for m in (self.a, self.b, self.c))
        eye = np.eye(a.shape[0])
        return np.array([c @ np.linalg.solve(1j * om * eye - a, b) for om in w]).reshape(
            w.size, c.shape[0], b.shape[1])

    def transfer(self, omega) -> np.ndarray:
        """K(iw), shape (n_w, n, n) (here: `realised_transfer`)."""
        return self.realised_transfer(omega)

    def poles(self) -> np.ndarray:
        """Eigenvalues of `a` [rad/s]."""
        return np.linalg.eigvals(self.a) if self.n_states else np.zeros(0, complex)


@dataclass(frozen=True, kw_only=True)
class RadiationStateSpace(StateSpace):
    """A fitted `StateSpace`, realised from common-pole second-order sections.

    Per section k the states are x1, x2 (r each): x1' = x2, x2' = -beta_k x1 - alpha_k x2 +
    V^T q', mu += V (beta_k M_k x1 + Gamma_k x2) (mu ~ int K(t - tau) q'(tau) dtau).

    Attributes
    ----------
    a, b, c, added_mass_inf, dofs
        As in `StateSpace`; ``added_mass_inf`` is the A_inf the kernel was fitted with.
    alpha, beta : numpy.ndarray, shape (n_sections,)
        Section denominators s^2 + alpha s + beta [rad/s, rad^2/s^2].
    gamma, dc : numpy.ndarray, shape (n_sections, n, n)
        V Gamma_k V^T and V M_k V^T (sum of dc = 0).
    """

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray = field(repr=False)
    dc: np.ndarray = field(repr=False)

    def transfer(self, omega) -> np.ndarray:
        """K_fit(iw) from the sections (closed form, equal to `realised_transfer`)."""
        return vf.transfer(np.atleast_1d(np.asarray(omega, dtype=float)), self.alpha,
                           self.beta, self.gamma, self.dc)

    def impulse_response(self, t) -> np.ndarray:
        """K_fit(t) = c e^{a t} b, shape (n_t, n, n) (per-section closed form)."""
        g_s, g_b = vf.section_impulse(np.asarray(t, dtype=float), self.alpha, self.beta)
        return (np.einsum("tk,kij->tij", g_s, self.gamma)
                + np.einsum("tk,kij->tij", g_b, self.dc))


@dataclass(frozen=True)
class FitReport:
    """Quality of a radiation fit over the wave band.

    Attributes
    ----------
    order : int
        Number of common second-order sections (poles = 2 * order).
    n_states : int
        States of the realisation (2 * subspace_rank * order).
    max_rel_error, mean_rel_error : float
        max / mean over the band of ||K_fit - K||_F / ||K||_F [-].
    passivity_margin : float
        min over a dense grid (4000 points, omega_min / 20 .. 20 omega_max, plus the w -> 0
        and w -> inf limits) of the smallest eigenvalue of V^T Re K_fit(iw) V (the Hermitian
        part on the fitted subspace; on its orthogonal complement Re K_fit is exactly 0),
        divided by max_w ||B(w)||_2 [-]; >= 0 means passive (|values| < 1e-12: round-off, 0).
    stable : bool
        All poles in the open left half plane.
    passivity_enforced : bool
        Whether the eigenvalue perturbation was needed.
    states_per_mode : float
        n_states / n_modes: the common-pole MIMO model shares its states between all modes
        (a per-mode count is not meaningful); see `subspace_rank`.
    subspace_rank : int
        r, the dimension of the mode subspace V (2 r states per section).
    band : tuple
        (omega_min, omega_max) of the error measure [rad/s].
    a_inf_correction : float
        ||A_inf_fit - A_inf_db||_F / ||A_inf_db||_F [-].
    response_error : float or None
        With `ResponseWeights`: the largest first-order change of any output row (relative
        to its peak; power rows scaled so 2/3 of the value is 0.2 %) over the rows'
        frequencies [-]; None for a fit made on the kernel alone.
    method : str
        "common-pole" (`fit_radiation`) or "spectral-factor" (`bagwec.timedomain.spectral`;
        ``order`` is then its number of sections, 4 states each).
    """

    order: int
    n_states: int
    max_rel_error: float
    mean_rel_error: float
    passivity_margin: float
    stable: bool
    passivity_enforced: bool
    states_per_mode: float
    subspace_rank: int
    band: tuple
    a_inf_correction: float
    dofs: tuple = ()
    response_error: float | None = None
    method: str = "common-pole"

    def as_dict(self) -> dict:
        """Plain types for JSON."""
        return {"order": self.order, "n_states": self.n_states,
                "max_rel_error": self.max_rel_error, "mean_rel_error": self.mean_rel_error,
                "passivity_margin": self.passivity_margin, "stable": self.stable,
                "passivity_enforced": self.passivity_enforced,
                "states_per_mode": self.states_per_mode, "subspace_rank": self.subspace_rank,
                "band_rad_s": list(self.band), "a_inf_correction": self.a_inf_correction,
                "response_error": self.response_error, "method": self.method}


@dataclass(frozen=True)
class RadiationFit:
    """A fitted state space, its report and the data it was fitted to (in its coordinates)."""

    state_space: RadiationStateSpace
    report: FitReport
    omega: np.ndarray
    added_mass: np.ndarray
    damping: np.ndarray
    #: Modes of the database left out of the fit, each (name, reason).
    dropped: tuple = ()
    #: The rows the fit was made on (`ResponseWeights`, fit modes), or None.
    response: ResponseWeights | None = None

    def fitted_coefficients(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """A_fit(w) = A_inf,fit - Im K_fit(iw) / w... precisely: from K(iw) = B(w) + i w (A(w)
        - A_inf), B_fit = Re K_fit(iw) and A_fit = A_inf,fit + Im K_fit(iw) / w on the fitted
        modes, shape (n_w, n, n) each: the added mass and damping the time-domain models
        realise."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        k = self.state_space.transfer(w)
        a_inf = np.asarray(self.state_space.added_mass_inf, dtype=float)
        return a_inf[None] + np.imag(k) / w[:, None, None], np.real(k)

    def entry_errors(self, band=None) -> dict:
        """The fit judged entry by entry over the band (default `report.band`).

        For every mode pair (i, j): size_ij = max_w |K_ij(iw)| of the data's causal kernel
        (K = B + i w (A - c), c the Ogilvie A_inf, `EntryJudgement`) and error_ij = max_w
        |K_fit,ij(iw) + i w A_inf,fit,ij - B_ij - i w A_ij| / size_ij, each entry by its own
        size, not the matrix's (the difference does not depend on how the fit split A into
        A_inf and K). With the fit's `ResponseWeights` also
        - effect_ij: the largest first-order change of any output row (relative to its peak)
          that the error of the pair (i, j), (j, i) alone causes, max over the rows'
          frequencies of |(l_i r_j + l_j r_i) dK_ij| (i != j; l_i r_i on the diagonal);
        - the `EntryJudgement` (``judgement``): which entries the ENTRY_TOLERANCE goal
          applies to (``retained``) and why the others are left out (``reasons``,
          {(i, j): text}).
        Without rows these are None. Returns ``size``, ``error``, ``effect``,
        ``judgement``, ``retained``, ``reasons`` and ``dofs``.
        """
        lo, hi = self.report.band if band is None else band
        sel = (self.omega >= lo * (1 - 1e-9)) & (self.omega <= hi * (1 + 1e-9))
        w = self.omega[sel]
        a_inf = np.asarray(self.state_space.added_mass_inf, dtype=float)
        k_ref = self.damping[sel] + 1j * w[:, None, None] * (self.added_mass[sel] - a_inf)
        k_fit = self.state_space.transfer(w)
        judgement, size, _ = judge_entries(self.omega, self.added_mass, self.damping,
                                           (lo, hi), self.response)
        diff = np.max(np.abs(k_fit - k_ref), axis=0)
        error = np.divide(diff, size, out=np.zeros_like(diff), where=size > 0)
        effect = retained = reasons = None
        if self.response is not None:
            rw = self.response
            idx = _frequency_index(self.omega, rw.omega)
            wr = self.omega[idx]
            dk = self.state_space.transfer(wr) - (
                self.damping[idx] + 1j * wr[:, None, None] * (self.added_mass[idx] - a_inf))
            effect = np.max(np.abs(_pair_weights(rw) * dk[:, None]), axis=(0, 1))
            retained = judgement.retained
            reasons = {(int(i), int(j)): judgement.reason(i, j)
                       for i, j in zip(*np.nonzero(~retained))}
        return {"size": size, "error": error, "effect": effect, "judgement": judgement,
                "retained": retained, "reasons": reasons,
                "dofs": tuple(self.state_space.dofs)}


def _pair_weights(rw: ResponseWeights) -> np.ndarray:
    """(n_w, n_o, n, n): |(l_i r_j + l_j r_i)| weights of entry (i, j) (l_i r_i on the diagonal)."""
    pair = np.einsum("woi,woj->woij", rw.left, rw.right)
    pair = pair + np.swapaxes(pair, 2, 3)
    n = pair.shape[2]
    pair[:, :, np.arange(n), np.arange(n)] *= 0.5
    return pair


def judge_entries(omega, added_mass, damping, band, response=None):
    """Each entry's own size and its `EntryJudgement`, from the data alone.

    size_ij = max_band |B_ij + i w (A_ij - c_ij)| (c the Ogilvie A_inf, `causality_deviation`);
    with `ResponseWeights` the judgement's ``whole`` is max over the rows' frequencies and
    outputs of |(l_i r_j + l_j r_i) K_ij| of that causal kernel. Returns (judgement or None
    without rows, size (n, n), c (n, n)).
    """
    omega = np.asarray(omega, dtype=float)
    lo, hi = band
    sel = (omega >= lo * (1 - 1e-9)) & (omega <= hi * (1 + 1e-9))
    w = omega[sel]
    deviation, c = causality_deviation(omega, added_mass, damping, (lo, hi))
    size = np.max(np.abs(damping[sel] + 1j * w[:, None, None] * (added_mass[sel] - c)), axis=0)
    if response is None:
        return None, size, c
    idx = _frequency_index(omega, response.omega)
    wr = omega[idx]
    k_c = damping[idx] + 1j * wr[:, None, None] * (added_mass[idx] - c)
    whole = np.max(np.abs(_pair_weights(response) * k_c[:, None]), axis=(0, 1))
    judgement = EntryJudgement(size=size, whole=np.maximum(whole, whole.T),
                               deviation=np.maximum(deviation, deviation.T))
    return judgement, size, c


def _frequency_index(omega, wanted) -> np.ndarray:
    """Indices of ``wanted`` in ``omega`` (to 1e-9 relative)."""
    idx = np.searchsorted(omega, np.asarray(wanted) * (1 - 1e-9))
    idx = np.minimum(idx, omega.size - 1)
    if not np.allclose(omega[idx], wanted, rtol=1e-9, atol=0):
        raise ValueError("ResponseWeights.omega: every frequency must be one of the data's")
    return idx


def relative_error(k_fit: np.ndarray, k_ref: np.ndarray) -> np.ndarray:
    """rel(w) = ||K_fit(iw) - K(iw)||_F / ||K(iw)||_F, shape (n_w,)."""
    num = np.linalg.norm((k_fit - k_ref).reshape(k_ref.shape[0], -1), axis=1)
    den = np.linalg.norm(k_ref.reshape(k_ref.shape[0], -1), axis=1)
    if np.any(den == 0):
        raise ValueError("K(iw) is zero at some frequency of the band: relative error undefined")
    return num / den


def passivity_check(ss: RadiationStateSpace, omega_grid) -> tuple[float, np.ndarray]:
    """Smallest eigenvalue of Re K_fit(iw) on a grid, and of its w -> 0, inf limits.

    Returns
    -------
    min_eig : float
        min over the grid of lambda_min(Re K_fit(iw)) [kg/s or generalized].
    per_omega : numpy.ndarray, shape (n_w,)
    """
    re = np.real(ss.transfer(omega_grid))
    per = np.linalg.eigvalsh(0.5 * (re + np.swapaxes(re, 1, 2)))[:, 0]
    return float(per.min()), per


def _check_matrices(omega, added_mass, damping, added_mass_inf):
    omega = np.asarray(omega, dtype=float)
    a = np.asarray(added_mass, dtype=float)
    b = np.asarray(damping, dtype=float)
    if omega.ndim != 1 or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
        raise ValueError("omega must be 1-D, increasing and > 0")
    if a.ndim == 1:
        a, b = a[:, None, None], b[:, None, None]
    n = a.shape[1]
    if a.shape != (omega.size, n, n) or b.shape != a.shape:
        raise ValueError(f"added_mass and damping must have shape ({omega.size}, n, n), got "
                         f"{a.shape}, {b.shape}")
    for name, arr in (("added_mass", a), ("radiation_damping", b)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} has non-finite values")
    if added_mass_inf is None:
        a_inf = a[-1].copy()
    else:
        a_inf = np.asarray(added_mass_inf, dtype=float).reshape(n, n)
    sym = lambda m: 0.5 * (m + np.swapaxes(m, -1, -2))  # noqa: E731
    return omega, sym(a), sym(b), sym(a_inf)


def fit_radiation(omega, added_mass, damping, added_mass_inf=None, *, transform=None,
                  dofs=None, band=None, max_rel_error: float = 0.02, max_order: int = 30,
                  fit_added_mass_inf: bool = True, response: ResponseWeights | None = None,
                  max_response_error: float = 1.5e-3) -> RadiationFit:
    """Fit the MIMO state space of K(s) = B(w) + i w (A(w) - A_inf), order chosen automatically.

    The mode subspace V is the smallest meeting max_rel_error / 4; then orders 1, 2, ...
    sections are tried and the first whose fit, after passivity enforcement, meets
    ``max_rel_error`` over the band is returned. If none does up to ``max_order``, the most
    accurate one is returned (check ``report.max_rel_error``).

    Parameters
    ----------
    omega : array_like, shape (n_w,)
        BEM frequencies [rad/s].
    added_mass, damping : array_like, shape (n_w, n_b, n_b)
        A(w), B(w) on the database modes [kg, kg/s or generalized].
    added_mass_inf : array_like, shape (n_b, n_b), optional
        A_inf (default A at the last frequency); corrected if ``fit_added_mass_inf``.
    transform : array_like, shape (n_b, n_q), optional
        Jacobian T of the database modes w.r.t. the model coordinates q: the fit is done on
        A_q = T^T A T, B_q = T^T B T.
    dofs : sequence of str, optional
        Names of the fitted coordinates.
    band : (float, float), optional
        Error band [rad/s] (default periods 0.6-4 s).
    max_rel_error : float
        Target of max_w rel(w) [-].
    max_order : int
        Largest number of sections tried.
    fit_added_mass_inf : bool
        Fit a correction of A_inf (term s dA) with the kernel.
    response : ResponseWeights, optional
        The fit judged where it matters. Then the subspace V is the smallest whose
        projection moves no response row by more than max_response_error / 4, the
        coefficients are fitted to the rows and the kernel together, passive by construction
        (`vectorfit.fit_order_response`), and the order is the first whose largest
        first-order row change is <= ``max_response_error`` (``max_rel_error`` is then only
        reported). Every entry is judged against its own size (`RadiationFit.entry_errors`,
        `EntryJudgement`), not fitted to it. Its modes must include ``dofs``.
    max_response_error : float
        Target of the response rows [-] (default 1.5e-3: below the 0.2 % of the peak the
        exact frequency-model check `bagwec.validation.analysis.fit_response_errors`
        accepts, which differs from the first-order rows by up to 20 %).

    Returns
    -------
    RadiationFit
    """
    omega, a, b, a_inf = _check_matrices(omega, added_mass, damping, added_mass_inf)
    if transform is not None:
        tr = np.asarray(transform, dtype=float)
        if tr.ndim != 2 or tr.shape[0] != a.shape[1]:
            raise ValueError(f"transform must have shape ({a.shape[1]}, n_q), got {tr.shape}")
        a = np.einsum("ip,wij,jq->wpq", tr, a, tr)
        b = np.einsum("ip,wij,jq->wpq", tr, b, tr)
        a_inf = tr.T @ a_inf @ tr
    n = a.shape[1]
    dofs = tuple(dofs) if dofs is not None else tuple(f"q{i}" for i in range(n))
    if len(dofs) != n:
        raise ValueError(f"dofs has {len(dofs)} names for {n} coordinates")
    band = wave_band() if band is None else (float(band[0]), float(band[1]))
    if not (omega[0] <= band[0] < band[1] <= omega[-1] * (1 + 1e-9)):
        raise ValueError(f"band {band} rad/s must lie inside the data [{omega[0]}, {omega[-1]}]")
    if not 0 < max_rel_error < 1:
        raise ValueError(f"max_rel_error must be in (0, 1), got {max_rel_error}")
    if not 1 <= max_order <= 200:
        raise ValueError(f"max_order must be in [1, 200], got {max_order}")
    k_data = b + 1j * omega[:, None, None] * (a - a_inf[None])
    if response is not None:
        if transform is not None:
            raise ValueError("response: the rows are on the database modes; not with transform")
        if not 0 < max_response_error < 1:
            raise ValueError(f"max_response_error must be in (0, 1), got {max_response_error}")
        return _fit_on_responses(omega, a, b, a_inf, k_data, response.on(dofs), dofs, band,
                                 max_order, fit_added_mass_inf, max_response_error)
    v = vf.output_subspace(omega, k_data, band, 0.25 * max_rel_error)
    k_sub = np.einsum("ia,wij,jb->wab", v, k_data, v)
    in_band = (omega >= band[0] * (1 - 1e-9)) & (omega <= band[1] * (1 + 1e-9))
    scale_b = float(np.max(np.linalg.norm(b, ord=2, axis=(1, 2))))
    best = None
    for order in range(1, max_order + 1):
        cand = vf.fit_order(omega, k_sub, order, band=band, fit_a_inf=fit_added_mass_inf)
        if cand is None:
            continue
        a_inf_fit = a_inf + v @ cand["d_a_inf"] @ v.T
        k_ref = b + 1j * omega[:, None, None] * (a - a_inf_fit[None])

        def error(c):
            k_fit = np.einsum("ia,wab,jb->wij", v, vf.transfer(
                omega, c["alpha"], c["beta"], c["gamma"], c["dc"]), v)
            return vf.rel_error(k_fit[in_band], k_ref[in_band])

        err = error(cand)
        cand.update(a_inf=a_inf_fit, max_rel_error=float(err.max()),
                    mean_rel_error=float(err.mean()), passivity_enforced=False)
        if err.max() <= max_rel_error or order == max_order:
            weight = vf.fit_weights(omega, k_sub, band)[0]
            gam, enforced, min_eig = vf.enforce_passivity(
                cand["alpha"], cand["beta"], cand["gamma"], cand["dc"], omega, weight, scale_b)
            cand.update(gamma=gam, passivity_enforced=enforced)
            err = error(cand)
            margin = min_eig / scale_b
            cand.update(max_rel_error=float(err.max()), mean_rel_error=float(err.mean()),
                        passivity_margin=0.0 if abs(margin) < vf.ZERO_EIG else margin)
        if best is None or cand["max_rel_error"] < best["max_rel_error"]:
            best = cand
        if cand["max_rel_error"] <= max_rel_error and cand.get("passivity_margin", -1) >= 0:
            best = cand
            break
    if best is None:
        raise RuntimeError("fit_radiation: vector fitting failed at every order")
    if "passivity_margin" not in best:  # the best order was not the checked one
        weight = vf.fit_weights(omega, k_sub, band)[0]
        gam, enforced, min_eig = vf.enforce_passivity(
            best["alpha"], best["beta"], best["gamma"], best["dc"], omega, weight, scale_b)
        best.update(gamma=gam, passivity_enforced=enforced,
                    passivity_margin=min_eig / scale_b)
    ss = _realise(best, v, dofs)
    report = _report(best, ss, a_inf, band, dofs, v.shape[1])
    return RadiationFit(state_space=ss, report=report, omega=omega, added_mass=a, damping=b)


def _fit_on_responses(omega, a, b, a_inf, k_data, response, dofs, band, max_order,
                      fit_a_inf, target) -> RadiationFit:
    """The `fit_radiation` path with `ResponseWeights` (see there)."""
    idx = _frequency_index(omega, response.omega)
    left, right = response.left, response.right
    v = vf.subspace_by_response(omega, k_data, band, left, right, idx, 0.25 * target)
    k_sub = np.einsum("ia,wij,jb->wab", v, k_data, v)
    lt = np.einsum("woi,ia->woa", left, v)
    rt = np.einsum("woi,ia->woa", right, v)
    rhs = response.effect(k_data[idx])
    in_band = (omega >= band[0] * (1 - 1e-9)) & (omega <= band[1] * (1 + 1e-9))
    scale_b = float(np.max(np.linalg.norm(b, ord=2, axis=(1, 2))))
    best, closest = None, None
    for order in range(1, max_order + 1):
        cand = vf.fit_order_response(omega, k_sub, order, band=band, fit_a_inf=fit_a_inf,
                                     left=lt, right=rt, rhs=rhs, rows_at=idx,
                                     scale_b=scale_b,
                                     screen=None if order == max_order else target)
        if cand is None:
            continue
        if cand["passivity_margin"] < 0:
            # an order that meets the rows only by leaving the passive set: higher orders
            # have more of that freedom and cost more (measured: case M at a target of
            # 5e-4 reached it at order 9, 90 states, non-passive after 40 cuts in 74 s)
            closest = (order, cand["response_error"])
            break
        a_inf_fit = a_inf + v @ cand["d_a_inf"] @ v.T
        k_ref = b + 1j * omega[:, None, None] * (a - a_inf_fit[None])
        k_fit = np.einsum("ia,wab,jb->wij", v, vf.transfer(
            omega, cand["alpha"], cand["beta"], cand["gamma"], cand["dc"]), v)
        err = vf.rel_error(k_fit[in_band], k_ref[in_band])
        cand.update(a_inf=a_inf_fit, max_rel_error=float(err.max()),
                    mean_rel_error=float(err.mean()))
        if best is None or cand["response_error"] < best["response_error"]:
            best = cand
        if cand["response_error"] <= target:
            best = cand
            break
    if best is None:
        detail = ("" if closest is None else f" (order {closest[0]} reaches "
                  f"{closest[1]:.3g} but is not passive)")
        raise ValueError(f"max_response_error = {target:g}: no passive radiation fit meets "
                         f"it{detail}; the default 1.5e-3 is met by the reference cases "
                         "with 18-24 states")
    ss = _realise(best, v, dofs)
    report = replace(_report(best, ss, a_inf, band, dofs, v.shape[1]),
                     response_error=float(best["response_error"]))
    return RadiationFit(state_space=ss, report=report, omega=omega, added_mass=a, damping=b,
                        response=response)


def _realise(cand: dict, v: np.ndarray, dofs: tuple) -> RadiationStateSpace:
    """Block-diagonal real realisation, 2 r states per section (see `RadiationStateSpace`)."""
    n, r = v.shape
    m = cand["alpha"].size
    nx = 2 * r * m
    a = np.zeros((nx, nx))
    b = np.zeros((nx, n))
    c = np.zeros((n, nx))
    eye = np.eye(r)
    for k in range(m):
        i = 2 * r * k
        a[i:i + r, i + r:i + 2 * r] = eye
        a[i + r:i + 2 * r, i:i + r] = -cand["beta"][k] * eye
        a[i + r:i + 2 * r, i + r:i + 2 * r] = -cand["alpha"][k] * eye
        b[i + r:i + 2 * r] = v.T
        c[:, i:i + r] = v @ (cand["beta"][k] * cand["dc"][k])
        c[:, i + r:i + 2 * r] = v @ cand["gamma"][k]
    full = lambda x: np.einsum("ia,kab,jb->kij", v, x, v)  # noqa: E731
    return RadiationStateSpace(a=a, b=b, c=c, added_mass_inf=cand["a_inf"],
                               alpha=cand["alpha"].copy(), beta=cand["beta"].copy(),
                               gamma=full(cand["gamma"]), dc=full(cand["dc"]), dofs=dofs)


def _report(cand, ss, a_inf_db, band, dofs, rank) -> FitReport:
    den = np.linalg.norm(a_inf_db)
    corr = float(np.linalg.norm(cand["a_inf"] - a_inf_db) / den) if den > 0 else 0.0
    stable = bool(np.all(cand["alpha"] > 0) and np.all(cand["beta"] > 0)
                  and np.all(ss.poles().real < 0))
    return FitReport(order=int(cand["alpha"].size), n_states=ss.n_states,
                     max_rel_error=float(cand["max_rel_error"]),
                     mean_rel_error=float(cand["mean_rel_error"]),
                     passivity_margin=float(cand["passivity_margin"]), stable=stable,
                     passivity_enforced=bool(cand["passivity_enforced"]),
                     states_per_mode=ss.n_states / max(len(dofs), 1), subspace_rank=int(rank),
                     band=band, a_inf_correction=corr, dofs=dofs)


def fit_database(ds, *, transform=None, dofs=None, drop_negligible: float = 1e-6,
                 cache: bool = True, **kwargs) -> RadiationFit:
    """`fit_radiation` on an xarray database (paper convention, see `bagwec.hydro.bem`).

    Without ``transform``, modes whose added-mass diagonal max_w |A_ii| is below
    ``drop_negligible`` times the largest diagonal are dropped (they carry no radiation).

    Parameters
    ----------
    ds : xarray.Dataset
        ``added_mass``, ``radiation_damping`` (omega, influenced_dof, radiating_dof) and
        optionally ``added_mass_inf`` (influenced_dof, radiating_dof).
    transform : array_like, shape (n_b, n_q), optional
        Jacobian of the database modes w.r.t. the model coordinates.
    dofs : sequence of str, optional
        Names of the model coordinates (with ``transform``).
    drop_negligible : float
        Relative threshold for dropping modes [-].
    cache : bool
        Return a fit of the same inputs made earlier in this process.
    **kwargs
        Passed to `fit_radiation`.

    A Froude-scaled database (attributes ``froude_length_ratio`` S and
    ``froude_density_ratio`` r, `bagwec.hydro.bem.froude_scale_database`) is fitted in the
    units of the model it was scaled from and the fit is scaled back (`froude_scale_fit`;
    ``band`` is taken at full scale): the fit's least-squares and passivity steps have
    absolute tolerances, so a direct fit of the scaled numbers differs from the model's by
    about 1e-5 of K, and the prototype's time-domain model would not be the exact Froude
    image of the model's.

    Fits are kept in this process (up to 32, by a hash of the database's arrays and of the
    arguments): the same database and arguments give the same `RadiationFit` object
    (``cache=False``: fit again, e.g. to time it).
    """
    key = _fit_key(ds, transform, dofs, drop_negligible, kwargs)
    if cache and key in _FITS:
        return _FITS[key]
    fit = _fit_database(ds, transform=transform, dofs=dofs, drop_negligible=drop_negligible,
                        **kwargs)
    if len(_FITS) >= _FITS_MAX:
        _FITS.pop(next(iter(_FITS)))
    _FITS[key] = fit
    return fit


#: Fits made in this process, by a hash of everything they depend on (`_fit_key`): a fit
#: costs seconds, and every command, batch run and test assembles the same cases again.
_FITS: dict = {}
_FITS_MAX = 32


def _fit_key(ds, transform, dofs, drop_negligible, kwargs) -> str:
    """sha256 of the database arrays, the attributes that change the fit and the arguments."""
    import hashlib

    h = hashlib.sha256()
    names = ["added_mass", "radiation_damping", "added_mass_inf"]
    for name in names:
        if name in ds:
            h.update(name.encode())
            h.update(np.ascontiguousarray(ds[name].transpose(*sorted(ds[name].dims)).values,
                                          dtype=float).tobytes())
    h.update(np.ascontiguousarray(ds["omega"].values, dtype=float).tobytes())
    h.update(repr([str(v) for v in ds["radiating_dof"].values]).encode())
    h.update(repr([ds.attrs.get(k) for k in ("froude_length_ratio",
                                             "froude_density_ratio")]).encode())
    if transform is not None:
        h.update(np.ascontiguousarray(transform, dtype=float).tobytes())
    h.update(repr((None if dofs is None else list(dofs), drop_negligible)).encode())
    for k in sorted(kwargs):
        v = kwargs[k]
        if isinstance(v, ResponseWeights):
            for arr in (v.omega, v.left, v.right):
                h.update(np.ascontiguousarray(arr).tobytes())
            h.update(repr((v.dofs, v.labels)).encode())
        else:
            h.update(repr((k, v)).encode())
    return h.hexdigest()


def _fit_database(ds, *, transform=None, dofs=None, drop_negligible: float = 1e-6,
                  **kwargs) -> RadiationFit:
    """`fit_database` without the memo."""
    a = ds["added_mass"].transpose("omega", "influenced_dof", "radiating_dof").values
    b = ds["radiation_damping"].transpose("omega", "influenced_dof", "radiating_dof").values
    a_inf = None
    if "added_mass_inf" in ds:
        a_inf = ds["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
    names = [str(v) for v in ds["radiating_dof"].values]
    dropped = ()
    if transform is None:
        diag = np.max(np.abs(np.diagonal(a, axis1=1, axis2=2)), axis=0)
        keep = np.nonzero(diag >= drop_negligible * diag.max())[0]
        kept = set(keep.tolist())
        dropped = tuple(
            (names[i], f"added-mass diagonal max_w |A_ii| = {diag[i]:.3g} is below "
                       f"{drop_negligible:g} of the largest ({diag.max():.3g}): it carries no "
                       "radiation")
            for i in range(len(names)) if i not in kept)
        a, b = a[:, keep][:, :, keep], b[:, keep][:, :, keep]
        a_inf = None if a_inf is None else a_inf[np.ix_(keep, keep)]
        dofs = [names[i] for i in keep]
    omega = ds["omega"].values
    response = kwargs.get("response")
    if response is not None and transform is None:
        response = kwargs["response"] = response.on(dofs)
    if transform is None and "froude_length_ratio" in ds.attrs:
        s_len = float(ds.attrs["froude_length_ratio"])
        r_rho = float(ds.attrs.get("froude_density_ratio", 1.0))
        mass, damp = r_rho * s_len**3, r_rho * s_len**2.5
        if kwargs.get("band") is not None:
            kwargs["band"] = tuple(float(w) * s_len**0.5 for w in kwargs["band"])
        if response is not None:
            kwargs["response"] = response.froude_to_model(s_len, r_rho)
        fit = fit_radiation(omega * s_len**0.5, a / mass, b / damp,
                            None if a_inf is None else a_inf / mass, dofs=dofs, **kwargs)
        fit = replace(froude_scale_fit(fit, length_ratio=s_len, density_ratio=r_rho),
                      response=response)
    else:
        fit = fit_radiation(omega, a, b, a_inf, transform=transform, dofs=dofs, **kwargs)
    return replace(fit, dropped=dropped) if dropped else fit


def froude_scale_fit(fit: RadiationFit, *, length_ratio: float,
                     density_ratio: float) -> RadiationFit:
    """The Froude image of a radiation fit: K_p(i w / S^0.5) = r S^2.5 K_m(i w).

    With K(iw) = B(w) + i w (A(w) - A_inf) [kg/s] ~ rho L^2.5 g^0.5 and the sections
    G_k(iw) = i w / (beta_k - w^2 + i alpha_k w), P_k = beta_k / (beta_k - w^2 + i alpha_k w):
    alpha_k x S^-0.5, beta_k x S^-1 (so P_k is unchanged and G_k x S^0.5 at the scaled
    frequency), Gamma_k x r S^2, M_k (dc) x r S^2.5, A_inf x r S^3. In the realisation
    (x1' = x2, x2' = -beta x1 - alpha x2 + V^T q', mu = V (beta M x1 + Gamma x2)) the
    -beta and -alpha blocks of ``a`` take those factors, ``b`` is unchanged and the x1 and
    x2 columns of ``c`` take r S^1.5 and r S^2. Any other realisation (the spectral
    factor's): a x S^-0.5, b unchanged, c x r S^2.

    Parameters
    ----------
    fit : RadiationFit
        A fit of the model-scale database (e.g. `fit_database`).
    length_ratio, density_ratio : float
        S and r = rho_prototype / rho_model.
    """
    s, r = float(length_ratio), float(density_ratio)
    ss = fit.state_space
    report = replace(fit.report, band=tuple(float(w) / s**0.5 for w in fit.report.band))
    if not isinstance(ss, RadiationStateSpace):
        # any realisation: K_p(s / S^0.5) = c_p (s/S^0.5 - a/S^0.5)^-1 b_p = r S^2.5 K_m(s)
        # with a_p = a / S^0.5, b_p = b, c_p = r S^2 c
        scaled = StateSpace(a=np.asarray(ss.a, dtype=float) / s**0.5,
                            b=np.array(ss.b, dtype=float),
                            c=np.asarray(ss.c, dtype=float) * r * s**2,
                            added_mass_inf=np.asarray(ss.added_mass_inf) * r * s**3,
                            dofs=ss.dofs)
        return replace(fit, state_space=scaled, report=report, omega=fit.omega / s**0.5,
                       added_mass=fit.added_mass * r * s**3,
                       damping=fit.damping * r * s**2.5)
    a, c = np.array(ss.a, dtype=float), np.array(ss.c, dtype=float)
    rank = fit.report.subspace_rank
    for k in range(ss.alpha.size):
        i = 2 * rank * k
        lower = slice(i + rank, i + 2 * rank)
        a[lower, i:i + rank] /= s
        a[lower, i + rank:i + 2 * rank] /= s**0.5
        c[:, i:i + rank] *= r * s**1.5
        c[:, i + rank:i + 2 * rank] *= r * s**2
    scaled = RadiationStateSpace(a=a, b=np.array(ss.b, dtype=float), c=c,
                                 added_mass_inf=np.asarray(ss.added_mass_inf) * r * s**3,
                                 alpha=ss.alpha / s**0.5, beta=ss.beta / s,
                                 gamma=ss.gamma * r * s**2, dc=ss.dc * r * s**2.5,
                                 dofs=ss.dofs)
    return RadiationFit(state_space=scaled, report=report, omega=fit.omega / s**0.5,
                        added_mass=fit.added_mass * r * s**3, damping=fit.damping * r * s**2.5)
