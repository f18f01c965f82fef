"""Time-domain runs of the nonlinear model (`bagwec.timedomain.model`) with CasADi's CVODES.

One integrator with a grid of output times covers a chunk of the run (default 5 s); the
chunks are chained from state to state, the output rate is free. BDF order is limited to 2
(`max_order`): orders 3-5 are not A-stable and crawl on the bag's lightly damped fast modes
(a prototype of the model ran at 4x real time with them, far faster with order 2; here
orders 3-5 gave no fewer steps either). With
``compiled=True`` the right-hand side, its Jacobian d(ode)/dx and the outputs are compiled
to C once and cached (`bagwec.timedomain.codegen`).

Excitation: a regular wave enters through the model's parameters (amplitude, frequency,
phase, ramp and X(w) at its frequency: exact in time); an irregular sea through the
integrator's piecewise input as a quintic Hermite polynomial per knot interval (default
0.25 s) matching the exact excitation and its first two derivatives (`irregular_input`).
Each change of the input restarts the BDF history, hence knots coarser than the output.

Validity limits (`bagwec.timedomain.model.LIMIT_NAMES`) are checked on every output sample
after each chunk; the first sample where one turns negative stops the run: the limit, the
crossing time (linear interpolation between the last valid and the first invalid sample)
and everything computed before are kept. An integration failure (CVODES error, too many
steps per output interval, non-finite state) also stops the run; the chunk is then re-run
one output interval at a time to keep what was valid. The result never holds NaN: the time
axis ends at the last valid sample.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bagwec.timedomain.model import LIMIT_NAMES, OUTPUT_NAMES, OUTPUT_UNITS, BagModel

__all__ = ["SimulationResult", "regular_wave_parameters",
           "irregular_input", "simulate", "save_run", "limit_functions", "OUTPUT_LONG_NAMES",
           "sigint_watch", "reraise_interrupt"]

OUTPUT_LONG_NAMES = {
    "eta": "incident wave elevation at the device axis",
    "z_float": "float heave displacement from equilibrium",
    "z_cylinder": "cylinder heave displacement from equilibrium",
    "z_top": "displacement of the top of the bag (node 1) from equilibrium",
    "z_bottom": "displacement of the bottom of the bag (node N+1) from equilibrium",
    "bag_volume": "bag volume (closed by the end discs)",
    "p1": "dynamic gauge pressure in chamber 1 (bag, pipe, V1 tanks)",
    "p2": "dynamic gauge pressure in chamber 2 (V2 tanks)",
    "mass_flow": "air mass flow through the PTO from V1 to V2",
    "pto_power": "PTO power (pressure drop times volume flow)",
    "tension": "tension of the top tendon element, sum over tendons",
    "draught": "draught of the cone apex",
    "excitation_power": "power of the wave excitation forces",
    "radiation_power": "power of the radiation memory forces on the device",
    "damping_power": "power dissipated by the optional bag damping",
    "constraint_error": "error of the bottom radial closure R_{N+1} - R_bot",
    "chord_ratio": "tendon chord / tendon length",
    "min_node_radius": "smallest radius of the interior bag nodes",
    "air_volume_transfer": "air volume moved from V2 to V1 at the mean density",
}
_DYNAMIC = ("p1", "p2")  # reported as deviations from the mean


@dataclass(frozen=True)
class SimulationResult:
    """A run: the dataset, how it ended, and the wave it ran in.

    Attributes
    ----------
    dataset : xarray.Dataset
        Time series on the output grid (ends at the last valid sample).
    status : str
        "ok", "limit" or "integration_failure".
    limit : str or None
        The validity limit (or "integration_failure") that stopped the run.
    limit_time : float or None
        When it stopped [s].
    wall_time_s : float
        Wall time of the integration [s].
    n_steps : int
        CVODES steps.
    wave : RegularWave, WaveComponents or None
        The sea the run was forced with (None: calm water).
    """

    dataset: object
    status: str
    limit: str | None
    limit_time: float | None
    wall_time_s: float
    n_steps: int
    wave: object = None

    def summary(self) -> dict:
        """mean_power_W, duration_s, wall_time_s, n_steps, status (+ limit, limit_time_s)."""
        ds = self.dataset
        t = ds["time"].values
        power = ds["pto_power"].values
        out = {"mean_power_W": float(np.mean(power)) if power.size else 0.0,
               "duration_s": float(t[-1] - t[0]) if t.size else 0.0,
               "wall_time_s": self.wall_time_s, "n_steps": int(self.n_steps),
               "status": self.status}
        if self.limit is not None:
            out["limit"] = self.limit
            out["limit_time_s"] = self.limit_time
        return out


def regular_wave_parameters(model: BagModel, wave) -> dict:
    """Keyword arguments of `BagModel.parameters` for a `bagwec.timedomain.waves.RegularWave`.

    X at the wave's frequency from the model's excitation table (`ExcitationTable.at`).
    """
    x = _excitation_table(model).at([wave.omega])[0]
    return dict(excitation=x, wave_amplitude=wave.amplitude, wave_omega=wave.omega,
                wave_phase=wave.phase, ramp_duration=wave.ramp_duration)


def _excitation_table(model: BagModel):
    if model.excitation is None:
        raise ValueError(f"model of case {model.case.name}: no excitation table (its "
                         "hydrodynamics carry none), so it cannot be run in waves")
    return model.excitation


def irregular_input(model: BagModel, components, dt: float, n_samples: int,
                    ramp_duration: float = 0.0, hold: int = 5):
    """Quintic Hermite input columns of an irregular sea, one polynomial per ``hold`` samples.

    F(t) = r(t) sum_k Re(a_k X(w_k) e^{i(w_k t + phi_k)}) and its exact first and second
    derivatives at the knots t_j = j D, D = hold dt (r the half-cosine ramp); per knot
    interval F(t_j + tau) = sum_{m=0..5} c_m tau^m matches F, F', F'' at both ends:

        c0 = F0, c1 = F0', c2 = F0''/2,
        c3 = (10 d0 - 4 d1 D + d2 D^2 / 2) / D^3,
        c4 = (-15 d0 + 7 d1 D - d2 D^2) / D^4,
        c5 = (6 d0 - 3 d1 D + d2 D^2 / 2) / D^5,

    with d0 = F1 - F0 - F0' D - F0'' D^2 / 2, d1 = F1' - F0' - F0'' D, d2 = F1'' - F0''.
    The error is of order (w D)^6 / 46080 per component (2e-6 at the JONSWAP peak of
    Tp = 1.6 s for D = 0.25 s); over the whole band up to 14 rad/s the largest error
    measured is 3e-4 of the peak force (tests/timedomain/test_integrate.py checks < 1e-3). The input
    changes only every D (each change restarts the BDF history).

    Returns
    -------
    t : ndarray, shape (n_samples,)
    eta : ndarray, shape (n_samples,)
        Elevation at the device axis [m].
    u : ndarray, shape (n_u, n_samples - 1)
        Input columns, output interval k in column k.
    """
    from bagwec.timedomain.waves import WaveComponents

    table = _excitation_table(model)
    if not (isinstance(hold, int) and hold >= 1):
        raise ValueError(f"hold = {hold!r}: must be an integer >= 1")
    big = dt * hold
    n_knots = -(-(n_samples - 1) // hold) + 1
    series = []
    n_fine = (n_knots - 1) * hold + 1  # on the output grid: FFT-friendly, then every hold-th
    for order in range(3):
        comp = WaveComponents(omega=components.omega,
                              amplitude=components.amplitude * components.omega**order,
                              phase=components.phase + 0.5 * math.pi * order,
                              repeat_period=components.repeat_period)
        series.append(comp.excitation_series(dt, n_fine, table.omega, table.force)[1][::hold])
    f, df, ddf = series
    tk = big * np.arange(n_knots)
    base = WaveComponents(omega=components.omega, amplitude=components.amplitude,
                          phase=components.phase, repeat_period=components.repeat_period)
    t, eta = base.elevation_series(dt, n_samples)
    if ramp_duration > 0:
        def ramp(tt):
            x = np.clip(tt / ramp_duration, 0.0, 1.0)
            on = tt < ramp_duration
            k = math.pi / ramp_duration
            return (0.5 * (1 - np.cos(math.pi * x)), np.where(on, 0.5 * k * np.sin(math.pi * x), 0),
                    np.where(on, 0.5 * k**2 * np.cos(math.pi * x), 0))

        r, dr, ddr = (v[:, None] for v in ramp(tk))
        f, df, ddf = r * f, dr * f + r * df, ddr * f + 2 * dr * df + r * ddf
        eta = ramp(t)[0] * eta
    f0, f1, d0_, d1_, e0, e1 = f[:-1], f[1:], df[:-1], df[1:], ddf[:-1], ddf[1:]
    d0 = f1 - f0 - d0_ * big - e0 * big**2 / 2
    d1 = d1_ - d0_ - e0 * big
    d2 = e1 - e0
    c3 = (10 * d0 - 4 * d1 * big + d2 * big**2 / 2) / big**3
    c4 = (-15 * d0 + 7 * d1 * big - d2 * big**2) / big**4
    c5 = (6 * d0 - 3 * d1 * big + d2 * big**2 / 2) / big**5
    cols = np.concatenate([f0.T, d0_.T, e0.T / 2, c3.T, c4.T, c5.T, tk[None, :-1]], axis=0)
    u = np.repeat(cols, hold, axis=1)[:, :n_samples - 1]
    return t, eta, u


def jit_options(flags=("-O1",)) -> dict:
    """CasADi options that compile the integrator's right-hand side and Jacobian with gcc.

    CasADi generates C for the oracle functions and builds them with the system compiler
    ("shell" JIT); -O1 because -O2 is much slower to build for little gain.
    """
    import shutil

    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("compiled=True needs a C compiler (gcc or cc) on the PATH")
    return {"jit": True, "compiler": "shell",
            "jit_options": {"compiler": compiler, "flags": list(flags), "verbose": False}}


def _compiled(model: BagModel) -> dict:
    """The model's DAE and outputs as cached compiled libraries (`bagwec.timedomain.codegen`)."""
    if "_compiled" not in model.__dict__:
        from bagwec.timedomain.codegen import compiled_dae, compiled_function

        model.__dict__["_compiled"] = {"dae": compiled_dae(model.dae),
                                       "outputs": compiled_function(model.outputs)}
    return model.__dict__["_compiled"]


def _integrator(model: BagModel, dt: float, n_intervals: int, rtol: float, atol: float,
                max_steps: int, compiled: bool):
    import casadi as ca

    cache = model.__dict__.setdefault("_integrators", {})
    key = (dt, n_intervals, rtol, atol, max_steps, compiled)
    if key not in cache:
        grid = dt * np.arange(1, n_intervals + 1)
        opts = {"max_order": 2, "reltol": rtol, "abstol": atol, "max_num_steps": max_steps,
                "print_stats": False, "disable_internal_warnings": True}
        dae = _compiled(model)["dae"] if compiled else model.dae
        cache[key] = ca.integrator("bag", "cvodes", dae, 0.0, grid, opts)
    return cache[key]


_SIGINT = {"seen": False}  # set by the handler of `sigint_watch`


@contextlib.contextmanager
def sigint_watch():
    """Note a Ctrl-C (SIGINT) that CasADi swallows.

    A SIGINT during an integrator call reaches Python inside CVODES's right-hand side, where
    CasADi turns the KeyboardInterrupt into "rhs failed" and CVODES into CV_RHSFUNC_FAIL, a
    RuntimeError that says nothing of the interrupt: the run would go on as an integration
    failure. The handler installed here (main thread only) records the signal, then behaves
    as the previous handler (KeyboardInterrupt), so `reraise_interrupt` can tell.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)

    def handler(signum, frame):
        _SIGINT["seen"] = True
        if callable(previous):
            previous(signum, frame)
        else:
            raise KeyboardInterrupt

    _SIGINT["seen"] = False
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _SIGINT["seen"] = False


def reraise_interrupt(exc: RuntimeError | None = None) -> None:
    """Raise KeyboardInterrupt if a Ctrl-C was swallowed by CasADi (see `sigint_watch`)."""
    if _SIGINT["seen"] or (exc is not None and "KeyboardInterrupt" in str(exc)):
        raise KeyboardInterrupt("interrupted during the time integration") from exc


@sigint_watch()
def simulate(model: BagModel, *, duration: float, dt: float = 0.05, wave=None,
             parameters: dict | None = None,
             rtol: float = 1e-6, atol: float = 1e-9, chunk_duration: float = 5.0,
             max_steps: int = 20000, compiled: bool = False, progress: bool = False,
             ramp_duration: float | None = None,
             input_interval: float = 0.25) -> SimulationResult:
    """Run the model from its mean equilibrium.

    Parameters
    ----------
    model : BagModel
    duration : float
        Simulated time [s], > 0.
    dt : float
        Output interval [s].
    wave : RegularWave or WaveComponents, optional
        The sea (None: calm water, the equilibrium should stay put); forced through the
        model's own excitation table (`BagModel.excitation`).
    parameters : dict, optional
        Overrides of `BagModel.parameters` (PTO conductance, tanks, ...).
    rtol, atol : float
        CVODES tolerances (the states are scaled: atol in m, m/s, L).
    chunk_duration : float
        Length of one integrator call [s]; the limits are checked after each, so past a
        limit at most this much is integrated in vain.
    max_steps : int
        Largest number of CVODES steps per output interval (then: integration failure).
    compiled : bool
        Compile the right-hand side and its Jacobian to C (`bagwec.timedomain.codegen`).
    progress : bool
        tqdm progress bar over the chunks.
    ramp_duration : float, optional
        Start-up ramp of an irregular sea [s] (default 10 s).
    input_interval : float
        Knot interval D of the irregular sea's quintic input (a multiple of dt) [s].

    Returns
    -------
    SimulationResult
    """
    from bagwec.timedomain.waves import RegularWave, WaveComponents

    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: must be > 0 [s]")
    if not 0 < dt <= duration:
        raise ValueError(f"dt = {dt!r}: must be in (0, duration] [s]")
    n_total = int(round(duration / dt))
    params = dict(parameters or {})
    irregular = None
    if wave is not None:
        if isinstance(wave, RegularWave):
            params.update(regular_wave_parameters(model, wave))
        elif isinstance(wave, WaveComponents):
            ramp = 10.0 if ramp_duration is None else float(ramp_duration)
            hold = max(1, int(round(input_interval / dt)))
            irregular = irregular_input(model, wave, dt, n_total + 1, ramp, hold=hold)
        else:
            raise ValueError(f"wave: {type(wave).__name__}: must be RegularWave or "
                             "WaveComponents")
    p_base = model.parameters(**params)
    i_offset = 8  # index of t_offset in PARAMETER_NAMES
    n_chunk = max(1, min(n_total, int(round(chunk_duration / dt))))
    t_all = dt * np.arange(n_total + 1)
    x_out = np.zeros((n_total + 1, model.n_x))
    x_out[0] = model.initial_state()
    status, limit, limit_time, n_steps = "ok", None, None, 0
    _RHS_STATS[:] = [0, 0.0]
    start = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_total, unit="sample", desc=f"simulate {model.case.name}")
    out_fn = _output_function(model, n_chunk, compiled)
    y_out = np.zeros((n_total + 1, len(OUTPUT_NAMES)))
    u_first = irregular[2][:, :1] if irregular is not None else u_zero_col(model)
    y_out[0] = _outputs(out_fn, n_chunk, t_all[:1], x_out[:1], u_first, p_base)[0]
    k = 0
    last = 0  # last valid sample
    while k < n_total:
        m = min(n_chunk, n_total - k)
        p = p_base.copy()
        p[i_offset] = t_all[k]
        if irregular is not None:
            u = irregular[2][:, k:k + m]
        else:
            u = np.repeat(u_zero_col(model), m, axis=1)
        # one integrator for every chunk (one compilation): pad the last one, with no
        # excitation (a repeated irregular-sea column would extrapolate its quintic far
        # beyond its knot interval and could make CVODES fail in the discarded padding)
        u_run = np.hstack([u, np.repeat(u_zero_col(model), n_chunk - m, axis=1)])
        states, steps, failed = _run_chunk(model, dt, n_chunk, x_out[k], p, u_run, rtol, atol,
                                           max_steps, compiled)
        n_steps += steps
        states = states[:m]
        got = states.shape[0]
        x_out[k + 1:k + 1 + got] = states
        # outputs of the new samples (absolute time, p_base: t_offset = 0); sample j uses
        # the input of the interval that ends at it
        if got:
            y_out[k + 1:k + 1 + got] = _outputs(out_fn, n_chunk, t_all[k + 1:k + 1 + got],
                                                states, u[:, :got], p_base)
        viol = _first_violation(model, t_all[k:k + 1 + got], y_out[k:k + 1 + got])
        if viol is not None:
            j, name, tcross = viol
            status, limit, limit_time = "limit", name, tcross
            last = k + j - 1
            break
        last = k + got
        if failed:
            status, limit, limit_time = "integration_failure", "integration_failure", \
                float(t_all[last])
            break
        k += m
        if bar is not None:
            bar.update(m)
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - start
    eta = _elevation(t_all[:last + 1], irregular, wave)
    ds = _dataset(model, t_all[:last + 1], x_out[:last + 1], y_out[:last + 1], eta)
    ds.attrs.update(status=status, limit=limit or "none",
                    limit_time_s=float("nan") if limit_time is None else limit_time,
                    wall_time_s=wall, n_steps=n_steps, rtol=rtol, atol=atol,
                    n_rhs_calls=_RHS_STATS[0], rhs_wall_time_s=_RHS_STATS[1],
                    case=model.case.name, n_states=model.n_x,
                    hydrodynamics=model.hydro.source, pto_law=model.pto_law)
    if limit_time is None:
        del ds.attrs["limit_time_s"]
    return SimulationResult(dataset=ds, status=status, limit=limit, limit_time=limit_time,
                            wall_time_s=wall, n_steps=n_steps, wave=wave)


_RHS_STATS = [0, 0.0]  # right-hand side calls and their wall time in the last `simulate`


def _run_chunk(model, dt, m, x0, p, u, rtol, atol, max_steps, compiled):
    """Integrate m output intervals; on failure re-run interval by interval."""
    integ = _integrator(model, dt, m, rtol, atol, max_steps, compiled)
    try:
        res = integ(x0=x0, p=p, u=u)
        states = np.array(res["xf"]).T
        stats = integ.stats()
        steps = int(stats.get("nsteps", 0))
        _RHS_STATS[0] += int(stats.get("n_call_daeF", 0))
        _RHS_STATS[1] += float(stats.get("t_wall_daeF", 0.0))
        reraise_interrupt()
        if np.all(np.isfinite(states)):
            return states, steps, False
    except RuntimeError as exc:
        reraise_interrupt(exc)
    one = _integrator(model, dt, 1, rtol, atol, max_steps, compiled)
    states, steps, x = [], 0, np.asarray(x0, dtype=float)
    i_offset = 8
    for j in range(m):
        pj = p.copy()
        pj[i_offset] = p[i_offset] + j * dt
        uj = u[:, j:j + 1].copy()
        try:
            xj = np.array(one(x0=x, p=pj, u=uj)["xf"]).ravel()
        except RuntimeError as exc:
            reraise_interrupt(exc)
            break
        steps += int(one.stats().get("nsteps", 0))
        if not np.all(np.isfinite(xj)):
            break
        states.append(xj)
        x = xj
    # failed only if an interval the caller asked for failed (the padding of a last, shorter
    # chunk may fail where the m intervals of the run do not)
    return np.array(states).reshape(-1, model.n_x), steps, len(states) < m


def u_zero_col(model):
    """One input column with no excitation, shape (n_u, 1)."""
    return model.zero_input()[:, None]


def _output_function(model, n, compiled):
    """The outputs mapped over n samples (compiled with the integrator if asked)."""
    cache = model.__dict__.setdefault("_output_functions", {})
    key = (n, compiled)
    if key not in cache:
        base = _compiled(model)["outputs"] if compiled else model.outputs
        cache[key] = base.map(n)
    return cache[key]


def _outputs(fn, n, t, x, u, p):
    """Evaluate the mapped outputs on up to n samples (padded), shape (len(t), n_out)."""
    m = t.size
    pad = n - m
    tt = np.concatenate([t, np.full(pad, t[-1])])
    xx = np.vstack([x, np.repeat(x[-1:], pad, axis=0)]).T
    uu = np.hstack([u, np.repeat(u[:, -1:], pad, axis=1)])
    y = np.array(fn(tt[None, :], xx, uu, np.tile(p[:, None], (1, n)))).T
    return y[:m]


def limit_functions(model: BagModel, y: np.ndarray) -> np.ndarray:
    """The `LIMIT_NAMES` functions from output rows ``y`` (>= 0 valid), shape (n, 6).

    float draught > 0 (leaves the water), < cone height (submerged past its top); bag
    volume > 0; interior node radii > 0 (the tendon crosses the axis); chord < (1 - tol) L
    (fully stretched); top tension > 0 (slack).
    """
    col = {name: i for i, name in enumerate(OUTPUT_NAMES)}
    draught = y[:, col["draught"]]
    return np.column_stack([
        draught, model.device.float_body.cone_height - draught,
        y[:, col["bag_volume"]] / model.equilibrium.bag_volume, y[:, col["min_node_radius"]],
        (1 - model.stretch_tolerance) - y[:, col["chord_ratio"]], y[:, col["tension"]]])


def _first_violation(model, t, y):
    """(sample index, limit name, crossing time) of the first violated limit, or None."""
    g = limit_functions(model, y)
    bad = ~(g >= 0)
    if not np.any(bad):
        return None
    j = int(np.argmax(np.any(bad, axis=1)))
    i = int(np.argmax(bad[j]))
    if j == 0:
        return 0, LIMIT_NAMES[i], float(t[0])
    g0, g1 = g[j - 1, i], g[j, i]
    frac = g0 / (g0 - g1) if np.isfinite(g1) and g0 != g1 else 1.0
    return j, LIMIT_NAMES[i], float(t[j - 1] + frac * (t[j] - t[j - 1]))


def _elevation(t, irregular, wave):
    if irregular is not None:
        return irregular[1][:t.size]
    return np.zeros(t.size) if wave is None else np.asarray(wave.elevation(t)).ravel()


def _dataset(model, t, x, y, eta):
    import xarray as xr

    data = {"eta": ("time", eta, {"long_name": OUTPUT_LONG_NAMES["eta"], "units": "m"})}
    eq = model.equilibrium
    for i, (name, unit) in enumerate(zip(OUTPUT_NAMES, OUTPUT_UNITS)):
        values = y[:, i]
        if name in _DYNAMIC:
            values = values - eq.pressure
        data[name] = ("time", values, {"long_name": OUTPUT_LONG_NAMES[name], "units": unit})
    data["state"] = (("time", "state_index"), x, {"long_name": "scaled model state",
                                                   "units": "1"})
    ds = xr.Dataset(data, coords={"time": ("time", t, {"long_name": "time", "units": "s"})})
    if not all(np.all(np.isfinite(ds[v].values)) for v in ds.data_vars):
        raise RuntimeError("simulate: non-finite output in a valid sample (model error)")
    return ds


def save_run(result: SimulationResult, path) -> Path:
    """Write the run's dataset to netCDF [path]."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = result.dataset.copy()
    ds.attrs = {k: (v if not isinstance(v, bool) else int(v)) for k, v in ds.attrs.items()}
    ds.to_netcdf(path)
    return path
