"""``bagwec simulate``: one time-domain run of a case's nonlinear model in one sea state.

`simulate_case` takes an assembled case (`bagwec.workflow.case.assemble`) and a
`bagwec.config.runspec.SeaState`, turns the sea into the wave the integrator takes
(`sea_wave`: a `RegularWave`, a JONSWAP `WaveComponents` inside the model's excitation
table, or None in calm water) and runs `bagwec.timedomain.integrate.simulate`. The dataset
it returns says which sea ran (attributes ``sea``, ``sea_kind`` and the sea's parameters
with units in their names).
"""

from __future__ import annotations

from pathlib import Path

from bagwec.config.paths import writable_file
from bagwec.config.runspec import SeaState, check_simulation
from bagwec.timedomain.integrate import SimulationResult, save_run, simulate
from bagwec.timedomain.waves import REPEAT_FACTOR, RegularWave, jonswap_wave
from bagwec.workflow.case import CaseAssembly

__all__ = ["sea_wave", "sea_attributes", "simulate_case", "COMPILE_ABOVE_S"]

#: `simulate_case` compiles the right-hand side to C (a few seconds once, then cached by
#: content hash) for runs longer than this [s] unless told otherwise.
COMPILE_ABOVE_S = 600.0


def sea_wave(sea: SeaState, *, repeat_period: float, omega_range):
    """The wave of a sea state for `bagwec.timedomain.integrate.simulate`.

    Parameters
    ----------
    sea : SeaState
    repeat_period : float
        Repeat period of a JONSWAP realisation [s] (its nominal duration is
        repeat_period / `REPEAT_FACTOR`): the run's length times REPEAT_FACTOR for a plain
        run, the analysis window for ``bagwec run`` (a whole number of periods in it).
    omega_range : (float, float)
        The excitation table's frequencies [rad/s]: the JONSWAP band is clipped to them.

    Returns
    -------
    RegularWave, WaveComponents or None (calm water)
    """
    if sea.kind == "calm":
        return None
    if sea.kind == "regular":
        return RegularWave(amplitude=sea.amplitude, period=sea.period, ramp_duration=sea.ramp)
    return jonswap_wave(hs=sea.hs, tp=sea.tp, gamma=sea.gamma, seed=sea.seed,
                        duration=repeat_period / REPEAT_FACTOR, omega_range=omega_range)


def sea_attributes(sea: SeaState) -> dict:
    """netCDF attributes naming the sea of a run (units in the names)."""
    attrs = {"sea": sea.label, "sea_kind": sea.kind}
    if sea.kind == "regular":
        attrs.update(wave_amplitude_m=sea.amplitude, wave_period_s=sea.period,
                     ramp_s=sea.ramp)
    elif sea.kind == "jonswap":
        attrs.update(hs_m=sea.hs, tp_s=sea.tp, gamma=sea.gamma, seed=sea.seed,
                     ramp_s=sea.ramp)
    return attrs


def simulate_case(case: CaseAssembly, sea: SeaState, *, duration: float, dt: float = 0.05,
                  rtol: float = 1e-4, atol: float = 1e-7, compiled: bool | None = None,
                  progress: bool = False, repeat_period: float | None = None,
                  out=None, option: str = "") -> SimulationResult:
    """Run a case's nonlinear model from its mean equilibrium in one sea state.

    Parameters
    ----------
    case : CaseAssembly
        From `bagwec.workflow.case.assemble` (its nonlinear model is built on first use).
    sea : SeaState
        Regular, JONSWAP or calm.
    duration, dt : float
        Simulated time and output interval [s].
    rtol, atol : float
        CVODES tolerances (scaled states: m, m/s, L).
    compiled : bool, optional
        Compile the right-hand side to C; default: runs longer than `COMPILE_ABOVE_S`.
    progress : bool
        tqdm progress bar.
    repeat_period : float, optional
        Of a JONSWAP realisation [s] (default REPEAT_FACTOR times ``duration``).
    out : path, optional
        netCDF file to write.
    option : str
        Prefix of the argument names in error messages (``"--"`` for ``bagwec simulate``).

    Raises
    ------
    ScenarioError, PathError
        (ValueErrors) A number out of `bagwec.config.runspec.SIMULATE_KEYS`, or an ``out``
        that cannot be written: checked before the model is built.
    """
    if not isinstance(case, CaseAssembly):
        raise ValueError(f"case: {type(case).__name__}: must be a CaseAssembly "
                         "(bagwec.workflow.case.assemble)")
    if not isinstance(sea, SeaState):
        raise ValueError(f"sea: {type(sea).__name__}: must be a bagwec.config.runspec.SeaState")
    check_simulation(duration=duration, dt=dt, rtol=rtol, atol=atol, option=option,
                     length_scale=case.scenario.length_scale)
    if out is not None:
        writable_file(out, f"{option}out")
    model = case.nonlinear
    if repeat_period is None:
        repeat_period = REPEAT_FACTOR * duration
    omega_range = model.excitation.omega_range if model.excitation is not None else None
    wave = sea_wave(sea, repeat_period=repeat_period, omega_range=omega_range)
    if compiled is None:
        compiled = duration > COMPILE_ABOVE_S
    result = simulate(model, duration=duration, dt=dt, wave=wave, rtol=rtol, atol=atol,
                      compiled=compiled, progress=progress,
                      ramp_duration=sea.ramp if sea.kind == "jonswap" else None)
    result.dataset.attrs.update(sea_attributes(sea), scenario=str(case.scenario.path),
                                compiled=int(bool(compiled)))
    if out is not None:
        save_run(result, Path(out))
    return result
