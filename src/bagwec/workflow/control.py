"""``bagwec control``: a controlled run of a case's nonlinear model, against the best constant PTO.

`control_case` takes an assembled case (`bagwec.workflow.case.assemble`), a sea state and a
strategy (`bagwec.timedomain.control`: constant, latching, declutching; or ``optimal``, the
non-causal bound of `bagwec.timedomain.optimal`), fills the strategy parameters that are not
given by tuning them on the linearised model (`tune_strategy`, in a regular wave of the
sea's period, Tp for an irregular sea), runs the nonlinear model under the strategy
(`simulate_controlled`) and under the best constant conductance in the same sea, and
returns the mean powers and their ratio.

The best constant conductance g_ref is that of the linear frequency-domain model
(`bagwec.frequency.linear.optimal_pto_conductance`, what ``bagwec rao --optimal-pto``
uses) at the wave's period (Tp for an irregular sea), clipped to [0, g_max]; g_max, the
conductance with every tube of the bank open, is `PTO_BANK_TUBES` (or the case's tubes if
more) over the resistance of one tube.
"""

from __future__ import annotations

import math

import numpy as np

from bagwec.config.runspec import SeaState
from bagwec.timedomain.control import (
    DEFAULT_CONTROL_INTERVAL_S,
    STRATEGIES,
    Schedule,
    Strategy,
    linear_controlled,
    simulate_controlled,
    tune_strategy,
    window_mean_power,
)
from bagwec.timedomain.waves import REPEAT_FACTOR, RegularWave
from bagwec.workflow.case import CaseAssembly
from bagwec.workflow.simulate import sea_attributes, sea_wave

__all__ = ["control_case", "CONTROL_STRATEGIES", "PTO_BANK_TUBES", "default_g_max",
           "best_constant_conductance", "default_duration"]

CONTROL_STRATEGIES = (*STRATEGIES, "optimal")
#: Tubes of the PTO bank of the tank model (paper section 3: "The assembly consisted of 17
#: tubes"; 9 to 17 were open in the tests).
PTO_BANK_TUBES = 17
#: Regular-wave runs: this many periods after the ramp by default.
DEFAULT_PERIODS = 25
#: Irregular-sea runs: default duration at model scale [s] (times sqrt(S)).
DEFAULT_IRREGULAR_S = 200.0


def default_g_max(case: CaseAssembly) -> float:
    """Conductance of the bank with every tube open [m3/(s Pa)] (`PTO_BANK_TUBES`)."""
    tubes = max(PTO_BANK_TUBES, case.case.pto_tubes)
    return tubes / case.device.pto.tube_resistance


def _period(sea: SeaState, option: str) -> float:
    if sea.kind == "regular":
        return sea.period
    if sea.kind == "jonswap":
        return sea.tp
    raise ValueError(f"{option}wave = calm: control needs waves (regular or jonswap)")


def _check_band(case: CaseAssembly, period: float, sea: SeaState, option: str) -> None:
    """The period (Tp) inside the frequencies of the case's BEM database."""
    if case.linear is None:
        raise ValueError(f"case {case.name}: hydro {case.hydro!r} has no BEM database; "
                         "control needs one (hydro 'bem')")
    omegas = np.asarray(case.linear.coefficients.omega, dtype=float)
    lo, hi = float(omegas.min()), float(omegas.max())
    omega = 2 * math.pi / period
    if not lo <= omega <= hi:
        name = "period" if sea.kind == "regular" else "tp"
        raise ValueError(f"{option}{name} = {period:g}: outside the BEM band of the case's "
                         f"database, periods {2 * math.pi / hi:.4g} to {2 * math.pi / lo:.4g} s "
                         f"(omega {lo:.4g} to {hi:.4g} rad/s)")


def best_constant_conductance(case: CaseAssembly, period: float, g_max: float) -> float:
    """g_ref: `optimal_pto_conductance` of the linear model at ``period``, clipped to
    [0, g_max] [m3/(s Pa)]."""
    from bagwec.frequency.linear import optimal_pto_conductance

    lin = case.linear
    if lin is None:
        raise ValueError(f"case {case.name}: hydro {case.hydro!r} has no linear model; control "
                         "needs the BEM database (hydro 'bem')")
    g = float(optimal_pto_conductance(lin.model, lin.coefficients, [2 * math.pi / period])[0])
    return min(max(g, 0.0), g_max)


#: Horizon of the irregular-sea optimal bound by default at model scale [s] (times
#: sqrt(S)): `bagwec.timedomain.optimal.optimal_horizon`'s, about 5 minutes of IPOPT.
OPTIMAL_HORIZON_S = 5.0
#: Start of that horizon after the sea's ramp at model scale [s] (times sqrt(S)).
OPTIMAL_SETTLE_S = 10.0


def optimal_horizon_start(sea: SeaState) -> float:
    """t_0 of the irregular-sea optimal bound: the ramp plus `OPTIMAL_SETTLE_S` x sqrt(S)
    [s]; the bound is solved on [t_0, duration] from the state of the best constant
    conductance's run at t_0."""
    return sea.ramp + OPTIMAL_SETTLE_S * math.sqrt(sea.length_scale)


def default_duration(sea: SeaState) -> float:
    """The ramp plus `DEFAULT_PERIODS` periods (regular), `DEFAULT_IRREGULAR_S` x sqrt(S)
    (irregular) [s]."""
    if sea.kind == "regular":
        return sea.ramp + DEFAULT_PERIODS * sea.period
    return DEFAULT_IRREGULAR_S * math.sqrt(sea.length_scale)


def _positive(option: str, name: str, value, unit: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{option}{name} = {value!r}: must be > 0 [{unit}]")
    return value


def control_case(case: CaseAssembly, sea: SeaState, strategy_name: str, *,
                 g_on: float | None = None, hold_s: float | None = None,
                 free_s: float | None = None, g_max: float | None = None,
                 control_interval_s: float | None = None, duration: float | None = None,
                 rtol: float = 1e-6, atol: float = 1e-9, compiled: bool = True,
                 progress: bool = False, tuning: dict | None = None,
                 option: str = "") -> dict:
    """A controlled run of the case's nonlinear model and the best constant one, same sea.

    Parameters
    ----------
    case : CaseAssembly
    sea : SeaState
        Regular or JONSWAP (the band of the case's database must hold its period / Tp).
    strategy_name : str
        "constant", "latching", "declutching" or "optimal".
    g_on, hold_s, free_s : float, optional
        Strategy parameters [m3/(s Pa)], [s] (design ranges, `Strategy.validated`); those
        not given are tuned on the linear model (constant: g_on = g_ref).
    g_max : float, optional
        Largest conductance [m3/(s Pa)], > 0 (default `default_g_max`).
    control_interval_s : float, optional
        dt_c [s] in (0, T / 10] (default 0.01 s x sqrt(S)).
    duration : float, optional
        Simulated time [s] (default `default_duration`); the mean powers are over the
        second half (whole periods of a regular wave).
    rtol, atol, compiled, progress
        Of the CVODES runs (`simulate_controlled`). The reference run of a sea (same
        duration, g_ref, interval, tolerances) is made once per case and kept on its model.
    tuning : dict, optional
        Keyword arguments of `tune_strategy` (``n_settle``, ``n_window``, ``refine``).
    option : str
        Prefix of the parameter names in messages (``"--"`` for the CLI).

    Returns
    -------
    dict
        ``strategy``, ``mean_power_W``, ``reference_power_W`` (the best constant
        conductance g_ref on the nonlinear model, same sea and window), ``gain``,
        ``status`` (the controlled run's; ``reference_status``), the parameters used
        (``g_on_m3_per_s_Pa``, ``hold_s`` / ``free_s``, ``control_interval_s``,
        ``g_max_m3_per_s_Pa``, ``reference_g_m3_per_s_Pa``), ``tuned`` (the names tuned on
        the linear model), ``linear_mean_power_W`` and ``linear_reference_power_W`` (the
        same strategies on the linearised model), ``window_s``, ``duration_s``, the sea,
        ``dataset`` and ``reference_dataset`` (xarray).

    Raises
    ------
    ValueError
        Bad input (exit 2 in the CLI), before any run: an unknown strategy, a parameter of
        another strategy, g_max <= 0, a parameter out of its range, a period outside the
        BEM band, calm water.
    """
    if not isinstance(case, CaseAssembly):
        raise ValueError(f"case: {type(case).__name__}: must be a CaseAssembly "
                         "(bagwec.workflow.case.assemble)")
    if not isinstance(sea, SeaState):
        raise ValueError(f"sea: {type(sea).__name__}: must be a bagwec.config.runspec.SeaState")
    if strategy_name not in CONTROL_STRATEGIES:
        raise ValueError(f"{option}strategy = {strategy_name!r}: must be one of "
                         f"{', '.join(CONTROL_STRATEGIES)}")
    opt = option.replace("_", "-") if option else ""
    names = {"g_on": f"{opt}g-on" if option else "g_on", "hold_s": f"{opt}hold" if option
             else "hold_s", "free_s": f"{opt}free" if option else "free_s",
             "g_max": f"{opt}g-max" if option else "g_max",
             "control_interval_s": f"{opt}control-interval" if option else
             "control_interval_s"}
    allowed = {"constant": {"g_on"}, "latching": {"g_on", "hold_s"},
               "declutching": {"g_on", "free_s"}, "optimal": set()}[strategy_name]
    for key, value in (("g_on", g_on), ("hold_s", hold_s), ("free_s", free_s)):
        if value is not None and key not in allowed:
            raise ValueError(f"{names[key]} = {value!r}: not a parameter of strategy "
                             f"{strategy_name} (its parameters: "
                             f"{', '.join(names[k] for k in sorted(allowed)) or 'none'})")
    period = _period(sea, option)
    if g_max is None:
        g_max = default_g_max(case)
    g_max = _positive("", names["g_max"], g_max, "m3/(s Pa)")
    scale = case.scenario.length_scale
    dt = DEFAULT_CONTROL_INTERVAL_S * math.sqrt(scale) if control_interval_s is None \
        else float(control_interval_s)
    if not (math.isfinite(dt) and 0 < dt <= period / 10):
        raise ValueError(f"{names['control_interval_s']} = {dt!r}: must be in (0, T / 10 = "
                         f"{period / 10:.6g}] [s] (T = {period:g} s)")
    if g_on is not None and not (math.isfinite(g_on) and 0 < g_on <= g_max):
        raise ValueError(f"{names['g_on']} = {g_on!r}: must be in (0, g_max = {g_max:.6g}] "
                         "[m3/(s Pa)]")
    for key, value in (("hold_s", hold_s), ("free_s", free_s)):
        if value is not None and not (math.isfinite(value) and 0 <= value <= 2 * period):
            raise ValueError(f"{names[key]} = {value!r}: must be in [0, 2 T = "
                             f"{2 * period:.6g}] [s] (T = {period:g} s)")
    horizon = strategy_name == "optimal" and sea.kind != "regular"
    if duration is None:
        duration = (optimal_horizon_start(sea) + OPTIMAL_HORIZON_S * math.sqrt(scale)
                    if horizon else default_duration(sea))
    duration = _positive("", f"{opt}duration" if option else "duration", duration, "s")
    if duration < 2 * period and not horizon:
        raise ValueError(f"{opt}duration = {duration!r}: must be at least two periods "
                         f"({2 * period:g} s)")
    if horizon and duration <= optimal_horizon_start(sea):
        raise ValueError(f"{opt}duration = {duration!r}: the optimal bound of an irregular "
                         f"sea is solved on [{optimal_horizon_start(sea):g} s, duration] "
                         f"(past the ramp): must be > {optimal_horizon_start(sea):g} s")
    _check_band(case, period, sea, option)
    model = case.nonlinear
    g_ref = best_constant_conductance(case, period, g_max)
    wave = sea_wave(sea, repeat_period=REPEAT_FACTOR * duration,
                    omega_range=model.excitation.omega_range)
    ramp = sea.ramp if sea.kind == "jonswap" else None
    runs = dict(duration=duration, rtol=rtol, atol=atol, compiled=compiled,
                progress=progress, ramp_duration=ramp)
    win_period = period if sea.kind == "regular" else None
    reference = Strategy.constant(g_ref, dt)
    tuned = []
    tuning = None
    if strategy_name == "constant":
        strategy = Strategy.constant(g_ref if g_on is None else g_on, dt)
        tuned = ["g_on"] if g_on is None else []
    elif strategy_name in ("latching", "declutching"):
        special = hold_s if strategy_name == "latching" else free_s
        if g_on is None or special is None:
            tuning = tune_strategy(model, RegularWave(amplitude=1.0, period=period),
                                   strategy_name, g_max=g_max, control_interval_s=dt,
                                   g_ref=g_ref, g_on=g_on, hold_s=special,
                                   **(tuning or {}))
            strategy = tuning.strategy
            tuned = [k for k, v in (("g_on", g_on), (strategy.special_name, special))
                     if v is None]
        elif strategy_name == "latching":
            strategy = Strategy.latching(g_on, special, dt)
        else:
            strategy = Strategy.declutching(g_on, special, g_max, dt)
    else:
        strategy = None
    if strategy is not None:
        strategy.validated(g_max, period)
    out = {"strategy": strategy_name, "case": case.name, "sea": sea.label,
           **sea_attributes(sea), "duration_s": duration, "g_max_m3_per_s_Pa": g_max,
           "reference_g_m3_per_s_Pa": g_ref, "control_interval_s": dt}
    memo = model.__dict__.setdefault("_control_references", {})
    key = (sea, duration, g_ref, dt, rtol, atol, bool(compiled))
    if key not in memo:
        memo[key] = simulate_controlled(model, wave=wave, strategy=reference, **runs)
    ref_run = memo[key]
    ref_win = window_mean_power(ref_run.dataset, period=win_period)
    lin_ref = linear_controlled(model, wave=wave, strategy=reference, duration=duration,
                                ramp_duration=ramp, record=False)
    out["linear_reference_power_W"] = window_mean_power(lin_ref, period=win_period)[
        "mean_power_W"]
    if strategy is not None:
        if strategy == reference:
            run = ref_run
        else:
            run = simulate_controlled(model, wave=wave, strategy=strategy, **runs)
        win = window_mean_power(run.dataset, period=win_period)
        lin = linear_controlled(model, wave=wave, strategy=strategy, duration=duration,
                                ramp_duration=ramp, record=False)
        out.update(strategy.parameters())
        out["tuned"] = tuned
        out["tuned_on"] = (f"linear model, regular wave of period {period:g} s"
                           if tuned else "")
        if tuning is not None:
            out["tuning_power_per_amplitude2_W_per_m2"] = tuning.mean_power_W
            out["tuning_runs"] = tuning.n_runs
        out["linear_mean_power_W"] = window_mean_power(lin, period=win_period)["mean_power_W"]
        dataset = run.dataset
        status, limit = run.status, run.limit
        mean_power = win["mean_power_W"]
        out["energy_W"] = {k: v for k, v in win.items() if k.endswith("_W")}
        out["window_s"] = win["window_s"]
    else:
        mean_power, status, limit, dataset = _optimal(model, sea, wave, g_max, g_ref,
                                                      duration, out, runs)
        out["window_s"] = ref_win["window_s"]
    ref_power = ref_win["mean_power_W"]
    if "horizon_reference_power_W" in out:  # irregular optimal: its own window
        ref_power = out["horizon_reference_power_W"]
        out["window_s"] = out["horizon_s"][1] - out["horizon_s"][0]
    out.update(mean_power_W=mean_power, reference_power_W=ref_power,
               gain=mean_power / ref_power if ref_power > 0 else float("nan"),
               status=status, reference_status=ref_run.status)
    if limit is not None:
        out["limit"] = limit
    if ref_run.limit is not None:
        out["reference_limit"] = ref_run.limit
    dataset.attrs.update(sea_attributes(sea), scenario=str(case.scenario.path))
    out["dataset"] = dataset
    out["reference_dataset"] = ref_run.dataset
    return out


def _optimal(model, sea, wave, g_max, g_ref, duration, out, runs):
    """The optimal bound (`bagwec.timedomain.optimal`), replayed open loop when periodic."""
    from bagwec.timedomain import optimal

    if sea.kind == "regular":
        res = optimal.optimal_periodic(model, wave, g_max=g_max)
    else:
        start = optimal_horizon_start(sea)
        res = optimal.optimal_horizon(model, wave, g_max=g_max, horizon_s=duration - start,
                                      start_s=start, g_start=g_ref, ramp_duration=sea.ramp,
                                      progress=runs["progress"])
        # the reference over the same window from the same state: the constant g_ref run
        # the horizon starts from (optimal_horizon's warm start)
        out["horizon_reference_power_W"] = float(res.info["warm_start_power_W"])
        out["horizon_s"] = [start, duration]
    out["optimal_status"] = str(res.status)
    dataset = res.dataset
    if sea.kind == "regular" and str(res.status) == "ok":
        t_s, g = np.asarray(res.t_s, dtype=float), np.asarray(res.g, dtype=float)
        if t_s.size == g.size + 1:
            t_s = t_s[:-1]
        try:
            schedule = Schedule(t_s=t_s - t_s[0], g=g, period=wave.period)
        except ValueError as exc:
            out["replay"] = f"not replayed: {exc}"
        else:
            replay = simulate_controlled(model, wave=wave, strategy=schedule, **runs)
            out["replay_mean_power_W"] = window_mean_power(replay.dataset,
                                                           period=wave.period)["mean_power_W"]
            out["replay_status"] = replay.status
    return float(res.mean_power_W), str(res.status), None, dataset
