"""bagwec.timedomain.waves and .rng: dispersion, spectra, realisations, excitation."""

import numpy as np
import pytest
from scipy.signal import welch

from bagwec.hydro import dispersion
from bagwec.timedomain import rng, waves

G = 9.81
DEPTH = 3.0


def _splitmix64_reference(seed: int, count: int) -> list[int]:
    """Scalar SplitMix64 written the way the C code would be (Python ints, mod 2**64)."""
    mask = 2**64 - 1
    out, state = [], seed
    for _ in range(count):
        state = (state + 0x9E3779B97F4A7C15) & mask
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        out.append(z ^ (z >> 31))
    return out


def test_splitmix64_matches_scalar_reference_and_known_value():
    # first output for seed 0 is the published test value 0xE220A8397B1DCDAF
    assert int(rng.splitmix64(0, 1)[0]) == 0xE220A8397B1DCDAF
    for seed in (0, 1, 42, 2**63 + 12345, 2**64 - 1):
        assert [int(v) for v in rng.splitmix64(seed, 64)] == _splitmix64_reference(seed, 64)


def test_phases_are_the_documented_mapping():
    seed = 2024
    z = _splitmix64_reference(seed, 100)
    expected = np.array([6.283185307179586 * ((v >> 11) * 2.0**-53) for v in z])
    phases = rng.random_phases(seed, 100)
    assert np.array_equal(phases, expected)  # bit for bit
    assert np.all((phases >= 0) & (phases < 2 * np.pi))


def test_rng_rejects_bad_seed():
    with pytest.raises(ValueError, match="seed"):
        rng.random_phases(-1, 3)
    with pytest.raises(ValueError, match="seed"):
        rng.random_phases(2**64, 3)


def test_dispersion_relation_finite_depth():
    omega = np.linspace(0.2, 30.0, 200)
    k = dispersion.wave_number(omega, DEPTH)
    np.testing.assert_allclose(G * k * np.tanh(k * DEPTH), omega**2, rtol=1e-12)
    # shallow limit w = k sqrt(g h) and deep limit k = w^2 / g
    assert dispersion.wave_number(0.01, DEPTH) == pytest.approx(0.01 / np.sqrt(G * DEPTH), rel=1e-4)
    assert dispersion.wave_number(20.0, DEPTH) == pytest.approx(400 / G, rel=1e-12)
    # group velocity: shallow limit sqrt(g h), deep limit g / (2 w)
    assert dispersion.group_velocity(0.01, DEPTH) == pytest.approx(np.sqrt(G * DEPTH), rel=1e-3)
    assert dispersion.group_velocity(20.0, DEPTH) == pytest.approx(G / 40.0, rel=1e-9)
    # deep water exactly, and the same k whichever gravity default
    np.testing.assert_array_equal(dispersion.wave_number(omega, np.inf, G), omega**2 / G)
    np.testing.assert_allclose(dispersion.group_velocity(omega, np.inf, G), G / (2 * omega),
                               rtol=1e-15)
    np.testing.assert_array_equal(dispersion.wave_number(omega, DEPTH),
                                  dispersion.wave_number(omega, DEPTH, G))


@pytest.mark.parametrize("kwargs, match", [
    ({"omega": [1.0, 0.0], "depth": DEPTH}, r"omega = \[1.0, 0.0\]: must be finite and > 0"),
    ({"omega": np.linspace(-1, 1, 9), "depth": DEPTH},
     r"omega \(9 values, min -1.0, max 1.0\): must be finite and > 0 \[rad/s\]"),
    ({"omega": 1.0, "depth": 0.0}, r"depth = 0.0: must be > 0 \[m\]"),
    ({"omega": 1.0, "depth": float("nan")}, r"depth = nan: must be > 0"),
    ({"omega": 1.0, "depth": DEPTH, "g": -9.81}, r"g = -9.81: must be finite and > 0"),
])
def test_dispersion_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        dispersion.wave_number(**kwargs)


def test_jonswap_dnv_definition():
    hs, tp = 0.1, 1.5
    wp = 2 * np.pi / tp
    omega = np.linspace(0.05, 60.0, 200_001)
    for gamma in (1.0, 2.0, 3.3, 5.0):
        s = waves.jonswap_spectrum(omega, hs, tp, gamma)
        # DNV's A_gamma normalises m0 to Hs^2/16 within about 1-2 % (DNV-RP-C205 3.5.5.5)
        assert 4 * np.sqrt(waves.spectral_moment(omega, s)) == pytest.approx(hs, rel=0.02)
        assert omega[np.argmax(s)] == pytest.approx(wp, rel=1e-3)
    pm = waves.pierson_moskowitz_spectrum(wp, hs, tp)
    j = waves.jonswap_spectrum(wp, hs, tp, 3.3)
    assert j / pm == pytest.approx((1 - 0.287 * np.log(3.3)) * 3.3, rel=1e-12)
    # sigma = 0.07 below the peak, 0.09 above
    x = 0.1
    below = waves.jonswap_spectrum(wp * (1 - x), hs, tp, 3.3) / waves.pierson_moskowitz_spectrum(
        wp * (1 - x), hs, tp)
    above = waves.jonswap_spectrum(wp * (1 + x), hs, tp, 3.3) / waves.pierson_moskowitz_spectrum(
        wp * (1 + x), hs, tp)
    a_gamma = 1 - 0.287 * np.log(3.3)
    assert below == pytest.approx(a_gamma * 3.3 ** np.exp(-0.5 * (x / 0.07) ** 2), rel=1e-12)
    assert above == pytest.approx(a_gamma * 3.3 ** np.exp(-0.5 * (x / 0.09) ** 2), rel=1e-12)


def test_spectrum_rejects_bad_input():
    with pytest.raises(ValueError, match="gamma"):
        waves.jonswap_spectrum([1.0], 0.1, 1.5, gamma=0.5)
    with pytest.raises(ValueError, match="hs"):
        waves.jonswap_spectrum([1.0], -0.1, 1.5)


def _three_hour_sea(seed=7, hs=0.1, tp=1.5, gamma=3.3):
    return waves.jonswap_wave(hs=hs, tp=tp, gamma=gamma, duration=3 * 3600.0, seed=seed)


def test_irregular_sea_hs_and_spectrum():
    hs, tp = 0.1, 1.5
    sea = _three_hour_sea(hs=hs, tp=tp)
    duration = 3 * 3600.0
    assert sea.repeat_period > duration
    dt = sea.repeat_period / 113_400  # FFT path: whole number of steps per repeat period
    n = int(duration / dt)
    t, eta = sea.elevation_series(dt, n)
    assert t[-1] < duration
    assert 4 * np.std(eta) == pytest.approx(hs, rel=0.02)
    # spectrum: Welch estimate vs target, energy in bands of 0.1 w_p within 10 %
    f, p = welch(eta, fs=1 / dt, nperseg=8192)
    w_est, s_est = 2 * np.pi * f, p / (2 * np.pi)  # one-sided [m^2 s/rad]
    wp = 2 * np.pi / tp
    edges = wp * np.arange(0.8, 2.01, 0.1)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (w_est >= lo) & (w_est < hi)
        fine = np.linspace(lo, hi, 400)
        target = np.trapezoid(waves.jonswap_spectrum(fine, hs, tp, 3.3), fine)
        estimate = np.sum(s_est[sel]) * (w_est[1] - w_est[0])
        assert estimate == pytest.approx(target, rel=0.10), (lo / wp, hi / wp)


def test_fft_and_direct_sums_agree():
    sea = waves.jonswap_wave(hs=0.1, tp=1.5, duration=200.0, seed=3)
    dt = sea.repeat_period / 4200
    t, eta = sea.elevation_series(dt, 3000)
    np.testing.assert_allclose(eta, sea.elevation(t), atol=1e-12 * 0.1)


def test_same_seed_same_series_different_seed_different():
    a = waves.jonswap_wave(hs=0.1, tp=1.5, duration=600.0, seed=11)
    b = waves.jonswap_wave(hs=0.1, tp=1.5, duration=600.0, seed=11)
    c = waves.jonswap_wave(hs=0.1, tp=1.5, duration=600.0, seed=12)
    t = np.linspace(0, 600, 1501)
    ea, eb, ec = a.elevation(t), b.elevation(t), c.elevation(t)
    assert np.array_equal(ea, eb)
    assert abs(np.corrcoef(ea, ec)[0, 1]) < 0.1
    assert a.significant_wave_height() == pytest.approx(c.significant_wave_height(), rel=1e-12)


def test_user_spectrum_table():
    omega = np.linspace(1.0, 10.0, 50)
    s = np.full_like(omega, 1e-4)  # flat: m0 = 9e-4 m^2
    sea = waves.irregular_wave((omega, s), duration=300.0, seed=1, omega_min=1.0,
                               omega_max=10.0)
    assert sea.significant_wave_height() == pytest.approx(4 * np.sqrt(9e-4), rel=0.01)


def test_regular_wave_force_and_ramp():
    omega_db = np.linspace(0.5, 20.0, 40)
    x_db = (1000.0 * np.exp(-1j * 0.2 * omega_db))[:, None] * np.array([1.0, -0.5j])[None, :]
    wave = waves.RegularWave(amplitude=0.03, period=1.2, phase=0.4, ramp_duration=6.0)
    t = np.array([0.0, 3.0, 6.0, 10.0])
    eta = wave.elevation(t)
    assert eta[0] == 0.0
    assert eta[-1] == pytest.approx(0.03 * np.cos(wave.omega * 10.0 + 0.4), rel=1e-12)
    f = wave.excitation_force(t, omega_db, x_db)
    x = waves.interpolate_excitation(omega_db, x_db, [wave.omega])[0]
    expected = (0.03 * x[None, :] * np.exp(1j * (wave.omega * t[:, None] + 0.4))).real
    expected *= np.array([0.0, 0.5, 1.0, 1.0])[:, None]
    np.testing.assert_allclose(f, expected, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="period"):
        waves.RegularWave(amplitude=0.03, period=0.0)
    with pytest.raises(ValueError, match="database range"):
        waves.RegularWave(amplitude=0.03, period=20.0).excitation_force(t, omega_db, x_db)


def test_excitation_impulse_response_reproduces_regular_wave_force():
    omega_db = np.linspace(0.3, 25.0, 400)
    lead = 0.3  # X ~ e^{+i w lead}: the force leads the elevation by 0.3 s (non-causal)
    x_db = 800.0 * np.exp(-((omega_db - 5.0) ** 2) / 4.0) * np.exp(1j * omega_db * lead)
    dtau = 0.01
    tau = np.arange(-20.0, 20.0 + dtau / 2, dtau)
    kernel, look_ahead = waves.excitation_impulse_response(omega_db, x_db[:, None], tau)
    assert look_ahead[0] > lead
    w = 5.5
    t0 = 30.0
    eta = np.cos(w * (t0 - tau))
    force = np.trapezoid(kernel[:, 0] * eta, tau)
    x5 = np.interp(w, omega_db, x_db.real) + 1j * np.interp(w, omega_db, x_db.imag)
    assert force == pytest.approx((x5 * np.exp(1j * w * t0)).real, abs=0.01 * abs(x5))


# --- IEC TS 62600-100 parameterisation (Hm0, Te) -----------------------------------------

def test_period_ratios_match_the_published_values():
    """Te/Tp and Tz/Tp integrated from the spectra against the values of IEC TS 62600-101 /
    DNV-RP-C205: Te = 0.857 Tp (Bretschneider), 0.9 Tp (JONSWAP 3.3), Tz = 0.710 Tp (PM);
    the published figures are rounded (3 digits; 0.9 to one), hence the tolerances."""
    from bagwec.timedomain.waves import spectrum_shape

    assert spectrum_shape(1.0).te_over_tp == pytest.approx(0.857, abs=6e-4)
    assert spectrum_shape(1.0).tz_over_tp == pytest.approx(0.710, abs=6e-4)
    assert spectrum_shape(3.3).te_over_tp == pytest.approx(0.9, rel=5e-3)
    assert spectrum_shape(1.0).hs_factor == pytest.approx(1.0, abs=1e-9)  # A_gamma = 1


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_iec_spectrum_has_its_hm0_and_te(gamma):
    """4 sqrt(m0) and 2 pi m_-1/m0 of the tabulated spectrum (trapezoid on a fine grid, an
    independent quadrature) are the Hm0 and Te asked for."""
    from bagwec.timedomain.waves import iec_spectrum

    w = np.linspace(1e-3, 60.0, 400001)
    s = iec_spectrum(w, 2.5, 7.0, gamma)
    m0 = np.trapezoid(s, w)
    m_1 = np.trapezoid(s / w, w)
    assert 4 * np.sqrt(m0) == pytest.approx(2.5, rel=1e-5)
    assert 2 * np.pi * m_1 / m0 == pytest.approx(7.0, rel=1e-5)


def test_iec_spectrum_and_flux_against_mhkit():
    """MHKiT's resource functions (another implementation) on the same spectrum in Hz:
    Hm0, Te and the finite-depth energy flux."""
    pd = pytest.importorskip("pandas")
    resource = pytest.importorskip("mhkit.wave.resource")
    from bagwec.timedomain.waves import energy_flux, iec_spectrum

    for gamma, hm0, te, depth in ((1.0, 2.0, 8.0, 50.0), (3.3, 0.03, 1.4, 3.0)):
        f = np.linspace(0.02, 15.0, 3000) / te  # up to 13 f_p: all but 0.02 % of m0
        s_f = 2 * np.pi * iec_spectrum(2 * np.pi * f, hm0, te, gamma)  # m2/Hz
        spectrum = pd.DataFrame({"S": s_f}, index=pd.Index(f, name="Frequency"))
        assert float(np.ravel(resource.significant_wave_height(spectrum))[0]) == \
            pytest.approx(hm0, rel=2e-3)
        assert float(np.ravel(resource.energy_period(spectrum))[0]) == \
            pytest.approx(te, rel=2e-3)
        theirs = float(np.ravel(resource.energy_flux(spectrum, depth, rho=1025.0, g=9.81))[0])
        assert energy_flux(hm0, te, gamma, depth, 1025.0, 9.81) == pytest.approx(theirs,
                                                                                rel=3e-3)


def test_energy_flux_deep_water_closed_form():
    """J = rho g^2 Hm0^2 Te / (64 pi) in deep water, for any spectrum shape."""
    from bagwec.timedomain.waves import energy_flux

    for gamma in (1.0, 3.3):
        expected = 1025 * 9.81**2 * 3.0**2 * 9.0 / (64 * np.pi)
        assert energy_flux(3.0, 9.0, gamma, np.inf, 1025.0, 9.81) == pytest.approx(
            expected, rel=1e-8)


def test_energy_fraction_of_the_band():
    from bagwec.timedomain.waves import energy_fraction

    assert energy_fraction(1.5, 3.3, 0.0, np.inf) == pytest.approx(1.0, rel=1e-8)
    inner = energy_fraction(1.5, 3.3, 1.0, 14.0)
    assert 0.9 < inner < 1.0
    assert energy_fraction(1.5, 3.3, 0.0, 1.0) + inner + energy_fraction(
        1.5, 3.3, 14.0, np.inf) == pytest.approx(1.0, rel=1e-8)
