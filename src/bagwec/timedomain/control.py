"""Causal control of the pneumatic PTO: strategies, the sampled controller, controlled runs.

The control signal is the PTO volume conductance g(t) [m3/(s Pa)], 0 <= g <= g_max (the
valve bank between the two air volumes can be opened and shut, never driven). In the
nonlinear model it is the parameter ``pto_conductance`` (`bagwec.timedomain.model`).

The controller (issue 16, the shared design: one definition, identical in the controller
FMU's C) is sampled every dt_c seconds. Sample k at t_k = k dt_c measures
dp_k = p1(t_k) - p2(t_k) [Pa]; the conductance applied over [t_k, t_{k+1}) is g_k, with a
one-sample delay: g_{k+1} follows from the controller state after sample k, g_0 = g_on.
State: mode (0 normal, 1 special), counter n, s the sign of dp at the last normal-mode
sample (initially 0). At sample k::

    if mode == 0:
        if N_hold > 0 and s != 0 and dp_k != 0 and sign(dp_k) != s:   # the flow reverses
            mode = 1; n = N_hold            N_hold = floor(hold_s / dt_c + 0.5)
        if dp_k != 0: s = sign(dp_k)
    else:
        n = n - 1
        if n == 0: mode = 0; s = sign(dp_k)          (0 if dp_k == 0)
    g_{k+1} = g_special if mode == 1 else g_on

Strategies: ``constant`` (g = g_on), ``latching`` (g_special = 0: the valve shut for hold_s
after each reversal of the flow), ``declutching`` (g_special = g_max: the bank fully open
for free_s, the same role as hold_s).

Runs:

- `simulate_controlled`: the nonlinear model with CVODES, one integrator call per control
  interval with p[pto_conductance] = g_k (the compiled right-hand side and integrator are
  built once per model and interval, cached). The work of the PTO, the excitation, the
  radiation and the fabric damping are integrated with the state (quadratures as extra
  states), so the mean powers over a window are exact to the integrator's tolerance.
- `linear_controlled`: the same law on the model linearised at rest,
  x' = A(g) x + E F(t), with A(g) = A(0) + g dA/dg exactly (the PTO flow is g (p1 - p2),
  linear in g, and vanishes at rest), discretised exactly per control interval:
  F over [t_k, t_k + h] is the quintic Hermite polynomial sum_m c_m s^m matching F, F', F''
  at both ends, and (Van Loan)

      x_{k+1} = Phi(g) x_k + sum_m Gamma_m(g) m! c_m,
      [Phi, Gamma_0..Gamma_5] = the first block row of expm(h [[A, E, 0, ...], [0, 0, I, ...],
                                ..., [0, ..., 0]]),

  one matrix exponential per distinct g. Fast enough to tune on (`tune_strategy`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from bagwec.config.device import FieldValueError
from bagwec.timedomain.integrate import (
    OUTPUT_LONG_NAMES,
    SimulationResult,
    irregular_input,
    limit_functions,
    regular_wave_parameters,
    reraise_interrupt,
    sigint_watch,
)
from bagwec.timedomain.model import LIMIT_NAMES, OUTPUT_NAMES, OUTPUT_UNITS, PARAMETER_NAMES

__all__ = ["STRATEGIES", "Strategy", "Controller", "Schedule", "simulate_controlled",
           "LinearisedModel", "linearised_model", "linear_controlled", "window_mean_power",
           "tune_strategy", "TuningResult", "HOLD_GRID", "G_ON_GRID_SIZE",
           "DEFAULT_CONTROL_INTERVAL_S"]

STRATEGIES = ("constant", "latching", "declutching")
#: Control interval at model scale [s] (times sqrt(S) for a Froude-scaled prototype).
DEFAULT_CONTROL_INTERVAL_S = 0.01
#: Tuning grid of hold_s / T (latching) or free_s / T (declutching).
HOLD_GRID = tuple(round(0.05 * i, 2) for i in range(13))  # 0, 0.05, ..., 0.6
#: Tuning grid size of g_on: geometric in [g_max / 100, g_max], plus the reference g.
G_ON_GRID_SIZE = 11
_I_G = PARAMETER_NAMES.index("pto_conductance")
_I_OFFSET = PARAMETER_NAMES.index("t_offset")
_POWERS = ("pto_power", "excitation_power", "radiation_power", "damping_power")
_WORKS = ("pto_work", "excitation_work", "radiation_work", "damping_work")


# --------------------------------------------------------------------------------------------
# Strategies and the controller
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Strategy:
    """A causal strategy (module docstring).

    Attributes
    ----------
    kind : str
        "constant", "latching" or "declutching".
    g_on : float
        Conductance in normal mode [m3/(s Pa)].
    g_special : float
        Conductance in special mode [m3/(s Pa)]: 0 (latching), g_max (declutching), g_on
        (constant).
    hold_s : float
        Time in special mode after a reversal of the flow [s] (free_s for declutching;
        0: never special).
    control_interval_s : float
        Sampling interval dt_c [s].
    """

    kind: str
    g_on: float
    g_special: float
    hold_s: float
    control_interval_s: float

    @classmethod
    def constant(cls, g_on: float, control_interval_s: float) -> Strategy:
        return cls("constant", float(g_on), float(g_on), 0.0, float(control_interval_s))

    @classmethod
    def latching(cls, g_on: float, hold_s: float, control_interval_s: float) -> Strategy:
        return cls("latching", float(g_on), 0.0, float(hold_s), float(control_interval_s))

    @classmethod
    def declutching(cls, g_on: float, free_s: float, g_max: float,
                    control_interval_s: float) -> Strategy:
        return cls("declutching", float(g_on), float(g_max), float(free_s),
                   float(control_interval_s))

    @property
    def n_hold(self) -> int:
        """N_hold = floor(hold_s / dt_c + 0.5): samples in special mode (0: never)."""
        return int(math.floor(self.hold_s / self.control_interval_s + 0.5))

    @property
    def special_name(self) -> str:
        """The JSON name of the special-mode time: ``hold_s`` or ``free_s``."""
        return "free_s" if self.kind == "declutching" else "hold_s"

    def parameters(self) -> dict:
        """The parameters by their JSON names (units in the names)."""
        out = {"g_on_m3_per_s_Pa": self.g_on, "control_interval_s": self.control_interval_s}
        if self.kind != "constant":
            out[self.special_name] = self.hold_s
        return out

    def validated(self, g_max: float, period: float) -> Strategy:
        """This strategy if every field is in its range, else `FieldValueError` (naming the
        field, the value and the range): g_max > 0, g_on in (0, g_max], hold_s / free_s in
        [0, 2 T], control_interval_s in (0, T / 10] (T the wave period; Tp for irregular
        seas), g_special 0 (latching), g_max (declutching), g_on (constant)."""
        name = {"g_on": "g_on_m3_per_s_Pa", "hold": self.special_name}
        if not (math.isfinite(g_max) and g_max > 0):
            raise FieldValueError("Strategy", "g_max_m3_per_s_Pa", g_max, "> 0 [m3/(s Pa)]")
        if not (math.isfinite(period) and period > 0):
            raise FieldValueError("Strategy", "period_s", period, "> 0 [s]")
        if self.kind not in STRATEGIES:
            raise FieldValueError("Strategy", "kind", self.kind, f"one of {', '.join(STRATEGIES)}")
        if not (math.isfinite(self.g_on) and 0 < self.g_on <= g_max):
            raise FieldValueError("Strategy", name["g_on"], self.g_on,
                                  f"in (0, g_max = {g_max:.6g}] [m3/(s Pa)]")
        if not (math.isfinite(self.hold_s) and 0 <= self.hold_s <= 2 * period):
            raise FieldValueError("Strategy", name["hold"], self.hold_s,
                                  f"in [0, 2 T = {2 * period:.6g}] [s]")
        dt = self.control_interval_s
        if not (math.isfinite(dt) and 0 < dt <= period / 10):
            raise FieldValueError("Strategy", "control_interval_s", dt,
                                  f"in (0, T / 10 = {period / 10:.6g}] [s]")
        special = {"constant": self.g_on, "latching": 0.0, "declutching": g_max}[self.kind]
        if self.g_special != special:
            raise FieldValueError("Strategy", "g_special", self.g_special,
                                  f"{special:.6g} for {self.kind} [m3/(s Pa)]")
        if self.kind == "constant" and self.hold_s != 0:
            raise FieldValueError("Strategy", "hold_s", self.hold_s, "0 for constant [s]")
        return self


class Controller:
    """The sampled controller of a `Strategy` (the law of the module docstring).

    Pure Python: the reference the controller FMU's C is tested against bit for bit.
    ``reset()`` returns g_0 = g_on; ``sample(dp_k)`` returns g_{k+1}.
    """

    def __init__(self, strategy: Strategy):
        self.strategy = strategy
        self.n_hold = strategy.n_hold
        self.reset()

    def reset(self) -> float:
        """Back to the initial state (mode 0, n 0, s 0); returns g_0 = g_on."""
        self.mode = 0
        self.n = 0
        self.s = 0
        return self.strategy.g_on

    def sample(self, dp: float) -> float:
        """Take the sample dp_k = p1 - p2 [Pa]; return g_{k+1} [m3/(s Pa)]."""
        dp = float(dp)
        if not math.isfinite(dp):
            raise ValueError(f"Controller.sample: dp = {dp!r}: must be finite [Pa]")
        sign = (dp > 0) - (dp < 0)
        if self.mode == 0:
            if self.n_hold > 0 and self.s != 0 and sign != 0 and sign != self.s:
                self.mode = 1
                self.n = self.n_hold
            if sign != 0:
                self.s = sign
        else:
            self.n -= 1
            if self.n == 0:
                self.mode = 0
                self.s = sign
        return self.strategy.g_special if self.mode == 1 else self.strategy.g_on

    def run(self, dp) -> np.ndarray:
        """g_0..g_n for the samples dp_0..dp_{n-1} (from the reset state), shape (n + 1,)."""
        out = [self.reset()]
        out.extend(self.sample(v) for v in np.asarray(dp, dtype=float).ravel())
        return np.array(out)


@dataclass(frozen=True)
class Schedule:
    """An open-loop piecewise-constant conductance history (e.g. an optimal solution).

    g[i] holds over [t_s[i], t_s[i] + h), h = t_s[1] - t_s[0] (uniform), the last value
    after the end; with ``period`` the history repeats with that period (a whole number of
    intervals).
    """

    t_s: np.ndarray = field(repr=False)
    g: np.ndarray = field(repr=False)
    period: float | None = None

    def __post_init__(self):
        t = np.asarray(self.t_s, dtype=float).ravel()
        g = np.asarray(self.g, dtype=float).ravel()
        if t.size < 2 or t.size != g.size:
            raise ValueError(f"Schedule: t_s ({t.size}) and g ({g.size}) must have the same "
                             "length >= 2")
        h = np.diff(t)
        if not (np.all(np.isfinite(t)) and h[0] > 0 and np.allclose(h, h[0], rtol=1e-9,
                                                                     atol=0)):
            raise ValueError("Schedule.t_s: must be uniformly spaced and increasing [s]")
        if abs(t[0]) > 1e-9 * h[0]:
            raise ValueError(f"Schedule.t_s[0] = {t[0]!r}: must be 0 [s]")
        if not (np.all(np.isfinite(g)) and np.all(g >= 0)):
            raise ValueError("Schedule.g: must be finite and >= 0 [m3/(s Pa)]")
        if self.period is not None:
            m = self.period / h[0]
            if not (abs(m - round(m)) < 1e-6 and round(m) == t.size):
                raise ValueError(f"Schedule.period = {self.period!r}: must be the schedule's "
                                 f"length {t.size} x {h[0]:.6g} s")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "g", g)

    @property
    def control_interval_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0])

    def value(self, k: int) -> float:
        """g over interval k [m3/(s Pa)]."""
        n = self.g.size
        return float(self.g[k % n] if self.period is not None else self.g[min(k, n - 1)])


# --------------------------------------------------------------------------------------------
# The nonlinear model under control
# --------------------------------------------------------------------------------------------

def _interval_integrator(model, h: float, rtol: float, atol: float, max_steps: int,
                         compiled: bool):
    """CVODES over one control interval [0, h] of the model's ODE with the four powers
    integrated as extra states (their works [J]); cached on the model."""
    import casadi as ca

    cache = model.__dict__.setdefault("_control_integrators", {})
    key = (h, rtol, atol, max_steps, compiled)
    if key not in cache:
        dae = model.dae
        t, x, u, p = dae["t"], dae["x"], dae["u"], dae["p"]
        y = model.outputs(t, x, u, p)
        powers = ca.vertcat(*[y[OUTPUT_NAMES.index(n)] for n in _POWERS])
        w = ca.SX.sym("w", len(_POWERS))
        aug = dict(t=t, x=ca.vertcat(x, w), u=u, p=p, ode=ca.vertcat(dae["ode"], powers))
        if compiled:
            from bagwec.timedomain.codegen import compiled_dae

            aug = compiled_dae(aug, name="bag_control_dae")
        opts = {"max_order": 2, "reltol": rtol, "abstol": atol, "max_num_steps": max_steps,
                "print_stats": False, "disable_internal_warnings": True}
        cache[key] = ca.integrator("bag_control", "cvodes", aug, 0.0, [h], opts)
    return cache[key]


def _output_function(model, compiled: bool):
    cache = model.__dict__.setdefault("_control_outputs", {})
    if compiled not in cache:
        if compiled:
            from bagwec.timedomain.codegen import compiled_function

            cache[compiled] = compiled_function(model.outputs)
        else:
            cache[compiled] = model.outputs
    return cache[compiled]


def _control_of(strategy):
    """(control interval, g_0, feed, description) of a strategy: feed(k, dp_k) = g_{k+1}."""
    if isinstance(strategy, Schedule):
        return (strategy.control_interval_s, strategy.value(0),
                lambda k, dp: strategy.value(k + 1), "schedule")
    if isinstance(strategy, Strategy):
        ctl = Controller(strategy)
        return strategy.control_interval_s, ctl.reset(), lambda k, dp: ctl.sample(dp), \
            strategy.kind
    raise ValueError(f"strategy: {type(strategy).__name__}: must be a Strategy or a Schedule")


@sigint_watch()
def simulate_controlled(model, *, wave, strategy, duration: float, rtol: float = 1e-6,
                        atol: float = 1e-9, progress: bool = False, compiled: bool = True,
                        parameters: dict | None = None, ramp_duration: float | None = None,
                        max_steps: int = 20000) -> SimulationResult:
    """Run the nonlinear model under a causal strategy or an open-loop schedule.

    One CVODES call per control interval [t_k, t_k + dt_c) with p[pto_conductance] = g_k;
    after it the sample dp_{k+1} = p1 - p2 goes to the controller (`Controller.sample`),
    which gives g_{k+2} (one-sample delay: g_{k+1} is known before the interval starts).
    Outputs on the control grid; the validity limits (`bagwec.timedomain.model.LIMIT_NAMES`)
    are checked on every sample as `bagwec.timedomain.integrate.simulate` does: the first
    violated sample stops the run (status "limit", the crossing time interpolated), a CVODES
    failure stops it with status "integration_failure"; the dataset ends at the last valid
    sample.

    Parameters
    ----------
    model : BagModel
    wave : RegularWave, WaveComponents or None
        The sea (a regular wave through the model's parameters, exact in time; an irregular
        sea through its quintic input with one knot per control interval).
    strategy : Strategy or Schedule
    duration : float
        Simulated time [s]; rounded to a whole number of control intervals.
    rtol, atol : float
        CVODES tolerances (scaled states).
    progress : bool
        tqdm progress bar over the samples.
    compiled : bool
        Right-hand side and Jacobian compiled to C (cached by content hash).
    parameters : dict, optional
        Other overrides of `BagModel.parameters` (not ``pto_conductance``).
    ramp_duration : float, optional
        Start-up ramp of an irregular sea [s] (default 10 s; a regular wave has its own).

    Returns
    -------
    SimulationResult
        Its dataset holds the model outputs, ``pto_conductance`` (g_k, applied from each
        sample) [m3/(s Pa)], ``control_mode`` (1 where g_k is the special value) and the
        cumulative works ``pto_work``, ``excitation_work``, ``radiation_work``,
        ``damping_work`` [J] from t = 0; attributes say the strategy and its parameters.
    """
    from bagwec.timedomain.waves import RegularWave, WaveComponents

    dt, g_first, feed, kind = _control_of(strategy)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be > 0 [s]")
    n_total = int(round(duration / dt))
    if n_total < 1:
        raise ValueError(f"duration = {duration!r}: must be at least one control interval "
                         f"({dt:g} s)")
    params = dict(parameters or {})
    if "pto_conductance" in params:
        raise ValueError("parameters: pto_conductance is the control signal, set by the "
                         "strategy")
    u_cols = None
    if isinstance(wave, RegularWave):
        params.update(regular_wave_parameters(model, wave))
    elif isinstance(wave, WaveComponents):
        ramp = 10.0 if ramp_duration is None else float(ramp_duration)
        u_cols = irregular_input(model, wave, dt, n_total + 1, ramp, hold=1)[2]
    elif wave is not None:
        raise ValueError(f"wave: {type(wave).__name__}: must be RegularWave or WaveComponents")
    p_base = model.parameters(**params)
    integ = _interval_integrator(model, dt, rtol, atol, max_steps, compiled)
    out_fn = _output_function(model, compiled)
    i_p1, i_p2 = OUTPUT_NAMES.index("p1"), OUTPUT_NAMES.index("p2")
    t_all = dt * np.arange(n_total + 1)
    n_x, n_w = model.n_x, len(_WORKS)
    x_out = np.zeros((n_total + 1, n_x))
    y_out = np.zeros((n_total + 1, len(OUTPUT_NAMES)))
    w_out = np.zeros((n_total + 1, n_w))
    u_zero = np.zeros((model.n_u, 1))

    def u_of(k):
        return u_zero if u_cols is None else u_cols[:, k:k + 1]

    def p_of(g):
        p = p_base.copy()
        p[_I_G] = g
        return p

    g_out = np.zeros(n_total + 2)
    g_out[0] = g_first
    y_out[0] = np.array(out_fn(0.0, x_out[0], u_of(0), p_of(g_first))).ravel()
    g_out[1] = feed(0, y_out[0, i_p1] - y_out[0, i_p2])
    status, limit, limit_time, n_steps, last = "ok", None, None, 0, 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_total, unit="sample", desc=f"control {model.case.name} ({kind})")
    start = time.perf_counter()
    xa = np.zeros(n_x + n_w)
    try:
        for k in range(n_total):
            p = p_of(g_out[k])
            p[_I_OFFSET] = t_all[k]
            xa[:n_x] = x_out[k]
            xa[n_x:] = 0.0
            try:
                xf = np.array(integ(x0=xa, p=p, u=u_of(k))["xf"]).ravel()
            except RuntimeError as exc:
                reraise_interrupt(exc)
                xf = None
            reraise_interrupt()
            if xf is None or not np.all(np.isfinite(xf)):
                status, limit, limit_time = "integration_failure", "integration_failure", \
                    float(t_all[k])
                break
            n_steps += int(integ.stats().get("nsteps", 0))
            x_out[k + 1] = xf[:n_x]
            w_out[k + 1] = w_out[k] + xf[n_x:]
            # sample k + 1: outputs with the conductance applied from it (g_{k+1})
            y_out[k + 1] = np.array(out_fn(t_all[k + 1], x_out[k + 1],
                                           u_of(min(k + 1, n_total - 1)),
                                           p_of(g_out[k + 1]))).ravel()
            lim = limit_functions(model, y_out[k:k + 2])
            if not np.all(lim[1] >= 0):
                i = int(np.argmax(~(lim[1] >= 0)))
                g0, g1 = lim[0, i], lim[1, i]
                frac = g0 / (g0 - g1) if np.isfinite(g1) and g0 != g1 else 1.0
                status, limit = "limit", LIMIT_NAMES[i]
                limit_time = float(t_all[k] + frac * dt)
                break
            last = k + 1
            g_out[k + 2] = feed(k + 1, y_out[k + 1, i_p1] - y_out[k + 1, i_p2])
            if bar is not None and (k + 1) % 100 == 0:
                bar.update(100)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    n = last + 1
    t = t_all[:n]
    if u_cols is not None:
        eta = wave.elevation(t) * _ramp(t, 10.0 if ramp_duration is None else ramp_duration)
    else:
        eta = np.zeros(n) if wave is None else np.asarray(wave.elevation(t)).ravel()
    ds = _dataset(model, t, x_out[:n], y_out[:n], eta, g_out[:n], w_out[:n], strategy)
    ds.attrs.update(status=status, limit=limit or "none", wall_time_s=wall, n_steps=n_steps,
                    rtol=rtol, atol=atol, case=model.case.name, n_states=model.n_x,
                    hydrodynamics=model.hydro.source, pto_law=model.pto_law,
                    model="nonlinear")
    if limit_time is not None:
        ds.attrs["limit_time_s"] = limit_time
    return SimulationResult(dataset=ds, status=status, limit=limit, limit_time=limit_time,
                            wall_time_s=wall, n_steps=n_steps, wave=wave)


def _ramp(t, duration):
    """The half-cosine start-up ramp r(t) of the model (1 without a ramp)."""
    t = np.asarray(t, dtype=float)
    if duration <= 0:
        return np.ones_like(t)
    x = np.clip(t / duration, 0.0, 1.0)
    return 0.5 * (1 - np.cos(math.pi * x))


def _ramp_derivatives(t, duration):
    """r(t), r'(t), r''(t) of the half-cosine ramp."""
    t = np.asarray(t, dtype=float)
    if duration <= 0:
        return np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
    x = np.clip(t / duration, 0.0, 1.0)
    on = (t > 0) & (t < duration)
    k = math.pi / duration
    return (0.5 * (1 - np.cos(math.pi * x)), np.where(on, 0.5 * k * np.sin(math.pi * x), 0.0),
            np.where(on, 0.5 * k**2 * np.cos(math.pi * x), 0.0))


def _strategy_attrs(strategy) -> dict:
    if isinstance(strategy, Schedule):
        return {"strategy": "schedule", "control_interval_s": strategy.control_interval_s,
                "schedule_period_s": strategy.period if strategy.period else 0.0}
    return {"strategy": strategy.kind, "g_special_m3_per_s_Pa": strategy.g_special,
            **strategy.parameters()}


def _dataset(model, t, x, y, eta, g, works, strategy):
    import xarray as xr

    data = {"eta": ("time", eta, {"long_name": OUTPUT_LONG_NAMES["eta"], "units": "m"})}
    for i, (name, unit) in enumerate(zip(OUTPUT_NAMES, OUTPUT_UNITS)):
        values = y[:, i]
        if name in ("p1", "p2"):
            values = values - model.equilibrium.pressure
        data[name] = ("time", values, {"long_name": OUTPUT_LONG_NAMES[name], "units": unit})
    _add_control_variables(data, g, strategy)
    for j, name in enumerate(_WORKS):
        data[name] = ("time", works[:, j], {
            "long_name": f"work of the {name.split('_')[0]} "
                         f"{'power' if name != 'pto_work' else 'PTO'} from t = 0 "
                         f"(integral of {_POWERS[j]})", "units": "J"})
    data["state"] = (("time", "state_index"), x, {"long_name": "scaled model state",
                                                   "units": "1"})
    ds = xr.Dataset(data, coords={"time": ("time", t, {"long_name": "time", "units": "s"})})
    ds.attrs.update(_strategy_attrs(strategy))
    if not all(np.all(np.isfinite(ds[v].values)) for v in ds.data_vars):
        raise RuntimeError("simulate_controlled: non-finite output in a valid sample")
    return ds


def _add_control_variables(data, g, strategy):
    special = strategy.g_special if isinstance(strategy, Strategy) else np.nan
    mode = (np.isclose(g, special, rtol=0, atol=0) & (strategy.kind != "constant")
            if isinstance(strategy, Strategy) else np.zeros(g.size, bool))
    data["pto_conductance"] = ("time", g, {
        "long_name": "PTO volume conductance g_k applied from this sample on",
        "units": "m3/(s Pa)"})
    data["control_mode"] = ("time", mode.astype(np.int8), {
        "long_name": "1 where g_k is the special-mode value (latched / declutched)",
        "units": "1"})


def window_mean_power(ds, window_s: float | None = None, period: float | None = None) -> dict:
    """Mean powers over the end of a controlled run, from the cumulative works [W].

    The window is the last ``window_s`` seconds (default: the second half of the run),
    shortened to a whole number of ``period`` (a regular wave) when given.

    Returns
    -------
    dict
        ``window_s``, ``mean_power_W`` (PTO) and, when the run has them, the mean
        ``excitation_power_W``, ``radiation_power_W``, ``damping_power_W``.
    """
    t = ds["time"].values
    span = t[-1] - t[0]
    w = 0.5 * span if window_s is None else min(float(window_s), span)
    if period is not None and period > 0 and w >= period:
        w = math.floor(w / period + 1e-9) * period
    dt = t[1] - t[0] if t.size > 1 else 0.0
    i0 = int(round((t[-1] - w - t[0]) / dt)) if dt > 0 else 0
    i0 = max(0, min(i0, t.size - 1))
    w = float(t[-1] - t[i0])
    out = {"window_s": w}
    if w <= 0:
        return dict(out, mean_power_W=0.0)
    for name, key in zip(_WORKS, ("mean_power_W", "excitation_power_W", "radiation_power_W",
                                   "damping_power_W")):
        if name in ds:
            v = ds[name].values
            out[key] = float((v[-1] - v[i0]) / w)
    return out


# --------------------------------------------------------------------------------------------
# The linearised model under control
# --------------------------------------------------------------------------------------------

#: Outputs of `linear_controlled` (linearised at rest), in the dataset.
LINEAR_OUTPUTS = ("z_float", "z_cylinder", "z_top", "z_bottom", "p1", "p2",
                  "air_volume_transfer")


@dataclass(eq=False)
class LinearisedModel:
    """x' = (A0 + g dA_dg) x + E c(t), y = C x (+ y at rest): the model at rest.

    Attributes
    ----------
    model : BagModel
    a0, da_dg : ndarray (n_x, n_x)
        A(0) and dA/dg [1/s, 1/s per m3/(s Pa)].
    e : ndarray (n_x, n_f)
        Input matrix of the generalized excitation forces (the first n_f = n_q components).
    c : ndarray (n_y, n_x)
        Output rows of `LINEAR_OUTPUTS` (deviations from rest).
    dp_row : ndarray (n_x,)
        d(p1 - p2)/dx.
    excitation : ExcitationTable
        The model's, for the forcing.
    """

    model: object
    a0: np.ndarray = field(repr=False)
    da_dg: np.ndarray = field(repr=False)
    e: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    dp_row: np.ndarray = field(repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    def a(self, g: float) -> np.ndarray:
        """A(g) = A(0) + g dA/dg."""
        return self.a0 + g * self.da_dg

    def discrete(self, g: float, h: float):
        """(Phi, Gamma (n_x, 6 n_f), Phi_half, Gamma_half) of one interval h and its half;
        Gamma[:, m n_f:(m+1) n_f] multiplies m! c_m (module docstring). Cached per (g, h)."""
        from scipy.linalg import expm

        key = (float(g), float(h))
        if key not in self._cache:
            n_x, n_f = self.e.shape
            size = n_x + 6 * n_f
            m = np.zeros((size, size))
            m[:n_x, :n_x] = self.a(g)
            m[:n_x, n_x:n_x + n_f] = self.e
            for j in range(5):
                r = n_x + j * n_f
                m[r:r + n_f, r + n_f:r + 2 * n_f] = np.eye(n_f)
            half_full = expm(m * (0.5 * h))
            half = half_full[:n_x]
            full = half @ half_full  # exp(M h) = exp(M h / 2)^2, first block row
            self._cache[key] = (full[:, :n_x], full[:, n_x:], half[:, :n_x], half[:, n_x:])
        return self._cache[key]


    def discrete_sine(self, g: float, h: float, omega: float):
        """(Phi, Psi, Phi_half, Psi_half) of one interval h (and its half) for a forcing
        E Re(c e^{i w s}), s the time in the interval: x(h) = Phi x0 + Re(Psi c) with

            Psi = (i w I - A)^-1 (e^{i w h} I - e^{A h}) E
                = int_0^h e^{A (h - s)} e^{i w s} ds E,

        exact (A(0) is singular, i w I - A is not). Cached per (g, h, w)."""
        from scipy.linalg import expm

        key = ("sine", float(g), float(h), float(omega))
        if key not in self._cache:
            a = self.a(g)
            n_x = a.shape[0]
            phi2 = expm(a * (0.5 * h))
            phi = phi2 @ phi2
            lhs = 1j * omega * np.eye(n_x) - a
            psi = np.linalg.solve(lhs, (np.exp(1j * omega * h) * np.eye(n_x) - phi) @ self.e)
            psi2 = np.linalg.solve(lhs, (np.exp(0.5j * omega * h) * np.eye(n_x) - phi2)
                                   @ self.e)
            self._cache[key] = (phi, psi, phi2, psi2)
        return self._cache[key]


def linearised_model(model) -> LinearisedModel:
    """The model linearised at rest (exact CasADi Jacobians), cached on the model."""
    import casadi as ca

    if "_control_linear" in model.__dict__:
        return model.__dict__["_control_linear"]
    dae = model.dae
    t, x, u, p, ode = dae["t"], dae["x"], dae["u"], dae["p"], dae["ode"]
    jx = ca.jacobian(ode, x)
    n_f = model.n_q  # the generalized forces (the last excitation component is the tension's)
    ju = ca.jacobian(ode, u[:n_f])
    djx = ca.jacobian(ca.vec(jx), p[_I_G])
    y = model.outputs(t, x, u, p)
    rows = [OUTPUT_NAMES.index(n) for n in LINEAR_OUTPUTS]
    cy = ca.jacobian(ca.vertcat(*[y[i] for i in rows]), x)
    fn = ca.Function("lin", [t, x, u, p], [jx, ju, djx, cy])
    p0 = model.parameters(pto_conductance=0.0)
    a0, e, da, c = (np.array(v) for v in fn(0.0, np.zeros(model.n_x), np.zeros(model.n_u), p0))
    da = da.reshape((model.n_x, model.n_x), order="F")
    i1, i2 = LINEAR_OUTPUTS.index("p1"), LINEAR_OUTPUTS.index("p2")
    lin = LinearisedModel(model=model, a0=a0, da_dg=da, e=e, c=c, dp_row=c[i1] - c[i2])
    model.__dict__["_control_linear"] = lin
    return lin


def _quintic(f, df, ddf, h):
    """Coefficients (m! c_m stacked, shape (n_int, 6 n_f)) of the quintic Hermite polynomial
    per interval matching F, F', F'' at both ends (as `integrate.irregular_input`)."""
    f0, f1, d0_, d1_, e0, e1 = f[:-1], f[1:], df[:-1], df[1:], ddf[:-1], ddf[1:]
    d0 = f1 - f0 - d0_ * h - e0 * h**2 / 2
    d1 = d1_ - d0_ - e0 * h
    d2 = e1 - e0
    c3 = (10 * d0 - 4 * d1 * h + d2 * h**2 / 2) / h**3
    c4 = (-15 * d0 + 7 * d1 * h - d2 * h**2) / h**4
    c5 = (6 * d0 - 3 * d1 * h + d2 * h**2 / 2) / h**5
    return np.concatenate([f0, d0_, e0, 6 * c3, 24 * c4, 120 * c5], axis=1)


def _forcing(lin: LinearisedModel, wave, h: float, n: int, ramp_duration):
    """m! c_m of the generalized excitation forces per control interval (n, 6 n_f)."""
    from bagwec.timedomain.waves import RegularWave, WaveComponents

    n_f = lin.e.shape[1]
    model = lin.model
    if wave is None:
        return np.zeros((n, 6 * n_f))
    if isinstance(wave, RegularWave):
        x = model.excitation.at([wave.omega])[0][:n_f]
        t = h * np.arange(n + 1)
        r, dr, ddr = _ramp_derivatives(t, wave.ramp_duration)
        ph = np.exp(1j * (wave.omega * t + wave.phase))[:, None]
        iw = 1j * wave.omega
        base = wave.amplitude * x[None, :] * ph
        s0, s1, s2 = base.real, (iw * base).real, (iw**2 * base).real
        f = r[:, None] * s0
        df = dr[:, None] * s0 + r[:, None] * s1
        ddf = ddr[:, None] * s0 + 2 * dr[:, None] * s1 + r[:, None] * s2
        return _quintic(f, df, ddf, h)
    if isinstance(wave, WaveComponents):
        ramp = 10.0 if ramp_duration is None else float(ramp_duration)
        u = irregular_input(model, wave, h, n + 1, ramp, hold=1)[2]
        n_exc = model.n_exc
        cols = [u[m * n_exc:m * n_exc + n_f].T * math.factorial(m) for m in range(6)]
        return np.concatenate(cols, axis=1)
    raise ValueError(f"wave: {type(wave).__name__}: must be RegularWave or WaveComponents")


def linear_controlled(model, *, wave, strategy, duration: float,
                      ramp_duration: float | None = None, record: bool = True):
    """The controlled run of the linearised model (module docstring), from rest.

    The same sampling and law as `simulate_controlled`; the PTO power g_k (p1 - p2)^2 is
    integrated per interval by Simpson's rule on the exact states at t_k, t_k + h/2 and
    t_{k+1} (the works in the dataset).

    Parameters
    ----------
    model : BagModel
    wave : RegularWave, WaveComponents or None
    strategy : Strategy or Schedule
    duration : float
        [s], rounded to whole control intervals.
    ramp_duration : float, optional
        Ramp of an irregular sea [s] (default 10 s).
    record : bool
        Keep the output time series (False: only g, dp and the PTO work, for tuning).

    Returns
    -------
    xarray.Dataset
        ``time``, ``eta`` (regular waves; zeros otherwise), `LINEAR_OUTPUTS` (p1, p2 as
        deviations [Pa], displacements [m], volume [m3]; with ``record``), ``pto_power``
        [W], ``pto_conductance`` [m3/(s Pa)], ``control_mode``, ``pto_work`` [J].
    """
    import xarray as xr

    from bagwec.timedomain.waves import RegularWave

    lin = linearised_model(model)
    h, g_first, feed, kind = _control_of(strategy)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be > 0 [s]")
    n = max(1, int(round(duration / h)))
    per_g = {}
    if isinstance(wave, RegularWave) and wave.ramp_duration == 0:
        # a steady sinusoid: the exact discretisation of E Re(c_k e^{i w s}) per interval
        n_f = lin.e.shape[1]
        xw = model.excitation.at([wave.omega])[0][:n_f]
        tk = h * np.arange(n)
        c = wave.amplitude * np.exp(1j * (wave.omega * tk + wave.phase))[:, None] * xw

        def terms(gv):
            if gv not in per_g:
                phi, psi, phi2, psi2 = lin.discrete_sine(gv, h, wave.omega)
                per_g[gv] = (phi, (c @ psi.T).real, phi2, (c @ psi2.T).real)
            return per_g[gv]
    else:
        forcing = _forcing(lin, wave, h, n, ramp_duration)

        def terms(gv):
            if gv not in per_g:
                phi, gam, phi2, gam2 = lin.discrete(gv, h)
                per_g[gv] = (phi, forcing @ gam.T, phi2, forcing @ gam2.T)
            return per_g[gv]

    n_x = lin.a0.shape[0]
    row = lin.dp_row
    fast = {}

    def step_terms(gv):  # (Phi, F_k, row Phi_half, row F_half_k): the midpoint as dot products
        if gv not in fast:
            phi, fk, phi2, fk2 = terms(gv)
            fast[gv] = (phi, fk, row @ phi2, fk2 @ row)
        return fast[gv]

    x = np.zeros(n_x)
    xs = np.zeros((n + 1, n_x)) if record else None
    dp = np.zeros(n + 1)
    dp_mid = np.zeros(n)
    gs = np.zeros(n + 2)
    gs[0] = g_first
    gs[1] = feed(0, 0.0)  # at rest
    g_cur, (phi, fk, r2, rf2) = None, (None, None, None, None)
    for k in range(n):
        if gs[k] != g_cur:
            g_cur = gs[k]
            phi, fk, r2, rf2 = step_terms(g_cur)
        dp_mid[k] = r2 @ x + rf2[k]
        x = phi @ x + fk[k]
        d = row @ x
        dp[k + 1] = d
        if record:
            xs[k + 1] = x
        gs[k + 2] = feed(k + 1, d)
    gs = gs[:n + 1]
    energy = gs[:-1] * (dp[:-1] ** 2 + 4 * dp_mid**2 + dp[1:] ** 2) * h / 6
    work = np.concatenate([[0.0], np.cumsum(energy)])
    t = h * np.arange(n + 1)
    data = {
        "pto_power": ("time", gs * dp**2, {"long_name": OUTPUT_LONG_NAMES["pto_power"],
                                           "units": "W"}),
        "pto_work": ("time", work, {"long_name": "work of the PTO from t = 0", "units": "J"}),
    }
    _add_control_variables(data, gs, strategy)
    if record:
        eta = (np.asarray(wave.elevation(t)).ravel() if isinstance(wave, RegularWave)
               else np.zeros(t.size))
        data["eta"] = ("time", eta, {"long_name": OUTPUT_LONG_NAMES["eta"], "units": "m"})
        y = xs @ lin.c.T
        for i, name in enumerate(LINEAR_OUTPUTS):
            data[name] = ("time", y[:, i], {"long_name": OUTPUT_LONG_NAMES[name],
                                            "units": OUTPUT_UNITS[OUTPUT_NAMES.index(name)]})
    ds = xr.Dataset(data, coords={"time": ("time", t, {"long_name": "time", "units": "s"})})
    ds.attrs.update(_strategy_attrs(strategy), model="linearised at rest",
                    case=model.case.name)
    return ds


# --------------------------------------------------------------------------------------------
# Tuning on the linear model
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TuningResult:
    """The tuned strategy and what the tuning saw.

    Attributes
    ----------
    strategy : Strategy
    mean_power_W : float
        Its mean power on the linear model in the tuning wave [W].
    grid : dict
        ``g_on`` [m3/(s Pa)] and ``hold_over_T`` values of the coarse grid, ``power_W``
        (g_on x hold) on it.
    n_runs : int
        Linear runs made.
    """

    strategy: Strategy
    mean_power_W: float
    grid: dict = field(repr=False)
    n_runs: int


def _periodic_power(model, wave, strategy, n_settle: int, n_window: int) -> float:
    period = wave.period
    ds = linear_controlled(model, wave=wave, strategy=strategy,
                           duration=(n_settle + n_window) * period, record=False)
    return window_mean_power(ds, window_s=n_window * period, period=period)["mean_power_W"]


def tune_strategy(model, wave, kind: str, *, g_max: float, control_interval_s: float,
                  g_ref: float | None = None, g_on: float | None = None,
                  hold_s: float | None = None, n_settle: int = 12, n_window: int = 8,
                  refine: int = 2, g_grid_size: int = G_ON_GRID_SIZE,
                  hold_grid=HOLD_GRID) -> TuningResult:
    """g_on and hold_s (latching) or free_s (declutching) maximising the mean power of the
    linearised model in a regular wave of period T (the amplitude scales the power by A^2
    and does not change the law, which only sees signs).

    Coarse grid: g_on geometric, ``g_grid_size`` (`G_ON_GRID_SIZE`) values in
    [g_max / 100, g_max] plus ``g_ref``; hold_s / T in ``hold_grid`` (`HOLD_GRID`: 0, 0.05,
    .., 0.6). Refinement from the best grid point,
    ``refine`` rounds of: golden-section search of log g_on between its grid neighbours
    (bounded to (0, g_max]), then a unit-step hill climb of N_hold (bounded to [0, 2 T]).
    Each evaluation: a run from rest without ramp, the mean over the last ``n_window``
    periods after ``n_settle``. A parameter given (``g_on``, ``hold_s``) is kept fixed.
    """
    from bagwec.timedomain.waves import RegularWave

    if kind not in ("latching", "declutching"):
        raise ValueError(f"tune_strategy: kind = {kind!r}: must be latching or declutching")
    if not isinstance(wave, RegularWave):
        raise ValueError("tune_strategy: tunes in a regular wave (for a sea: of period Tp)")
    period = wave.period
    unit = RegularWave(amplitude=1.0, period=period)
    dt = control_interval_s
    cache = {}

    def make(gv, n_hold):
        hold = n_hold * dt
        if kind == "latching":
            return Strategy.latching(gv, hold, dt)
        return Strategy.declutching(gv, hold, g_max, dt)

    def power(gv, n_hold):
        key = (float(gv), int(n_hold))
        if key not in cache:
            cache[key] = _periodic_power(model, unit, make(gv, n_hold), n_settle, n_window)
        return cache[key]

    if g_on is not None:
        g_grid = np.array([float(g_on)])
    else:
        g_grid = np.geomspace(g_max / 100, g_max, g_grid_size)
        if g_ref is not None and 0 < g_ref <= g_max:
            g_grid = np.unique(np.append(g_grid, g_ref))
    n_max = int(math.floor(2 * period / dt + 1e-9))
    if hold_s is not None:
        n_grid = [int(math.floor(hold_s / dt + 0.5))]
    else:
        n_grid = sorted({min(n_max, int(math.floor(f * period / dt + 0.5))) for f in hold_grid})
    table = np.array([[power(gv, nh) for nh in n_grid] for gv in g_grid])
    i, j = np.unravel_index(int(np.argmax(table)), table.shape)
    best_g, best_n = float(g_grid[i]), int(n_grid[j])
    for _ in range(refine):
        if g_on is None:
            lo = g_grid[max(i - 1, 0)] if best_g == g_grid[i] else best_g / 1.5
            hi = g_grid[min(i + 1, g_grid.size - 1)] if best_g == g_grid[i] else best_g * 1.5
            best_g = _golden_log(lambda gv: power(gv, best_n), lo, min(hi, g_max), best_g)
        if hold_s is None:
            best_n = _climb(lambda nh: power(best_g, nh), best_n, n_max)
    best = make(best_g, best_n)
    return TuningResult(strategy=best, mean_power_W=power(best_g, best_n),
                        grid={"g_on": g_grid.tolist(),
                              "hold_over_T": [nh * dt / period for nh in n_grid],
                              "power_W": table.tolist()}, n_runs=len(cache))


def _golden_log(f, lo, hi, x0, iters: int = 10):
    """Maximise f over [lo, hi] by golden-section search in log x; never worse than x0."""
    a, b = math.log(lo), math.log(hi)
    if not b > a:
        return x0
    r = (math.sqrt(5) - 1) / 2
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = f(math.exp(c)), f(math.exp(d))
    for _ in range(iters):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = f(math.exp(c))
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = f(math.exp(d))
    cand = math.exp(c) if fc > fd else math.exp(d)
    return cand if f(cand) > f(x0) else x0


def _climb(f, n0: int, n_max: int) -> int:
    """Unit-step hill climb of an integer in [0, n_max] from n0."""
    n, fn = n0, f(n0)
    while True:
        moved = False
        for step in (1, -1):
            m = n + step
            while 0 <= m <= n_max and f(m) > fn:
                n, fn, moved = m, f(m), True
                m = n + step
        if not moved:
            return n


def with_interval(strategy: Strategy, control_interval_s: float) -> Strategy:
    """The strategy with another control interval (same times in seconds)."""
    return replace(strategy, control_interval_s=float(control_interval_s))
