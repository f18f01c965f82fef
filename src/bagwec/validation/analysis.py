"""Linear vs nonlinear vs FMU: harmonic and spectral analysis of time series.

The time-domain runs of ``bagwec run`` are built so that the analysis is exact for a linear
system:

- irregular sea: the realisation's frequencies are w_k = k dw with dw = 2 pi / W, W the
  analysis window, so after the transient the response is periodic with period W and the
  discrete Fourier transform of the last W seconds of samples t_n = t_0 + n dt,
  n = 0..N-1 (N = W / dt), gives the complex amplitude of every component exactly:

      Y_k = (2 / N) sum_n y(t_n) e^{-i w_k t_n},     y(t) = sum_k Re(Y_k e^{i w_k t}).

  The linear prediction is Y_k = H(w_k) a_k e^{i phi_k} with H the frequency-domain
  transfer function (per unit incident amplitude, phase relative to the incident wave at
  the device axis) and a_k, phi_k the wave components; the mean power of the linear model
  over the window is the spectral sum

      P_lin = sum_k a_k^2 P(w_k),      P(w) = C / (2 rho_air) |p1 - p2|^2 / A^2   [W/m2]

  (the cross terms average to zero over a whole period W), i.e. int 2 S(w) P(w) dw.
  The response spectrum is S_y(w_k) = |Y_k|^2 / (2 dw), the linear one |H(w_k)|^2 S(w_k).
- regular wave: a least-squares fit of a mean and the first three harmonics over the last
  whole number of periods of the window gives the first-harmonic amplitude Y_1.

At the spectral peak the transfer function estimate of a run is the least-squares ratio
H_eff = sum conj(E_k) Y_k / sum |E_k|^2 over the components with S(w_k) >= S_max / 2
(E_k = a_k e^{i phi_k}); the linear counterpart is the same weighted mean of H(w_k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LinearTransfer", "linear_transfer", "Comparison", "component_amplitudes",
           "harmonic_fit", "analyse_irregular", "analyse_regular", "analyse_calm",
           "compare", "wrap_phase", "energy_budget", "RESPONSE_NAMES"]

#: Outputs compared by amplitude and phase: name -> (label, unit of the RAO).
RESPONSE_NAMES = {"z_top": ("top heave (float)", "m/m"),
                  "z_bottom": ("bottom heave (cylinder)", "m/m"),
                  "p1": ("pressure p1", "Pa/m"), "p2": ("pressure p2", "Pa/m")}


@dataclass(frozen=True)
class LinearTransfer:
    """Transfer functions of the frequency-domain model at a set of frequencies.

    Attributes
    ----------
    omega : ndarray (n,)  [rad/s]
    response : dict of ndarray (n,) complex
        ``z_top``, ``z_bottom`` [m/m], ``p1``, ``p2`` [Pa/m] per unit wave amplitude.
    power : ndarray (n,)
        Mean absorbed power per unit amplitude squared [W/m2].
    excitation : ndarray (n, 2N) complex
        The X(w) on the basis modes the reference was forced with [N/m].
    """

    omega: np.ndarray
    response: dict
    power: np.ndarray
    excitation: np.ndarray


def linear_transfer(linear, omegas) -> LinearTransfer:
    """The linear model's response at ``omegas`` [rad/s] (`bagwec.frequency.linear.solve`).

    ``linear`` is a `bagwec.workflow.case.LinearCase`-like pair (``model``,
    ``coefficients``). A(w) and B(w) are the coefficients' own interpolation; X(w) is
    interpolated exactly as the time-domain runs and the FMU do (linear in the real and
    imaginary parts, `bagwec.timedomain.waves.interpolate_excitation`), so the reference and
    the runs are forced by the same X at every frequency of the sea.
    """
    from dataclasses import replace

    from bagwec.frequency.linear import solve
    from bagwec.timedomain.waves import interpolate_excitation

    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    coefficients = linear.coefficients
    added_mass, damping, _ = coefficients.at(w)
    excitation = interpolate_excitation(coefficients.omega, coefficients.excitation, w)
    at_sea = replace(coefficients, omega=w, added_mass=added_mass, damping=damping,
                     excitation=excitation)
    sol = solve(linear.model, at_sea, w)
    return LinearTransfer(omega=w, response={"z_top": sol["xi"][:, 0],
                                             "z_bottom": sol["xi"][:, 1],
                                             "p1": sol["p1"], "p2": sol["p2"]},
                          power=np.asarray(sol["power"], dtype=float), excitation=excitation)


def fit_response_errors(linear, fit, omegas) -> dict:
    """The radiation fit judged where it matters: the frequency model with the fitted A, B.

    Solves the linear model Y x = F (`bagwec.frequency.linear.solve`) twice at ``omegas``
    [rad/s]: with the BEM's A(w), B(w) and with the fit's (`RadiationFit.fitted_coefficients`:
    B_fit = Re K_fit, A_fit = A_inf,fit + Im K_fit / w, which is what the time-domain models
    realise; entries of modes the fit dropped keep the BEM's), the same X. For every output
    the largest difference over ``omegas`` relative to that output's own peak: ``z_top``,
    ``z_bottom`` [m/m], ``p1``, ``p2`` [Pa/m], ``tension`` (the worst element, each element
    by its own peak), and ``power`` [W/m2]. An output that is zero at every frequency (the
    pressures and power of a case without air) is left out, not divided by zero.

    Returns
    -------
    dict
        output name -> relative error [-].
    """
    from dataclasses import replace

    from bagwec.frequency.linear import solve

    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    coefficients = linear.coefficients
    added_mass, damping, excitation = coefficients.at(w)
    names = list(coefficients.mode_names)
    index = [names.index(d) for d in fit.state_space.dofs]
    a_fit, b_fit = fit.fitted_coefficients(w)
    a_mixed, b_mixed = added_mass.copy(), damping.copy()
    a_mixed[np.ix_(range(w.size), index, index)] = a_fit
    b_mixed[np.ix_(range(w.size), index, index)] = b_fit
    bem = solve(linear.model, replace(coefficients, omega=w, added_mass=added_mass,
                                      damping=damping, excitation=excitation), w)
    fitted = solve(linear.model, replace(coefficients, omega=w, added_mass=a_mixed,
                                         damping=b_mixed, excitation=excitation), w)

    def rel(key, column=None):
        ref, got = np.asarray(bem[key]), np.asarray(fitted[key])
        if column is not None:
            ref, got = ref[:, column], got[:, column]
        peak = np.max(np.abs(ref), axis=0)
        live = np.atleast_1d(peak > 0)
        if not live.any():
            return None  # the output is zero in this case (no air: no p1, p2, power)
        err = np.atleast_1d(np.max(np.abs(got - ref), axis=0))[live]
        return float(np.max(err / np.atleast_1d(peak)[live]))

    out = {"z_top": rel("xi", 0), "z_bottom": rel("xi", 1), "p1": rel("p1"),
           "p2": rel("p2"), "tension": rel("tension"), "power": rel("power")}
    return {k: v for k, v in out.items() if v is not None}


def wrap_phase(angle):
    """Angle wrapped to (-pi, pi] [rad]."""
    return np.angle(np.exp(1j * np.asarray(angle)))


def window_indices(time: np.ndarray, window: float) -> slice:
    """Samples of the last ``window`` seconds, the end sample excluded (periodic window)."""
    dt = float(time[1] - time[0])
    n = int(round(window / dt))
    if n + 1 > time.size:
        raise ValueError(f"window = {window!r} s: longer than the run "
                         f"({time[-1] - time[0]:.4g} s)")
    return slice(time.size - 1 - n, time.size - 1)


def energy_budget(time: np.ndarray, pto_power: np.ndarray, damping_power: np.ndarray,
                  window: float) -> dict:
    """Energy absorbed by the PTO and dissipated by the fabric damping over the last window.

    The fabric damping of the nonlinear model (`bagwec.timedomain.model`, eq (4): the force
    zeta C_f qd on the bag's fast shape modes) dissipates the power zeta qd^T C_f qd >= 0
    (the output ``damping_power``). Over the window W (the samples of `window_indices`, the
    same as the mean powers; exact for a W-periodic response)

        E_PTO = int_W (p1 - p2) Q dt,   E_fabric = int_W zeta qd^T C_f qd dt   [J],

    and the share E_fabric / E_PTO [-] says how much of the result the fabric damping (a
    numerical regularisation, not a measured loss) decides.

    Returns
    -------
    dict
        ``window_s`` [s], ``pto_energy_J``, ``fabric_damping_energy_J`` [J],
        ``fabric_damping_share`` [-] (None when the PTO absorbed no energy, e.g. calm water).
    """
    time = np.asarray(time, dtype=float)
    sl = window_indices(time, window)
    dt = float(time[1] - time[0])
    e_pto = float(np.sum(np.asarray(pto_power)[sl]) * dt)
    e_fabric = float(np.sum(np.asarray(damping_power)[sl]) * dt)
    share = e_fabric / e_pto if e_pto > 0 else None
    return {"window_s": (sl.stop - sl.start) * dt, "pto_energy_J": e_pto,
            "fabric_damping_energy_J": e_fabric, "fabric_damping_share": share}


def component_amplitudes(time: np.ndarray, values: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Complex amplitudes Y_k = (2/N) sum_n y(t_n) e^{-i w_k t_n} (absolute time t_n)."""
    t = np.asarray(time, dtype=float)
    y = np.asarray(values, dtype=float)
    n = t.size
    dt = t[1] - t[0]
    dw = 2 * math.pi / (n * dt)
    k = np.rint(np.asarray(omega) / dw).astype(int)
    if np.max(np.abs(k * dw - omega)) > 1e-6 * dw:
        raise ValueError("component_amplitudes: frequencies are not multiples of 2 pi / window")
    spectrum = np.fft.rfft(y)
    return 2.0 / n * spectrum[k] * np.exp(-1j * omega * t[0])


def harmonic_fit(time: np.ndarray, values: np.ndarray, omega: float, n_harmonics: int = 3):
    """Least-squares y = c0 + sum_h Re(Y_h e^{i h w t}); returns (c0, [Y_1..Y_n])."""
    t = np.asarray(time, dtype=float)
    cols = [np.ones_like(t)]
    for h in range(1, n_harmonics + 1):
        cols += [np.cos(h * omega * t), -np.sin(h * omega * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), np.asarray(values, dtype=float),
                               rcond=None)
    return coef[0], coef[1::2] + 1j * coef[2::2]


@dataclass(frozen=True)
class Comparison:
    """One row of a validation table.

    ``error`` is relative (amplitudes, power, variances) or absolute [rad] (phases);
    ``passed`` is None where the row is not graded.
    """

    quantity: str
    unit: str
    linear: float | None
    nonlinear: float | None
    fmu: float | None
    error_nonlinear: float | None
    tol_nonlinear: float | None
    passed_nonlinear: bool | None
    error_fmu: float | None
    tol_fmu: float | None
    passed_fmu: bool | None
    kind: str = "amplitude"  # amplitude, phase, power, variance, rest


def _err(kind, value, ref):
    if value is None or ref is None:
        return None
    if kind == "phase":
        return float(abs(wrap_phase(value - ref)))
    if kind == "rest":
        return float(abs(value))
    return float(abs(value / ref - 1.0)) if ref != 0 else float(abs(value))


def compare(quantity, unit, kind, linear, nonlinear, fmu, tol_nonlinear, tol_fmu,
            graded: bool = True) -> Comparison:
    """A validation row: nonlinear against linear, FMU against nonlinear."""
    e_nl = _err(kind, nonlinear, linear)
    e_fmu = _err(kind, fmu, nonlinear) if kind != "rest" else _err(kind, fmu, None)
    if kind == "rest" and fmu is not None:
        e_fmu = float(abs(fmu))
    ok_nl = None if (e_nl is None or not graded) else bool(e_nl <= tol_nonlinear)
    ok_fmu = None if e_fmu is None else bool(e_fmu <= tol_fmu)
    return Comparison(quantity, unit, linear, nonlinear, fmu, e_nl, tol_nonlinear, ok_nl,
                      e_fmu, tol_fmu, ok_fmu, kind)


def _peak_band(amplitude: np.ndarray) -> np.ndarray:
    s = amplitude**2
    return s >= 0.5 * s.max()


def analyse_irregular(components, transfer: LinearTransfer, runs: dict, window: float,
                      settings, graded: bool = True) -> dict:
    """Spectral validation of irregular-sea runs.

    Parameters
    ----------
    components : bagwec.timedomain.waves.WaveComponents
        The sea (repeat period = ``window``).
    transfer : LinearTransfer
        At ``components.omega``.
    runs : dict
        ``{"nonlinear": Dataset, "fmu": Dataset or None}`` with ``time``, the
        `RESPONSE_NAMES` variables and ``pto_power``.
    window : float
        Analysis window W [s].
    settings : RunSettings
        Tolerances.

    Returns
    -------
    dict
        ``rows`` (list of Comparison), ``spectra`` (per run and output: Y_k arrays,
        plus ``linear``), ``omega``, ``d_omega``, ``wave_spectrum`` S(w_k) [m2 s/rad],
        ``mean_power`` per run and ``linear``.
    """
    w = components.omega
    dw = 2 * math.pi / window
    e = components.amplitude * np.exp(1j * components.phase)
    band = _peak_band(components.amplitude)
    weight = np.abs(e[band])**2
    spectra = {"linear": {}}
    mean_power = {"linear": float(np.sum(components.amplitude**2 * transfer.power))}
    for name in RESPONSE_NAMES:
        spectra["linear"][name] = transfer.response[name] * e
    for label, ds in runs.items():
        if ds is None:
            continue
        t = ds["time"].values
        sl = window_indices(t, window)
        spectra[label] = {name: component_amplitudes(t[sl], ds[name].values[sl], w)
                          for name in RESPONSE_NAMES}
        mean_power[label] = float(np.mean(ds["pto_power"].values[sl]))
    rows = []
    have_fmu = "fmu" in spectra

    def fmu_or_none(value):
        return value if have_fmu else None

    for name, (label, unit) in RESPONSE_NAMES.items():
        h = {}
        for run in spectra:
            y = spectra[run][name][band]
            h[run] = np.sum(np.conj(e[band]) * y) / np.sum(weight)
        rows.append(compare(f"{label}: |H| at the peak", unit, "amplitude", abs(h["linear"]),
                            abs(h["nonlinear"]), fmu_or_none(abs(h.get("fmu", 0))),
                            settings.tol_amplitude, settings.tol_fmu, graded))
        rows.append(compare(f"{label}: phase at the peak", "rad", "phase",
                            float(np.angle(h["linear"])), float(np.angle(h["nonlinear"])),
                            fmu_or_none(float(np.angle(h.get("fmu", 1)))),
                            settings.tol_phase, settings.tol_fmu, graded))
    for name in ("z_top", "z_bottom"):
        var = {run: 0.5 * float(np.sum(np.abs(spectra[run][name])**2)) for run in spectra}
        label, _ = RESPONSE_NAMES[name]
        rows.append(compare(f"{label}: variance m0 over the wave band", "m2", "variance",
                            var["linear"], var["nonlinear"], fmu_or_none(var.get("fmu")),
                            settings.tol_spectrum, settings.tol_fmu, graded))
    rows.append(compare("mean PTO power", "W", "power", mean_power["linear"],
                        mean_power["nonlinear"], fmu_or_none(mean_power.get("fmu")),
                        settings.tol_power, settings.tol_fmu, graded))
    return {"rows": rows, "spectra": spectra, "omega": w, "d_omega": dw,
            "wave_spectrum": components.amplitude**2 / (2 * dw), "mean_power": mean_power,
            "peak_band": (float(w[band].min()), float(w[band].max()))}


def analyse_regular(sea, transfer: LinearTransfer, runs: dict, window: float, settings,
                    graded: bool = True) -> dict:
    """First-harmonic validation of regular-wave runs (amplitude ``sea.amplitude``).

    The fit covers the largest whole number of periods inside the last ``window`` seconds.
    Returns ``rows``, ``harmonics`` (per run: name -> [Y_1, Y_2, Y_3] per unit amplitude),
    ``mean_power`` per run and ``linear``.
    """
    omega = 2 * math.pi / sea.period
    harmonics, mean_power = {}, {"linear": float(sea.amplitude**2 * transfer.power[0])}
    harmonics["linear"] = {name: np.array([transfer.response[name][0], 0, 0])
                           for name in RESPONSE_NAMES}
    for label, ds in runs.items():
        if ds is None:
            continue
        t = ds["time"].values
        dt = t[1] - t[0]
        n_periods = max(1, int(math.floor(window / sea.period + 1e-9)))
        n = int(round(n_periods * sea.period / dt))
        n = min(n, t.size - 1)
        sl = slice(t.size - 1 - n, t.size - 1)
        harmonics[label] = {}
        for name in RESPONSE_NAMES:
            _, y = harmonic_fit(t[sl], ds[name].values[sl], omega)
            harmonics[label][name] = y / sea.amplitude
        mean_power[label] = float(np.mean(ds["pto_power"].values[sl]))
    have_fmu = "fmu" in harmonics
    rows = []
    for name, (label, unit) in RESPONSE_NAMES.items():
        lin, nl = harmonics["linear"][name][0], harmonics["nonlinear"][name][0]
        fm = harmonics["fmu"][name][0] if have_fmu else None
        rows.append(compare(f"{label}: |RAO|", unit, "amplitude", abs(lin), abs(nl),
                            None if fm is None else abs(fm), settings.tol_amplitude,
                            settings.tol_fmu, graded))
        rows.append(compare(f"{label}: phase", "rad", "phase", float(np.angle(lin)),
                            float(np.angle(nl)), None if fm is None else float(np.angle(fm)),
                            settings.tol_phase, settings.tol_fmu, graded))
    rows.append(compare("mean PTO power", "W", "power", mean_power["linear"],
                        mean_power["nonlinear"], mean_power.get("fmu"), settings.tol_power,
                        settings.tol_fmu, graded))
    return {"rows": rows, "harmonics": harmonics, "mean_power": mean_power, "omega": omega}


def analyse_calm(runs: dict, settings, scale: float = 1e-6) -> dict:
    """Calm water: the mean equilibrium must stay put (|z| below ``scale`` [m])."""
    rows = []
    for name in ("z_top", "z_bottom"):
        values = {label: float(np.max(np.abs(ds[name].values))) for label, ds in runs.items()
                  if ds is not None}
        rows.append(compare(f"{RESPONSE_NAMES[name][0]}: max |drift| from rest", "m", "rest",
                            0.0, values["nonlinear"], values.get("fmu"), scale, scale))
    mean_power = {label: float(np.mean(ds["pto_power"].values)) for label, ds in runs.items()
                  if ds is not None}
    mean_power["linear"] = 0.0
    return {"rows": rows, "mean_power": mean_power}
