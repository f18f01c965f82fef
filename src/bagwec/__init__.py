"""bagwec: a submerged air-bag wave energy converter, from statics to a validated FMU.

Physics reference: Kurniawan, Chaplin, Hann, Greaves, Farley, "Wave energy absorption by a
submerged air bag connected to a rigid float". One subpackage per stage of the pipeline
(see ``docs/architecture.md``)::

    config -> statics -> hydro -> frequency -> timedomain -> fmu -> validation
           -> plotting -> workflow -> cli
"""

from bagwec.config.device import (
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
from bagwec.config.scenario import (
    Scenario,
    ScenarioError,
    dump_device_toml,
    load_device,
    load_scenario,
)
from bagwec.statics.chain import (
    Equilibrium,
    StaticsError,
    deflated_equilibrium,
    solve_case,
    solve_volume,
    stability_limit,
)
from bagwec.statics.trajectory import Trajectory, equilibria_at_pressure, turning_points

__version__ = "0.1.0"

# The higher layers are imported on first use (PEP 562), so `import bagwec` stays light.
_LAZY = {
    # hydrodynamics
    "compute_database": "hydro.bem", "load_database": "hydro.bem",
    "load_or_compute": "hydro.bem", "to_paper_convention": "hydro.bem",
    "meshes_from_equilibrium": "hydro.mesh",
    # frequency domain
    "linear_model": "frequency.linear", "solve": "frequency.linear",
    "scenario_response": "frequency.response",
    # radiation and waves
    "fit_radiation": "timedomain.radiation", "fit_database": "timedomain.radiation",
    "RegularWave": "timedomain.waves", "jonswap_wave": "timedomain.waves",
    "irregular_wave": "timedomain.waves",
    # nonlinear model and runs
    "build_model": "timedomain.model", "run_scenario": "workflow.simulate",
    # FMU, main job
    "export_fmu": "fmu.export", "export_scenario": "fmu.export", "run": "workflow.run",
    "run_batch": "workflow.batch",
}


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'bagwec' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{module}", __name__), name)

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
    # higher layers (lazy)
    *sorted(_LAZY),
]
