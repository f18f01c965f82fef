"""Calibration of the device dimensions the paper does not give.

The model-dimension figure of the paper is missing, so the cone half-angle, the pipe length
below the cone and the cylinder's size are fitted so that the static model passes through
the six (mean bag volume, mean pressure) pairs of Tables 1 and 2: the residual of case k is

    r_k = P_model(V_k) / (rho g) - P_table,k     [m of water],

the model pressure at the tabulated volume (volume fixes the case; pressure is ill-conditioned
near the vertical tangents). The table fit leaves a one-parameter family (a trial fit made
during the design reproduced all six pairs within 3e-4 m along it), which the deflated heave
natural period (1.17 s predicted in the paper, measured 1.19 s) pins down: `calibrate_family` fits
the tables at fixed cone half-angles, and the hydrodynamics (`bagwec.hydro.bem`) give the
natural period along that family; `scripts/calibrate.py` does both and writes
`scenarios/device.toml`.

The dimensions that stay assumed (cylinder radius, cone height, centre of gravity, pipe
radius, pipe/hose air volume) have plausible ranges in `ASSUMED_DIMENSIONS`; the
calibration family (`bagwec.workflow.family`, `scripts/calibration_family.py`) refits the
tables over them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from bagwec.config.device import Case, Device
from bagwec.statics.chain import solve_volume

__all__ = ["TABLE_CASES", "ASSUMED_DIMENSIONS", "AssumedDimension", "CalibrationResult",
           "table_residuals", "fit_tables", "with_parameters", "FITTED_PARAMETERS"]

#: (name, mean bag volume [m3], mean pressure [m of water]) of Tables 1 and 2.
TABLE_CASES = (
    ("U", 30.754e-3, 1.1881),
    ("M", 11.165e-3, 1.2301),
    ("L", 3.986e-3, 1.2502),
    ("M1", 26.522e-3, 1.1552),
    ("M2", 20.625e-3, 1.1802),
    ("M3", 16.250e-3, 1.2051),
)

#: Parameters that may be fitted, as (section, field) of `Device`.
PARAMETERS = {
    "cone_half_angle": ("float_body", "cone_half_angle"),
    "pipe_length": ("float_body", "pipe_length"),
    "cylinder_height": ("cylinder", "height"),
    "cylinder_radius": ("cylinder", "radius"),
    "pipe_radius": ("float_body", "pipe_radius"),
    "cone_height": ("float_body", "cone_height"),
    "cg_above_apex": ("float_body", "cg_above_apex"),
    "pipe_air_volume": ("air", "pipe_air_volume"),
}

#: The three parameters `scripts/calibrate.py` and the calibration family fit to the tables.
FITTED_PARAMETERS = ("cone_half_angle", "pipe_length", "cylinder_height")


@dataclass(frozen=True)
class AssumedDimension:
    """A device dimension the paper does not give: its plausible range and why [SI]."""

    name: str  # a key of PARAMETERS
    low: float
    high: float
    unit: str
    reason: str


#: Plausible ranges of the dimensions the paper does not give (its model-dimension figure
#: is missing). The defaults of scenarios/device.toml lie inside. The calibration family
#: (`bagwec.workflow.family`) samples them and refits `FITTED_PARAMETERS` per sample.
ASSUMED_DIMENSIONS = (
    AssumedDimension(
        "cylinder_radius", 0.08, 0.15, "m",
        "aluminium cylinder with lead shot, 21.6 kg, bolted under the bag's bottom disc; the "
        "table fit gives about 4.4 L, so 0.08 m is a 0.22 m tall can and 0.15 m a 0.06 m "
        "flat drum; it must exceed the tendons' end radius 0.02 m (default 0.10 m)"),
    AssumedDimension(
        "cone_height", 0.70, 0.90, "m",
        "the water line must cut the cone in every case: the deflated draught is about "
        "0.61 m, and a float of about 1 m waterplane diameter (D_w = 1.02 m in case M) with "
        "some freeboard; only the dry part changes (default 0.75 m)"),
    AssumedDimension(
        "cg_above_apex", 0.10, 0.40, "m",
        "float ballasted with lead shot (low centre of gravity); the paper's own stability "
        "example assumes d_G = 0.15 m; a hollow cone shell of 0.75 m has its centroid 0.5 m "
        "above the apex; enters only the static stability limit (default 0.25 m)"),
    AssumedDimension(
        "pipe_radius", 0.020, 0.032, "m",
        "central PVC pipe through the float whose bottom carries the bag top (brass skin "
        "fitting) where the tendons end at r = 0.02 m, so at least 0.02 m; common PVC pipes "
        "up to 63 mm outside diameter (default 0.02 m, the lower end)"),
    AssumedDimension(
        "pipe_air_volume", 0.001, 0.005, "m3",
        "bore of the about 1.1 m long pipe (0.5-2.5 L) plus the flexible hose to the tank "
        "assembly (about 0.5 L per metre at 25 mm bore, a few metres), part of V1 "
        "(default 2 L)"),
)


def with_parameters(device: Device, **values: float) -> Device:
    """A copy of `device` with some of the `PARAMETERS` replaced (SI units)."""
    sections: dict[str, dict] = {}
    for name, value in values.items():
        if name not in PARAMETERS:
            raise ValueError(f"calibration parameter {name!r}: must be one of "
                             f"{sorted(PARAMETERS)}")
        section, fld = PARAMETERS[name]
        sections.setdefault(section, {})[fld] = float(value)
    changes = {s: dataclasses.replace(getattr(device, s), **f) for s, f in sections.items()}
    return dataclasses.replace(device, **changes)


def table_residuals(device: Device, cases=TABLE_CASES) -> np.ndarray:
    """Model minus table pressure at each tabulated bag volume [m of water]."""
    out = []
    for _, volume, p_table in cases:
        eq = solve_volume(device, volume)
        out.append(eq.pressure_m - p_table)
    return np.array(out)


@dataclass(frozen=True)
class CalibrationResult:
    """Result of a table fit."""

    device: Device
    parameters: dict  # name -> value [SI]
    residuals_m: np.ndarray  # per table case [m of water]
    max_abs_residual_m: float
    cases: tuple = TABLE_CASES


def fit_tables(device: Device, free=("pipe_length", "cylinder_height"),
               fixed: dict | None = None, cases=TABLE_CASES) -> CalibrationResult:
    """Least-squares fit of the free parameters to the table pressures.

    Parameters
    ----------
    device : Device
        Starting device (its values of the free parameters are the initial guess).
    free : sequence of str
        Names from `PARAMETERS` to fit.
    fixed : dict, optional
        Parameters set before fitting (e.g. a cone half-angle of the family).
    """
    base = with_parameters(device, **(fixed or {}))
    x0 = np.array([getattr(getattr(base, PARAMETERS[p][0]), PARAMETERS[p][1]) for p in free])

    def residuals(x):
        try:
            return table_residuals(with_parameters(base, **dict(zip(free, x))), cases)
        except (ValueError, RuntimeError):
            return np.full(len(cases), 1.0)

    sol = optimize.least_squares(residuals, x0, x_scale=np.abs(x0) + 1e-3,
                                 diff_step=1e-6, xtol=1e-12, ftol=1e-12)
    best = with_parameters(base, **dict(zip(free, sol.x)))
    res = table_residuals(best, cases)
    params = dict(zip(free, map(float, sol.x)))
    params.update({k: float(v) for k, v in (fixed or {}).items()})
    return CalibrationResult(device=best, parameters=params, residuals_m=res,
                             max_abs_residual_m=float(np.max(np.abs(res))), cases=cases)


def cylinder_height_for_volume(volume: float, radius: float) -> float:
    """Height of a cylinder of given volume and radius [m]."""
    return volume / (math.pi * radius**2)


def case_check(device: Device, case: Case) -> float | None:
    """Model minus tabulated pressure of a case [m of water], None if not tabulated."""
    if case.pressure_table is None or case.bag_volume == 0:
        return None
    eq = solve_volume(device, case.bag_volume)
    return eq.pressure_m - case.pressure_table / device.water.rho_g
