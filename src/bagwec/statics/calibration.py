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
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from bagwec.config.device import Case, Device
from bagwec.statics.chain import solve_volume

__all__ = ["TABLE_CASES", "CalibrationResult", "table_residuals", "fit_tables",
           "with_parameters"]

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
}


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
