"""Tests of bagwec.timedomain.spectral: the spectral-factor radiation fit.

Tier 1: a kernel made from a known spectral factor g (so the data are rank one in B, as the
device's are), which the fit must recover; its structure (passive, symmetric, causal,
K(0) = 0) checked against the identity Re K = Re(g g^H) it is built on.
Tier 3: the committed device databases: every retained entry within 5 % of its own size,
and the frequency model's outputs with the fitted A and B within 0.2 % of their peaks
(0.3 % in power), issue 13.
"""

import numpy as np
import pytest
from scipy.linalg import null_space

from bagwec.timedomain import radiation as rad
from bagwec.timedomain import spectral as sp
from tests.conftest import reference_path, scenario_path

OMEGA = np.concatenate([np.arange(0.3, 12.0, 0.15), np.arange(12.5, 25.01, 0.5)])
DOFS = tuple(f"q{i}" for i in range(4))


def known_factor(seed=3):
    """A spectral factor with three sections, g(0) = 0, in its Gramian-I coordinates."""
    alpha, beta = np.array([2.5, 4.0, 6.0]), np.array([16.0, 45.0, 110.0])
    a_g, b_g = sp._sections_matrix(alpha, beta)
    from scipy.linalg import solve_continuous_lyapunov

    chol = np.linalg.cholesky(solve_continuous_lyapunov(a_g, -np.outer(b_g, b_g)))
    a_g, b_g = np.linalg.solve(chol, a_g @ chol), np.linalg.solve(chol, b_g)
    q = null_space(np.linalg.solve(a_g, b_g)[None, :])
    gen = np.random.default_rng(seed)
    c = 30.0 * gen.normal(size=(len(DOFS), q.shape[1])) @ q.T
    return sp.SpectralFactor(a=a_g, b=b_g, c=c, alpha=alpha, beta=beta)


def known_database():
    factor = known_factor()
    a_inf = 60.0 * np.eye(len(DOFS)) + 4.0
    k = factor.kernel_state_space(a_inf, DOFS).transfer(OMEGA)
    return factor, a_inf, a_inf[None] + k.imag / OMEGA[:, None, None], k.real


def rows_for(a, b, a_inf, seed=5):
    """Random response rows scaled so the data's own effect peaks at 1."""
    band = rad.wave_band()
    sel = (OMEGA >= band[0]) & (OMEGA <= band[1])
    w = OMEGA[sel]
    gen = np.random.default_rng(seed)
    shape = (w.size, 3, len(DOFS))
    left = gen.normal(size=shape) + 1j * gen.normal(size=shape)
    right = gen.normal(size=shape) + 1j * gen.normal(size=shape)
    k = b[sel] + 1j * w[:, None, None] * (a[sel] - a_inf)
    size = np.max(np.abs(np.einsum("woi,wij,woj->wo", left, k, right)))
    return band, rad.ResponseWeights(omega=w, left=left / size, right=right, dofs=DOFS)


def test_realisation_is_the_spectral_identity():
    """The 4-states-per-section realisation: K(iw) = C M(w) C^T with M = R + R^T, its real
    part is Re(g g^H) >= 0 (the positive-real identity), it is symmetric, K(0) = 0 and it
    decays like 1/w (no feed-through)."""
    factor = known_factor()
    ss = factor.kernel_state_space(np.eye(len(DOFS)), DOFS)
    assert ss.n_states == 4 * factor.alpha.size
    w = np.array([0.7, 3.0, 9.0, 20.0])
    k = ss.transfer(w)
    n_x = factor.a.shape[0]
    for om, kk in zip(w, k):
        r = np.linalg.inv(1j * om * np.eye(n_x) - factor.a)
        np.testing.assert_allclose(kk, factor.c @ (r + r.T) @ factor.c.T, rtol=1e-10,
                                   atol=1e-12 * np.abs(kk).max())
    g = factor.response(w)
    gg = np.einsum("wi,wj->wij", g, np.conj(g)).real
    np.testing.assert_allclose(k.real, gg, rtol=1e-9, atol=1e-11 * np.abs(gg).max())
    np.testing.assert_allclose(k, np.swapaxes(k, 1, 2), atol=1e-12 * np.abs(k).max())
    k0 = ss.transfer(np.array([1e-7]))[0]
    assert np.abs(k0).max() < 1e-5 * np.abs(k).max()
    k_hi = ss.transfer(np.array([1e4, 1e5]))
    assert np.abs(k_hi[1]).max() < 0.2 * np.abs(k_hi[0]).max()


def test_fit_recovers_a_known_factor_passive_and_symmetric():
    """Data made from a known g (three sections): the fit with three sections meets every
    entry to 0.5 % of its own size (measured 0.20 %; one and two sections: 99 % and 130 %),
    the rows to 5e-4 (1.4e-4), the poles and A_inf to 0.5 % (4e-4, 8e-4); it is stable,
    passive to round-off, symmetric and K(0) = 0."""
    _, a_inf, a, b = known_database()
    band, rows = rows_for(a, b, a_inf)
    factor, a_fit, judged = sp.fit_spectral_factor(OMEGA, a, b, band=band, response=rows,
                                                   n_sections=3)
    assert judged.retained.all()
    ss = factor.kernel_state_space(a_fit, DOFS)
    assert np.all(ss.poles().real < 0)
    np.testing.assert_allclose(np.sort(factor.beta), [16.0, 45.0, 110.0], rtol=5e-3)
    sel = (OMEGA >= band[0]) & (OMEGA <= band[1])
    w = OMEGA[sel]
    k_fit = ss.transfer(w) + 1j * w[:, None, None] * a_fit
    k_data = b[sel] + 1j * w[:, None, None] * a[sel]
    size = np.max(np.abs(b[sel] + 1j * w[:, None, None] * (a[sel] - a_inf)), axis=0)
    worst = np.max(np.abs(k_fit - k_data), axis=0) / size
    assert worst.max() < 5e-3, worst
    effect = rows.effect(k_fit - k_data)
    assert np.max(np.abs(effect)) < 5e-4
    assert np.abs(a_fit - a_inf).max() < 5e-3 * np.abs(a_inf).max()
    grid = np.geomspace(OMEGA[0] / 20, OMEGA[-1] * 20, 2000)
    min_eig, _ = rad.passivity_check(ss, grid)
    assert min_eig >= -1e-12 * np.abs(b).max()
    k = ss.transfer(np.array([1e-7, 2.0]))
    np.testing.assert_allclose(k, np.swapaxes(k, 1, 2), atol=1e-12 * np.abs(k).max())
    assert np.abs(k[0]).max() < 1e-5 * np.abs(k[1]).max()
    np.testing.assert_allclose(a_fit, a_fit.T)


def test_fit_does_not_depend_on_the_blas_thread_count():
    """The same data give the same fit bit for bit whatever the caller's BLAS threads: a
    resumed power matrix (one thread per worker) must equal its first run. Before the fit
    set its own thread count, two threads gave a different C in the last bits."""
    from threadpoolctl import threadpool_limits

    _, a_inf, a, b = known_database()
    band, rows = rows_for(a, b, a_inf)
    fits = []
    for threads in (1, 2):
        with threadpool_limits(threads):
            factor, a_fit, _ = sp.fit_spectral_factor(OMEGA, a, b, band=band, response=rows,
                                                      n_sections=3)
        fits.append((factor.c, factor.a, a_fit))
    for one, two in zip(*fits):
        assert np.array_equal(one, two)


def test_froude_image_of_a_spectral_fit():
    """`froude_scale_fit` of a realisation that is not the common-pole sections' (a x
    S^-0.5, c x r S^2): K_p(i w / S^0.5) = r S^2.5 K_m(i w) to round-off, A_inf x r S^3,
    and the scaled data and band with it."""
    factor, a_inf, a, b = known_database()
    band, rows = rows_for(a, b, a_inf)
    ss = factor.kernel_state_space(a_inf, DOFS)
    report = rad.FitReport(order=3, n_states=ss.n_states, max_rel_error=0.0,
                           mean_rel_error=0.0, passivity_margin=0.0, stable=True,
                           passivity_enforced=False, states_per_mode=3.0, subspace_rank=4,
                           band=band, a_inf_correction=0.0, dofs=DOFS,
                           method="spectral-factor")
    fit = rad.RadiationFit(state_space=ss, report=report, omega=OMEGA, added_mass=a,
                           damping=b, response=rows)
    s, r = 20.0, 1.025
    proto = rad.froude_scale_fit(fit, length_ratio=s, density_ratio=r)
    w = np.array([0.5, 2.0, 7.0, 20.0])
    k_m = ss.transfer(w)
    k_p = proto.state_space.transfer(w / s**0.5)
    np.testing.assert_allclose(k_p, r * s**2.5 * k_m, rtol=1e-12,
                               atol=1e-12 * np.abs(r * s**2.5 * k_m).max())
    np.testing.assert_allclose(proto.state_space.added_mass_inf, r * s**3 * a_inf, rtol=1e-14)
    np.testing.assert_allclose(proto.omega, OMEGA / s**0.5, rtol=1e-14)
    np.testing.assert_allclose(proto.damping, r * s**2.5 * b, rtol=1e-14)
    assert proto.report.band == pytest.approx(tuple(x / s**0.5 for x in band))
    assert proto.report.method == "spectral-factor"


def _dataset(omega, a, b, attrs=None):
    xr = pytest.importorskip("xarray")
    dims = ("omega", "influenced_dof", "radiating_dof")
    coords = {"omega": omega, "influenced_dof": list(DOFS), "radiating_dof": list(DOFS)}
    return xr.Dataset({"added_mass": (dims, a), "radiation_damping": (dims, b)},
                      coords=coords, attrs=attrs or {})


def test_database_fit_of_a_froude_scaled_database_is_the_image_of_the_models():
    """`spectral.fit_database` of a Froude-scaled database (S = 20, r = 1.025): fitted in
    the model's units and scaled back, so its kernel is the exact image of the model's fit
    (to 1e-9), and the method is named in the report."""
    _, a_inf, a, b = known_database()
    band, rows = rows_for(a, b, a_inf)
    s, r = 20.0, 1.025
    model = sp.fit_database(_dataset(OMEGA, a, b), response=rows, band=band)
    scaled_rows = rad.ResponseWeights(omega=rows.omega / s**0.5,
                                      left=rows.left / (r * s**2.5), right=rows.right,
                                      dofs=DOFS)
    proto = sp.fit_database(
        _dataset(OMEGA / s**0.5, a * r * s**3, b * r * s**2.5,
                 {"froude_length_ratio": s, "froude_density_ratio": r}),
        response=scaled_rows, band=tuple(x / s**0.5 for x in band))
    assert model.report.method == proto.report.method == "spectral-factor"
    w = np.linspace(1.0, 20.0, 40)
    k_m = model.state_space.transfer(w)
    k_p = proto.state_space.transfer(w / s**0.5) / (r * s**2.5)
    assert np.max(np.abs(k_p - k_m)) < 1e-9 * np.max(np.abs(k_m))
    # the same inputs give the same fit object (kept in the process)
    assert sp.fit_database(_dataset(OMEGA, a, b), response=rows, band=band) is model
    with pytest.raises(ValueError, match="response = None"):
        sp.fit_database(_dataset(OMEGA, a, b), response=None)


def test_database_fits_are_kept_on_disk(monkeypatch, tmp_path):
    """`spectral.fit_database` writes its fit to cache_dir("radiation"); another process
    (here: the in-process memo emptied) reads the same fit bit for bit, report included;
    a corrupt file is fitted again and replaced; other rows are another file."""
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(sp, "_FITS", {})
    _, a_inf, a, b = known_database()
    band, rows = rows_for(a, b, a_inf)
    ds = _dataset(OMEGA, a, b)
    first = sp.fit_database(ds, response=rows, band=band)
    files = list((tmp_path / "radiation").glob("spectral_*.npz"))
    assert len(files) == 1
    monkeypatch.setattr(sp, "_FITS", {})
    calls = []
    real = sp.spectral_factor_fit
    monkeypatch.setattr(sp, "spectral_factor_fit", lambda *x, **k: calls.append(1) or real(*x, **k))
    again = sp.fit_database(ds, response=rows, band=band)
    assert calls == [] and again is not first
    for name in ("a", "b", "c", "added_mass_inf"):
        assert np.array_equal(getattr(again.state_space, name),
                              getattr(first.state_space, name)), name
    assert again.report == first.report and again.dropped == first.dropped
    files[0].write_bytes(b"not a zip file")
    monkeypatch.setattr(sp, "_FITS", {})
    mended = sp.fit_database(ds, response=rows, band=band)
    assert calls == [1]
    assert np.array_equal(mended.state_space.c, first.state_space.c)
    assert np.load(files[0])["c"].shape == first.state_space.c.shape
    other = rad.ResponseWeights(omega=rows.omega, left=2.0 * rows.left, right=rows.right,
                                dofs=DOFS)
    sp.fit_database(ds, response=other, band=band)
    names = [f.name for f in (tmp_path / "radiation").iterdir()]
    assert len(names) == 2 and all(n.startswith("spectral_") for n in names), names
    assert calls == [1, 1]


def test_bad_input_raises():
    _, a_inf, a, b = known_database()
    band, rows = rows_for(a, b, a_inf)
    with pytest.raises(ValueError, match="n_sections = 0"):
        sp.fit_spectral_factor(OMEGA, a, b, band=band, response=rows, n_sections=0)
    with pytest.raises(ValueError, match="extend = 0.5"):
        sp.fit_spectral_factor(OMEGA, a, b, band=band, response=rows, n_sections=2,
                               extend=0.5)


def test_damped_poles_raise_light_poles_to_the_bound():
    """`damped_poles`: zeta = -Re p / |p| raised to the bound with |p| kept; poles already
    damped enough (and real ones) unchanged; bad input refused by name."""
    p = np.array([-0.108 + 11.215j, -2.976 + 4.464j, -0.372 + 0.0j])
    out = sp.damped_poles(p, 0.2)
    np.testing.assert_allclose(np.abs(out), np.abs(p), rtol=1e-14)
    np.testing.assert_allclose(-out[0].real / abs(out[0]), 0.2, rtol=1e-14)
    assert out[0].imag > 0
    np.testing.assert_array_equal(out[1:], p[1:])
    with pytest.raises(ValueError, match="zeta_min = 1.0"):
        sp.damped_poles(p, 1.0)
    with pytest.raises(ValueError, match="must be stable"):
        sp.damped_poles(np.array([0.1 + 1j]), 0.2)


@pytest.mark.slow
def test_fitted_kernel_of_case_m_does_not_ring():
    """The default fit of case M: its float-heave kernel K_fit(t) = c e^(a t) b follows the
    BEM's K(t) (`impulse_response`) after the first 5 s within 0.05 % of K's peak, and no
    pole pair is damped less than `MIN_POLE_DAMPING`. Measured: 0.01 % (the common-pole fit
    0.01 %); before the bound a pair at 11.2 rad/s with zeta 0.0096 made it ring at 0.16 %
    (this test failed), where the BEM's K(t) is below 0.03 % of its peak."""
    import bagwec

    fit = bagwec.assemble(scenario_path("M"), database=reference_path("M")).radiation_fit
    assert fit.report.method == "spectral-factor"
    ss = fit.state_space
    lam = ss.poles()
    assert np.min(-lam.real / np.abs(lam)) >= sp.MIN_POLE_DAMPING * (1 - 1e-9)
    i = list(ss.dofs).index("float_heave")
    t = np.linspace(0.0, 40.0, 4001)
    k_bem = rad.impulse_response(fit.omega, fit.damping, t)[0][:, i, i]
    vals, vecs = np.linalg.eig(ss.a)
    weights = (ss.c @ vecs)[i] * np.linalg.solve(vecs, ss.b)[:, i]
    k_fit = np.real(np.exp(np.outer(t, vals)) @ weights)
    late = t >= 5.0
    assert np.max(np.abs(k_fit - k_bem)[late]) <= 5e-4 * np.max(np.abs(k_bem))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["U", "M", "L"])
def test_device_spectral_fit_acceptance(case, capsys):
    """`bagwec fit --method spectral-factor --json` on the committed database: every
    retained entry within 5 % of its own size (issue 13.2), the left-out ones named with the
    reason, passive and stable by construction, and the frequency model with the fitted A
    and B within 0.2 % of each output's peak and 0.3 % in power."""
    import json

    from bagwec.cli.main import main

    assert main(["fit", str(scenario_path(case)), "--database", str(reference_path(case)),
                 "--method", "spectral-factor", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "spectral-factor"
    assert out["stable"] is True and out["passivity_margin"] >= 0
    assert out["n_states"] == 4 * out["order"]
    kept = [e for e in out["entry_errors"] if e["retained"]]
    worst = max(e["max_rel_error"] for e in kept)
    assert worst <= out["entry_tolerance"] == 0.05, worst
    assert out["retained_over_tolerance"] == 0
    assert all(e["left_out_because"] for e in out["entry_errors"] if not e["retained"])
    resp = out["response_errors"]
    assert max(v for k, v in resp.items() if k != "power") <= 0.002, resp
    assert resp["power"] <= 0.003, resp
    assert out["response_error"] <= 1.5e-3


@pytest.mark.slow
@pytest.mark.parametrize("case", ["M1", "M2", "M3"])
def test_calibration_cases_meet_the_fit_targets(case, capsys):
    """Cases M1-M3 (the paper's table cases) with the default fit: every retained entry
    within 5 % of its own size, the rows and the frequency model with the fitted A and B
    within the targets (0.2 %, 0.3 % in power). Measured, worst retained entry: M1 4.36 %,
    M2 3.94 %, M3 4.82 % (5 sections each). Before `MIN_POLE_DAMPING` M1 reached 5.26 % and
    M3 5.34 % at best, at no order of 4-10 within 5 % (this test failed); before the order
    rule preferred fits meeting the rows M3 took 10 sections, rows 3.1e-3, z_top 0.31 %."""
    import json

    from bagwec.cli.main import main

    assert main(["fit", str(scenario_path(case)), "--database", str(reference_path(case)),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "spectral-factor"
    assert out["stable"] is True and out["passivity_margin"] >= 0
    assert out["response_error"] <= 1.5e-3
    resp = out["response_errors"]
    assert max(v for k, v in resp.items() if k != "power") <= 0.002, resp
    assert resp["power"] <= 0.003, resp
    worst = max(e["max_rel_error"] for e in out["entry_errors"] if e["retained"])
    assert worst <= out["entry_tolerance"] == 0.05, worst
    assert out["retained_over_tolerance"] == 0
