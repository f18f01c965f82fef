"""Regular and irregular long-crested seas and the wave excitation forces they produce.

Time convention (the paper's): a component of amplitude a, frequency w and phase phi has the
elevation eta(t) = a cos(w t + phi) = Re(a e^{i(w t + phi)}) at the device axis (x = 0), and
the excitation force on mode j is F_j(t) = Re(a X_j(w) e^{i(w t + phi)}), X_j the BEM
excitation force per unit amplitude in the e^{+iwt} convention.

An irregular sea is a sum of components on the equally spaced grid w_k = k dw with amplitudes
a_k = sqrt(2 S(w_k) dw) (deterministic amplitudes, random phases from `bagwec.timedomain.rng`), so
  eta(t) = sum_k a_k cos(w_k t + phi_k),
which repeats after 2 pi / dw: dw is chosen so that this repeat period exceeds the simulation
length.  Spectra follow DNV-RP-C205 (sec. 3.5.5): Pierson-Moskowitz
  S_PM(w) = 5/16 Hs^2 w_p^4 w^-5 exp(-5/4 (w / w_p)^-4),
and JONSWAP
  S_J(w) = A_gamma S_PM(w) gamma^exp(-0.5 ((w - w_p) / (sigma w_p))^2),
  A_gamma = 1 - 0.287 ln(gamma),  sigma = 0.07 for w <= w_p, 0.09 for w > w_p.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from bagwec.timedomain.rng import random_phases

__all__ = [
    "REPEAT_FACTOR", "JONSWAP_BAND", "jonswap_band",
    "pierson_moskowitz_spectrum", "jonswap_spectrum",
    "RegularWave", "WaveComponents", "irregular_wave", "jonswap_wave", "interpolate_excitation",
    "spectral_moment", "excitation_impulse_response",
    "SpectrumShape", "spectrum_shape", "iec_spectrum", "energy_fraction", "energy_flux",
]

#: Repeat period of an irregular realisation over its nominal duration: dw = 2 pi /
#: (REPEAT_FACTOR duration), so the record does not repeat within the run (the FMU's C uses
#: the same factor, written into its generated parameter header).
REPEAT_FACTOR = 1.05
#: The JONSWAP band in multiples of the peak frequency w_p (`jonswap_band`).
JONSWAP_BAND = (0.5, 5.0)


def _positive(name: str, value: float, upper: float = np.inf) -> float:
    value = float(value)
    if not (0.0 < value < upper):
        raise ValueError(f"{name} must be in (0, {upper}), got {value}")
    return value


def pierson_moskowitz_spectrum(omega, hs: float, tp: float) -> np.ndarray:
    """Pierson-Moskowitz spectrum, DNV-RP-C205 eq. 3.5.5.1.

    S_PM(w) = 5/16 Hs^2 w_p^4 w^-5 exp(-5/4 (w / w_p)^-4),  w_p = 2 pi / Tp.

    Parameters
    ----------
    omega : array_like
        Angular frequencies >= 0 [rad/s] (S = 0 at w = 0).
    hs : float
        Significant wave height Hs = 4 sqrt(m0) [m].
    tp : float
        Peak period [s].

    Returns
    -------
    numpy.ndarray
        Spectral density [m^2 s/rad].
    """
    return jonswap_spectrum(omega, hs, tp, gamma=1.0)


def jonswap_spectrum(omega, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectrum, DNV-RP-C205 eq. 3.5.5.4 with its normalising factor A_gamma.

    S_J(w) = A_gamma S_PM(w) gamma^exp(-0.5 ((w - w_p) / (sigma w_p))^2),
    A_gamma = 1 - 0.287 ln(gamma),  sigma = 0.07 (w <= w_p), 0.09 (w > w_p).
    DNV gives the shape for 3.6 <= Tp / sqrt(Hs) <= 5 [s/m^0.5]; A_gamma makes m0 close to
    Hs^2 / 16 (within about 1% for 1 <= gamma <= 7).

    Parameters
    ----------
    omega : array_like
        Angular frequencies >= 0 [rad/s].
    hs : float
        Significant wave height [m].
    tp : float
        Peak period [s].
    gamma : float
        Peak enhancement factor, 1 <= gamma <= 10 [-] (1 gives Pierson-Moskowitz).

    Returns
    -------
    numpy.ndarray
        Spectral density [m^2 s/rad].
    """
    hs = _positive("hs", hs)
    tp = _positive("tp", tp)
    if not 1.0 <= float(gamma) <= 10.0:
        raise ValueError(f"gamma must be in [1, 10], got {gamma}")
    omega = np.asarray(omega, dtype=float)
    if np.any(omega < 0):
        raise ValueError(f"omega must be >= 0, got min {omega.min()}")
    wp = 2 * np.pi / tp
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s_pm = np.where(omega > 0, 5.0 / 16.0 * hs**2 * wp**4 * omega**-5.0
                        * np.exp(-1.25 * (omega / wp) ** -4.0), 0.0)
    sigma = np.where(omega <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-0.5 * ((omega - wp) / (sigma * wp)) ** 2)
    return (1.0 - 0.287 * np.log(gamma)) * s_pm * peak


def spectral_moment(omega, spectrum, order: int = 0) -> float:
    """m_n = int w^n S(w) dw by the trapezoidal rule [m^2 rad^n / s^n]."""
    omega = np.asarray(omega, dtype=float)
    return float(np.trapezoid(omega**order * np.asarray(spectrum, dtype=float), omega))


@dataclass(frozen=True)
class SpectrumShape:
    """Period ratios and normalisation of a JONSWAP shape (gamma = 1: Bretschneider / PM).

    All from the spectrum itself, integrated numerically over 0 < w < inf (`spectrum_shape`).

    Attributes
    ----------
    gamma : float
        Peak enhancement factor [-].
    te_over_tp : float
        Energy period over peak period, Te / Tp = m_{-1} / m0 / Tp [-] (IEC TS 62600-100).
    tz_over_tp : float
        Zero-crossing period over peak period, Tz / Tp = 2 pi sqrt(m0 / m2) / Tp [-].
    hs_factor : float
        `jonswap_spectrum`'s ``hs`` parameter that gives Hm0 = 4 sqrt(m0) = 1 m [-]
        (1 / (4 sqrt(m0)) for hs = 1; A_gamma makes it close to 1).
    """

    gamma: float
    te_over_tp: float
    tz_over_tp: float
    hs_factor: float


@functools.lru_cache(maxsize=64)
def spectrum_shape(gamma: float = 3.3) -> SpectrumShape:
    """Te / Tp, Tz / Tp and the Hm0 normalisation of `jonswap_spectrum` by quadrature.

    With Tp = 1 s and hs = 1 m:  m_n = int_0^inf w^n S(w) dw  (n = -1, 0, 2),
    Te = 2 pi m_{-1} / m0,  Tz = 2 pi sqrt(m0 / m2),  hs_factor = 1 / (4 sqrt(m0)).
    Every spectrum of this shape has the same ratios (S scales as Hs^2 and as a function of
    w / w_p). Published values (IEC TS 62600-101, DNV-RP-C205 3.5.5): Te = 0.857 Tp for
    Bretschneider (gamma = 1), 0.9 Tp for JONSWAP gamma = 3.3; Tz = 0.710 Tp (gamma = 1).
    """
    from scipy.integrate import quad

    gamma = float(gamma)
    if not 1.0 <= gamma <= 10.0:
        raise ValueError(f"gamma = {gamma!r}: must be in [1, 10]")
    wp = 2 * np.pi

    def moment(n):
        # the peak region and the two tails separately: quad on [0, inf) misses the peak
        edges = [0.0, 0.5 * wp, 0.8 * wp, wp, 1.2 * wp, 2 * wp, 8 * wp, np.inf]
        total = 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            value, _ = quad(lambda w: w**n * float(jonswap_spectrum(w, 1.0, 1.0, gamma))
                            if w > 0 else 0.0, a, b, limit=200, epsabs=0, epsrel=1e-12)
            total += value
        return total

    m_1, m0, m2 = moment(-1), moment(0), moment(2)
    return SpectrumShape(gamma=gamma, te_over_tp=float(2 * np.pi * m_1 / m0),
                         tz_over_tp=float(2 * np.pi * np.sqrt(m0 / m2)),
                         hs_factor=float(1.0 / (4.0 * np.sqrt(m0))))


def iec_spectrum(omega, hm0: float, te: float, gamma: float = 3.3) -> np.ndarray:
    """The JONSWAP (gamma = 1: Bretschneider) spectrum of a given Hm0 and energy period.

    IEC TS 62600-100 conventions: Hm0 = 4 sqrt(m0), Te = 2 pi m_{-1} / m0. The shape is
    `jonswap_spectrum` with Tp = Te / (Te/Tp) and hs = Hm0 hs_factor (`spectrum_shape`), so
    m0 = Hm0^2 / 16 and m_{-1} / m0 = Te / (2 pi) exactly (not A_gamma's approximation).

    Returns
    -------
    numpy.ndarray
        S(w) [m^2 s/rad].
    """
    shape = spectrum_shape(gamma)
    hm0, te = _positive("hm0", hm0), _positive("te", te)
    return jonswap_spectrum(omega, hm0 * shape.hs_factor, te / shape.te_over_tp, gamma)


def _spectrum_integral(te: float, gamma: float, weight, lo: float = 0.0,
                       hi: float = np.inf) -> float:
    """int_lo^hi weight(w) S(w) dw of the Hm0 = 1 m `iec_spectrum`, by pieces around w_p."""
    from scipy.integrate import quad

    wp = 2 * np.pi * spectrum_shape(gamma).te_over_tp / te
    inner = [x * wp for x in (0.5, 0.8, 1.0, 1.2, 2.0, 8.0) if lo < x * wp < hi]
    edges = [lo, *inner, hi]
    return float(sum(quad(lambda w: weight(w) * float(iec_spectrum(w, 1.0, te, gamma))
                          if w > 0 else 0.0, a, b, limit=200, epsabs=0, epsrel=1e-10)[0]
                     for a, b in zip(edges[:-1], edges[1:])))


def energy_fraction(te: float, gamma: float, omega_lo: float, omega_hi: float) -> float:
    """Share of m0 of an `iec_spectrum` of energy period ``te`` in [omega_lo, omega_hi] [-].

    fraction = int_lo^hi S dw / m0, m0 = Hm0^2 / 16 (`iec_spectrum`'s normalisation).
    """
    te = _positive("te", te)
    lo, hi = max(float(omega_lo), 0.0), float(omega_hi)
    if not hi > lo:
        return 0.0
    return 16.0 * _spectrum_integral(te, gamma, lambda w: 1.0, lo, hi)


def energy_flux(hm0: float, te: float, gamma: float, depth: float, rho: float = 1000.0,
                g: float = 9.81) -> float:
    """Omnidirectional wave energy flux of an `iec_spectrum` sea [W/m] (IEC TS 62600-101).

    J = rho g int_0^inf S(w) c_g(w, h) dw,  c_g the finite-depth group velocity
    (`bagwec.hydro.dispersion.group_velocity`); in deep water J = rho g^2 Hm0^2 Te / (64 pi).
    """
    from bagwec.hydro.dispersion import group_velocity

    hm0, te = _positive("hm0", hm0), _positive("te", te)
    integral = _spectrum_integral(
        te, gamma, lambda w: float(np.ravel(group_velocity(w, depth, g))[0]))
    return float(rho * g * hm0**2 * integral)


def _ramp(t: np.ndarray, ramp_duration: float) -> np.ndarray:
    """Half-cosine ramp r(t) = (1 - cos(pi t / T_r)) / 2 for 0 <= t < T_r, 1 after, 0 before."""
    if ramp_duration <= 0:
        return np.where(t >= 0, 1.0, 0.0) if np.any(t < 0) else np.ones_like(t)
    x = np.clip(t / ramp_duration, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def interpolate_excitation(omega_db, excitation, omega) -> np.ndarray:
    """Excitation force per unit amplitude at `omega`, linear in real and imaginary parts.

    Parameters
    ----------
    omega_db : array_like, shape (n_w,)
        Database frequencies, increasing [rad/s].
    excitation : array_like, shape (n_w, n_dof)
        X(w) per unit wave amplitude, e^{+iwt} convention [N/m or generalized].
    omega : array_like, shape (n,)
        Frequencies wanted, inside [omega_db[0], omega_db[-1]] [rad/s].

    Returns
    -------
    numpy.ndarray, complex, shape (n, n_dof)
    """
    omega_db = np.asarray(omega_db, dtype=float)
    excitation = np.asarray(excitation)
    if excitation.ndim == 1:
        excitation = excitation[:, None]
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    lo, hi = omega_db[0] * (1 - 1e-12), omega_db[-1] * (1 + 1e-12)
    if np.any(omega < lo) or np.any(omega > hi):
        raise ValueError(f"omega must lie in the database range [{omega_db[0]}, {omega_db[-1]}]"
                         f" rad/s, got [{omega.min()}, {omega.max()}]")
    out = np.empty((omega.size, excitation.shape[1]), dtype=complex)
    for j in range(excitation.shape[1]):
        out[:, j] = (np.interp(omega, omega_db, excitation[:, j].real)
                     + 1j * np.interp(omega, omega_db, excitation[:, j].imag))
    return out


@dataclass(frozen=True, kw_only=True)
class WaveComponents:
    """A sum of wave components eta(t) = r(t) sum_k a_k cos(w_k t + phi_k).

    Parameters
    ----------
    omega : numpy.ndarray, shape (n,)
        Component frequencies [rad/s].
    amplitude : numpy.ndarray, shape (n,)
        Component amplitudes [m].
    phase : numpy.ndarray, shape (n,)
        Component phases [rad].
    ramp_duration : float
        Half-cosine start-up ramp r(t) [s] (0: none).
    repeat_period : float
        2 pi / dw for an equally spaced grid, inf otherwise [s].
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    ramp_duration: float = 0.0
    repeat_period: float = np.inf

    def __post_init__(self) -> None:
        n = np.shape(self.omega)
        if np.shape(self.amplitude) != n or np.shape(self.phase) != n:
            raise ValueError("omega, amplitude and phase must have the same shape, got "
                             f"{n}, {np.shape(self.amplitude)}, {np.shape(self.phase)}")
        if np.any(np.asarray(self.amplitude) < 0):
            raise ValueError("amplitude must be >= 0")
        if self.ramp_duration < 0:
            raise ValueError(f"ramp_duration must be >= 0, got {self.ramp_duration}")

    def _sum(self, t, coefficients: np.ndarray, chunk: int = 4096) -> np.ndarray:
        """Re sum_k c_k e^{i(w_k t + phi_k)} for complex c (n,) or (n, m): direct sum."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        c = np.asarray(coefficients)
        c2 = c.reshape(c.shape[0], -1) * np.exp(1j * np.asarray(self.phase))[:, None]
        out = np.empty((t.size, c2.shape[1]))
        for start in range(0, t.size, chunk):
            tt = t[start:start + chunk]
            out[start:start + chunk] = (np.exp(1j * np.outer(tt, self.omega)) @ c2).real
        out *= _ramp(t, self.ramp_duration)[:, None]
        return out.reshape((t.size,) + c.shape[1:])

    def elevation(self, t) -> np.ndarray:
        """Free-surface elevation at the device axis eta(t) [m], shape (n_t,)."""
        return self._sum(t, np.asarray(self.amplitude, dtype=complex))

    def excitation_force(self, t, omega_db, excitation) -> np.ndarray:
        """F_j(t) = r(t) sum_k Re(a_k X_j(w_k) e^{i(w_k t + phi_k)}) [N or generalized].

        Parameters
        ----------
        t : array_like, shape (n_t,)
            Times [s].
        omega_db : array_like, shape (n_w,)
            Database frequencies [rad/s].
        excitation : array_like, shape (n_w, n_dof)
            X(w) per unit amplitude, e^{+iwt} convention; components outside the database
            range raise ValueError (choose the wave band inside it).

        Returns
        -------
        numpy.ndarray, shape (n_t, n_dof)
        """
        x = interpolate_excitation(omega_db, excitation, self.omega)
        return self._sum(t, np.asarray(self.amplitude)[:, None] * x)

    def _sum_grid(self, dt: float, n_samples: int, coefficients: np.ndarray):
        """`_sum` on t_n = n dt, n = 0..n_samples-1: by FFT when the repeat period is a
        whole number M of steps and the components sit on k 2 pi / (M dt), else direct."""
        if not dt > 0 or n_samples < 1:
            raise ValueError(f"need dt > 0 and n_samples >= 1, got {dt}, {n_samples}")
        t = np.arange(n_samples) * dt
        m = self.repeat_period / dt
        m_int = int(round(m)) if np.isfinite(m) else 0
        c = np.asarray(coefficients)
        if m_int < 2 or abs(m - m_int) > 1e-9 * m:
            return t, self._sum(t, c)
        index = np.rint(np.asarray(self.omega) * self.repeat_period / (2 * np.pi)).astype(int)
        if np.any(index >= m_int // 2) or not np.allclose(
                index * 2 * np.pi / self.repeat_period, self.omega, rtol=1e-12, atol=0):
            return t, self._sum(t, c)
        c2 = c.reshape(c.shape[0], -1) * np.exp(1j * np.asarray(self.phase))[:, None]
        spec = np.zeros((m_int, c2.shape[1]), dtype=complex)
        np.add.at(spec, index, c2)
        period = (np.fft.ifft(spec, axis=0) * m_int).real  # one repeat period
        reps = int(np.ceil(n_samples / m_int))
        out = np.tile(period, (reps, 1))[:n_samples]
        out *= _ramp(t, self.ramp_duration)[:, None]
        return t, out.reshape((n_samples,) + c.shape[1:])

    def elevation_series(self, dt: float, n_samples: int):
        """(t, eta) on t_n = n dt [s, m]; FFT-fast when repeat_period / dt is an integer."""
        return self._sum_grid(dt, n_samples, np.asarray(self.amplitude, dtype=complex))

    def excitation_series(self, dt: float, n_samples: int, omega_db, excitation):
        """(t, F) on t_n = n dt, F shape (n_samples, n_dof); see `excitation_force`."""
        x = interpolate_excitation(omega_db, excitation, self.omega)
        return self._sum_grid(dt, n_samples, np.asarray(self.amplitude)[:, None] * x)

    def significant_wave_height(self) -> float:
        """Hs = 4 sqrt(m0), m0 = sum a_k^2 / 2 [m]."""
        return 4.0 * float(np.sqrt(0.5 * np.sum(np.asarray(self.amplitude) ** 2)))


@dataclass(frozen=True, kw_only=True)
class RegularWave:
    """Regular wave eta(t) = r(t) a cos(w t + phi), w = 2 pi / period.

    Parameters
    ----------
    amplitude : float
        Wave amplitude a, >= 0 [m].
    period : float
        Wave period, > 0 [s].
    phase : float
        Phase phi [rad].
    ramp_duration : float
        Half-cosine ramp r(t) = (1 - cos(pi t / T_r)) / 2 for t < T_r [s] (0: none).
    """

    amplitude: float
    period: float
    phase: float = 0.0
    ramp_duration: float = 0.0

    def __post_init__(self) -> None:
        if not self.amplitude >= 0:
            raise ValueError(f"amplitude must be >= 0 m, got {self.amplitude}")
        if not self.period > 0:
            raise ValueError(f"period must be > 0 s, got {self.period}")
        if not self.ramp_duration >= 0:
            raise ValueError(f"ramp_duration must be >= 0 s, got {self.ramp_duration}")

    @property
    def omega(self) -> float:
        """Angular frequency [rad/s]."""
        return 2 * np.pi / self.period

    def components(self) -> WaveComponents:
        """The wave as a one-component `WaveComponents`."""
        return WaveComponents(omega=np.array([self.omega]), amplitude=np.array([self.amplitude]),
                              phase=np.array([self.phase]), ramp_duration=self.ramp_duration,
                              repeat_period=self.period)

    def elevation(self, t) -> np.ndarray:
        """eta(t) [m]."""
        return self.components().elevation(t)

    def excitation_force(self, t, omega_db, excitation) -> np.ndarray:
        """F_j(t) = r(t) Re(a X_j(w) e^{i(w t + phi)}), shape (n_t, n_dof)."""
        return self.components().excitation_force(t, omega_db, excitation)


def irregular_wave(spectrum: Callable[[np.ndarray], np.ndarray] | tuple, *, duration: float,
                   seed: int, omega_min: float, omega_max: float, ramp_duration: float = 0.0,
                   repeat_factor: float = REPEAT_FACTOR) -> WaveComponents:
    """Seeded random-phase realisation of a long-crested sea.

    Components w_k = k dw for k = ceil(omega_min / dw) .. floor(omega_max / dw), with
    dw = 2 pi / (repeat_factor * duration) so the repeat period 2 pi / dw exceeds the
    simulation length; a_k = sqrt(2 S(w_k) dw); phi_k = k-th phase of
    `bagwec.timedomain.rng.random_phases(seed, n)` in order of increasing frequency.

    Parameters
    ----------
    spectrum : callable or (omega, S) tuple
        S(w) [m^2 s/rad] as a function of w [rad/s], or tabulated (linear interpolation,
        zero outside the table).
    duration : float
        Simulation length [s].
    seed : int
        SplitMix64 seed, 0 <= seed < 2**64.
    omega_min, omega_max : float
        Band kept [rad/s] (e.g. the BEM database range).
    ramp_duration : float
        Start-up ramp [s].
    repeat_factor : float
        Repeat period / duration, >= 1 [-].

    Returns
    -------
    WaveComponents
    """
    duration = _positive("duration", duration)
    if not repeat_factor >= 1.0:
        raise ValueError(f"repeat_factor must be >= 1, got {repeat_factor}")
    if not 0 < omega_min < omega_max:
        raise ValueError(f"need 0 < omega_min < omega_max, got {omega_min}, {omega_max}")
    if callable(spectrum):
        s_of_w = spectrum
    else:
        w_tab, s_tab = (np.asarray(v, dtype=float) for v in spectrum)
        if np.any(s_tab < 0):
            raise ValueError("user spectrum must be >= 0")

        def s_of_w(w):
            return np.interp(w, w_tab, s_tab, left=0.0, right=0.0)

    d_omega = 2 * np.pi / (repeat_factor * duration)
    k = np.arange(int(np.ceil(omega_min / d_omega)), int(np.floor(omega_max / d_omega)) + 1)
    omega = k * d_omega
    density = np.asarray(s_of_w(omega), dtype=float)
    if np.any(~np.isfinite(density)) or np.any(density < 0):
        raise ValueError("spectrum must be finite and >= 0 on the band")
    return WaveComponents(omega=omega, amplitude=np.sqrt(2 * density * d_omega),
                          phase=random_phases(seed, omega.size), ramp_duration=ramp_duration,
                          repeat_period=2 * np.pi / d_omega)


def jonswap_band(tp: float, omega_range=None) -> tuple[float, float]:
    """The frequency band of a JONSWAP realisation [rad/s]: `JONSWAP_BAND` times w_p.

    [0.5 w_p, 5 w_p] holds all but about 0.2 % of m0 (Hs within 0.1 %); with
    ``omega_range`` (an excitation table's (w_0, w_end)) the band is clipped to it, as the
    FMU clips it to its table (the same rule in C).
    """
    wp = 2 * np.pi / _positive("tp", tp)
    lo, hi = JONSWAP_BAND[0] * wp, JONSWAP_BAND[1] * wp
    if omega_range is not None:
        lo, hi = max(lo, float(omega_range[0])), min(hi, float(omega_range[1]))
        if not lo < hi:
            raise ValueError(f"tp = {tp!r} s: its JONSWAP band {JONSWAP_BAND[0] * wp:.4g}.."
                             f"{JONSWAP_BAND[1] * wp:.4g} rad/s misses the excitation table "
                             f"{omega_range[0]:.4g}..{omega_range[1]:.4g} rad/s")
    return lo, hi


def jonswap_wave(*, hs: float, tp: float, gamma: float = 3.3, duration: float, seed: int,
                 omega_min: float | None = None, omega_max: float | None = None,
                 omega_range=None, ramp_duration: float = 0.0) -> WaveComponents:
    """`irregular_wave` of a JONSWAP spectrum (gamma = 1: Pierson-Moskowitz).

    Band: ``omega_min``..``omega_max`` if given, else `jonswap_band` (clipped to
    ``omega_range``, the excitation table's range, if given). Repeat period
    `REPEAT_FACTOR` times ``duration``.
    """
    lo, hi = jonswap_band(tp, omega_range)
    return irregular_wave(lambda w: jonswap_spectrum(w, hs, tp, gamma), duration=duration,
                          seed=seed, omega_min=lo if omega_min is None else omega_min,
                          omega_max=hi if omega_max is None else omega_max,
                          ramp_duration=ramp_duration)


def excitation_impulse_response(omega_db, excitation, tau, threshold: float = 0.01):
    """Non-causal excitation impulse response for a measured elevation at the device axis.

    F_j(t) = int K_e,j(tau) eta(t - tau) dtau,
    K_e,j(tau) = (1 / pi) Re int_0^inf X_j(w) e^{i w tau} dw   (e^{+iwt}; X(-w) = conj X(w)),
    with X linear between the database points and zero outside their range (the sea must lie
    in the band).  K_e is not zero for tau < 0: F at time t needs eta up to t + look-ahead.

    Parameters
    ----------
    omega_db : array_like, shape (n_w,)
        Database frequencies [rad/s].
    excitation : array_like, shape (n_w, n_dof)
        X(w) per unit amplitude, e^{+iwt} convention.
    tau : array_like, shape (n_tau,)
        Lags, symmetric about 0, uniform [s].
    threshold : float
        Fraction of max |K_e| defining the required look-ahead [-].

    Returns
    -------
    kernel : numpy.ndarray, shape (n_tau, n_dof)
        K_e(tau) [N/m/s or generalized].
    look_ahead : numpy.ndarray, shape (n_dof,)
        Largest -tau with |K_e(tau)| >= threshold * max |K_e| [s].
    """
    from bagwec.timedomain.radiation import fourier_integral_linear

    omega_db = np.asarray(omega_db, dtype=float)
    x = np.asarray(excitation)
    if x.ndim == 1:
        x = x[:, None]
    tau = np.asarray(tau, dtype=float)
    # Re(X e^{iwt}) = Re X cos(wt) - Im X sin(wt)
    kernel = (fourier_integral_linear(omega_db, x.real, tau, "cos")
              - fourier_integral_linear(omega_db, x.imag, tau, "sin")) / np.pi
    peak = np.max(np.abs(kernel), axis=0)
    look_ahead = np.zeros(kernel.shape[1])
    for j in range(kernel.shape[1]):
        big = np.nonzero((np.abs(kernel[:, j]) >= threshold * peak[j]) & (tau < 0))[0]
        look_ahead[j] = -tau[big[0]] if big.size else 0.0
    return kernel, look_ahead
