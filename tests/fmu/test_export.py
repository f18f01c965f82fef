"""FMU export (bagwec.fmu.export): standards, same sea in C, agreement with simulate and the RAOs.

One FMU is built per session (case M with its committed BEM database bagwec/hydro/data/hydro_M.nc
and the fitted radiation model, as `bagwec export-fmu scenarios/case_M.toml` builds it) and
shared by the tests. Reference figures come from the Python model itself:
`bagwec.timedomain.integrate` (CVODES), a Python ROS2 with the same algorithm as the C step, and the
frequency-domain model `bagwec.frequency.linear`.
"""

import ctypes
import math
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, reference_database, reference_path, scenario_path

pytest.importorskip("fmpy")
if shutil.which("gcc") is None and shutil.which("cc") is None:
    pytest.skip("no C compiler", allow_module_level=True)

from fmpy import simulate_fmu  # noqa: E402

# every test here builds C (the session FMU, or the sea library) with gcc
pytestmark = pytest.mark.integration


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """Case M's FMU with the default radiation fit (spectral-factor)."""
    return _build(tmp_path_factory, None, "bagwec_M")


@pytest.fixture(scope="session")
def built_common_pole(tmp_path_factory):
    """Case M's FMU with the common-pole radiation fit (``[run] radiation_fit``)."""
    return _build(tmp_path_factory, "common-pole", "bagwec_M_cp")


def _build(tmp_path_factory, method, identifier):
    from bagwec.fmu.export import export_fmu
    from bagwec.workflow.case import assemble

    case = assemble(scenario_path("M"), hydro="bem", database=reference_path("M"),
                    radiation_method=method)
    model = case.nonlinear
    path = tmp_path_factory.mktemp("fmu") / "case_M.fmu"
    result = export_fmu(model, path, model_identifier=identifier)
    # (omega, X) arrays of the model's own table, for the reference computations below
    excitation = (model.excitation.omega, model.excitation.force)
    return {"model": model, "excitation": excitation, "path": str(path), "result": result,
            "method": case.radiation_fit.report.method}


def _run(built, fmi_type="CoSimulation", stop=20.0, dt=0.05, outputs=None, **start):
    names = outputs or ["eta", "z_float", "z_top", "z_bottom", "p1", "p2", "tension",
                        "pto_power", "mass_flow"]
    kw = {"relative_tolerance": 1e-9} if fmi_type == "ModelExchange" else {}
    return simulate_fmu(built["path"], fmi_type=fmi_type, stop_time=stop, output_interval=dt,
                        start_values=start, output=names, **kw)


def _parameters(model, excitation, mode, *, amplitude=0.0, period=1.5, ramp=0.0,
                pto_conductance=None):
    """The model parameter vector the C wrapper builds (make_parameters)."""
    from bagwec.timedomain.waves import interpolate_excitation

    omega = 2 * math.pi / period
    g = model.defaults["pto_conductance"] if pto_conductance is None else pto_conductance
    x = (interpolate_excitation(*excitation, [omega])[0] if mode == 0
         else np.zeros(model.n_exc, complex))
    return model.parameters(excitation=x, pto_conductance=g, ramp_duration=ramp,
                            wave_omega=omega, wave_amplitude=amplitude if mode == 0 else 0.0)


#: the error tests of the C step (bagwec_step.c: BW_ETD_TOL, BW_ETD_LEVELS, BW_ETD_RTOL,
#: BW_ENV_TAU, BW_ENV_FLOOR, BW_ENV_DT, BW_ENV_PHASE; bagwec.fmu.export.STEP_CONTROLLED_OUTPUTS
#: and their targets)
ETD_TOL, ETD_LEVELS, ETD_RTOL, ENV_TAU, ENV_FLOOR = 4e-3, 5, 0.015, 10.0, 1e-6
ENV_DT, ENV_PHASE = 0.1, 0.041421356237309505


def _etd2_reference(model, p, u_of_t, stop, comm, step, *, x0=None, t_start=0.0,
                    return_state=False, carry=None):
    """The C Co-Simulation step in Python: ETD2RK on L = df/dx at the equilibrium (zero
    input, t = 0), its phi functions from scipy's expm of the augmented matrix. Each full
    sub-step: the output error estimate C h (phi_3 - phi_2 / 2)(hL) D2 (D2 the second
    difference of N = f - L x over the previous, this and the next point) relative to
    ETD_RTOL times each controlled output's target times its amplitude (half the sum of the
    envelopes of its excursions above and below its equilibrium value, sampled from the
    outputs on the full sub-step that reaches each k ENV_DT + ENV_PHASE) sets 2^k
    sub-steps; every (sub-)step is halved (down to 1/32) while max |x+ - a| (the embedded
    ETD1 estimate) exceeds ETD_TOL; outputs at the communication points t_start + k comm
    (and the final state and the envelopes, to carry into a next call: a new call has no
    history, as the C step after a change of the conductance)."""
    import casadi as ca
    import scipy.linalg as sl

    from bagwec.fmu.export import STEP_CONTROLLED_OUTPUTS, STEP_OUTPUT_TARGETS
    from bagwec.timedomain.model import OUTPUT_NAMES

    n = model.n_x
    x_sym = ca.SX.sym("x", n)
    x_eq = model.initial_state()
    u0 = model.zero_input()
    jac = np.array(ca.Function("j", [x_sym], [ca.jacobian(
        model.ode(0.0, x_sym, u0, p), x_sym)])(x_eq))
    rows = [OUTPUT_NAMES.index(k) for k in STEP_CONTROLLED_OUTPUTS]
    c_out = np.array(ca.Function("c", [x_sym], [ca.jacobian(
        model.outputs(0.0, x_sym, u0, p), x_sym)])(x_eq))[rows]
    floor = ENV_FLOOR * np.max(np.abs(c_out), axis=1)
    target = np.array(STEP_OUTPUT_TARGETS)
    x = x_eq.copy() if x0 is None else np.array(x0, dtype=float)
    n_sub = max(1, math.ceil(comm / step - 1e-9))
    phis = {}
    y_eq = np.array(model.outputs(0.0, x_eq, u0, p)).ravel()[rows]
    state = {"env": (np.zeros((2, len(rows))) if carry is None else np.array(carry)),
             "hist": None}

    def phi(h):
        if h not in phis:
            aug = np.zeros((4 * n, 4 * n))
            aug[:n, :n] = h * jac
            aug[:n, n:2 * n] = np.eye(n)
            aug[n:2 * n, 2 * n:3 * n] = np.eye(n)
            aug[2 * n:3 * n, 3 * n:] = np.eye(n)
            big = sl.expm(aug)  # [[e^{hL}, phi_1(hL), phi_2(hL), phi_3(hL)], ...]
            phis[h] = big[:n, n:2 * n], big[:n, 2 * n:3 * n], big[:n, 3 * n:]
        return phis[h]

    def f(t, xx):
        return np.array(model.ode(t, xx, u_of_t(t), p)).ravel()

    def trial(t, x, h):
        phi1, phi2, phi3 = phi(h)
        f0 = f(t, x)
        a = x + h * phi1 @ f0
        f1 = f(t + h, a)
        xn = a + h * phi2 @ (f1 - jac @ a - f0 + jac @ x)
        return xn, a, f0, f1, np.max(np.abs(xn - a))

    def advance(t, x, h, level):
        xn, _a, _f0, _f1, err = trial(t, x, h)
        if err > ETD_TOL and level < ETD_LEVELS:
            return advance(t + h / 2, advance(t, x, h / 2, level + 1), h / 2, level + 1)
        return xn

    def full(t, x, h):
        xn, a, f0, f1, err = trial(t, x, h)
        _, phi2, phi3 = phi(h)
        y = np.zeros(len(rows))
        if math.floor((t + h - ENV_PHASE) / ENV_DT) > math.floor((t - ENV_PHASE) / ENV_DT):
            y = np.array(model.outputs(t, x, u_of_t(t), p)).ravel()[rows] - y_eq
        decay = math.exp(-h / ENV_TAU)
        state["env"] = np.maximum(np.vstack([y, -y]), state["env"] * decay)
        amplitude = 0.5 * (state["env"][0] + state["env"][1])
        levels, hist = 0, state["hist"]
        if hist is not None and abs(hist[0] + h - t) <= 1e-9 * (1 + abs(t)):
            d2 = (f1 - 2 * f0 + hist[2]) - jac @ (a - 2 * x + hist[1])
            e = c_out @ (h * (phi3 - 0.5 * phi2)) @ d2
            ratio = np.max(np.abs(e) / (ETD_RTOL * target * np.maximum(amplitude, floor)))
            while levels < ETD_LEVELS and 4.0 ** levels < ratio:
                levels += 1
        state["hist"] = (t, x.copy(), f0)
        if levels == 0 and err > ETD_TOL:
            levels = 1
        if levels == 0:
            return xn
        hs = h / 2 ** levels
        for j in range(2 ** levels):
            x = advance(t + j * hs, x, hs, levels)
        return x

    h = comm / n_sub
    n_comm = int(round(stop / comm))
    ys = [np.array(model.outputs(t_start, x, u_of_t(t_start), p)).ravel()]
    for k in range(n_comm):
        t0 = t_start + k * comm
        for i in range(n_sub):
            x = full(t0 + i * h, x, h)
        tc = t0 + comm
        ys.append(np.array(model.outputs(tc, x, u_of_t(tc), p)).ravel())
    if return_state:
        return np.array(ys), x, state["env"]
    return np.array(ys)


def _compare(fmu_res, y_ref, model, rel):
    from bagwec.timedomain.model import OUTPUT_NAMES

    mean_p = model.equilibrium.pressure
    for name in ("z_float", "z_bottom", "p1", "p2", "tension", "pto_power"):
        ref = y_ref[:, OUTPUT_NAMES.index(name)] - (mean_p if name in ("p1", "p2") else 0.0)
        got = fmu_res[name][:ref.size]
        scale = np.max(np.abs(ref - ref[0])) if name == "tension" else np.max(np.abs(ref))
        err = np.max(np.abs(got - ref)) / scale
        assert err < rel, f"{name}: max error {err:.2e} of its range > {rel}"


def test_validate(built):
    from fmpy.validation import validate_fmu

    assert validate_fmu(built["path"]) == []
    names = zipfile.ZipFile(built["path"]).namelist()
    for name in ("modelDescription.xml", "binaries/linux64/bagwec_M.so", "sources/bag_model.c",
                 "sources/bagwec_fmi2.c", "sources/model_data.h"):
        assert name in names
    res = built["result"]
    # the compile time is recorded (its speed is a benchmark's, bench_fmu.py, not a test's)
    assert math.isfinite(res.compile_time_s) and res.compile_time_s > 0
    assert res.n_states == built["model"].n_x


@pytest.fixture(scope="module")
def sea_lib(tmp_path_factory):
    """bagwec_sea.c alone as a shared library with default visibility (ctypes)."""
    from bagwec.fmu.export import fmu_source_dir

    out = tmp_path_factory.mktemp("sea") / "libsea.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", "-std=c99",
                    str(fmu_source_dir() / "bagwec_sea.c"), "-o", str(out), "-lm"], check=True)
    lib = ctypes.CDLL(str(out))
    lib.bagwec_splitmix64.restype = ctypes.c_uint64
    lib.bagwec_splitmix64.argtypes = [ctypes.c_uint64, ctypes.c_uint64]
    lib.bagwec_phase.restype = ctypes.c_double
    lib.bagwec_phase.argtypes = [ctypes.c_uint64, ctypes.c_uint64]
    lib.bagwec_sea_struct_size.restype = ctypes.c_size_t
    return lib


def test_splitmix64_bit_for_bit(sea_lib):
    from bagwec.timedomain.rng import random_phases, splitmix64

    for seed in (0, 1, 12345, 2**63 + 7, 2**64 - 1):
        z = splitmix64(seed, 300)
        c = np.array([sea_lib.bagwec_splitmix64(seed, k) for k in range(300)], dtype=np.uint64)
        assert np.array_equal(z, c)
        ph = np.array([sea_lib.bagwec_phase(seed, k) for k in range(300)])
        assert np.array_equal(ph, random_phases(seed, 300))  # bit for bit


def test_sea_grid_matches_python(sea_lib, built):
    """Knot values of eta, the excitation and their two derivatives in C == Python (FFT)
    to 5e-12 of their maxima, across several Bluestein blocks and the repeat period."""
    from bagwec.fmu.export import fmu_sea
    from bagwec.timedomain.waves import JONSWAP_BAND, REPEAT_FACTOR

    model = built["model"]
    omega_db, x_model = built["excitation"]
    hs, tp, gamma, seed, duration, knot, ramp = 0.05, 1.3, 3.3, 7, 600.0, 0.25, 10.0
    sea = fmu_sea(model.excitation, hs=hs, tp=tp, gamma=gamma, seed=seed, duration=duration)
    buf = ctypes.create_string_buffer(sea_lib.bagwec_sea_struct_size())
    libc = ctypes.CDLL(None)
    dp = ctypes.POINTER(ctypes.c_double)
    x_re = np.ascontiguousarray(x_model.real)
    x_im = np.ascontiguousarray(x_model.imag)
    w_db = np.ascontiguousarray(omega_db, dtype=float)
    rc = sea_lib.bagwec_sea_init(
        buf, ctypes.c_double(hs), ctypes.c_double(tp), ctypes.c_double(gamma),
        ctypes.c_uint64(seed), ctypes.c_double(duration), ctypes.c_double(knot),
        ctypes.c_double(ramp), ctypes.c_double(REPEAT_FACTOR),
        ctypes.c_double(JONSWAP_BAND[0]), ctypes.c_double(JONSWAP_BAND[1]),
        w_db.ctypes.data_as(dp), x_re.ctypes.data_as(dp),
        x_im.ctypes.data_as(dp), ctypes.c_int(w_db.size), ctypes.c_int(model.n_exc),
        ctypes.cast(libc.calloc, ctypes.c_void_p))
    assert rc == 0
    n_knots = int(round(REPEAT_FACTOR * duration / knot))
    knots = np.concatenate([np.arange(0, 3 * n_knots, 7), [3 * n_knots - 1]])
    ncol = 1 + model.n_exc
    got = np.zeros((3, knots.size, ncol))
    v, d, e = (np.zeros(ncol) for _ in range(3))
    for j, n in enumerate(knots):
        sea_lib.bagwec_sea_knot(buf, ctypes.c_long(int(n)), v.ctypes.data_as(dp),
                                d.ctypes.data_as(dp), e.ctypes.data_as(dp))
        got[:, j] = v, d, e
    sea_lib.bagwec_sea_free(buf, ctypes.cast(libc.free, ctypes.c_void_p))
    from bagwec.timedomain.waves import WaveComponents

    t = knots * knot
    x_ramp = np.clip(t / ramp, 0, 1)
    k = math.pi / ramp
    r = 0.5 * (1 - np.cos(math.pi * x_ramp))
    dr = np.where(t < ramp, 0.5 * k * np.sin(math.pi * x_ramp), 0.0)
    ddr = np.where(t < ramp, 0.5 * k**2 * np.cos(math.pi * x_ramp), 0.0)
    series = []
    for order in range(3):
        comp = WaveComponents(omega=sea.omega, amplitude=sea.amplitude * sea.omega**order,
                              phase=sea.phase + 0.5 * math.pi * order,
                              repeat_period=sea.repeat_period)
        _, eta = comp.elevation_series(knot, 3 * n_knots)
        _, force = comp.excitation_series(knot, 3 * n_knots, omega_db, x_model)
        series.append(np.column_stack([eta, force])[knots])
    f, df, ddf = series
    rr, dd, ee = r[:, None], dr[:, None], ddr[:, None]
    ref = [rr * f, dd * f + rr * df, ee * f + 2 * dd * df + rr * ddf]
    for order in range(3):
        scale = np.max(np.abs(ref[order]), axis=0)
        err = np.max(np.abs(got[order] - ref[order]), axis=0) / scale
        # round-off of a length-4096 Bluestein transform over 3 repeat periods: ~2e-12
        assert np.max(err) < 5e-12, f"derivative {order}: relative error {np.max(err):.2e}"


def test_cs_equals_same_integrator_regular(built):
    """CS (ETD2RK in C) == ETD2RK in Python on the CasADi model, regular wave: 1e-6."""
    model, exc = built["model"], built["excitation"]
    a, period, ramp = 0.01, 1.5, 3.0
    res = _run(built, wave_amplitude=a, wave_period=period, ramp_time=ramp, step_size=0.025)
    p = _parameters(model, exc, 0, amplitude=a, period=period, ramp=ramp)
    u0 = model.zero_input()
    y_ref = _etd2_reference(model, p, lambda t: u0, 20.0, 0.05, 0.025)
    _compare(res, y_ref, model, 1e-6)


def test_cs_equals_same_integrator_jonswap(built):
    """CS in a JONSWAP sea == Python ETD2RK with simulate's quintic input of the same sea."""
    from bagwec.fmu.export import fmu_sea
    from bagwec.timedomain.integrate import irregular_input

    model, exc = built["model"], built["excitation"]
    hs, tp, seed, duration, ramp, stop = 0.04, 1.4, 3, 1000.0, 5.0, 15.0
    sea = fmu_sea(model.excitation, hs=hs, tp=tp, gamma=3.3, seed=seed, duration=duration)
    res = _run(built, stop=stop, wave_mode=1, hs=hs, tp=tp, seed=seed, wave_duration=duration,
               ramp_time=ramp, wave_dt=0.25, step_size=0.025)
    _, _, u = irregular_input(model, sea, 0.05, int(stop / 0.05) + 21, ramp,
                              hold=5)

    def u_of_t(t):
        n = int(math.floor(t / 0.25))
        return u[:, min(5 * n, u.shape[1] - 1)]

    p = _parameters(model, exc, 1, ramp=ramp)
    y_ref = _etd2_reference(model, p, u_of_t, stop, 0.05, 0.025)
    _compare(res, y_ref, model, 1e-6)


def test_pto_control_step_relinearises(built):
    """pto_control 1 -> 20 at t = 2 s: the FMU recomputes L at the new conductance (with L
    kept at the old one the explicit remainder is unstable at this step) and equals a
    Python ETD2RK that does the same, to 1e-6."""
    from bagwec.timedomain.model import OUTPUT_NAMES

    model, exc = built["model"], built["excitation"]
    a, period, ramp, factor = 0.01, 1.5, 3.0, 20.0
    fmu, vr, _, _cb = _slave(built)
    _start(fmu, vr, {"wave_amplitude": a, "wave_period": period, "ramp_time": ramp})
    names = ("z_float", "p1", "tension")
    first = _steps(fmu, vr, 0.0, 40, names=names)
    fmu.setReal([vr["pto_control"]], [factor])
    second = _steps(fmu, vr, 2.0, 100, names=names)
    fmu.terminate()
    fmu.freeInstance()
    g0 = model.defaults["pto_conductance"]
    p1 = _parameters(model, exc, 0, amplitude=a, period=period, ramp=ramp)
    p2 = _parameters(model, exc, 0, amplitude=a, period=period, ramp=ramp,
                     pto_conductance=factor * g0)
    u0 = model.zero_input()
    y1, x, env = _etd2_reference(model, p1, lambda t: u0, 2.0, 0.05, 0.025,
                                 return_state=True)
    y2 = _etd2_reference(model, p2, lambda t: u0, 5.0, 0.05, 0.025, x0=x, t_start=2.0,
                         carry=env)
    mean_p = model.equilibrium.pressure
    ref = np.vstack([y1[1:], y2[1:]])
    got = np.vstack([first, second])
    assert np.all(np.isfinite(got))
    for j, name in enumerate(names):
        r = ref[:, OUTPUT_NAMES.index(name)] - (mean_p if name == "p1" else 0.0)
        scale = np.max(np.abs(r - r[0])) if name == "tension" else np.max(np.abs(r))
        assert np.max(np.abs(got[:, j] - r)) <= 1e-6 * scale, name


def _simulate_reference(model, exc, wave, stop, ramp=None):
    from bagwec.timedomain.integrate import simulate

    r = simulate(model, duration=stop, dt=0.05, wave=wave, rtol=1e-8,
                 atol=1e-10, ramp_duration=ramp)
    assert r.status == "ok"
    return r.dataset


def _compare_ds(res, ds, rel):
    for name in ("eta", "z_float", "z_bottom", "p1", "p2", "tension", "pto_power"):
        ref = ds[name].values
        got = res[name][:ref.size]
        scale = np.max(np.abs(ref - ref[0])) if name == "tension" else np.max(np.abs(ref))
        err = np.max(np.abs(got - ref)) / scale
        assert err < rel, f"{name}: max error {err:.2e} of its range > {rel}"


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_regular_wave_equals_simulate(built, fmi_type):
    """fmpy CS and ME vs `bagwec simulate` (CVODES): different integrators, 1 %."""
    from bagwec.timedomain.waves import RegularWave

    a, period, ramp = 0.01, 1.5, 3.0
    ds = _simulate_reference(built["model"], built["excitation"],
                             RegularWave(amplitude=a, period=period, ramp_duration=ramp), 20.0)
    res = _run(built, fmi_type, wave_amplitude=a, wave_period=period, ramp_time=ramp)
    _compare_ds(res, ds, 0.01)


def test_jonswap_equals_simulate(built):
    """The FMU's own JONSWAP sea (same seed) vs `bagwec simulate` of `fmu_sea`: 1 %."""
    from bagwec.fmu.export import fmu_sea

    hs, tp, seed, duration, ramp = 0.04, 1.4, 5, 1000.0, 5.0
    sea = fmu_sea(built["model"].excitation, hs=hs, tp=tp, gamma=3.3, seed=seed,
                  duration=duration)
    ds = _simulate_reference(built["model"], built["excitation"], sea, 20.0, ramp=ramp)
    res = _run(built, wave_mode=1, hs=hs, tp=tp, seed=seed, wave_duration=duration,
               ramp_time=ramp)
    _compare_ds(res, ds, 0.01)


@pytest.mark.parametrize("fit", ["spectral-factor",
                                 pytest.param("common-pole", marks=pytest.mark.slow)])
def test_small_regular_waves_reproduce_raos(fit, request):
    """Steady-state harmonics at 6 periods (a = 1 mm) against bagwec.frequency.linear with
    the same BEM database (its tabulated A, B, X; the FMU carries the fitted memory model).
    Measured with the default spectral-factor fit (2026-12-25): amplitudes <= 0.46 %,
    phases <= 1.1e-3 rad, mean power <= 0.91 % (0.8 s, where the FMU's step adds most);
    with the common-pole fit (slow; 2026-12-15) 0.74 %, 2.2e-3 rad, 0.79 %; bounds 1.5 %,
    0.01 rad, 1.6 % (before: 2 %, 0.05 rad, 2 %). Until 2026-12-25 the "common-pole" case
    ran the default fit: the fit is asserted now."""
    from bagwec.frequency import linear as frequency

    built = request.getfixturevalue("built" if fit == "spectral-factor" else "built_common_pole")
    assert built["method"] == fit
    model = built["model"]
    worst = {"amplitude": 0.0, "phase": 0.0, "power": 0.0}
    periods = np.linspace(0.8, 2.5, 6)[::-1]  # omega increasing
    omegas = 2 * np.pi / periods
    lin = frequency.linear_model(model.equilibrium, model.case)
    coeffs = frequency.hydro_coefficients(reference_database("M"), lin.mode_names,
                                          model.equilibrium)
    ref = frequency.solve(lin, coeffs, omegas)
    amp, n_fit = 0.001, 10
    for k, (period, omega) in enumerate(zip(periods, omegas)):
        # >= 45 s: the lightly damped bag modes' free transients must have died out
        stop = period * math.ceil(max(30 * period, 45.0) / period)
        dt = period / 40
        res = _run(built, stop=stop, dt=dt, wave_amplitude=amp, wave_period=period,
                   ramp_time=5 * period)
        t = res["time"]
        sel = t > stop - n_fit * period + 1e-9
        phase = np.exp(-1j * omega * t[sel])

        def harmonic(name):
            return 2 * np.mean(res[name][sel] * phase) / amp

        for name, expected in (("z_top", ref["xi"][k, 0]), ("z_bottom", ref["xi"][k, 1]),
                               ("p1", ref["p1"][k]), ("p2", ref["p2"][k])):
            z = harmonic(name)
            worst["amplitude"] = max(worst["amplitude"], abs(abs(z) / abs(expected) - 1))
            worst["phase"] = max(worst["phase"], abs(np.angle(z / expected)))
            assert abs(z) == pytest.approx(abs(expected), rel=0.015), (name, period)
            assert abs(np.angle(z / expected)) < 0.01, (name, period)
        power = np.mean(res["pto_power"][sel]) / amp**2
        worst["power"] = max(worst["power"], abs(power / ref["power"][k] - 1))
        assert power == pytest.approx(ref["power"][k], rel=0.016), ("power", period)
    print(f"FMU RAOs, {fit} fit ({model.n_r} radiation states): amplitudes within "
          f"{worst['amplitude']:.2%}, phases {worst['phase']:.1e} rad, power "
          f"{worst['power']:.2%}")


def _slave(built, name="a"):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (
        FMU2Slave,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    md = read_model_description(built["path"])
    folder = built.setdefault("unzipped", extract(built["path"]))
    messages = []

    def logger(env, instance, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    libc = ctypes.CDLL(None)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(("calloc", libc))
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(("free", libc))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate(callbacks=cb)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr, messages, cb


def _start(fmu, vr, reals=None, ints=None):
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for k, v in (reals or {}).items():
        fmu.setReal([vr[k]], [v])
    for k, v in (ints or {}).items():
        fmu.setInteger([vr[k]], [v])
    fmu.exitInitializationMode()


def _steps(fmu, vr, t0, n, h=0.05, names=("z_float", "p1", "tension")):
    out = []
    for i in range(n):
        fmu.doStep(t0 + i * h, h)
        out.append(fmu.getReal([vr[k] for k in names]))
    return np.array(out)


def test_outputs_are_finite_in_initialisation_mode(built):
    """Every output read in initialisation mode (what libcosim forwards to the connected
    inputs before the first step) is finite and, at the equilibrium, the pressures'
    deviations and the PTO power are 0; also after a parameter is set there."""
    from bagwec.fmu.description import OUTPUTS

    md_outputs = [name for name, _unit, _text in OUTPUTS]
    fmu, vr, _messages, _cb = _slave(built)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    before = fmu.getReal([vr[k] for k in md_outputs])
    fmu.setReal([vr["pto_conductance"]], [2.0 * fmu.getReal([vr["pto_conductance"]])[0]])
    after = fmu.getReal([vr[k] for k in md_outputs])
    fmu.exitInitializationMode()
    ready = fmu.getReal([vr[k] for k in md_outputs])
    fmu.terminate()
    fmu.freeInstance()
    for values in (before, after, ready):
        assert all(math.isfinite(v) for v in values), dict(zip(md_outputs, values))
        for name, v in zip(md_outputs, values):
            if name in ("p1", "p2", "pto_power", "mass_flow"):
                assert abs(v) < 1e-9, (name, v)


def test_invalid_parameters_are_refused(built):
    from fmpy.fmi1 import FMICallException

    fmu, vr, messages, _cb = _slave(built)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for name, value in (("wave_amplitude", -0.1), ("wave_period", float("nan")),
                        ("gamma", 20.0), ("pto_conductance", -1.0)):
        with pytest.raises(FMICallException):
            fmu.setReal([vr[name]], [value])
        assert name in messages[-1][2] and messages[-1][0] == 3  # fmi2Error
    with pytest.raises(FMICallException):
        fmu.setInteger([vr["wave_mode"]], [7])
    assert "wave_mode" in messages[-1][2]
    # consistent values only checked at the end of initialisation: the longest peak period
    # with the shortest realisation leaves no component in the band
    fmu.setInteger([vr["wave_mode"]], [1])
    fmu.setReal([vr["tp"]], [20.0])
    fmu.setReal([vr["wave_duration"]], [1.0])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert "no wave component" in messages[-1][2]
    fmu.freeInstance()


def test_limit_is_reported_not_crashed(built):
    """A wave far too big for the device: CS stops with fmi2Discard, logs the limit."""
    from bagwec.timedomain.model import LIMIT_NAMES

    messages = []

    def logger(env, instance, status, category, message):
        messages.append(message.decode())

    res = simulate_fmu(built["path"], stop_time=30.0, output_interval=0.05, logger=logger,
                       start_values={"wave_amplitude": 0.6, "wave_period": 2.5,
                                     "ramp_time": 2.0}, output=["z_float"])
    assert res["time"][-1] < 30.0
    assert any("validity limit" in m or "integration failed" in m for m in messages)
    assert any(name in m for m in messages for name in LIMIT_NAMES) or any(
        "integration failed" in m for m in messages)


def test_instances_reset_and_state(built):
    fmu_a, vr, _, _cb_a = _slave(built, "a")
    fmu_b, _, _, _cb_b = _slave(built, "b")
    _start(fmu_a, vr, {"wave_amplitude": 0.01, "ramp_time": 2.0})
    _start(fmu_b, vr, {"wave_amplitude": 0.02, "wave_period": 2.0, "ramp_time": 2.0})
    ya, yb = [], []
    for i in range(100):  # interleaved
        ya.append(_steps(fmu_a, vr, i * 0.05, 1)[0])
        yb.append(_steps(fmu_b, vr, i * 0.05, 1)[0])
    ya, yb = np.array(ya), np.array(yb)
    # a alone after a reset equals a interleaved with b
    fmu_a.reset()
    _start(fmu_a, vr, {"wave_amplitude": 0.01, "ramp_time": 2.0})
    again = _steps(fmu_a, vr, 0.0, 100)
    assert np.array_equal(again, ya)
    assert not np.allclose(ya, yb)
    # get/set and serialised state: replaying from t = 5 s gives the same values
    state = fmu_a.getFMUstate()
    blob = fmu_a.serializeFMUstate(state)
    first = _steps(fmu_a, vr, 5.0, 40)
    fmu_a.setFMUstate(state)
    assert np.array_equal(_steps(fmu_a, vr, 5.0, 40), first)
    restored = fmu_a.deSerializeFMUstate(blob)
    fmu_a.setFMUstate(restored)
    assert np.array_equal(_steps(fmu_a, vr, 5.0, 40), first)
    fmu_a.freeFMUstate(state)
    fmu_a.freeFMUstate(restored)
    for fmu in (fmu_a, fmu_b):
        fmu.terminate()
        fmu.freeInstance()


def test_instances_in_threads_equal_sequential(built):
    """Instances share no mutable state: two stepping at the same time in two threads (ctypes
    releases the GIL during the C calls) give the results of running them one after the
    other, bit for bit."""
    import threading

    starts = ({"wave_amplitude": 0.01, "ramp_time": 2.0},
              {"wave_amplitude": 0.02, "wave_period": 2.0, "ramp_time": 2.0})

    def runs(parallel):
        slaves = [_slave(built, f"thread{i}") for i in range(len(starts))]
        for (fmu, vr, _, _cb), start in zip(slaves, starts):
            _start(fmu, vr, start)
        out = [None] * len(slaves)

        def work(i):
            fmu, vr, _, _cb = slaves[i]
            out[i] = _steps(fmu, vr, 0.0, 200)

        if parallel:
            threads = [threading.Thread(target=work, args=(i,)) for i in range(len(slaves))]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
        else:
            for i in range(len(slaves)):
                work(i)
        for fmu, *_ in slaves:
            fmu.terminate()
            fmu.freeInstance()
        return out

    sequential, parallel = runs(False), runs(True)
    for seq, par in zip(sequential, parallel):
        assert np.array_equal(seq, par)
    assert not np.allclose(sequential[0], sequential[1])


def test_step_failed_state_and_restore(built):
    """A validity limit left in fmi2DoStep: fmi2Discard, the instance is in stepFailed (the
    status and the outputs can be read, another step is an illegal call), and restoring an
    FMU state saved before goes back to stepComplete and steps again."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2LastSuccessfulTime, fmi2Terminated

    fmu, vr, messages, _cb = _slave(built)
    _start(fmu, vr, {"wave_amplitude": 0.6, "wave_period": 2.5, "ramp_time": 2.0})
    saved = fmu.getFMUstate()
    h, t = 0.05, 0.0
    with pytest.raises(FMICallException) as failed:
        for _ in range(600):  # the limit is left after ~1 s (test_limit_is_reported...)
            fmu.doStep(t, h)
            t += h
    assert failed.value.status == fmi2Discard
    assert fmu.getBooleanStatus(fmi2Terminated)
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(t, abs=1e-12)
    assert math.isfinite(fmu.getReal([vr["z_float"]])[0])
    with pytest.raises(FMICallException) as again:
        fmu.doStep(t, h)
    assert again.value.status == fmi2Error
    assert "fmi2DoStep: not allowed in state stepFailed" in messages[-1][2]
    fmu.setFMUstate(saved)
    fmu.doStep(0.0, h)
    assert math.isfinite(fmu.getReal([vr["z_float"]])[0])
    fmu.freeFMUstate(saved)
    fmu.terminate()
    fmu.freeInstance()


SMALL_GUID = "{00000000-0000-0000-0000-0000bagwec04}"


def _gcc(*args):
    """gcc with the arguments; no output allowed (a warning fails the test)."""
    proc = subprocess.run(["gcc", *map(str, args)], capture_output=True, text=True)
    assert proc.returncode == 0 and not proc.stderr.strip(), \
        f"gcc {' '.join(map(str, args))}:\n{proc.stderr[-6000:]}"


def _defined_symbols(path, dynamic=False):
    proc = subprocess.run(["nm", "--defined-only", "-D" if dynamic else "-g", str(path)],
                          capture_output=True, text=True, check=True)
    return sorted(line.split()[-1] for line in proc.stdout.splitlines()
                  if line.split()[-2:-1] in (["T"], ["t"]))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The wrapper of both FMI versions with the generated C of a small model (4 tendon
    elements, no radiation memory, synthetic excitation: generated and compiled in a few
    seconds), every wrapper file compiled with gcc -std=c99 -Wall -Wextra -Werror -O2 (-O2:
    some warnings, e.g. maybe-uninitialized, come from the optimiser's analysis; the
    generated bag_model.c also with -Wno-unused-parameter, as CasADi's functions ignore
    some of their arguments), and the front-ends once more with a function-name prefix."""
    import dataclasses

    from bagwec.config.scenario import load_scenario
    from bagwec.fmu.export import (
        PLATFORM_DIR,
        WRAPPER_FILES,
        fmi_header_dir,
        generate_sources,
    )
    from bagwec.statics.trajectory import solve_case
    from bagwec.timedomain.model import build_model

    if shutil.which("gcc") is None or shutil.which("nm") is None:
        pytest.skip("needs gcc and nm")
    sc = load_scenario(REPO / "scenarios" / "case_M.toml")
    device = dataclasses.replace(sc.device, bag=dataclasses.replace(sc.device.bag,
                                                                    n_elements=4))
    # strip hydrodynamics: no memory states, the strip excitation table (a small C model)
    model = build_model(device, sc.case, None, equilibrium=solve_case(device, sc.case))
    root = tmp_path_factory.mktemp("small")
    warn = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-fPIC", "-fvisibility=hidden",
            f"-I{fmi_header_dir()}"]
    # laid out as unzipped FMUs: <root>/fmi<version>/binaries/<platform>/small.so (fmpy)
    out = {"model": model, "unzipped": {}, "exports": {}, "prefixed": {}}
    for version in (2, 3):
        src = root / f"sources{version}"
        generate_sources(model, src, guid=SMALL_GUID, fmi_version=version)
        objects = [src / "bag_model.o"]
        _gcc(*warn, "-Wno-unused-parameter", f"-I{src}", "-c", src / "bag_model.c",
             "-o", objects[0])
        for name in WRAPPER_FILES[version]:
            if name.endswith(".c"):
                objects.append(src / name.replace(".c", ".o"))
                _gcc(*warn, f"-I{src}", "-c", src / name, "-o", objects[-1])
        out["unzipped"][version] = root / f"fmi{version}"
        lib = out["unzipped"][version] / "binaries" / PLATFORM_DIR[version] / "small.so"
        lib.parent.mkdir(parents=True)
        _gcc("-shared", *objects, "-o", lib, "-lm")
        out["exports"][version] = _defined_symbols(lib, dynamic=True)
        prefixed = src / "prefixed.o"
        _gcc(*warn, f"-I{src}", f"-DFMI{version}_FUNCTION_PREFIX=bagwec_small_", "-c",
             src / f"bagwec_fmi{version}.c", "-o", prefixed)
        out["prefixed"][version] = _defined_symbols(prefixed)
    return out


def _standard_functions(version):
    """The function names fmi<version>Functions.h defines (its fmi*FullName macros)."""
    import re

    from bagwec.fmu.export import fmi_header_dir

    text = (fmi_header_dir() / f"fmi{version}Functions.h").read_text()
    return sorted(set(re.findall(rf"#define\s+(fmi{version}\w+)\s+fmi{version}FullName", text)))


def test_wrapper_compiles_clean_and_exports_the_standard(small):
    """Both front-ends compile without a warning (-Wall -Wextra -Werror, see `small`), each
    binary exports exactly the functions of its standard and nothing else (no fmi2* in an
    FMI 3 binary, no model internals), and FMIx_FUNCTION_PREFIX prefixes every one."""
    for version in (2, 3):
        standard = _standard_functions(version)
        assert len(standard) > 40
        assert small["exports"][version] == standard
        assert small["prefixed"][version] == sorted("bagwec_small_" + f for f in standard)


def _small_fmu2(small, kind, messages, name="small"):
    from fmpy.fmi2 import (
        FMU2Model,
        FMU2Slave,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    def logger(env, instance, status, category, message):
        messages.append(message.decode())

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    libc = ctypes.CDLL(None)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(("calloc", libc))
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(("free", libc))
    cls = FMU2Slave if kind == "cs" else FMU2Model
    fmu = cls(guid=SMALL_GUID, unzipDirectory=str(small["unzipped"][2]),
              modelIdentifier="small", instanceName=name)
    fmu.instantiate(callbacks=cb)
    fmu._keep_callbacks = cb  # the C keeps pointers to them
    return fmu


def _refused(call, messages, *words):
    """call() fails with an error status and logs a message holding every word."""
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status == 3, info.value
    assert all(w in messages[-1] for w in words), (words, messages[-1])


def _raw(fmu, name, *args):
    """Status of the C function `name` called directly (functions fmpy's class for the
    other interface type does not wrap)."""
    fn = getattr(fmu.dll, name)
    fn.restype = ctypes.c_int
    component = fmu.component
    if not isinstance(component, ctypes.c_void_p):  # a plain int would be cut to a C int
        component = ctypes.c_void_p(component)
    return fn(component, *args)


def test_state_machine_fmi2(small):
    """Every FMI 2 function checks the state first: illegal calls return fmi2Error and log
    the function and the state; ME-only functions refuse a Co-Simulation instance and vice
    versa; legal sequences (reset, terminate, ...) work."""
    from bagwec.fmu.description import VR

    z = VR["out0"] + 1
    msgs = []
    cs = _small_fmu2(small, "cs", msgs)
    _refused(lambda: cs.doStep(0.0, 0.05), msgs, "fmi2DoStep", "state instantiated")
    _refused(lambda: cs.getReal([z]), msgs, "fmi2GetReal", "state instantiated")
    cs.setupExperiment(startTime=0.0)
    cs.enterInitializationMode()
    _refused(lambda: cs.setupExperiment(startTime=0.0), msgs, "fmi2SetupExperiment",
             "state initializationMode")
    dx = (ctypes.c_double * small["model"].n_x)()
    assert _raw(cs, "fmi2GetDerivatives", dx, ctypes.c_size_t(len(dx))) == 3
    assert "fmi2GetDerivatives" in msgs[-1] and "Co-Simulation instance" in msgs[-1]
    cs.exitInitializationMode()
    cs.doStep(0.0, 0.05)
    assert math.isfinite(cs.getReal([z])[0])
    _refused(lambda: cs.enterInitializationMode(), msgs, "fmi2EnterInitializationMode",
             "state stepComplete")
    cs.terminate()
    _refused(lambda: cs.doStep(0.05, 0.05), msgs, "fmi2DoStep", "state terminated")
    assert math.isfinite(cs.getReal([z])[0])  # allowed when terminated
    cs.reset()
    cs.setupExperiment(startTime=0.0)  # instantiated again
    cs.freeInstance()

    me = _small_fmu2(small, "me", msgs)
    me.setupExperiment(startTime=0.0)
    me.enterInitializationMode()
    me.exitInitializationMode()
    assert not me.newDiscreteStates()[1]  # eventMode, not terminated
    me.enterContinuousTimeMode()
    _refused(lambda: me.newDiscreteStates(), msgs, "fmi2NewDiscreteStates",
             "state continuousTimeMode")
    assert _raw(me, "fmi2DoStep", ctypes.c_double(0.0), ctypes.c_double(0.05), 1) == 3
    assert "fmi2DoStep" in msgs[-1] and "Model Exchange instance" in msgs[-1]
    me.getDerivatives(dx, len(dx))
    assert np.all(np.isfinite(np.array(dx)))
    me.terminate()
    me.freeInstance()


def test_state_machine_fmi3(small):
    """The FMI 3 front-end, over the same model: its own state machine (no fmi2 underneath),
    illegal calls refused with the function and the state named."""
    from fmpy.fmi3 import FMU3Model, FMU3Slave

    from bagwec.fmu.description import VR

    z = VR["out0"] + 1
    msgs = []

    def log(env, status, category, message):
        msgs.append(message.decode())

    def make(cls):
        fmu = cls(guid=SMALL_GUID, unzipDirectory=str(small["unzipped"][3]),
                  modelIdentifier="small", instanceName="small3")
        fmu.instantiate(logMessage=log)
        return fmu

    cs = make(FMU3Slave)
    _refused(lambda: cs.getFloat64([z]), msgs, "fmi3GetFloat64", "state Instantiated")
    _refused(lambda: cs.doStep(0.0, 0.05), msgs, "fmi3DoStep", "state Instantiated")
    cs.enterInitializationMode(startTime=0.0)
    cs.exitInitializationMode()
    _refused(lambda: cs.enterStepMode(), msgs, "fmi3EnterStepMode", "state StepMode")
    _refused(lambda: cs.enterEventMode(), msgs, "fmi3EnterEventMode", "Co-Simulation")
    event, terminate, early, last = cs.doStep(0.0, 0.05)
    assert not (event or terminate or early) and last == pytest.approx(0.05, abs=1e-15)
    assert math.isfinite(cs.getFloat64([z])[0])
    assert cs.getFloat64([VR["time"]])[0] == pytest.approx(0.05, abs=1e-15)
    cs.terminate()
    _refused(lambda: cs.doStep(0.05, 0.05), msgs, "fmi3DoStep", "state Terminated")
    cs.reset()
    cs.enterInitializationMode(startTime=0.0)  # Instantiated again
    cs.freeInstance()

    me = make(FMU3Model)
    me.enterInitializationMode(startTime=0.0)
    me.exitInitializationMode()
    assert not me.updateDiscreteStates()[1]  # EventMode, not terminated
    me.enterContinuousTimeMode()
    _refused(lambda: me.updateDiscreteStates(), msgs, "fmi3UpdateDiscreteStates",
             "state ContinuousTimeMode")
    flags = [ctypes.c_bool() for _ in range(3)]
    last = ctypes.c_double()
    status = _raw(me, "fmi3DoStep", ctypes.c_double(0.0), ctypes.c_double(0.05), True,
                  *map(ctypes.byref, flags), ctypes.byref(last))
    assert status == 3 and "fmi3DoStep" in msgs[-1] and "Model Exchange instance" in msgs[-1]
    dx = (ctypes.c_double * small["model"].n_x)()
    me.getContinuousStateDerivatives(dx, len(dx))
    assert np.all(np.isfinite(np.array(dx)))
    me.terminate()
    me.freeInstance()


def test_c_checks_the_parameter_table(small):
    """The C accepts each parameter and input at its limits and refuses the next double (or
    integer) outside, naming it; its defaults are the table's (bagwec_parameters.h is
    generated from bagwec.fmu.parameters, the sea defaults from SEA_DEFAULTS)."""
    from bagwec.config.runspec import SEA_DEFAULTS
    from bagwec.fmu.description import VR
    from bagwec.fmu.parameters import INTEGER_PARAMETERS, PTO_CONTROL, case_parameters

    msgs = []
    fmu = _small_fmu2(small, "cs", msgs)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    model = small["model"]
    omega = model.excitation.omega
    REAL_PARAMETERS = case_parameters(model.defaults["pto_conductance"],  # noqa: N806
                                      (omega.min(), omega.max()))
    defaults = fmu.getReal([VR["par0"] + i for i in range(len(REAL_PARAMETERS))])
    for p, got in zip(REAL_PARAMETERS, defaults):
        want = model.defaults["pto_conductance"] if p.default is None else p.default
        assert got == want, p.name
    assert defaults[0] == SEA_DEFAULTS["amplitude_m"][0]
    assert fmu.getInteger([VR[p.name] for p in INTEGER_PARAMETERS]) == [
        p.default for p in INTEGER_PARAMETERS]
    rows = [(VR["par0"] + i, p) for i, p in enumerate(REAL_PARAMETERS)]
    rows += [(VR["pto_control"], PTO_CONTROL)]
    for vr, p in rows:
        for value in (p.minimum, p.maximum):
            fmu.setReal([vr], [value])
        for value in (np.nextafter(p.minimum, -np.inf), np.nextafter(p.maximum, np.inf)):
            _refused(lambda: fmu.setReal([vr], [float(value)]), msgs, p.name)
    from bagwec.fmu.parameters import EXCITATION_INPUT

    exc = EXCITATION_INPUT
    for value in (exc.minimum, exc.maximum):
        fmu.setReal([VR["exc0"]], [value])
    _refused(lambda: fmu.setReal([VR["exc0"]], [np.nextafter(exc.maximum, np.inf)]), msgs,
             "excitation_float_heave")
    for p in INTEGER_PARAMETERS:
        for value in (p.minimum, p.maximum):
            fmu.setInteger([VR[p.name]], [value])
        _refused(lambda: fmu.setInteger([VR[p.name]], [p.minimum - 1]), msgs, p.name)
    _refused(lambda: fmu.setInteger([VR["wave_mode"]], [3]), msgs, "wave_mode")
    fmu.freeInstance()


def test_readme_variables_are_the_table():
    """The variable table of the FMU's README.md (shipped as documentation/README.md) shows
    the defaults, units and ranges of bagwec.fmu.parameters."""
    from bagwec.fmu.export import fmu_source_dir
    from bagwec.fmu.parameters import EXCITATION_INPUT, PARAMETERS, PTO_CONTROL

    rows = {}
    for line in (fmu_source_dir() / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = cells
    for p in (*PARAMETERS, PTO_CONTROL, EXCITATION_INPUT):
        name = "excitation_<mode>" if p is EXCITATION_INPUT else p.name
        _, causality, kind, unit, default, meaning = rows[name]
        assert causality.startswith(p.causality) and kind == p.type, name
        assert unit == (p.unit or "-"), name
        assert default == ("case value" if p.default is None else repr(p.default)), name
        if p.type == "Real" and p.minimum is None:  # bagwec.fmu.parameters.case_parameters
            assert meaning.endswith("range: the periods of the excitation table"), name
        elif p.type == "Real":
            assert meaning.endswith(f"range [{p.minimum!r}, {p.maximum!r}]"), name


def test_libcosimpy_equals_fmpy(built):
    """Open Simulation Platform's libcosim (FMI Library) runs the CS FMU like fmpy: 1e-6."""
    cosim = pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    names = ["z_float", "p1", "p2", "tension", "pto_power"]
    start = {"wave_amplitude": 0.01, "wave_period": 1.8, "ramp_time": 3.0}
    ref = _run(built, stop=10.0, outputs=names, **start)
    from bagwec.fmu.description import REAL_PARAMETERS, VR

    par = {name: VR["par0"] + i for i, (name, *_rest) in enumerate(REAL_PARAMETERS)}
    out_vr = {v.name: v.valueReference for v in _model_variables(built) if v.causality ==
              "output"}
    ex = cosim.CosimExecution.from_step_size(step_size=int(0.05e9))
    slave = CosimLocalSlave(fmu_path=built["path"], instance_name="wec")
    idx = ex.add_local_slave(local_slave=slave)
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    for name, value in start.items():
        ex.real_initial_value(slave_index=idx, variable_reference=par[name], value=value)
    rows = []
    for _ in range(200):
        assert ex.step()
        rows.append(obs.last_real_values(slave_index=idx,
                                         variable_references=[out_vr[n] for n in names]))
    rows = np.array(rows)
    for j, name in enumerate(names):
        r = ref[name][1:201]
        scale = np.max(np.abs(r - r[0])) if name == "tension" else np.max(np.abs(r))
        assert np.max(np.abs(rows[:, j] - r)) <= 1e-6 * scale, name


def _model_variables(built):
    from fmpy import read_model_description

    return read_model_description(built["path"]).modelVariables


@pytest.mark.slow
def test_million_steps_without_memory_growth(built):
    """1e6 CS steps (dt = 1 ms): the resident memory does not grow."""
    fmu, vr, _, _cb = _slave(built)
    _start(fmu, vr, {"wave_amplitude": 0.01, "ramp_time": 2.0, "step_size": 0.001})

    def rss_kb():
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * 4

    h = 0.001
    ref = None
    vr_out = [vr["z_float"]]
    for i in range(1_000_000):
        fmu.doStep(i * h, h)
        if i % 1000 == 0:
            fmu.getReal(vr_out)
        if i == 100_000:
            ref = rss_kb()
    grown = rss_kb() - ref
    assert grown < 1024, f"resident memory grew by {grown} kB over 9e5 steps"
    assert math.isfinite(fmu.getReal(vr_out)[0])
    fmu.terminate()
    fmu.freeInstance()


def test_cli_export_fmi3_writes_an_fmi3_fmu(tmp_path):
    """``bagwec export-fmu ... --fmi 3`` reaches the exporter (it wrote an FMI 2.0 FMU before
    the assembly: export_scenario did not pass the version on)."""
    from bagwec.cli.main import main

    out = tmp_path / "m3.fmu"
    assert main(["export-fmu", str(scenario_path("M")), "-o", str(out), "--fmi", "3",
                 "--hydro", "strip", "--optimisation=-O0"]) == 0
    with zipfile.ZipFile(out) as zf:
        xml = zf.read("modelDescription.xml").decode()
        names = zf.namelist()
    assert 'fmiVersion="3.0"' in xml
    assert any(n.startswith("binaries/x86_64-linux/") for n in names)
    assert "sources/bagwec_fmi3.c" in names and "sources/bagwec_fmi2.c" not in names


@pytest.mark.slow
def test_cli_export_and_wheel(tmp_path):
    """The acceptance command `bagwec export-fmu scenarios/case_M.toml -o FILE` (default BEM
    hydrodynamics, the committed database found by content hash) gives a valid FMU; a built
    wheel carries the wrapper and finds it."""
    from fmpy.validation import validate_fmu

    from bagwec.cli.main import main

    out = tmp_path / "case_M.fmu"
    assert main(["export-fmu", str(scenario_path("M")), "-o", str(out),
                 "--optimisation=-O1"]) == 0
    assert validate_fmu(str(out)) == []
    with pytest.raises(ValueError, match="fmi"):
        _raise_fmi4(out)
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q", "-w",
                    str(wheels)], check=True, capture_output=True)
    wheel = next(wheels.glob("bagwec-*.whl"))
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import bagwec.fmu.export as f; "
            "print(f.__file__); print(f.fmu_source_dir())")
    proc = subprocess.run([sys.executable, "-c", code, str(site)], capture_output=True,
                          text=True, check=True)
    module_file, folder = proc.stdout.split()
    assert module_file.startswith(str(site)) and folder == str(site / "bagwec" / "fmu" / "c")
    assert (site / "bagwec" / "fmu" / "c" / "bagwec_fmi2.c").is_file()
    assert (site / "bagwec" / "hydro" / "data" / "hydro_M.nc").is_file()


def _raise_fmi4(out):
    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import export_case

    export_case(assemble(scenario_path("M"), hydro="strip"), out, fmi_version=4)


@pytest.mark.slow
def test_fmi3_equals_fmi2(built, tmp_path):
    """The FMI 3.0 FMU of the same model: validates, exports only fmi3*, and its CS and ME
    runs in fmpy equal the FMI 2.0 FMU's (the same C underneath) to 1e-12; a validity limit
    ends the run early with the logged message."""
    from fmpy import extract
    from fmpy.validation import validate_fmu

    from bagwec.fmu.export import export_fmu

    path = tmp_path / "case_M_fmi3.fmu"
    res = export_fmu(built["model"], path, fmi_version=3,
                     model_identifier="bagwec_M", optimisation="-O1")
    assert math.isfinite(res.compile_time_s) and res.compile_time_s > 0
    assert validate_fmu(str(path)) == []
    lib = ctypes.CDLL(str(Path(extract(str(path))) / "binaries" / "x86_64-linux"
                          / "bagwec_M.so"))
    assert hasattr(lib, "fmi3DoStep") and not hasattr(lib, "fmi2DoStep")
    start = {"wave_amplitude": 0.01, "wave_period": 1.5, "ramp_time": 3.0}
    jonswap = {"wave_mode": 1, "hs": 0.04, "tp": 1.4, "seed": 5, "wave_duration": 1000.0,
               "ramp_time": 5.0}
    names = ["eta", "z_float", "z_bottom", "p1", "p2", "pto_power"]
    for fmi_type, values in (("CoSimulation", start), ("ModelExchange", start),
                             ("CoSimulation", jonswap)):
        kw = {"relative_tolerance": 1e-9} if fmi_type == "ModelExchange" else {}
        ref = simulate_fmu(built["path"], fmi_type=fmi_type, stop_time=10.0,
                           output_interval=0.05, start_values=values, output=names, **kw)
        got = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=10.0, output_interval=0.05,
                           start_values=values, output=names, **kw)
        assert got.size == ref.size
        for name in names:
            scale = np.max(np.abs(ref[name]))
            assert np.max(np.abs(got[name] - ref[name])) <= 1e-12 * scale, (fmi_type, name)
    messages = []

    def logger(env, status, category, message):
        messages.append(message.decode())

    res = simulate_fmu(str(path), stop_time=30.0, output_interval=0.05, logger=logger,
                       start_values={"wave_amplitude": 0.6, "wave_period": 2.5,
                                     "ramp_time": 2.0}, output=["z_float"])
    assert res["time"][-1] < 30.0
    assert any("validity limit" in m or "integration failed" in m for m in messages)
