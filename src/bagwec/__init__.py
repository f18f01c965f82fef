"""bagwec: a submerged air-bag wave energy converter, from statics to a validated FMU.

Physics reference: Kurniawan, Chaplin, Hann, Greaves, Farley, "Wave energy absorption by a
submerged air bag connected to a rigid float". Each subpackage is a pipeline stage and a
layer; a module imports only from its own layer or those to its left
(``docs/architecture.md``, checked by ``scripts/check_architecture.py``)::

    config -> statics -> hydro -> frequency -> timedomain -> fmu -> validation
           -> plotting -> workflow -> cli

Example (from the repository root; about 5 s once the compiled-model cache is warm)::

    import bagwec
    from bagwec.config.runspec import SeaState

    case = bagwec.assemble("scenarios/case_M.toml")  # a CaseAssembly: nothing computed yet
    rao = case.response                              # statics, database, Y x = F: a Dataset
    print(float(rao["capture_width"].max()), "m peak capture width")
    sea = SeaState(kind="regular", amplitude=0.005, period=1.4)
    result = bagwec.simulate_case(case, sea, duration=20.0)  # nonlinear model, CVODES
    print(result.dataset["z_top"].values.max(), "m largest heave of the bag's top")
    outcome = bagwec.run("scenarios/default.toml", "runs/quick", shorten=True,
                         overrides={"fmu": False})   # bagwec run --short --no-fmu
    print(outcome.passed, sorted(outcome.files))

Public names, by stage (``bagwec.__all__``, one line each; ``dir(bagwec)`` lists them all).
Those from hydrodynamics on are imported on first use, so ``import bagwec`` stays light:

Package
    __version__             the package version
Device and scenario (`bagwec.config`)
    Water                   water and atmosphere (density, g, depth, air)
    FloatBody               the rigid conical float with its central pipe
    Bag                     the tendons and membrane of the air bag
    Cylinder                the bottom cylinder (ballast) hanging from the bag
    AirSystem               air tanks and pipe air volume
    PTO                     the capillary-tube power take-off between V1 and V2
    Device                  the whole device (SI units)
    Case                    one test condition: bag volume, tanks, PTO tubes
    FieldValueError         a parameter outside its allowed range
    Scenario                a loaded case file: device + case (+ [sea], [run])
    ScenarioError           a scenario file that cannot be read as a device and case
    load_scenario           read a case file and the device file it names
    load_device             read a device file
    dump_device_toml        a device as device-file text that load_device reads back
Statics (`bagwec.statics`)
    Equilibrium             one static equilibrium: nodes, pressure, tensions
    StaticsError            the static equations have no solution for the request
    solve_case              the mean equilibrium of a case, fixed by its bag volume
    solve_volume            the equilibrium at a given bag volume
    deflated_equilibrium    the equilibrium with the bag fully deflated
    stability_limit         largest tendon force for static stability (paper eq 5)
    Trajectory              the static S trajectory traced in bag volume
    turning_points          the vertical tangents of the S trajectory
    equilibria_at_pressure  all (1 or 3) equilibria at one bag pressure
Hydrodynamics (`bagwec.hydro`)
    compute_database        Capytaine BEM database of an equilibrium (minutes)
    load_database           read a database file (paper's e^{+iwt} convention)
    load_or_compute         a database from the cache or the shipped references, else BEM
    to_paper_convention     convert a database from Capytaine's e^{-iwt}
    meshes_from_equilibrium the Capytaine meshes of float, bag and cylinder
Frequency domain (`bagwec.frequency`)
    linear_model            the linear model Y x = F about an equilibrium
    solve                   its response at given frequencies
    scenario_response       RAOs, pressures, power, capture width and bounds (Dataset)
    natural_period_curve    the cylinder's heave natural period, float fixed (figure 8)
Radiation, waves and the nonlinear model (`bagwec.timedomain`)
    fit_radiation           MIMO state-space fit of the radiation kernel (Cummins)
    fit_database            fit_radiation on a database
    RegularWave             a regular wave with an optional start-up ramp
    jonswap_wave            a seeded JONSWAP realisation
    irregular_wave          a seeded realisation of any spectrum
    ExcitationTable         excitation per unit amplitude, one interpolation rule
    build_model             the nonlinear CasADi model of a case
FMU (`bagwec.fmu`)
    export_fmu              a model as an FMI 2.0/3.0 FMU (ME + CS, C code, gcc)
    export_controller_fmu   the sampled PTO controller as an FMI 2.0 CS FMU (C)
    write_ssp               an SSP archive: the WEC FMU driven by the controller FMU
Workflow: the commands' library calls (`bagwec.workflow`)
    assemble                a scenario's CaseAssembly: each stage once, on first use
    CaseAssembly            the stages of a case (equilibrium ... nonlinear model)
    simulate_case           one nonlinear run in one sea state (``bagwec simulate``)
    export_case             the FMU of a case (``bagwec export-fmu``)
    export_ssp_case         the controlled-WEC SSP of a case (``bagwec export-ssp``)
    run                     the whole job and its run folder (``bagwec run``)
    run_batch               many runs in worker processes (``bagwec batch``)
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
    solve_volume,
    stability_limit,
)
from bagwec.statics.trajectory import (
    Trajectory,
    equilibria_at_pressure,
    solve_case,
    turning_points,
)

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
    "natural_period_curve": "frequency.fixed_float",
    # radiation and waves
    "fit_radiation": "timedomain.radiation", "fit_database": "timedomain.radiation",
    "RegularWave": "timedomain.waves", "jonswap_wave": "timedomain.waves",
    "irregular_wave": "timedomain.waves",
    # nonlinear model and runs
    "build_model": "timedomain.model", "ExcitationTable": "timedomain.excitation",
    # one assembly of a case, and the commands' library calls
    "assemble": "workflow.case", "CaseAssembly": "workflow.case",
    "simulate_case": "workflow.simulate", "export_case": "workflow.export",
    # FMU, main job
    "export_fmu": "fmu.export", "run": "workflow.run",
    "export_controller_fmu": "fmu.controller", "write_ssp": "fmu.ssp",
    "export_ssp_case": "workflow.cosim",
    "run_batch": "workflow.batch",
}


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'bagwec' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{module}", __name__), name)


def __dir__():
    """The module's names with the lazily imported ones (`dir(bagwec)`, completion)."""
    return sorted(set(globals()) | set(_LAZY))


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
