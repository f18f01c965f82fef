"""The FMU in independent importers: a regular-wave Co-Simulation through fmpy, libcosimpy
(Open Simulation Platform's libcosim, FMI Library) and ecospy (Ecos) agrees with fmpy's run
of the FMI 2.0 FMU to 1e-9 of each output's range, for FMI 2.0 and 3.0 (libcosimpy 0.0.6
crashes on any FMI 3 FMU, the Reference-FMUs' too: FMI 2.0 only). The importers call doStep
at their own communication points (ecos adds the step to the time, fmpy multiplies), so the
runs differ by rounding only (measured: /work/shared/notes/fmu-importers.md, up to 1.5e-11
over 60 s)."""

import numpy as np
import pytest

from bagwec.fmu.description import OUTPUTS

pytestmark = pytest.mark.integration

START = {"wave_amplitude": 0.01, "wave_period": 1.5, "ramp_time": 2.0}
NAMES = [name for name, _, _ in OUTPUTS]
DT, N_STEPS = 0.05, 200  # 10 s
REL = 1e-9


def _fmpy(path):
    from fmpy import simulate_fmu

    res = simulate_fmu(path, stop_time=DT * N_STEPS, output_interval=DT, start_values=START,
                       output=NAMES)
    return np.array([res[n] for n in NAMES]).T[1:]  # after each step


def _vr(path):
    from fmpy import read_model_description

    return {v.name: v.valueReference for v in read_model_description(path).modelVariables}


def _libcosimpy(path):
    cosim = pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    vr = _vr(path)
    ex = cosim.CosimExecution.from_step_size(step_size=int(round(DT * 1e9)))
    idx = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=path, instance_name="wec"))
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    for name, value in START.items():
        ex.real_initial_value(slave_index=idx, variable_reference=vr[name], value=value)
    rows = []
    for _ in range(N_STEPS):
        assert ex.step()
        rows.append(obs.last_real_values(slave_index=idx,
                                         variable_references=[vr[n] for n in NAMES]))
    return np.array(rows)


def _ecospy(path):
    pytest.importorskip("ecospy")
    from ecospy import EcosSimulation
    from ecospy.EcosParameterSet import EcosParameterSet
    from ecospy.EcosSimulationStructure import EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("wec", path)
    values = EcosParameterSet()
    for name, value in START.items():
        values.add_real(f"wec::{name}", value)
    structure.add_parameter_set("start", values)
    sim = EcosSimulation(structure=structure, step_size=DT)
    sim.init(parameter_set="start")
    rows = []
    for _ in range(N_STEPS):
        sim.step()
        rows.append([sim.get_real(f"wec::{n}") for n in NAMES])
    assert sim.get_time() == pytest.approx(DT * N_STEPS, abs=1e-9)
    sim.terminate()
    sim.free()
    return np.array(rows)


@pytest.fixture(scope="module")
def reference(strip_fmus):
    return _fmpy(strip_fmus[2])


def _agree(rows, ref, what):
    assert rows.shape == ref.shape, what
    dev = np.max(np.abs(rows - ref), axis=0) / np.ptp(ref, axis=0)
    worst = int(np.argmax(dev))
    print(f"{what}: {dev[worst]:.1e} of the range ({NAMES[worst]})")
    assert dev[worst] <= REL, f"{what}: {NAMES[worst]} deviates by {dev[worst]:.2e} of its range"


@pytest.mark.parametrize("importer,version", [("fmpy", 3), ("libcosimpy", 2), ("ecospy", 2),
                                              ("ecospy", 3)])
def test_importer_equals_fmpy(strip_fmus, reference, importer, version):
    run = {"fmpy": _fmpy, "libcosimpy": _libcosimpy, "ecospy": _ecospy}[importer]
    _agree(run(strip_fmus[version]), reference, f"{importer} FMI {version}.0")
