"""The fixed-float configuration: the cylinder's heave natural period as the bag deflates.

Paper figure 8: the float is fixed so that the top of the bag is ``top_depth`` (1 m) below
the mean free surface, V1 + V2 = 1 + 3 tanks, 9 PTO tubes open; the bottom cylinder is
forced through a line at its base in otherwise still water, and its natural period is the
period of the peak of its heave displacement. As the bag deflates that period first rises
to a maximum and then falls.

Model, per bag volume V0 of the deflation (`bagwec.statics.fixed_float`):

1. statics with the float fixed (the chain with the draught removed from the unknowns);
2. the linear model Y x = F of `bagwec.frequency.linear` about that equilibrium with the
   float heave clamped (`bagwec.frequency.linear.clamp_float`: its row and column
   removed), bag modes and cylinder heave free, the air chambers of the given tanks and
   tubes, and A(w), B(w) of a BEM of that shape (the float is in the BEM as a fixed body,
   submerged to d = top_depth - L_pipe);
3. the right-hand side a unit vertical force on the cylinder, F = e_c (no waves), so

       Y(w) x = e_c,   H(w) = zeta_c / F   [m/N],

   and the natural period T_n = 2 pi / w_peak with w_peak the maximum of |H(w)|
   (`natural_period`), on a spline of the BEM coefficients.

The static heave stiffness of the cylinder (`static_cylinder_stiffness`), the w -> 0 limit
of 1 / H, is the condensation of K on the inextensible chain with the air:

    | K + v v^T / c   G^T | |xi |   |e_c|
    | G               0   | |tau| = | 0 |,    k_c = 1 / zeta_c,

c = c1 + c2 with the PTO open (quasi-static: V1 and V2 one chamber), c1 with it closed;
`bagwec.statics.fixed_float.cylinder_line_force` gives the same from the nonlinear statics.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from bagwec.config.device import Case, Device, FieldValueError
from bagwec.frequency.linear import (
    HydroCoefficients,
    LinearModel,
    clamp_float,
    hydro_coefficients,
    linear_model,
    solve,
)
from bagwec.frequency.response import case_with_air_system
from bagwec.statics.chain import length_ratio
from bagwec.statics.fixed_float import (
    DEFAULT_TOP_DEPTH,
    FixedFloatState,
    fixed_float_trajectory,
)

__all__ = ["DEFAULT_TANKS", "DEFAULT_TUBES", "COARSE_BEM", "DEFAULT_OMEGAS", "VARIABLE_ATTRS",
           "DEFAULT_VOLUME_MIN", "fixed_float_case", "fixed_float_model", "fixed_float_database",
           "auto_band", "AUTO_BAND_OMEGAS", "static_cylinder_stiffness", "cylinder_response",
           "natural_period", "rises_then_falls", "natural_period_curve",
           "PAPER_DEFLATED_PERIOD_MEASURED"]

#: The air system of the paper's figure-8 test.
DEFAULT_TANKS = "1+3"
DEFAULT_TUBES = 9
#: The coarse BEM mesh of the sweep (the coarse-vs-fine difference is in the README).
COARSE_BEM = {"n_sectors": 24, "panel_size": 0.08, "panels_per_element": 1}
#: BEM frequencies of the sweep [rad/s]: 1.2..8 step 0.4, 9..24 step 1.5 (periods
#: 0.26-5.2 s). The natural period falls to about 0.35 s at the default "near empty" 2.5 L
#: (the tendons straighten and the chain stiffens), hence the upper end.
DEFAULT_OMEGAS = np.round(np.concatenate([np.arange(1.2, 8.0 + 1e-9, 0.4),
                                          np.arange(9.0, 24.0 + 1e-9, 1.5)]), 10)
#: "Near empty" end of the default sweep [m3] (times `length_ratio` ** 3).
DEFAULT_VOLUME_MIN = 2.5e-3
#: The measured heave natural period of the deflated free device (paper section 3) [s].
PAPER_DEFLATED_PERIOD_MEASURED = 1.19
_CASE_NAME = "fixed_float"
#: Frequencies of an ``omegas="auto"`` band (`auto_band`).
AUTO_BAND_OMEGAS = 10

#: long_name and units of every variable of `natural_period_curve`'s Dataset.
VARIABLE_ATTRS = {
    "point": ("deflation step, 0 = fullest bag", "1"),
    "bag_volume": ("bag volume", "L"),
    "pressure": ("bag gauge pressure in metres of water", "m"),
    "natural_period": ("cylinder heave natural period: peak of |zeta_c / F|", "s"),
    "peak_response": ("|zeta_c / F| at the peak, F a vertical force on the cylinder", "m/N"),
    "static_stiffness": ("static heave stiffness of the cylinder, PTO open (V1 + V2)", "N/m"),
    "cylinder_added_mass": ("cylinder heave added mass A_cc at the peak", "kg"),
    "z_bottom": ("elevation of the bottom of the bag (cylinder top)", "m"),
    "support_force": ("downward force of the support on the fixed float", "N"),
    "bem_omega_min": ("lowest BEM frequency of the point", "rad/s"),
    "bem_omega_max": ("highest BEM frequency of the point", "rad/s"),
    "bem_n_omegas": ("number of BEM frequencies of the point", "1"),
    "deflated_natural_period": ("heave natural period of the deflated FREE device (model, "
                                "same BEM mesh)", "s"),
}


def fixed_float_case(device: Device, bag_volume: float, tanks: str = DEFAULT_TANKS,
                     tubes: int = DEFAULT_TUBES) -> Case:
    """The air system of one fixed-float point as a `Case` (name ``fixed_float``)."""
    base = Case(name=_CASE_NAME, bag_volume=float(bag_volume), tanks_v1=1, tanks_v2=1,
                pto_tubes=1)
    return case_with_air_system(base, tanks, tubes)


def fixed_float_model(state: FixedFloatState, tanks: str = DEFAULT_TANKS,
                      tubes: int = DEFAULT_TUBES) -> LinearModel:
    """Y x = F about a fixed-float equilibrium, float heave clamped (`clamp_float`)."""
    eq = state.equilibrium
    case = fixed_float_case(eq.device, eq.bag_volume, tanks, tubes)
    return clamp_float(linear_model(dataclasses.replace(eq, case=case), case))


def fixed_float_database(state: FixedFloatState, *, omegas=None, cache_dir=None,
                         bem: dict | None = None):
    """BEM database of a fixed-float equilibrium (cached by content hash; computed if new).

    ``bem``: mesh resolution (``n_sectors``, ``panel_size``, ``panels_per_element``),
    default `COARSE_BEM`; ``omegas`` default `DEFAULT_OMEGAS` [rad/s].
    """
    from bagwec.hydro.bem import load_or_compute

    eq = state.equilibrium
    case = fixed_float_case(eq.device, eq.bag_volume)
    options = dict(COARSE_BEM if bem is None else bem)
    return load_or_compute(dataclasses.replace(eq, case=case), cache_dir=cache_dir,
                           progress=False,
                           omegas=DEFAULT_OMEGAS if omegas is None else omegas, **options)


def auto_band(model: LinearModel, n_omegas: int = AUTO_BAND_OMEGAS) -> np.ndarray:
    """A narrow BEM band around a point's natural period, from its static stiffness [rad/s].

    With a = 8/3 rho R_c^3 (a thin disc of the cylinder's radius) and m the cylinder's
    mass, the band spans the periods 0.8 x 2 pi sqrt((m + a) / k_closed) to
    1.6 x 2 pi sqrt((m + 2 a) / k_open) (the PTO between closed and open, the bag's added
    mass lengthening the period), ``n_omegas`` frequencies equally spaced in omega. A peak
    at its edge makes `natural_period_curve` fall back to `DEFAULT_OMEGAS`.

    Raises
    ------
    RuntimeError
        If a static stiffness is not positive (a statically unstable point).
    """
    device = model.equilibrium.device
    disc = 8.0 / 3.0 * device.water.rho * device.cylinder.radius**3
    m = device.cylinder.mass
    k_closed, k_open = (static_cylinder_stiffness(model, pto_open=p) for p in (False, True))
    if not min(k_closed, k_open) > 0:
        raise RuntimeError(f"fixed float, bag volume {model.equilibrium.bag_volume * 1e3:.3f} "
                           f"L: the cylinder's static stiffness is not positive (PTO closed "
                           f"{k_closed:.4g}, open {k_open:.4g} N/m): no natural period")
    t_short = 0.8 * 2 * math.pi * math.sqrt((m + disc) / k_closed)
    t_long = 1.6 * 2 * math.pi * math.sqrt((m + 2 * disc) / k_open)
    lo = max(2 * math.pi / t_long, 0.3)
    return np.round(np.linspace(lo, 2 * math.pi / t_short, int(n_omegas)), 10)


def static_cylinder_stiffness(model: LinearModel, *, pto_open: bool = True) -> float:
    """Static heave stiffness of the cylinder of a clamped model, k_c [N/m] (module docstring).

    Raises
    ------
    ValueError
        If the model's float is not clamped.
    """
    if not model.float_fixed:
        raise ValueError("model.float_fixed = False: clamp the float first (clamp_float)")
    k = model.stiffness.copy()
    if model.has_air:
        comp = model.compliance_v1 + (model.compliance_v2 if pto_open else 0.0)
        k += np.outer(model.volume_gradient, model.volume_gradient) / comp
    g = model.constraints
    n_xi, n_c = k.shape[0], g.shape[0]
    system = np.block([[k, g.T], [g, np.zeros((n_c, n_c))]])
    rhs = np.zeros(n_xi + n_c)
    rhs[model.mode_names.index("cylinder_heave")] = 1.0
    sol = np.linalg.solve(system, rhs)
    return float(1.0 / sol[model.mode_names.index("cylinder_heave")])


def cylinder_response(model: LinearModel, coeffs: HydroCoefficients, omegas,
                      conductance=None) -> np.ndarray:
    """H(w) = zeta_c / F, the cylinder heave per unit vertical force on it [m/N] (complex)."""
    if not model.float_fixed:
        raise ValueError("model.float_fixed = False: clamp the float first (clamp_float)")
    force = np.zeros(len(model.mode_names))
    ic = model.mode_names.index("cylinder_heave")
    force[ic] = 1.0
    sol = solve(model, coeffs, omegas, conductance=conductance, force=force)
    return sol["xi"][:, ic]


def natural_period(model: LinearModel, coeffs: HydroCoefficients, *, conductance=None,
                   n_grid: int = 400) -> tuple[float, float]:
    """Period of the peak of |zeta_c / F| and the peak value: (T_n [s], |H| [m/N]).

    |H| on ``n_grid`` frequencies over the database's band (coefficients by spline), then
    the maximum refined by a bounded scalar search (to 1e-10 rad/s). An undamped system
    (B = 0, PTO closed) has a pole there: the search converges onto it.

    Raises
    ------
    RuntimeError
        If the peak lies at an end of the database frequencies (the natural period is
        outside the band: compute the database over wider frequencies).
    """
    from scipy.optimize import minimize_scalar

    w = np.linspace(coeffs.omega[0], coeffs.omega[-1], int(n_grid))
    mag = np.abs(cylinder_response(model, coeffs, w, conductance))
    i = int(np.argmax(mag))
    if i == 0 or i == w.size - 1:
        raise RuntimeError(f"the peak of |zeta_c / F| is at the end of the database band "
                           f"{coeffs.omega[0]:.3g}..{coeffs.omega[-1]:.3g} rad/s (period "
                           f"{2 * math.pi / w[i]:.3g} s): widen the BEM frequencies")

    def inverse(x):
        return 1.0 / abs(cylinder_response(model, coeffs, [x], conductance)[0])

    best = minimize_scalar(inverse, bounds=(w[i - 1], w[i + 1]), method="bounded",
                           options={"xatol": 1e-10})
    w_peak = float(best.x) if best.fun <= 1.0 / mag[i] else float(w[i])
    return 2 * math.pi / w_peak, float(1.0 / inverse(w_peak))


def _point(state, model, band, cache_dir, options):
    """(coefficients, T_n, peak) of one point on a BEM band."""
    ds = fixed_float_database(state, omegas=band, cache_dir=cache_dir, bem=options)
    coeffs = hydro_coefficients(ds, model.mode_names, equilibrium=state.equilibrium)
    return (coeffs, *natural_period(model, coeffs))


def rises_then_falls(periods) -> bool:
    """True if the periods (in deflation order) rise to an interior maximum and then fall:
    non-decreasing up to the maximum and non-increasing after it (no other turn)."""
    t = np.asarray(periods, dtype=float)
    i = int(np.argmax(t))
    if i == 0 or i == t.size - 1:
        return False
    return bool(np.all(np.diff(t[:i + 1]) >= 0) and np.all(np.diff(t[i:]) <= 0))


def natural_period_curve(device: Device, top_depth: float = DEFAULT_TOP_DEPTH,
                         tanks: str = DEFAULT_TANKS, tubes: int = DEFAULT_TUBES, *,
                         n_points: int = 16, volume_min: float | None = None,
                         volume_max: float | None = None, omegas="auto",
                         bem: dict | None = None, cache_dir=None, progress: bool = False,
                         deflated_reference: bool = True):
    """The cylinder's heave natural period over a deflation with the float fixed (figure 8).

    Parameters
    ----------
    device : Device
        Any device (e.g. one member of a calibration family).
    top_depth : float
        Depth of the bag top below the mean water line [m] (checked by
        `bagwec.statics.fixed_float.fixed_draught`).
    tanks, tubes
        V1 + V2 tanks (``"n1+n2"``) and open PTO tubes.
    n_points, volume_min, volume_max
        The deflation (`bagwec.statics.fixed_float.fixed_float_trajectory`) [-, m3, m3];
        volume_min defaults to `DEFAULT_VOLUME_MIN` (2.5 L times the length ratio cubed).
    omegas, bem, cache_dir
        BEM frequencies [rad/s]: ``"auto"`` (default) a narrow band per point
        (`auto_band`: 10 frequencies instead of 29; on case M's device the same periods
        to 4 decimals and the peaks within 0.73 % of the fixed band's, README), None the fixed
        `DEFAULT_OMEGAS`, or an array; mesh resolution and cache of `fixed_float_database`.
    progress : bool
        A progress bar over the points.
    deflated_reference : bool
        Also compute the deflated free device's heave natural period on the same mesh
        (`bagwec.hydro.bem.deflated_natural_period`; a one-mode BEM, seconds).

    Returns
    -------
    xarray.Dataset
        Over dim ``point`` (fullest bag first): ``bag_volume`` [L], ``pressure`` [m of
        water], ``natural_period`` [s], ``peak_response`` [m/N], ``static_stiffness``
        [N/m], ``cylinder_added_mass`` [kg], ``z_bottom`` [m], ``support_force`` [N];
        ``deflated_natural_period`` [s] (if asked); attributes top_depth_m, tanks, tubes,
        the BEM resolution and band, ``rises_then_falls`` (1/0), ``max_period_s`` and
        ``max_period_pressure_m``. Every variable has ``units``.
    """
    import xarray as xr
    from tqdm import tqdm

    case = fixed_float_case(device, 1e-3, tanks, tubes)  # checks tanks / tubes
    if volume_min is None:
        volume_min = DEFAULT_VOLUME_MIN * length_ratio(device) ** 3
    traj = fixed_float_trajectory(device, top_depth, n_points=n_points,
                                  volume_min=volume_min, volume_max=volume_max)
    options = dict(COARSE_BEM if bem is None else bem)
    auto = isinstance(omegas, str)
    if auto and omegas != "auto":
        raise FieldValueError("fixed_float", "omegas", omegas,
                              "None, 'auto' or an array of frequencies [rad/s]")
    omegas = DEFAULT_OMEGAS if omegas is None or auto else np.asarray(omegas, dtype=float)
    rows, bands = [], []
    for state in tqdm(traj.states, desc="fixed float", unit="point", disable=not progress):
        model = fixed_float_model(state, tanks, tubes)
        band = auto_band(model) if auto else omegas
        try:
            coeffs, period, peak = _point(state, model, band, cache_dir, options)
        except RuntimeError:  # the peak at the edge of an auto band: the whole default band
            if not auto:
                raise
            band = DEFAULT_OMEGAS
            coeffs, period, peak = _point(state, model, band, cache_dir, options)
        bands.append((band[0], band[-1], band.size))
        ic = model.mode_names.index("cylinder_heave")
        a_peak, _, _ = coeffs.at([2 * math.pi / period])
        rows.append((period, peak, static_cylinder_stiffness(model), float(a_peak[0, ic, ic])))
    rows = np.array(rows)
    rho_g = device.water.rho_g
    pressure_m = traj.pressure / rho_g
    pt = ("point",)
    data = {
        "bag_volume": (pt, traj.bag_volume * 1e3),
        "pressure": (pt, pressure_m),
        "natural_period": (pt, rows[:, 0]),
        "peak_response": (pt, rows[:, 1]),
        "static_stiffness": (pt, rows[:, 2]),
        "cylinder_added_mass": (pt, rows[:, 3]),
        "z_bottom": (pt, traj.z_bottom),
        "support_force": (pt, traj.support_force),
    }
    if deflated_reference:
        from bagwec.hydro.bem import deflated_natural_period

        data["deflated_natural_period"] = ((), deflated_natural_period(device, **options)[0])
    bands = np.array(bands)
    data["bem_omega_min"] = (pt, bands[:, 0])
    data["bem_omega_max"] = (pt, bands[:, 1])
    data["bem_n_omegas"] = (pt, bands[:, 2].astype(int))
    out = xr.Dataset(data, coords={"point": np.arange(len(traj.states))})
    for name, (long_name, units) in VARIABLE_ATTRS.items():
        if name in out.variables:
            out[name].attrs.update(long_name=long_name, units=units)
    i_max = int(np.argmax(rows[:, 0]))
    out.attrs.update(
        top_depth_m=float(top_depth), tanks=f"{case.tanks_v1}+{case.tanks_v2}",
        tubes=int(case.pto_tubes), band="auto" if auto else "fixed",
        omega_min_rad_s=float(bands[:, 0].min()), omega_max_rad_s=float(bands[:, 1].max()),
        n_omegas=int(bands[:, 2].max()),
        **{f"bem_{k}": v for k, v in options.items()},
        rises_then_falls=int(rises_then_falls(rows[:, 0])),
        max_period_s=float(rows[i_max, 0]), max_period_pressure_m=float(pressure_m[i_max]),
        max_period_bag_volume_L=float(traj.bag_volume[i_max] * 1e3),
        paper_deflated_period_measured_s=PAPER_DEFLATED_PERIOD_MEASURED,
    )
    return out
