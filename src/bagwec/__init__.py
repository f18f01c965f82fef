"""bagwec: a submerged air-bag wave energy converter, from statics to a validated FMU.

Physics reference: Kurniawan, Chaplin, Hann, Greaves, Farley, "Wave energy absorption by a
submerged air bag connected to a rigid float". Module dependencies are one-way (see
``docs/architecture.md``)::

    device -> scenario -> statics -> trajectory/paper_method -> calibration
           -> mesh -> modes -> hydro
           -> frequency -> radiation -> waves -> commands/* (cli)
"""

from .device import (
    PTO,
    AirSystem,
    Bag,
    Case,
    Cylinder,
    Device,
    FieldValueError,
    FloatBody,
    Water,
)
from .scenario import Scenario, ScenarioError, dump_device_toml, load_device, load_scenario
from .statics import (
    Equilibrium,
    StaticsError,
    deflated_equilibrium,
    solve_case,
    solve_volume,
    stability_limit,
)
from .trajectory import Trajectory, equilibria_at_pressure, turning_points

__version__ = "0.1.0"

__all__ = [
    "__version__",
    # device
    "Water",
    "FloatBody",
    "Bag",
    "Cylinder",
    "AirSystem",
    "PTO",
    "Device",
    "Case",
    "FieldValueError",
    # scenario
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "load_device",
    "dump_device_toml",
    # statics
    "Equilibrium",
    "StaticsError",
    "solve_case",
    "solve_volume",
    "deflated_equilibrium",
    "stability_limit",
    "Trajectory",
    "turning_points",
    "equilibria_at_pressure",
]
