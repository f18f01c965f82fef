"""Frequency responses of the linear model as xarray Datasets: RAOs, pressures, power, bounds.

`response_dataset` solves the linear system of `bagwec.frequency.linear` (`solve`) over a
set of frequencies and adds the capture width, the lambda/2pi and Budal bounds and the
rigid-body reference of `bagwec.frequency.bounds`; `scenario_response` does it from a
scenario and a database in one call (what the ``bagwec rao`` command prints). All
variables carry ``long_name`` and ``units`` from `VARIABLE_ATTRS`; complex amplitudes are
per unit incident wave amplitude A, in the paper's x(t) = Re(X e^{+i w t}), phase relative
to the incident wave elevation at the device axis.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from bagwec.frequency import bounds
from bagwec.frequency.linear import (
    HydroCoefficients,
    LinearModel,
    hydro_coefficients,
    linear_model,
    optimal_pto_conductance,
    solve,
)
from bagwec.hydro.dispersion import group_velocity, wave_number

__all__ = ["VARIABLE_ATTRS", "response_dataset", "rigid_reference", "scenario_response",
           "case_with_air_system", "static_stability"]

#: long_name and units of every variable of a response Dataset.
VARIABLE_ATTRS = {
    "omega": ("angular frequency", "rad/s"),
    "period": ("wave period", "s"),
    "node": ("bag node number, 1 = top (float), N+1 = bottom (cylinder)", "1"),
    "element": ("tendon element number, 1 = top", "1"),
    "radiating_dof": ("BEM basis mode", "1"),
    "basis_amplitude": ("complex amplitude of the BEM basis modes per unit wave amplitude",
                        "m/m"),
    "node_dr": ("complex radial displacement of the bag nodes per unit wave amplitude", "m/m"),
    "node_dz": ("complex vertical displacement of the bag nodes per unit wave amplitude",
                "m/m"),
    "top_rao": ("|displacement| of the top of the bag (float heave) / A", "m/m"),
    "bottom_rao": ("|displacement| of the bottom of the bag (cylinder heave) / A", "m/m"),
    "top_phase": ("phase of the top displacement relative to the incident wave", "rad"),
    "bottom_phase": ("phase of the bottom displacement relative to the incident wave", "rad"),
    "tension": ("complex dynamic element tension, sum over tendons, per unit amplitude",
                "N/m"),
    "p1": ("complex gauge pressure amplitude in V1 per unit wave amplitude", "Pa/m"),
    "p2": ("complex gauge pressure amplitude in V2 per unit wave amplitude", "Pa/m"),
    "p1_rao": ("|p1| in metres of water per unit wave amplitude", "m/m"),
    "p2_rao": ("|p2| in metres of water per unit wave amplitude", "m/m"),
    "pressure_phase_difference": ("phase of p1 minus phase of p2, arg(p1 / p2)", "rad"),
    "mass_flow": ("complex PTO air mass flow V1 -> V2, C (p1 - p2), per unit amplitude",
                  "kg/s/m"),
    "pto_conductance": ("PTO volume conductance g = 1/R = C / rho_air", "m3/(Pa s)"),
    "power": ("mean absorbed power C / (2 rho_air) |p1 - p2|^2 per A^2", "W/m2"),
    "excitation_power": ("mean power of the wave excitation forces per A^2", "W/m2"),
    "radiated_power": ("mean radiated power 1/2 v^H B v per A^2", "W/m2"),
    "capture_width": ("capture width P / J", "m"),
    "wavenumber": ("wavenumber (finite depth)", "rad/m"),
    "group_velocity": ("group velocity (finite depth)", "m/s"),
    "incident_power_flux": ("J / A^2 = 1/2 rho g v_g", "W/m/m2"),
    "bound_lambda_2pi": ("capture-width bound lambda / (2 pi)", "m"),
    "bound_budal": ("Budal capture-width bound, stroke 2 A S_w: 2 pi S_w / (T v_g)", "m"),
    "rigid_capture_width_resonance": ("rigid body, same mean geometry, heave against a fixed "
                                      "reference, PTO damping = B(resonance)", "m"),
    "rigid_capture_width_optimal": ("rigid body heave against a fixed reference, PTO damping "
                                    "optimal at every period", "m"),
    "waterplane_radius": ("radius of the float waterplane", "m"),
    "waterplane_diameter": ("diameter of the float waterplane", "m"),
    "rigid_resonance_period": ("undamped heave resonance period of the rigid body", "s"),
    "rigid_pto_damping": ("rigid-body PTO damping, its radiation damping at resonance",
                          "kg/s"),
    "static_stiffness_min": ("smallest eigenvalue of the quasi-static stiffness on the "
                             "constraint manifold, PTO open (V1 + V2 as one chamber)", "N/m"),
}


def _set_attrs(ds):
    for name, (long_name, units) in VARIABLE_ATTRS.items():
        if name in ds.variables:
            ds[name].attrs.update(long_name=long_name, units=units)
    return ds


def static_stability(model: LinearModel) -> dict:
    """Smallest eigenvalues of the quasi-static stiffness of the mean equilibrium [N/m].

    On the null space Z of the constraints (inextensible chain), the structure's stiffness
    Z^T K Z is that at constant bag pressure; the air adds v v^T / c with c the compliance
    of the air that the bag compresses: c1 with the PTO closed, c1 + c2 in the quasi-static
    limit (w -> 0, PTO open). On the middle section of the S trajectory the constant-pressure
    stiffness has a negative eigenvalue (three equilibria at one pressure) and only the
    air's compressibility makes the mean state stable; a negative ``open`` value means the
    mean equilibrium is statically unstable and its frequency response meaningless.

    Returns
    -------
    dict
        ``constant_pressure``, ``pto_closed``, ``pto_open`` [N/m] (per metre of unit-norm
        generalized displacement).
    """
    from scipy.linalg import eigh, null_space

    z = null_space(model.constraints)
    k = z.T @ model.stiffness @ z
    out = {"constant_pressure": float(eigh(k, eigvals_only=True)[0])}
    if model.has_air:
        v = z.T @ model.volume_gradient
        for key, comp in (("pto_closed", model.compliance_v1),
                          ("pto_open", model.compliance_v1 + model.compliance_v2)):
            out[key] = float(eigh(k + np.outer(v, v) / comp, eigvals_only=True)[0])
    else:
        out["pto_closed"] = out["pto_open"] = out["constant_pressure"]
    return out


def rigid_reference(model: LinearModel, coeffs: HydroCoefficients, omegas) -> dict:
    """Capture width of a rigid body of the device's mean geometry heaving against a fixed
    reference (paper figures 11-13, grey lines).

    Rigid heave = float_heave + cylinder_heave + sum(bag_z) of the same database
    (c = `bagwec.hydro.modes.rigid_heave_combination`): A_r = c^T A c, B_r = c^T B c,
    X_r = c^T X; mass M_float + M_cyl (= rho times the displaced volume, eq 2), stiffness
    C = rho g pi R_w^2. PTO damping B_r(w_0) at the undamped resonance
    C = w_0^2 (M + A_r(w_0)), and the optimum at every period (`bounds.rigid_heave_capture`).

    Returns
    -------
    dict
        ``resonance_period`` [s], ``pto_damping`` [kg/s], ``capture_width_resonance``,
        ``capture_width_optimal`` [m] over omegas, and ``added_mass``, ``damping``,
        ``excitation`` of the rigid heave at omegas.
    """
    from bagwec.hydro.bem import rigid_heave_resonance
    from bagwec.hydro.modes import rigid_heave_combination

    c = rigid_heave_combination(model.mode_names)
    water = model.equilibrium.device.water
    stiffness = water.rho_g * model.waterplane_area
    mass = model.total_mass
    a_db = np.einsum("i,wij,j->w", c, coeffs.added_mass, c)
    omega0 = rigid_heave_resonance(coeffs.omega, a_db, mass, stiffness)
    _, b0, _ = coeffs.at([omega0])
    b_pto = float(c @ b0[0] @ c)
    w = np.atleast_1d(np.asarray(omegas, dtype=float))
    a, b, x = coeffs.at(w)
    a_r = np.einsum("i,wij,j->w", c, a, c)
    b_r = np.einsum("i,wij,j->w", c, b, c)
    x_r = x @ c
    flux = bounds.incident_power_flux(w, water.depth, water.rho, water.g)
    fixed = bounds.rigid_heave_capture(w, a_r, b_r, x_r, mass, stiffness, b_pto)
    best = bounds.rigid_heave_capture(w, a_r, b_r, x_r, mass, stiffness, None)
    return {"resonance_period": 2 * math.pi / omega0, "pto_damping": b_pto,
            "capture_width_resonance": fixed["power"] / flux,
            "capture_width_optimal": best["power"] / flux,
            "added_mass": a_r, "damping": b_r, "excitation": x_r, "mass": mass,
            "stiffness": stiffness}


def response_dataset(model: LinearModel, coeffs: HydroCoefficients, omegas=None, *,
                     optimal_pto: bool = False):
    """The linear model's response as an xarray Dataset over omega: RAOs, power, bounds.

    `bagwec.frequency.linear.solve` (the linear system Y x = F) at ``omegas``, with the
    basis amplitudes mapped to node motions, the capture width, the lambda/2pi and Budal
    bounds and the rigid-body reference (`rigid_reference`) added, every variable with
    its ``long_name`` and ``units``.

    Parameters
    ----------
    model : LinearModel
    coeffs : HydroCoefficients
    omegas : array_like, optional
        [rad/s]; default the database frequencies.
    optimal_pto : bool
        Use the PTO conductance that maximises the power at every frequency
        (`bagwec.frequency.linear.optimal_pto_conductance`) instead of the case's.

    Returns
    -------
    xarray.Dataset
        dims omega, node, element, radiating_dof; coordinate period(omega). Variables:
        see `VARIABLE_ATTRS`. Capture width = power / J, J = 1/2 rho g A^2 v_g in finite
        depth.
    """
    import xarray as xr

    w = coeffs.omega if omegas is None else np.atleast_1d(np.asarray(omegas, dtype=float))
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"omegas shape {w.shape}: must be a non-empty 1-D array [rad/s]")
    eq = model.equilibrium
    water = eq.device.water
    n = model.n_elements
    g = optimal_pto_conductance(model, coeffs, w) if optimal_pto else None
    sol = solve(model, coeffs, w, conductance=g)
    xi = sol["xi"]
    node_dr = np.zeros((w.size, n + 1), dtype=complex)
    node_dz = np.zeros((w.size, n + 1), dtype=complex)
    node_dz[:, 0], node_dz[:, n] = xi[:, 0], xi[:, 1]
    node_dr[:, 1:n] = xi[:, 2:n + 1]
    node_dz[:, 1:n] = xi[:, n + 1:2 * n]
    flux = bounds.incident_power_flux(w, water.depth, water.rho, water.g)
    k = wave_number(w, water.depth, water.g)
    cw = sol["power"] / flux
    rigid = rigid_reference(model, coeffs, w)
    p1, p2 = sol["p1"], sol["p2"]
    with np.errstate(invalid="ignore", divide="ignore"):
        dphase = np.where(np.abs(p2) > 0, np.angle(p1 / np.where(p2 == 0, 1, p2)), 0.0)
    om = ("omega",)
    ds = xr.Dataset(
        {
            "basis_amplitude": (("omega", "radiating_dof"), xi),
            "node_dr": (("omega", "node"), node_dr),
            "node_dz": (("omega", "node"), node_dz),
            "top_rao": (om, np.abs(xi[:, 0])),
            "bottom_rao": (om, np.abs(xi[:, 1])),
            "top_phase": (om, np.angle(xi[:, 0])),
            "bottom_phase": (om, np.angle(xi[:, 1])),
            "tension": (("omega", "element"), sol["tension"]),
            "p1": (om, p1),
            "p2": (om, p2),
            "p1_rao": (om, np.abs(p1) / water.rho_g),
            "p2_rao": (om, np.abs(p2) / water.rho_g),
            "pressure_phase_difference": (om, dphase),
            "mass_flow": (om, sol["mass_flow"]),
            "pto_conductance": (om, sol["conductance"]),
            "power": (om, sol["power"]),
            "excitation_power": (om, sol["excitation_power"]),
            "radiated_power": (om, sol["radiated_power"]),
            "capture_width": (om, cw),
            "wavenumber": (om, k),
            "group_velocity": (om, group_velocity(w, water.depth, water.g)),
            "incident_power_flux": (om, flux),
            "bound_lambda_2pi": (om, 1.0 / k),
            "bound_budal": (om, bounds.budal_bound(w, water.depth, model.waterplane_area,
                                                    water.g)),
            "rigid_capture_width_resonance": (om, rigid["capture_width_resonance"]),
            "rigid_capture_width_optimal": (om, rigid["capture_width_optimal"]),
            "waterplane_radius": ((), model.waterplane_radius),
            "waterplane_diameter": ((), 2.0 * model.waterplane_radius),
            "rigid_resonance_period": ((), rigid["resonance_period"]),
            "rigid_pto_damping": ((), rigid["pto_damping"]),
            "static_stiffness_min": ((), static_stability(model)["pto_open"]),
        },
        coords={"omega": w, "period": ("omega", 2 * math.pi / w),
                "node": np.arange(1, n + 2), "element": np.arange(1, n + 1),
                "radiating_dof": list(model.mode_names)},
    )
    case = model.case
    ds.attrs.update(
        case=case.name, tanks=f"{case.tanks_v1}+{case.tanks_v2}", pto_tubes=case.pto_tubes,
        optimal_pto=int(bool(optimal_pto)), bag_volume_m3=eq.bag_volume,
        mean_pressure_Pa=float(eq.pressure) if eq.pressure is not None else 0.0,
        time_convention="exp(+i omega t) (paper)",
        amplitude_normalisation="per unit incident wave amplitude A [m]",
    )
    return _set_attrs(ds)


def case_with_air_system(case, tanks: str | None = None, tubes: int | None = None):
    """The case with its V1+V2 tanks (``"n1+n2"``) and/or open PTO tubes overridden."""
    changes = {}
    if tanks is not None:
        parts = str(tanks).split("+")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"tanks = {tanks!r}: must be 'n1+n2' with integers n1, n2 >= 0")
        changes.update(tanks_v1=int(parts[0]), tanks_v2=int(parts[1]))
    if tubes is not None:
        changes.update(pto_tubes=int(tubes))
    return dataclasses.replace(case, **changes) if changes else case


def scenario_response(scenario, database, omegas=None, *, tanks: str | None = None,
                      tubes: int | None = None, optimal_pto: bool = False):
    """`response_dataset` of a scenario from its BEM database, in one call.

    Parameters
    ----------
    scenario : bagwec.config.scenario.Scenario
    database : xarray.Dataset
        Paper-convention database of the scenario's mean equilibrium
        (`bagwec.hydro.bem.load_database` / `load_or_compute`); its bag nodes are checked
        against the statics.
    omegas : array_like, optional
        [rad/s]; default the database frequencies.
    tanks, tubes : optional
        Override the air system (V1+V2 tanks) and the number of open PTO tubes; the mean
        equilibrium (fixed by the mean bag volume) is unchanged.
    optimal_pto : bool
        PTO conductance optimised at every frequency.
    """
    from bagwec.statics.trajectory import solve_case

    eq = solve_case(scenario.device, scenario.case, where=str(scenario.path))
    case = case_with_air_system(scenario.case, tanks, tubes)
    model = linear_model(eq, case)
    coeffs = hydro_coefficients(database, model.mode_names, equilibrium=eq)
    return response_dataset(model, coeffs, omegas, optimal_pto=optimal_pto)
