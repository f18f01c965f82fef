"""The optimal passive, time-varying PTO: the conductance history g(t) in [0, g_max] that
maximises the mean absorbed power of the nonlinear model (issue 16, point 1).

The PTO is a valve bank between two air volumes: its volume conductance g(t) [m3/(s Pa)] can
be varied in time but never made negative (no reactive control: latching and declutching
are the extremes g = 0 and g = g_max). The question answered here is how much such a PTO can
gain over the best constant conductance on the NONLINEAR model (`bagwec.timedomain.model`),
with the validity limits of the model respected: an upper bound for every causal strategy
(`bagwec.timedomain.control`).

Method: direct collocation (why)
--------------------------------
The state x (n_x = 47 for case M) has stiff bag shape modes at 300-800 rad/s, damped by
the fabric damping above 60 rad/s, next to the wave-frequency dynamics at 2-8 rad/s.
Single shooting through CVODES would give an objective that depends on g through 47-state
sensitivities over whole periods (poorly conditioned, and a periodic orbit is a boundary
value problem); direct collocation makes the periodic orbit, the path constraints and the
objective explicit, sparse functions of the unknowns, and IPOPT solves them all at once.
The collocation is Radau IIA with d points per interval (default d = 3, order 2d - 1 = 5):
L-stable and stiffly accurate, so the fast modes are damped by the discretisation instead
of aliased, and the end of an interval is its last collocation point (no extrapolation).

Discretised problem (regular wave of period T, periodic steady state)
---------------------------------------------------------------------
Intervals k = 0..N-1 of length h = T / N, t_k = k h; collocation points tau_1..tau_d of
Radau IIA on (0, 1] (tau_d = 1), tau_0 = 0; the states X_{k,j} ~ x(t_k + tau_j h) are the
unknowns (scaled, see below), X_{k,0} = X_{k-1,d} the start of interval k, with the
periodic wrap X_{0,0} = X_{N-1,d} (x(0) = x(T)). With D_{r,j} = dl_r/dtau(tau_j) (l_r the
Lagrange polynomials on tau_0..tau_d), the collocation equations are

    sum_{r=0..d} D_{r,j} X_{k,r} = h f(t_k + tau_j h, X_{k,j}, g_k),   j = 1..d,       (C)

with f the model's right-hand side (`BagModel.ode`, wave excitation from its own table,
`regular_wave_parameters`, no start-up ramp: ramp_duration = 0, t_offset = 0) and g_k the
conductance on interval k (piecewise constant, the parameter ``pto_conductance``). The
objective is the Radau quadrature (weights b_j = int_0^1 l_j) of the PTO power
P = (p1 - p2) Q(g, p1 - p2):

    max over X, g   (1/T) sum_k h sum_{j=1..d} b_j P(X_{k,j}, g_k),                  (J)
    subject to (C), 0 <= g_k <= g_max, and the validity limits (`BagModel.limits`)
    l(t_k + tau_j h, X_{k,j}, g_k) >= 0 at every collocation point.

``constant=True`` makes g_0 = ... = g_{N-1} one decision value (the best constant
conductance of the nonlinear model, the reference of the free optimum).

Scaling: the unknowns are X / s (s per state, from the warm start's largest deviation over
the period, floored at 1e-3 of the largest), the equations (C) are divided by s, g by
g_max, the objective by the warm start's power: all O(1) for IPOPT.

Warm start: a CVODES run (`bagwec.timedomain.integrate.simulate`) at the best constant
conductance of the linear model (`bagwec.frequency.linear.optimal_pto_conductance` when a
linear case is given, else the model's own linearisation scanned), ``warm_periods`` periods
with a ramp, the last period interpolated to the collocation points.

Energy balance
--------------
Over one period of a periodic solution the stored energy (kinetic, potential, air,
radiation states) returns to its start, so

    W_exc = E_pto + E_rad + E_fabric + E_c,

the work of the wave excitation (output ``excitation_power``) equals the PTO energy
(``pto_power``), the energy radiated by the memory forces (``radiation_power``), the fabric
damping's (``damping_power``) and E_c, the work of the constraint stabilisation and the
discretisation error (should be ~0). Each term is integrated with the collocation
quadrature (J); `OptimalResult.energy_balance` reports them in J per period and the
relative residual (W_exc - E_pto - E_rad - E_fabric) / W_exc.

Measured (case M, 5 mm, g_max = 45 tubes, N = 20, d = 3; tests/timedomain/test_optimal.py,
benchmarks/bench_optimal.py, 2026-12-15 on 2 shared cores)
-------------------------------------------------------------------------------------------
constant=True: 0.05543 W at 1.4 s, 0.01395 W at 2.0 s, within 8.7e-4 and 5.4e-4 of the
model's own linearisation at its optimum (the fitted radiation both sides), the conductance
within 1.0e-3 of ``optimal_pto_conductance``. Free g(t): 0.06325 W (gain 1.141, 0.969 of
the lambda/2pi bound) and 0.03549 W (gain 2.544, 0.183 of it), latching-like histories
(g = g_max, then 0 for a few intervals near the turning points); 2840 unknowns, 3180
constraints, 30 and 12 IPOPT iterations, 38.5 s and 20.3 s wall for the whole call
(`python benchmarks/bench_optimal.py 1.4,2.0 20`, idle machine; N = 40 at 2.0 s: 23
iterations, 233 s on a loaded one, 0.03704 W). CVODES with the optimal history
(`replay`) gives 3.0e-3 and 8.1e-3 more power (6.9e-3 with N = 40): the L-stable
collocation damps the fast bag modes (300-800 rad/s) that every jump of g excites, CVODES
resolves them; with a constant g the two agree to 5e-6. Most of the cost per IPOPT
iteration is the Jacobian and the Hessian of the collocation equations (CasADi SX, about
0.5 s each for N = 20); IPOPT's linear algebra is negligible.

Finite horizon (irregular sea, future known): `optimal_horizon`
----------------------------------------------------------------
The same collocation on [t_0, t_0 + H + H_tail] with h the interval, the irregular
excitation through the model's input (quintic Hermite per interval, `irregular_input` with
the knot interval h), the initial state fixed to that of a CVODES run up to t_0 with the
constant conductance g_start (the linear optimum at the peak frequency by default), and a
FREE end state. A free end state lets the optimiser drain
the energy stored in the device at the end (the end game); to keep it out of the figure,
the horizon is extended by a tail H_tail (default two peak periods) whose power is not
counted: the reported mean power is over [t_0, t_0 + H] only (the optimum on the first part
of a longer horizon approaches the infinite-horizon one: turnpike). A terminal energy
condition would need the stored energy of the nonlinear model with its radiation states,
which the model does not define.

Convergence: MUMPS's pivot tolerance (measured 2026-12-15, case M, JONSWAP Hs 1 cm, Tp 1.6 s,
seed 3, t_0 = 12 s, h = 0.07 s, d = 3, exact Hessian)
-----------------------------------------------------------------------------------------
With IPOPT's default MUMPS relative pivot tolerance (mumps_pivtol = 1e-6) the horizon problem
stalled: feasible after 1-2 iterations, then a Hessian regularisation delta_w of 1e2-1e4
(11 intervals: H = 0.5 s, tail 0.28 s) or 1e10 (35 intervals: 1.5 s + 1 s) at every
iteration, steps of 1e-11..1e-5, g never moving from g_start (0.528 g_max), the dual
infeasibility stuck at 2.14e-3, Maximum_Iterations_Exceeded. The problem itself does not ask
for that regularisation: at the warm start of the 11-interval problem, with the exact
costates (J_X^T lambda = -grad_X f, J_X of condition 4.6e6), the reduced Hessian's generalised
eigenvalues (Z^T H Z v = mu Z^T Z v) lie in [-2.4e-3, 5.6e-3], so delta_w ~ 1e-3 would give
the right inertia. The inertia MUMPS reports with such small pivots is wrong: IPOPT's
inertia-free curvature test (neg_curv_test_tol = 1e-12, pivtol unchanged) moves g at once
and reaches 0.06254 W, the same history (to 1e-3 of g_max) as the fix. The fix: the horizon
problem is solved with mumps_pivtol = 1e-2 (`_HORIZON_PIVTOL`; stabler pivots, a correct
inertia count). Measured with it: 11 intervals, 16 iterations, 0.06254 W (constant g_start
0.05144 W); 35 intervals (tests/timedomain/test_optimal.py::
test_horizon_beats_the_best_constant_conductance), 19 iterations, 32 s in IPOPT, 43 s for
the call on 2 shared cores, 0.05879 W over the 1.47 s horizon (0.05779 W with the tail),
CVODES replay of the history over the horizon 0.05905 W (+4.4e-3, the fast bag modes as in
the periodic case), the best constant conductance over the same horizon from the same state
(CVODES, bounded scalar search) 0.395 g_max with 0.05506 W: gain 1.068. Why the periodic
problem converges with the default tolerance (12-30 iterations) is not established; it is
left at the default (its measured figures above were obtained so). The default horizon
(5 s + 3.2 s tail, 117 intervals) converges too: 57 iterations (`optimal_horizon`).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from bagwec.config.device import FieldValueError
from bagwec.timedomain.model import (
    OUTPUT_NAMES,
    OUTPUT_UNITS,
    PARAMETER_NAMES,
    BagModel,
)

__all__ = ["OptimalResult", "optimal_periodic", "optimal_horizon", "replay",
           "radau_coefficients"]

_I_G = PARAMETER_NAMES.index("pto_conductance")
_I_OFFSET = PARAMETER_NAMES.index("t_offset")
_OUT = {name: i for i, name in enumerate(OUTPUT_NAMES)}
_DYNAMIC = ("p1", "p2")  # reported as deviations from the mean, as in integrate
#: The outputs of the energy balance, in the order of the interval quadrature.
_ENERGY_TERMS = ("pto_power", "excitation_power", "radiation_power", "damping_power")
#: IPOPT return statuses that count as converged.
_CONVERGED = ("Solve_Succeeded",)
#: MUMPS relative pivot tolerance of the horizon problem (module docstring, "Finite horizon").
_HORIZON_PIVTOL = 1e-2
#: IPOPT print level (0: quiet; 5: its iteration table, for debugging a solve).
_PRINT_LEVEL = 0


@dataclass(frozen=True)
class OptimalResult:
    """The solution of an optimal PTO problem.

    Attributes
    ----------
    t_s : ndarray, shape (N,)
        Start of each control interval [s] (g is constant on [t_k, t_k + h)).
    g : ndarray, shape (N,)
        Conductance history g_k [m3/(s Pa)].
    mean_power_W : float
        Mean absorbed PTO power, quadrature (J) [W] (optimal_horizon: over the horizon
        without the tail).
    status : str
        "ok" (IPOPT converged) or "not_converged" (see ``message``).
    message : str
        IPOPT's return status.
    dataset : xarray.Dataset
        Outputs (`OUTPUT_NAMES`, units) at t = 0 and at the collocation points, the
        conductance ``pto_conductance`` (piecewise constant) and the scaled state.
    energy_balance : dict
        ``excitation_J``, ``pto_J``, ``radiation_J``, ``damping_J``, ``residual_J``,
        ``relative_residual`` (per period for the periodic problem, over the horizon
        without the tail for optimal_horizon, where the residual also holds the change of
        the stored energy).
    x0 : ndarray
        State at t_s[0] (scaled model state).
    info : dict
        Sizes (``n_intervals``, ``degree``, ``n_variables``, ``n_constraints``), IPOPT
        ``iterations``, ``solve_time_s``, ``warm_start_power_W``, ``period_s`` or
        ``horizon_s`` and what else the solve recorded.
    """

    t_s: np.ndarray
    g: np.ndarray
    mean_power_W: float
    status: str
    message: str
    dataset: object = field(repr=False)
    energy_balance: dict = field(default_factory=dict)
    x0: np.ndarray = field(default=None, repr=False)
    info: dict = field(default_factory=dict)

    @property
    def interval_s(self) -> float:
        """Control interval h [s]."""
        return float(self.info["interval_s"])

    def summary(self) -> dict:
        """mean_power_W, status, message, energy balance and info (JSON-friendly)."""
        return {"mean_power_W": self.mean_power_W, "status": self.status,
                "message": self.message, "energy_balance": dict(self.energy_balance),
                **{k: v for k, v in self.info.items() if np.isscalar(v)}}


# --------------------------------------------------------------------------------------------
# Collocation
# --------------------------------------------------------------------------------------------

def radau_coefficients(degree: int):
    """Radau IIA collocation on [0, 1]: points tau_0 = 0, tau_1..tau_d (tau_d = 1), the
    derivative matrix D[r, j] = dl_r/dtau(tau_j) (j = 1..d) and the quadrature weights
    b_j = int_0^1 l_j dtau (j = 1..d)."""
    import casadi as ca

    tau = np.concatenate([[0.0], ca.collocation_points(degree, "radau")])
    d = degree
    dmat = np.zeros((d + 1, d))
    b = np.zeros(d)
    for r in range(d + 1):
        poly = np.poly1d([1.0])
        for m in range(d + 1):
            if m != r:
                poly *= np.poly1d([1.0, -tau[m]]) / (tau[r] - tau[m])
        dmat[r] = np.polyder(poly)(tau[1:])
    for j in range(1, d + 1):  # the quadrature of the d collocation points alone
        poly = np.poly1d([1.0])
        for m in range(1, d + 1):
            if m != j:
                poly *= np.poly1d([1.0, -tau[m]]) / (tau[j] - tau[m])
        integ = np.polyint(poly)
        b[j - 1] = integ(1.0) - integ(0.0)
    return tau, dmat, b


def _interval_function(model: BagModel, degree: int):
    """CasADi function of one interval: (x_start, X (n_x, d), t0, h, p, u) ->
    (collocation residuals (n_x, d), quadrature of pto/excitation/radiation/damping power
    (4,) [J], limits (6, d))."""
    import casadi as ca

    tau, dmat, b = radau_coefficients(degree)
    n_x = model.n_x
    xs = ca.MX.sym("xs", n_x)
    xc = ca.MX.sym("xc", n_x, degree)
    t0 = ca.MX.sym("t0")
    h = ca.MX.sym("h")
    p = ca.MX.sym("p", model.n_p)
    u = ca.MX.sym("u", model.n_u)
    cols = [xs] + [xc[:, j] for j in range(degree)]
    res, quad, lims = [], 0, []
    idx = [_OUT[k] for k in _ENERGY_TERMS]
    for j in range(degree):
        tj = t0 + tau[j + 1] * h
        xp = sum(dmat[r, j] * cols[r] for r in range(degree + 1))
        res.append(xp - h * model.ode(tj, cols[j + 1], u, p))
        y = model.outputs(tj, cols[j + 1], u, p)
        quad = quad + b[j] * h * ca.vertcat(*[y[i] for i in idx])
        lims.append(model.limits(tj, cols[j + 1], u, p))
    return ca.Function("interval", [xs, xc, t0, h, p, u],
                       [ca.horzcat(*res), quad, ca.horzcat(*lims)],
                       ["xs", "xc", "t0", "h", "p", "u"], ["res", "quad", "lim"])


class _Progress:
    """IPOPT iteration callback: one compact line per iteration on stderr."""

    def __new__(cls, n_x, n_g, label, power_of):
        import casadi as ca

        class Callback(ca.Callback):
            def __init__(self):
                ca.Callback.__init__(self)
                self.iteration = 0
                self.start = time.perf_counter()
                self.construct("progress", {})

            def get_n_in(self):
                return ca.nlpsol_n_out()

            def get_n_out(self):
                return 1

            def get_name_in(self, i):
                return ca.nlpsol_out(i)

            def get_name_out(self, i):
                return "ret"

            def get_sparsity_in(self, i):
                name = ca.nlpsol_out(i)
                if name == "f":
                    return ca.Sparsity.scalar()
                if name in ("x", "lam_x"):
                    return ca.Sparsity.dense(n_x)
                if name in ("g", "lam_g"):
                    return ca.Sparsity.dense(n_g)
                return ca.Sparsity(0, 0)

            def eval(self, arg):
                power = power_of(float(arg[1]))
                print(f"{label}: iteration {self.iteration:4d}  mean power {power:.6g} W  "
                      f"({time.perf_counter() - self.start:.1f} s)", file=sys.stderr,
                      flush=True)
                self.iteration += 1
                return [0]

        return Callback()


def _solve(nlp, x0, lbx, ubx, lbg, ubg, *, tol, max_iter, progress, label, power_of,
           hessian, pivtol=None):
    """IPOPT on the NLP dict; returns (x, stats, solve time). ``pivtol``: MUMPS's relative
    pivot tolerance (None: IPOPT's default, 1e-6; see "Finite horizon" in the module
    docstring for why the horizon problem needs 1e-2)."""
    import casadi as ca

    opts = {"ipopt.tol": tol, "ipopt.max_iter": max_iter, "ipopt.print_level": _PRINT_LEVEL,
            "print_time": False, "ipopt.sb": "yes", "ipopt.mu_strategy": "adaptive",
            "ipopt.nlp_scaling_method": "none"}
    if pivtol is not None:
        opts["ipopt.mumps_pivtol"] = float(pivtol)
    if hessian == "limited-memory":
        opts["ipopt.hessian_approximation"] = "limited-memory"
    elif hessian != "exact":
        raise ValueError(f"hessian = {hessian!r}: must be 'exact' or 'limited-memory'")
    callback = None
    if progress:
        callback = _Progress(nlp["x"].shape[0], nlp["g"].shape[0], label, power_of)
        opts["iteration_callback"] = callback
    solver = ca.nlpsol("optimal_pto", "ipopt", nlp, opts)
    start = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    wall = time.perf_counter() - start
    stats = solver.stats()
    if progress:
        timing = {k[7:]: v for k, v in stats.items() if k.startswith("t_wall_")}
        print(f"{label}: wall time per function {timing}", file=sys.stderr)
    del callback
    return np.array(sol["x"]).ravel(), stats, wall


# --------------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------------

def _check_positive(owner, name, value, unit):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise FieldValueError(owner, name, value, f"a finite number > 0 [{unit}]") from None
    if not (math.isfinite(v) and v > 0):
        raise FieldValueError(owner, name, value, f"finite and > 0 [{unit}]")
    return v


def _check_int(owner, name, value, low, high):
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            and low <= value <= high):
        raise FieldValueError(owner, name, value, f"an integer in [{low}, {high}]")
    return int(value)


def _check_band(model: BagModel, omegas, what: str, owner: str):
    if model.excitation is None:
        raise ValueError(f"model of case {model.case.name}: no excitation table (its "
                         "hydrodynamics carry none), so it cannot be run in waves")
    lo, hi = model.excitation.omega_range
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    if not np.all(np.isfinite(w)) or np.any(w < lo * (1 - 1e-12)) or np.any(w > hi * (1 + 1e-12)):
        bad = w[~((w >= lo * (1 - 1e-12)) & (w <= hi * (1 + 1e-12)))]
        raise FieldValueError(owner, what, float(bad[0]) if bad.size else float("nan"),
                              f"inside the BEM band [{lo:.4g}, {hi:.4g}] rad/s (periods "
                              f"{2 * math.pi / hi:.4g}..{2 * math.pi / lo:.4g} s)")


# --------------------------------------------------------------------------------------------
# Periodic problem
# --------------------------------------------------------------------------------------------

def best_constant_linear(model: BagModel, omega: float, linear=None) -> float:
    """The best constant conductance of the linear model at ``omega`` [m3/(s Pa)].

    With ``linear`` (a `bagwec.workflow.case.LinearCase`-like object with ``model`` and
    ``coefficients``): `bagwec.frequency.linear.optimal_pto_conductance`, what
    ``bagwec rao --optimal-pto`` uses. Without: the same Thevenin argument on the model's
    own exact linearisation with its fitted radiation (`linearised_response` at g = 0 and a
    trial g): p1 - p2 = D0 / (1 + g Z), g_opt = 1 / |Z|.
    """
    if linear is not None:
        from bagwec.frequency.linear import optimal_pto_conductance

        return float(optimal_pto_conductance(linear.model, linear.coefficients, [omega])[0])
    from bagwec.timedomain.linearise import linearised_response

    a, b = model.hydro.frequency_coefficients([omega])
    x = model.hydro.excitation.at([omega])
    g_t = model.defaults["pto_conductance"] or 1e-5
    out = []
    for g in (0.0, g_t):
        lin = linearised_response(model, [omega], a, b, x,
                                  parameters=model.parameters(pto_conductance=g))
        out.append(lin["p1"][0] - lin["p2"][0])
    z = (out[0] / out[1] - 1.0) / g_t
    return float(1.0 / abs(z))


def _warm_start(model, params, g, period, n_periods, times, rtol, atol):
    """States at ``times`` (in [0, period]) of the last period of a CVODES run at constant
    g from rest with a ramp of 3 periods (`simulate`); None if the run stopped early."""
    from scipy.interpolate import CubicSpline

    from bagwec.timedomain.integrate import simulate
    from bagwec.timedomain.waves import RegularWave

    wave = RegularWave(amplitude=params["wave_amplitude"], period=period,
                       phase=params["wave_phase"], ramp_duration=3 * period)
    dt = period / 100
    res = simulate(model, duration=n_periods * period, dt=dt, wave=wave,
                   parameters={"pto_conductance": g}, rtol=rtol, atol=atol)
    if res.status != "ok":
        return None, res
    ds = res.dataset
    t = ds["time"].values
    sel = t >= t[-1] - period - 1e-9
    spline = CubicSpline(t[sel] - t[sel][0], ds["state"].values[sel], axis=0)
    return spline(times), res


def optimal_periodic(model: BagModel, wave, *, g_max: float, n_intervals: int = 40,
                     degree: int = 3, constant: bool = False, g_start: float | None = None,
                     linear=None, warm_periods: int = 15, tol: float = 1e-8,
                     max_iter: int = 500, hessian: str = "exact",
                     progress: bool = False) -> OptimalResult:
    """The periodic g(t) in [0, g_max] of largest mean PTO power in a regular wave.

    Problem (C), (J) of the module docstring: Radau IIA collocation of the nonlinear model
    over one period, periodic x(0) = x(T), g piecewise constant on ``n_intervals``
    intervals, validity limits at the collocation points, IPOPT.

    Parameters
    ----------
    model : BagModel
    wave : RegularWave
        The wave (amplitude, period, phase); its ramp is ignored (periodic steady state).
    g_max : float
        Largest conductance, > 0 [m3/(s Pa)].
    n_intervals : int
        Control intervals per period N (g constant on each) [-].
    degree : int
        Radau collocation points per interval d (order 2d - 1) [-].
    constant : bool
        One conductance for the whole period (the best constant conductance).
    g_start : float, optional
        Conductance of the warm-start run [m3/(s Pa)] (default: the linear optimum
        `best_constant_linear`, clipped to [0, g_max]).
    linear : LinearCase, optional
        ``case.linear`` (frequency model on the BEM data) for the default ``g_start``.
    warm_periods : int
        Periods of the warm-start CVODES run [-].
    tol, max_iter : float, int
        IPOPT tolerance and iteration limit.
    hessian : {"exact", "limited-memory"}
        IPOPT's Hessian (exact: CasADi's second derivatives).
    progress : bool
        One line per IPOPT iteration on stderr.

    Returns
    -------
    OptimalResult
        ``status`` "ok" only if IPOPT converged (else "not_converged" and its message).
    """
    from bagwec.timedomain.integrate import regular_wave_parameters
    from bagwec.timedomain.waves import RegularWave

    owner = "optimal_periodic"
    if not isinstance(wave, RegularWave):
        raise FieldValueError(owner, "wave", type(wave).__name__, "a RegularWave "
                              "(irregular seas: optimal_horizon)")
    g_max = _check_positive(owner, "g_max", g_max, "m3/(s Pa)")
    n_intervals = _check_int(owner, "n_intervals", n_intervals, 4, 2000)
    degree = _check_int(owner, "degree", degree, 1, 9)
    warm_periods = _check_int(owner, "warm_periods", warm_periods, 4, 1000)
    _check_positive(owner, "wave.amplitude", wave.amplitude, "m")
    period = _check_positive(owner, "wave.period", wave.period, "s")
    omega = 2 * math.pi / period
    _check_band(model, [omega], "wave.period -> omega", owner)
    if g_start is None:
        g_start = min(best_constant_linear(model, omega, linear), g_max)
    else:
        g_start = _check_positive(owner, "g_start", g_start, "m3/(s Pa)")
        if g_start > g_max:
            raise FieldValueError(owner, "g_start", g_start, f"<= g_max = {g_max:.6g}")
    wave0 = RegularWave(amplitude=wave.amplitude, period=period, phase=wave.phase)
    params = regular_wave_parameters(model, wave0)
    params.update(ramp_duration=0.0, t_offset=0.0)
    h = period / n_intervals
    tau, _, _ = radau_coefficients(degree)
    t_col = (np.arange(n_intervals)[:, None] * h + tau[None, 1:] * h).ravel()  # (N d,)
    x_warm, warm_run = _warm_start(model, params, g_start, period, warm_periods, t_col,
                                   rtol=1e-8, atol=1e-11)
    if x_warm is None:
        raise RuntimeError(f"{owner}: the warm-start run at g = {g_start:.6g} m3/(s Pa) "
                           f"stopped: {warm_run.status} ({warm_run.limit} at "
                           f"{warm_run.limit_time} s); the wave is too large for the model")
    p_base = model.parameters(**params, pto_conductance=g_start)
    warm_power = float(warm_run.dataset["pto_power"].values[
        warm_run.dataset["time"].values >= warm_run.dataset["time"].values[-1] - period
        + 1e-9].mean())
    return _collocate(model, owner=owner, h=h, n_intervals=n_intervals, degree=degree,
                      t_col=t_col, x_warm=x_warm, p_base=p_base, u_cols=None,
                      g_max=g_max, g_start=g_start, constant=constant, periodic=True,
                      x_init=None, n_count=n_intervals, tol=tol, max_iter=max_iter,
                      hessian=hessian, progress=progress, warm_power=warm_power,
                      info={"period_s": period, "wave_amplitude_m": wave.amplitude})


def _collocate(model, *, owner, h, n_intervals, degree, t_col, x_warm, p_base, u_cols, g_max,
               g_start, constant, periodic, x_init, n_count, tol, max_iter, hessian,
               progress, warm_power, info, t_base=0.0):
    """Build and solve the collocation NLP (periodic, or from a fixed x_init with a free
    end state); the objective is the mean power over all intervals, the power reported
    that of the first ``n_count``."""
    import casadi as ca

    n, d, n_x = n_intervals, degree, model.n_x
    fn = _interval_function(model, d).expand()  # SX: about 2.5x faster per iteration
    fmap = fn.map(n, "serial")
    # scaling of the states: the warm start's largest deviation, floored
    amp = np.max(np.abs(x_warm), axis=0)
    if x_init is not None:
        amp = np.maximum(amp, np.abs(x_init))
    scale = np.maximum(amp, 1e-3 * amp.max())
    z = ca.MX.sym("z", n_x, n * d)  # scaled collocation states, interval k in columns k d..
    n_g = 1 if constant else n
    w = ca.MX.sym("w", n_g)  # g / g_max
    xc = z * ca.repmat(ca.DM(scale), 1, n * d)
    ends = xc[:, d - 1::d]  # (n_x, n): X_{k,d}
    if periodic:
        starts = ca.horzcat(ends[:, n - 1], ends[:, :n - 1])
    else:
        starts = ca.horzcat(ca.DM(x_init), ends[:, :n - 1])
    g_row = (ca.repmat(w, 1, n) if constant else w.T) * g_max
    p_mat = ca.repmat(ca.DM(p_base), 1, n)
    p_mat = ca.vertcat(p_mat[:_I_G, :], g_row, p_mat[_I_G + 1:, :])
    t0 = ca.DM(t_base + h * np.arange(n)).T
    if u_cols is None:
        u_mat = ca.DM.zeros(model.n_u, n)
    else:
        u_mat = ca.DM(u_cols)
    res, quad, lim = fmap(starts, xc, t0, ca.DM.ones(1, n) * h, p_mat, u_mat)
    res_scaled = res / ca.repmat(ca.DM(scale), 1, n * d)
    duration = h * n_count
    power = ca.sum2(quad[0, :]) / (h * n)  # the tail counts in the objective, not the report
    p_ref = abs(warm_power) if warm_power and math.isfinite(warm_power) else 1.0
    # IPOPT minimises: -power / p_ref
    g_con = ca.vertcat(ca.vec(res_scaled), ca.vec(lim))
    n_res = n_x * n * d
    n_lim = lim.numel()
    nlp = {"x": ca.vertcat(ca.vec(z), w), "f": -power / p_ref, "g": g_con}
    x0 = np.concatenate([(x_warm / scale[None, :]).ravel(),  # (N d, n_x) -> column-major
                         np.full(n_g, g_start / g_max)])
    lbx = np.concatenate([np.full(n_x * n * d, -np.inf), np.zeros(n_g)])
    ubx = np.concatenate([np.full(n_x * n * d, np.inf), np.ones(n_g)])
    lbg = np.concatenate([np.zeros(n_res), np.zeros(n_lim)])
    ubg = np.concatenate([np.zeros(n_res), np.full(n_lim, np.inf)])
    label = f"{owner} {model.case.name}"
    sol, stats, wall = _solve(nlp, x0, lbx, ubx, lbg, ubg, tol=tol, max_iter=max_iter,
                              progress=progress, label=label,
                              power_of=lambda f: -f * p_ref, hessian=hessian,
                              pivtol=None if periodic else _HORIZON_PIVTOL)
    message = str(stats.get("return_status", "unknown"))
    status = "ok" if stats.get("success", False) and message in _CONVERGED else "not_converged"
    zs = sol[:n_x * n * d].reshape(n * d, n_x)
    x_sol = zs * scale[None, :]
    g_sol = np.clip(sol[n_x * n * d:], 0.0, 1.0) * g_max  # IPOPT relaxes bounds by ~1e-8
    g_hist = np.full(n, g_sol[0]) if constant else g_sol.copy()
    x_start = x_sol[-1] if periodic else np.asarray(x_init, dtype=float)
    # evaluate at the solution
    p_num = np.tile(p_base[:, None], (1, n))
    p_num[_I_G] = g_hist
    starts_num = np.vstack([x_start, x_sol[d - 1::d][:n - 1]]).T
    u_num = np.zeros((model.n_u, n)) if u_cols is None else np.asarray(u_cols)
    res_n, quad_n, lim_n = (np.array(v) for v in fmap(starts_num, x_sol.T,
                                                       t_base + h * np.arange(n),
                                                       np.full(n, h), p_num, u_num))
    if status == "ok" and np.min(lim_n) < -1e-6:
        status, message = "not_converged", f"{message}; validity limit violated " \
                                          f"(min {np.min(lim_n):.3g})"
    q = quad_n[:, :n_count].sum(axis=1)
    energy = {"excitation_J": float(q[1]), "pto_J": float(q[0]), "radiation_J": float(q[2]),
              "damping_J": float(q[3])}
    energy["residual_J"] = energy["excitation_J"] - energy["pto_J"] - energy["radiation_J"] \
        - energy["damping_J"]
    energy["relative_residual"] = energy["residual_J"] / energy["excitation_J"] \
        if energy["excitation_J"] != 0 else float("nan")
    mean_power = float(q[0] / duration)
    if n_count < n:
        info = dict(info, mean_power_with_tail_W=float(quad_n[0].sum() / (h * n)))
    if not math.isfinite(mean_power):
        status, message = "not_converged", f"{message}; non-finite power"
    ds = _dataset(model, h, n, d, x_start, x_sol, g_hist, p_base, u_num, periodic, t_base)
    info = dict(info, n_intervals=n, degree=d, interval_s=h, n_variables=int(nlp["x"].shape[0]),
                n_constraints=int(g_con.shape[0]), iterations=int(stats.get("iter_count", -1)),
                solve_time_s=wall, warm_start_power_W=warm_power, g_start=g_start, g_max=g_max,
                constant=bool(constant), max_collocation_residual=float(
                    np.max(np.abs(res_n) / scale[:, None])), min_limit=float(np.min(lim_n)))
    ds.attrs.update(status=status, message=message, mean_power_W=mean_power,
                    **{k: v for k, v in info.items() if isinstance(v, (int, float, str))})
    return OptimalResult(t_s=t_base + h * np.arange(n), g=g_hist, mean_power_W=mean_power,
                         status=status, message=message, dataset=ds, energy_balance=energy,
                         x0=x_start, info=info)


def _dataset(model, h, n, d, x_start, x_sol, g_hist, p_base, u_num, periodic, t_base):
    """Outputs at t = 0 and at the collocation points, with units."""
    import xarray as xr

    tau, _, _ = radau_coefficients(d)
    t_col = (np.arange(n)[:, None] * h + tau[None, 1:] * h).ravel()
    times = t_base + np.concatenate([[0.0], t_col])
    states = np.vstack([x_start, x_sol])
    g_pts = np.concatenate([[g_hist[0]], np.repeat(g_hist, d)])
    p_all = np.tile(p_base[:, None], (1, times.size))
    p_all[_I_G] = g_pts
    u_all = np.concatenate([u_num[:, :1], np.repeat(u_num, d, axis=1)], axis=1)
    # t = 0 of a periodic solution: evaluated at t = T (the same state and wave phase; the
    # excitation's ramp switch sits at t = 0 exactly)
    t_eval = times.copy()
    if periodic:
        t_eval[0] = t_base + n * h
    y = np.array(model.outputs.map(times.size)(t_eval[None, :], states.T, u_all, p_all)).T
    data = {}
    eq = model.equilibrium
    for i, (name, unit) in enumerate(zip(OUTPUT_NAMES, OUTPUT_UNITS)):
        values = y[:, i] - (eq.pressure if name in _DYNAMIC else 0.0)
        data[name] = ("time", values, {"units": unit})
    data["pto_conductance"] = ("time", g_pts, {"long_name": "PTO volume conductance "
                                               "(piecewise constant per interval)",
                                               "units": "m3/(s Pa)"})
    data["state"] = (("time", "state_index"), states, {"long_name": "scaled model state",
                                                        "units": "1"})
    return xr.Dataset(data, coords={"time": ("time", times, {"long_name": "time",
                                                             "units": "s"})})




# --------------------------------------------------------------------------------------------
# Finite horizon in an irregular sea
# --------------------------------------------------------------------------------------------

def optimal_horizon(model: BagModel, wave_components, *, g_max: float, horizon_s: float = 5.0,
                    start_s: float = 20.0, tail_s: float | None = None,
                    interval_s: float = 0.07, degree: int = 3, g_start: float | None = None,
                    linear=None, ramp_duration: float = 10.0, tol: float = 1e-8,
                    max_iter: int = 500, hessian: str = "exact",
                    progress: bool = False) -> OptimalResult:
    """The g(t) in [0, g_max] of largest PTO energy over a record of an irregular sea with
    the future known (the non-causal bound; module docstring, "Finite horizon").

    The collocation (C), (J) on [t_0, t_0 + H + H_tail], t_0 = ``start_s``, from the state
    of a CVODES run up to t_0 at the constant conductance ``g_start`` (the run starts from
    rest with the sea's ``ramp_duration``), free end state; the reported mean power is over
    [t_0, t_0 + H] (the tail takes the end game of a free end state), the power with the
    tail is ``info["mean_power_with_tail_W"]`` and that of the constant-g run over the same
    window ``info["warm_start_power_W"]``.

    Parameters
    ----------
    model : BagModel
    wave_components : WaveComponents
        The sea (all components inside the BEM band), e.g. `jonswap_wave`.
    g_max : float
        Largest conductance, > 0 [m3/(s Pa)].
    horizon_s : float
        Horizon H whose power is reported [s]. The default, 5 s (71 intervals of 0.07 s and
        46 more of the tail of two peak periods of 1.6 s), measured 2026-12-15 on case M,
        JONSWAP Hs 1 cm, seed 3, start_s = 12 s: 57 iterations, 280 s in IPOPT on 2 shared
        cores, 0.02939 W against 0.02239 W at the constant g_start; the cost grows about
        linearly with the number of intervals per IPOPT iteration.
    start_s : float
        Start t_0 of the horizon (>= ramp_duration: past the start-up ramp) [s].
    tail_s : float, optional
        Tail H_tail [s]; default two peak periods (the period of the largest component).
    interval_s : float
        Control and collocation interval h [s].
    degree : int
        Radau points per interval.
    g_start : float, optional
        Constant conductance of the run up to t_0 and of the warm start [m3/(s Pa)];
        default the linear optimum at the peak frequency (`best_constant_linear`), clipped
        to g_max.
    linear : LinearCase, optional
        ``case.linear`` for the default ``g_start``.
    ramp_duration : float
        Start-up ramp of the sea in the run up to t_0 [s].
    tol, max_iter, hessian, progress
        As `optimal_periodic`.

    Returns
    -------
    OptimalResult
        ``t_s`` in absolute time of the record (t_0 + k h).
    """
    from scipy.interpolate import CubicSpline

    from bagwec.timedomain.integrate import irregular_input, simulate
    from bagwec.timedomain.waves import WaveComponents

    owner = "optimal_horizon"
    if not isinstance(wave_components, WaveComponents):
        raise FieldValueError(owner, "wave_components", type(wave_components).__name__,
                              "a WaveComponents (regular waves: optimal_periodic)")
    g_max = _check_positive(owner, "g_max", g_max, "m3/(s Pa)")
    horizon_s = _check_positive(owner, "horizon_s", horizon_s, "s")
    h = _check_positive(owner, "interval_s", interval_s, "s")
    degree = _check_int(owner, "degree", degree, 1, 9)
    if not (math.isfinite(float(ramp_duration)) and ramp_duration >= 0):
        raise FieldValueError(owner, "ramp_duration", ramp_duration, "finite and >= 0 [s]")
    if not (math.isfinite(float(start_s)) and start_s >= ramp_duration):
        raise FieldValueError(owner, "start_s", start_s,
                              f">= ramp_duration = {ramp_duration} s and finite")
    amp = np.asarray(wave_components.amplitude, dtype=float)
    if amp.size == 0 or not np.any(amp > 0):
        raise FieldValueError(owner, "wave_components.amplitude", "all zero", "some > 0 [m]")
    _check_band(model, wave_components.omega, "wave_components.omega", owner)
    omega_peak = float(np.asarray(wave_components.omega)[int(np.argmax(amp))])
    tp = 2 * math.pi / omega_peak
    if tail_s is None:
        tail_s = 2 * tp
    elif not (math.isfinite(float(tail_s)) and tail_s >= 0):
        raise FieldValueError(owner, "tail_s", tail_s, "finite and >= 0 [s]")
    k_start = int(round(start_s / h))
    n_count = max(1, int(round(horizon_s / h)))
    n = n_count + int(round(tail_s / h))
    if n > 5000:
        raise FieldValueError(owner, "(horizon_s + tail_s) / interval_s", n, "<= 5000 intervals")
    if g_start is None:
        g_start = min(best_constant_linear(model, omega_peak, linear), g_max)
    else:
        g_start = _check_positive(owner, "g_start", g_start, "m3/(s Pa)")
        if g_start > g_max:
            raise FieldValueError(owner, "g_start", g_start, f"<= g_max = {g_max:.6g}")
    t_base = k_start * h
    # the run up to t_0 and on through the horizon (warm start): input knots every h, as
    # in the collocation
    sub = 4
    run = simulate(model, duration=(k_start + n) * h, dt=h / sub, wave=wave_components,
                   parameters={"pto_conductance": g_start}, rtol=1e-8, atol=1e-11,
                   ramp_duration=ramp_duration, input_interval=h, progress=progress)
    if run.status != "ok":
        raise RuntimeError(f"{owner}: the constant-g run at g = {g_start:.6g} m3/(s Pa) "
                           f"stopped: {run.status} ({run.limit} at {run.limit_time} s); the "
                           "sea is too large for the model")
    ds = run.dataset
    t_run = ds["time"].values
    x_run = ds["state"].values
    x_init = x_run[k_start * sub]
    tau, _, _ = radau_coefficients(degree)
    t_col = (t_base + np.arange(n)[:, None] * h + tau[None, 1:] * h).ravel()
    sel = t_run >= t_base - 1e-9
    x_warm = CubicSpline(t_run[sel], x_run[sel], axis=0)(t_col)
    window = (t_run > t_base + 1e-9) & (t_run <= t_base + n_count * h + 1e-9)
    warm_power = float(ds["pto_power"].values[window].mean())
    _, _, u_all = irregular_input(model, wave_components, h, k_start + n + 1, ramp_duration,
                                  hold=1)
    u_cols = u_all[:, k_start:k_start + n]
    p_base = model.parameters(pto_conductance=g_start, wave_amplitude=0.0)
    return _collocate(model, owner=owner, h=h, n_intervals=n, degree=degree, t_col=t_col,
                      x_warm=x_warm, p_base=p_base, u_cols=u_cols, g_max=g_max,
                      g_start=g_start, constant=False, periodic=False, x_init=x_init,
                      n_count=n_count, tol=tol, max_iter=max_iter, hessian=hessian,
                      progress=progress, warm_power=warm_power, t_base=t_base,
                      info={"horizon_s": n_count * h, "tail_s": (n - n_count) * h,
                            "start_s": t_base, "peak_period_s": tp})


# --------------------------------------------------------------------------------------------
# Independent check: CVODES with the optimal history
# --------------------------------------------------------------------------------------------

def replay(model: BagModel, result: OptimalResult, *, wave, n_repeat: int = 1,
           samples_per_interval: int = 4, rtol: float = 1e-9, atol: float = 1e-12,
           ramp_duration: float = 10.0):
    """Run CVODES with the result's g(t) as a piecewise-constant history from its x0.

    One integrator call per control interval with p[pto_conductance] = g_k and the model's
    time shifted by t_offset = t_k (a regular wave without ramp, or the irregular sea's
    input of that interval, knots every h as in `optimal_horizon`); the periodic history
    is repeated ``n_repeat`` times. The independent check of the collocation (a different
    integrator, variable order BDF with error control, the same model).

    Returns
    -------
    xarray.Dataset
        Outputs (`OUTPUT_NAMES`, p1 and p2 as deviations) and ``pto_conductance`` on
        ``samples_per_interval`` points per interval and the start [s], with units; attrs
        ``mean_power_W`` and the energies ``pto_power_J``, ``excitation_power_J``,
        ``radiation_power_J``, ``damping_power_J`` over the run (CVODES quadratures).
    """
    import casadi as ca
    import xarray as xr

    from bagwec.timedomain.integrate import irregular_input, regular_wave_parameters
    from bagwec.timedomain.waves import RegularWave, WaveComponents

    n_repeat = _check_int("replay", "n_repeat", n_repeat, 1, 1000)
    m = _check_int("replay", "samples_per_interval", samples_per_interval, 1, 1000)
    h = result.interval_s
    n = result.g.size
    t_base = float(result.t_s[0])
    if isinstance(wave, RegularWave):
        params = regular_wave_parameters(model, RegularWave(amplitude=wave.amplitude,
                                                            period=wave.period,
                                                            phase=wave.phase))
        params.update(ramp_duration=0.0)
        u_cols = np.zeros((model.n_u, n * n_repeat))
    elif isinstance(wave, WaveComponents):
        params = {"wave_amplitude": 0.0}
        k0 = int(round(t_base / h))
        u_all = irregular_input(model, wave, h, k0 + n * n_repeat + 1, ramp_duration,
                                hold=1)[2]
        u_cols = u_all[:, k0:k0 + n * n_repeat]
    else:
        raise FieldValueError("replay", "wave", type(wave).__name__,
                              "a RegularWave or WaveComponents")
    p_base = model.parameters(**params)
    opts = {"max_order": 5, "reltol": rtol, "abstol": atol, "max_num_steps": 100000,
            "quad_err_con": True,
            "print_stats": False, "disable_internal_warnings": True}
    dae = dict(model.dae)
    y_sym = model.outputs(dae["t"], dae["x"], dae["u"], dae["p"])
    dae["quad"] = ca.vertcat(*[y_sym[_OUT[k]] for k in _ENERGY_TERMS])
    integ = ca.integrator("replay", "cvodes", dae, 0.0, list(h * np.arange(1, m + 1) / m),
                          opts)
    energy = np.zeros(len(_ENERGY_TERMS))
    x = np.asarray(result.x0, dtype=float)
    states, times, gs = [x], [t_base], [result.g[0]]
    for k in range(n * n_repeat):
        p = p_base.copy()
        p[_I_G] = result.g[k % n]
        p[_I_OFFSET] = t_base + k * h
        sol = integ(x0=x, p=p, u=u_cols[:, k:k + 1])
        xf = np.array(sol["xf"]).T
        energy += np.array(sol["qf"])[:, -1]
        if not np.all(np.isfinite(xf)):
            raise RuntimeError(f"replay: CVODES failed in interval {k} (t = "
                               f"{t_base + k * h:.4g} s)")
        states.extend(xf)
        times.extend(t_base + k * h + h * np.arange(1, m + 1) / m)
        gs.extend([result.g[k % n]] * m)
        x = xf[-1]
    states = np.array(states)
    times = np.array(times)
    g_pts = np.array(gs)
    p_all = np.tile(p_base[:, None], (1, times.size))
    p_all[_I_G] = g_pts
    # sample j > 0 belongs to the interval ending at it (its input and conductance)
    idx = np.concatenate([[0], np.repeat(np.arange(n * n_repeat), m)])
    u_pts = u_cols[:, idx]
    y = np.array(model.outputs.map(times.size)(times[None, :], states.T, u_pts, p_all)).T
    eq = model.equilibrium
    data = {name: ("time", y[:, i] - (eq.pressure if name in _DYNAMIC else 0.0),
                   {"units": unit}) for i, (name, unit) in enumerate(zip(OUTPUT_NAMES,
                                                                           OUTPUT_UNITS))}
    data["pto_conductance"] = ("time", g_pts, {"units": "m3/(s Pa)"})
    data["state"] = (("time", "state_index"), states, {"units": "1"})
    out = xr.Dataset(data, coords={"time": ("time", times, {"units": "s"})})
    duration = times[-1] - times[0]
    out.attrs["mean_power_W"] = float(energy[0] / duration)
    for name, value in zip(_ENERGY_TERMS, energy):
        out.attrs[f"{name}_J"] = float(value)
    return out
