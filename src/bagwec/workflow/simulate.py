"""Scenario-level time-domain runs: hydrodynamics of a case, the sea, one call.

`case_hydrodynamics` gives the BEM hydrodynamics of a case's mean equilibrium (database from
the cache or computed, `bagwec.hydro.bem.load_or_compute`, or a given file; radiation state
space fitted by `bagwec.timedomain.radiation.fit_database`) or, for development without
BEM, the strip estimate with a Froude-Krylov excitation of the float's waterplane only.
`run_scenario` is what ``bagwec simulate`` calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bagwec.timedomain.integrate import SimulationResult, excitation_from_database, simulate
from bagwec.timedomain.model import BagModel, Hydrodynamics, build_model

__all__ = ["CaseModel", "case_model", "sea", "run_scenario", "HYDRO_SOURCES", "WAVE_KINDS"]

HYDRO_SOURCES = ("bem", "strip")
WAVE_KINDS = ("regular", "jonswap", "calm")


@dataclass(frozen=True)
class CaseModel:
    """A built model with the excitation of its hydrodynamics.

    Attributes
    ----------
    model : BagModel
    excitation : (omega, X) tuple
        [rad/s], complex (n_w, n_exc) [N/m] (see
        `bagwec.timedomain.integrate.excitation_from_database`).
    fit_report : dict or None
        The radiation fit's report (BEM only).
    """

    model: BagModel
    excitation: tuple
    fit_report: dict | None = None


def _strip_excitation(model: BagModel):
    """Froude-Krylov heave force of the waterplane, rho g pi R_w^2 e^{-k d/2} (no BEM)."""
    from bagwec.statics.chain import basis_mode_names
    from bagwec.timedomain.waves import wave_number

    eq = model.equilibrium
    water = model.device.water
    omega = np.linspace(0.3, 14.0, 140)
    k = wave_number(omega, water.depth, water.g)
    x = np.zeros((omega.size, len(basis_mode_names(eq.n_elements))), dtype=complex)
    x[:, 0] = water.rho_g * math.pi * eq.waterplane_radius**2 * np.exp(-k * eq.draught / 2)
    return omega, model.excitation_vector(x)


def case_model(scenario, *, hydro: str = "bem", database=None, progress: bool = False,
               pto_law: str | None = None, pto_quadratic: float = 0.0,
               max_rel_error: float = 0.02) -> CaseModel:
    """Build the nonlinear model of a scenario with its hydrodynamics.

    Parameters
    ----------
    scenario : bagwec.config.scenario.Scenario
    hydro : {"bem", "strip"}
        BEM database and fitted radiation, or the crude strip estimate (no BEM).
    database : path, optional
        A database file (paper or capytaine convention as written by `bagwec.hydro.bem`);
        default the cache (computed if missing: minutes of BEM).
    max_rel_error : float
        Target of the radiation fit over the wave band [-].
    """
    from bagwec.statics.chain import solve_case

    if hydro not in HYDRO_SOURCES:
        raise ValueError(f"hydro = {hydro!r}: must be one of {', '.join(HYDRO_SOURCES)}")
    device, case = scenario.device, scenario.case
    eq = solve_case(device, case)
    if hydro == "strip":
        model = build_model(device, case, Hydrodynamics.strip_estimate(eq), equilibrium=eq,
                            pto_law=pto_law, pto_quadratic=pto_quadratic)
        return CaseModel(model=model, excitation=_strip_excitation(model))
    from bagwec.hydro import bem as bhydro
    from bagwec.timedomain.radiation import fit_database

    if database is not None:
        ds = bhydro.load_database(Path(database))
        ds.attrs["database_path"] = str(database)
    else:
        ds = bhydro.load_or_compute(eq, progress=progress)
    fit = fit_database(ds, max_rel_error=max_rel_error)
    hyd = Hydrodynamics.from_database(ds, fit=fit)
    model = build_model(device, case, hyd, equilibrium=eq, pto_law=pto_law,
                        pto_quadratic=pto_quadratic)
    return CaseModel(model=model, excitation=excitation_from_database(model, ds),
                     fit_report=fit.report.as_dict())


def sea(kind: str, *, duration: float, amplitude: float = 0.001, period: float = 1.4,
        hs: float = 0.04, tp: float = 1.6, gamma: float = 3.3, seed: int = 1,
        ramp_duration: float | None = None, omega_range=None):
    """The wave of a run: `RegularWave`, JONSWAP `WaveComponents`, or None (calm).

    The regular wave gets a half-cosine ramp of 5 periods by default; JONSWAP components are
    kept inside ``omega_range`` (the database frequencies) and the JONSWAP band.
    """
    from bagwec.timedomain.waves import RegularWave, jonswap_wave

    if kind not in WAVE_KINDS:
        raise ValueError(f"wave = {kind!r}: must be one of {', '.join(WAVE_KINDS)}")
    if kind == "calm":
        return None
    if kind == "regular":
        ramp = 5 * period if ramp_duration is None else ramp_duration
        return RegularWave(amplitude=amplitude, period=period, ramp_duration=ramp)
    wp = 2 * math.pi / tp
    lo, hi = 0.5 * wp, 5.0 * wp
    if omega_range is not None:
        lo, hi = max(lo, omega_range[0]), min(hi, omega_range[1])
    return jonswap_wave(hs=hs, tp=tp, gamma=gamma, duration=duration, seed=seed,
                        omega_min=lo, omega_max=hi)


def run_scenario(scenario, *, wave: str = "regular", duration: float = 60.0,
                 dt: float = 0.05, amplitude: float = 0.001, period: float = 1.4,
                 hs: float = 0.04, tp: float = 1.6, gamma: float = 3.3, seed: int = 1,
                 ramp_duration: float | None = None, hydro: str = "bem", database=None,
                 rtol: float = 1e-4, atol: float = 1e-7, compiled: bool | None = None,
                 progress: bool = False, out=None, case: CaseModel | None = None,
                 **model_options) -> SimulationResult:
    """Build (or reuse ``case``) and run one scenario; save to ``out`` (netCDF) if given.

    ``compiled`` defaults to True for runs longer than 10 minutes (the C build takes a few
    seconds). Other keywords go to `case_model`.
    """
    from bagwec.timedomain.integrate import save_run

    cm = case_model(scenario, hydro=hydro, database=database, progress=progress,
                    **model_options) if case is None else case
    omega_db = cm.excitation[0]
    seaway = sea(wave, duration=duration, amplitude=amplitude, period=period, hs=hs, tp=tp,
                 gamma=gamma, seed=seed, ramp_duration=ramp_duration,
                 omega_range=(omega_db[0], omega_db[-1]))
    if compiled is None:
        compiled = duration > 600
    result = simulate(cm.model, duration=duration, dt=dt, wave=seaway,
                      excitation=cm.excitation, rtol=rtol, atol=atol, compiled=compiled,
                      progress=progress,
                      ramp_duration=None if wave != "jonswap" else ramp_duration)
    result.dataset.attrs.update(wave=wave, scenario=str(scenario.path))
    if wave == "regular":
        result.dataset.attrs.update(wave_amplitude_m=amplitude, wave_period_s=period)
    elif wave == "jonswap":
        result.dataset.attrs.update(hs_m=hs, tp_s=tp, gamma=gamma, seed=seed)
    if out is not None:
        save_run(result, out)
    return result
