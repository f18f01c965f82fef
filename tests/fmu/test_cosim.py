"""The controller FMU, the SSP and the three co-simulation engines (issue 16, point 3).

- the controller FMU against the Python law bit for bit (recorded p1, p2 of a WEC run and
  sequences with exact zeros and sign changes), through fmpy's ``simulate_fmu`` with an
  input table and through FMU2Slave;
- FMI probes in the manner of the FMUComplianceChecker: the state machine, every invalid
  argument an Error with a logged message, a step of another size, stopTime, FMU state
  get/set/serialise, reset;
- the SSP of case M (strip hydrodynamics) in ecospy, libcosimpy and the fmpy master: the
  three agree within 1e-6 of each output's range, and each engine's pto_control is the law
  of the recorded p1 - p2 one sample earlier (a Jacobi master);
- the latching run's mean power against the nonlinear model's ``simulate_controlled``
  (`bagwec.timedomain.control`, the same law on the CasADi model);
- bad input of ``bagwec export-ssp``: exit 2.
"""

from __future__ import annotations

import ctypes
import shutil
import zipfile

import numpy as np
import pytest

from bagwec.cli.main import main
from tests.conftest import scenario_path

pytest.importorskip("fmpy")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")

DT = 0.01
LATCHING = {"on_control": 2.5, "special_control": 0.0, "hold_time": 0.15,
            "sample_interval": DT}
REL = 1e-6  # engine agreement, relative to each output's range (issue 16)


# ---------------------------------------------------------------- the law in Python
def _law(params):
    """The Python reference of the law (`bagwec.timedomain.control.Controller`) with the
    controller FMU's parameters (conductances relative to the WEC FMU's, so its outputs
    are pto_control values)."""
    from bagwec.timedomain.control import Controller, Strategy

    on, special, hold = params["on_control"], params["special_control"], params["hold_time"]
    kind = "constant" if hold == 0 else ("latching" if special == 0 else "declutching")
    return Controller(Strategy(kind, on, special, hold, params["sample_interval"]))


# ---------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def controller_fmu(tmp_path_factory):
    from bagwec.fmu.controller import export_controller_fmu

    path = tmp_path_factory.mktemp("ctrl") / "controller.fmu"
    return str(export_controller_fmu(path, **LATCHING).path)


class _Slave:
    """An FMU2Slave of the controller with a logger that keeps the messages."""

    def __init__(self, path, name="ctrl"):
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def logger(env, name, status, category, message):
            self.messages.append((status, message.decode()))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(path),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb)

    def start(self, stop=None, **params):
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        for k, v in params.items():
            self.fmu.setReal([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def u(self):
        return self.fmu.getReal([self.vr["pto_control"]])[0]

    def step(self, k, p1, p2=0.0):
        self.fmu.setReal([self.vr["p1"], self.vr["p2"]], [p1, p2])
        self.fmu.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)

    def fails(self, call, *args, match, **kw):
        from fmpy.fmi1 import FMICallException

        n = len(self.messages)
        with pytest.raises(FMICallException, match="status 3"):
            call(*args, **kw)
        logged = " | ".join(m for _, m in self.messages[n:])
        assert match in logged, f"expected {match!r} in the logged message, got {logged!r}"
        return logged

    def free(self):
        self.fmu.freeInstance()


def _sequences():
    """dp sequences with exact zeros, single-sample blips and sign changes."""
    rng = np.random.default_rng(7)
    t = np.arange(600) * DT
    smooth = np.sin(2 * np.pi * t / 1.4) * 800.0
    zeros = smooth.copy()
    zeros[::17] = 0.0
    zeros[100:130] = 0.0
    noisy = smooth + rng.normal(0, 200.0, t.size)
    blips = np.repeat([1.0, -1.0, 0.0, -2.0, 3.0, 0.0, 0.0, 5.0], 75)
    return {"smooth": smooth, "zeros": zeros, "noisy": noisy, "blips": blips}


# ---------------------------------------------------------------- bit for bit
@pytest.mark.parametrize("hold", [0.0, 0.01, 0.15, 0.4])
def test_controller_equals_law_bit_for_bit(controller_fmu, hold):
    """FMU2Slave driven sample by sample == the Python law (==, not a tolerance); p2
    nonzero so that the C's p1 - p2 is checked too."""
    params = {**LATCHING, "hold_time": hold, "special_control": 0.3}
    law = _law(params)
    slave = _Slave(controller_fmu)
    try:
        for name, dp in _sequences().items():
            slave.fmu.reset()
            slave.start(**params)
            law.reset()
            p2 = np.linspace(-50.0, 70.0, dp.size)
            p1 = dp + p2
            got, want = [slave.u()], [params["on_control"]]
            for k in range(dp.size):
                slave.step(k, p1[k], p2[k])
                got.append(slave.u())
                want.append(law.sample(float(p1[k] - p2[k])))
            got, want = np.array(got), np.array(want)
            assert np.array_equal(got, want), f"{name}: first difference at sample " \
                f"{int(np.argmax(got != want))}"
            if hold > 0 and name != "blips":
                assert np.any(got == 0.3), f"{name}: never in special mode"
    finally:
        slave.free()


def test_simulate_fmu_with_input_table(controller_fmu):
    """fmpy.simulate_fmu with an input table of p1, p2 at the sample times: the recorded
    pto_control is the law of the table, one sample later (bit for bit)."""
    from fmpy import simulate_fmu

    dp = _sequences()["zeros"]
    t = np.arange(dp.size) * DT
    table = np.array(list(zip(t, dp, np.zeros_like(dp))),
                     dtype=[("time", float), ("p1", float), ("p2", float)])
    res = simulate_fmu(controller_fmu, stop_time=t[-1], step_size=DT, output_interval=DT,
                       input=table, output=["pto_control"])
    law = _law(LATCHING)
    want = [law.reset()] + [law.sample(float(x)) for x in dp[:-1]]
    got = res["pto_control"]
    assert got.size == dp.size
    assert np.array_equal(got, np.array(want))
    assert np.count_nonzero(got == 0.0) > 50  # it latched


@pytest.mark.integration
def test_fmu_on_recorded_wec_pressures(controller_fmu, strip_fmus):
    """The pressures of a WEC FMU run (regular wave 1 cm, T 1.4 s, constant PTO) fed to the
    controller FMU: == the law."""
    from fmpy import simulate_fmu

    res = simulate_fmu(strip_fmus[2], stop_time=10.0, output_interval=DT,
                       start_values={"wave_amplitude": 0.01, "wave_period": 1.4,
                                     "ramp_time": 3.0}, output=["p1", "p2"])
    slave = _Slave(controller_fmu)
    law = _law(LATCHING)
    try:
        slave.start(**LATCHING)
        got, want = [], []
        for k, (p1, p2) in enumerate(zip(res["p1"], res["p2"])):
            slave.step(k, float(p1), float(p2))
            got.append(slave.u())
            want.append(law.sample(float(p1) - float(p2)))
    finally:
        slave.free()
    assert got == want
    print(f"recorded dp: {len(got)} samples, {got.count(0.0)} latched")
    assert 0 < got.count(0.0) < len(got)


# ---------------------------------------------------------------- FMI probes
def test_fmu_validates(controller_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(controller_fmu) == []
    with zipfile.ZipFile(controller_fmu) as zf:
        names = zf.namelist()
    assert "sources/bagwec_controller.c" in names
    assert "binaries/linux64/bagwec_controller.so" in names


def test_sources_compile_clean(controller_fmu, tmp_path):
    from bagwec.fmu.export import fmi_header_dir

    with zipfile.ZipFile(controller_fmu) as zf:
        zf.extractall(tmp_path)
    import subprocess

    proc = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                           "-shared", "-fPIC", f"-I{fmi_header_dir()}",
                           str(tmp_path / "sources" / "bagwec_controller.c"),
                           "-o", str(tmp_path / "x.so"), "-lm"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_invalid_calls_are_errors_with_messages(controller_fmu):
    s = _Slave(controller_fmu)
    vr = s.vr
    try:
        # before initialisation
        s.fails(s.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=DT,
                match="fmi2DoStep: not allowed in state instantiated")
        for name, value, text in (("on_control", 0.0, "on_control = 0: must be in (0, 1e+06]"),
                                  ("on_control", float("nan"), "on_control = nan"),
                                  ("special_control", -1.0, "special_control = -1"),
                                  ("hold_time", -0.1, "hold_time = -0.1 s"),
                                  ("hold_time", 2e5, "hold_time = 200000 s"),
                                  ("sample_interval", 0.0, "sample_interval = 0 s"),
                                  ("p1", 2e9, "p1 = 2e+09 Pa")):
            s.fails(s.fmu.setReal, [vr[name]], [value], match=text)
        s.fails(s.fmu.setReal, [vr["pto_control"]], [1.0], match="pto_control is an output")
        s.fails(s.fmu.setReal, [999], [1.0], match="unknown value reference 999")
        s.fails(s.fmu.getReal, [vr["p1"]], match="fmi2GetReal: not allowed in state "
                "instantiated")
        s.fails(s.fmu.setInteger, [0], [1], match="no Integer variables")
        s.start(stop=0.05, **LATCHING)
        assert s.u() == LATCHING["on_control"]
        s.fails(s.fmu.getReal, [999], match="unknown value reference 999")
        s.fails(s.fmu.setReal, [vr["hold_time"]], [0.2], match="fixed parameter")
        s.fails(s.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=0.02,
                match="communication step 0.02 s differs from sample_interval 0.01")
        s.fails(s.fmu.doStep, currentCommunicationPoint=0.01, communicationStepSize=DT,
                match="currentCommunicationPoint 0.01")
        s.fails(s.fmu.doStep, currentCommunicationPoint=float("nan"),
                communicationStepSize=DT, match="must be finite")
        s.fails(s.fmu.setReal, [vr["p1"]], [float("inf")], match="p1 = inf Pa")
        for k in range(5):
            s.step(k, 1.0)
        s.fails(s.fmu.doStep, currentCommunicationPoint=0.05, communicationStepSize=DT,
                match="passes stopTime")
        s.fails(s.fmu.enterInitializationMode, match="not allowed in state stepComplete")
        s.fmu.terminate()
        s.fails(s.fmu.doStep, currentCommunicationPoint=0.05, communicationStepSize=DT,
                match="not allowed in state terminated")
    finally:
        s.free()


def test_model_exchange_is_refused(controller_fmu):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    md = read_model_description(controller_fmu)
    assert md.modelExchange is None
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(controller_fmu),
                      modelIdentifier="bagwec_controller", instanceName="me")
    with pytest.raises(Exception, match="Failed to instantiate"):
        model.instantiate()


def test_wrong_guid_is_refused_with_a_message(controller_fmu):
    from fmpy import calloc, extract, free
    from fmpy.fmi2 import (
        FMU2Slave,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    messages = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, n, status, cat, msg:
                                       messages.append(msg.decode()))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    slave = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}",
                      unzipDirectory=extract(controller_fmu),
                      modelIdentifier="bagwec_controller", instanceName="x")
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate(callbacks=cb)
    assert any("GUID does not match" in m for m in messages), messages


def test_nan_input_during_initialisation(controller_fmu):
    """A non-finite input before the end of initialisation (libcosim forwards the WEC FMU's
    outputs of initialisation mode) is a warning; still there at doStep: an error."""
    s = _Slave(controller_fmu)
    try:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        status = s.fmu.fmi2SetReal(s.fmu.component, (ctypes.c_uint * 1)(s.vr["p2"]), 1,
                                   (ctypes.c_double * 1)(float("nan")))
        assert status == 1  # fmi2Warning
        assert "kept, but it must be finite" in s.messages[-1][1]
        s.fmu.exitInitializationMode()
        s.fails(s.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=DT,
                match="p2 = nan Pa sampled at 0")
        s.fmu.setReal([s.vr["p2"]], [0.0])
        s.step(0, 1.0)
    finally:
        s.free()


def test_state_round_trip_and_reset(controller_fmu):
    """get/set and serialise/deserialise continue bit-identically (also in a fresh instance
    with no parameter set); a corrupt buffer is an Error; reset equals a fresh instance."""
    dp = _sequences()["noisy"]
    params = {**LATCHING, "hold_time": 0.07}

    def run(slave, start, stop):
        out = []
        for k in range(start, stop):
            slave.step(k, float(dp[k]))
            out.append(slave.u())
        return out

    a = _Slave(controller_fmu, "a")
    b = _Slave(controller_fmu, "b")
    try:
        a.start(**params)
        run(a, 0, 200)
        state = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(state)
        tail = run(a, 200, 400)
        a.fmu.setFMUstate(state)
        assert run(a, 200, 400) == tail
        b.start()  # defaults, then the state brings the parameters
        restored = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(restored)
        assert run(b, 200, 400) == tail
        bad = bytearray(blob)
        bad[80] ^= 0xFF
        b.fails(b.fmu.deSerializeFMUstate, bytes(bad), match="corrupt state")
        b.fails(b.fmu.deSerializeFMUstate, bytes(blob[:-1]), match="a state of this FMU has")
        a.fmu.reset()
        a.start(**params)
        fresh = _Slave(controller_fmu, "fresh")
        fresh.start(**params)
        assert run(a, 0, 300) == run(fresh, 0, 300)
        fresh.free()
    finally:
        a.free()
        b.free()


def test_export_rejects_bad_parameters(tmp_path):
    from bagwec.fmu.controller import export_controller_fmu

    for key, value, text in (("on_control", 0.0, "on_control = 0.0: must be in (0, 1e+06]"),
                             ("hold_time", -1.0, "hold_time = -1.0: must be in [0, 100000]"),
                             ("sample_interval", float("inf"), "sample_interval = inf")):
        with pytest.raises(ValueError, match=text.replace("(", r"\(").replace("[", r"\[")
                           .replace("]", r"\]").replace("+", r"\+")):
            export_controller_fmu(tmp_path / "x.fmu", **{**LATCHING, key: value})
    assert not (tmp_path / "x.fmu").exists()


@pytest.mark.skipif(shutil.which("x86_64-w64-mingw32-gcc") is None, reason="no mingw-w64")
def test_win64_binary(tmp_path):
    """platforms=("linux64", "win64"): a PE DLL next to the .so exporting the same fmi2*
    functions (objdump of both), importing only KERNEL32.dll and msvcrt.dll."""
    import subprocess

    from bagwec.fmu.controller import export_controller_fmu

    path = export_controller_fmu(tmp_path / "c.fmu", platforms=("linux64", "win64"),
                                 **LATCHING).path
    with zipfile.ZipFile(path) as zf:
        zf.extractall(tmp_path / "x")
    dll = tmp_path / "x" / "binaries" / "win64" / "bagwec_controller.dll"
    so = tmp_path / "x" / "binaries" / "linux64" / "bagwec_controller.so"
    assert dll.read_bytes()[:2] == b"MZ"
    if shutil.which("x86_64-w64-mingw32-objdump") is None or shutil.which("nm") is None:
        pytest.skip("no x86_64-w64-mingw32-objdump / nm to list the exports")
    table = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True,
                           text=True, check=True).stdout
    exports = {w for line in table.splitlines() for w in line.split()
               if w.startswith("fmi2")}
    imports = {line.split()[-1] for line in table.splitlines() if "DLL Name" in line}
    linux = {line.split()[-1] for line in subprocess.run(
        ["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True,
        check=True).stdout.splitlines() if line.split()[-1].startswith("fmi2")}
    assert len(linux) == 44 and exports == linux
    assert imports == {"KERNEL32.dll", "msvcrt.dll"}


# ---------------------------------------------------------------- the SSP in three engines
@pytest.fixture(scope="module")
def latching_ssp(strip_fmus, controller_fmu, tmp_path_factory):
    """Case M (strip), regular wave 1 cm, T 1.4 s, 25 s, latching 0.15 s at dt 0.01 s."""
    from bagwec.config.runspec import SeaState
    from bagwec.fmu.ssp import write_ssp

    sea = SeaState(kind="regular", amplitude=0.01, period=1.4, ramp=5.0)
    path = tmp_path_factory.mktemp("ssp") / "latching.ssp"
    return str(write_ssp(path, strip_fmus[2], controller_fmu, sea=sea, duration=25.0))


@pytest.mark.integration
def test_ssp_contents(latching_ssp):
    from bagwec.fmu.ssp import CONNECTIONS, read_ssp

    system = read_ssp(latching_ssp)
    assert system.step_size == DT and system.stop_time == 25.0
    assert system.connections == CONNECTIONS
    assert system.parameters["controller"] == {k: ("Real", v) for k, v in LATCHING.items()}
    wec = system.parameters["wec"]
    assert wec["wave_mode"] == ("Integer", 0)
    assert wec["wave_amplitude"] == ("Real", 0.01) and wec["wave_period"] == ("Real", 1.4)


@pytest.mark.integration
def test_write_ssp_rejects_bad_input(strip_fmus, controller_fmu, tmp_path):
    from bagwec.config.runspec import SeaState
    from bagwec.fmu.ssp import write_ssp

    sea = SeaState(kind="regular", amplitude=0.01, period=1.4)
    with pytest.raises(ValueError, match="no output p1"):
        write_ssp(tmp_path / "a.ssp", controller_fmu, strip_fmus[2], sea=sea, duration=5.0)
    with pytest.raises(ValueError, match=r"hold_time = -1.0: must be in \[0, 100000\]"):
        write_ssp(tmp_path / "a.ssp", strip_fmus[2], controller_fmu, sea=sea, duration=5.0,
                  controller_parameters={"hold_time": -1.0})
    with pytest.raises(ValueError, match="wave_period = 0.4"):
        write_ssp(tmp_path / "a.ssp", strip_fmus[2], controller_fmu, duration=5.0,
                  sea=SeaState(kind="regular", amplitude=0.01, period=0.5),
                  wec_parameters={"wave_period": 0.4})
    with pytest.raises(ValueError, match="duration"):
        write_ssp(tmp_path / "a.ssp", strip_fmus[2], controller_fmu, sea=sea, duration=0.0)
    assert not list(tmp_path.iterdir())


@pytest.fixture(scope="module")
def engine_runs(latching_ssp):
    pytest.importorskip("ecospy")
    pytest.importorskip("libcosimpy")
    from bagwec.validation.cosim import run_ecospy, run_fmpy, run_libcosimpy

    return {"fmpy": run_fmpy(latching_ssp), "fmpy_right": run_fmpy(latching_ssp,
                                                                   sampling="right"),
            "ecospy": run_ecospy(latching_ssp), "libcosimpy": run_libcosimpy(latching_ssp)}


@pytest.mark.integration
@pytest.mark.parametrize("engine,reference", [("libcosimpy", "fmpy"), ("ecospy", "fmpy_right")])
def test_engines_agree(engine_runs, engine, reference):
    """Each engine against the fmpy master of the same output sampling (libcosim reads the
    outputs before the inputs change, Ecos after): every output within 1e-6 of its range;
    the state outputs (p1, p2, z_float) and pto_control also across samplings."""
    run, ref = engine_runs[engine], engine_runs[reference]
    assert run.sizes["time"] == ref.sizes["time"] == 2501
    assert run.attrs["pto_power_sampling"] == ref.attrs["pto_power_sampling"]
    np.testing.assert_array_equal(run["time"].values, ref["time"].values)
    worst = {}
    for name in ref.data_vars:
        assert run[name].attrs["units"] == ref[name].attrs["units"]
        worst[name] = float(np.max(np.abs(run[name].values - ref[name].values))
                            / np.ptp(ref[name].values))
    print(f"{engine} vs {reference}: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    assert max(worst.values()) <= REL, worst
    other = engine_runs["fmpy"]
    for name in ("p1", "p2", "z_float", "pto_control"):
        dev = np.max(np.abs(run[name].values - other[name].values)) / np.ptp(other[name].values)
        assert dev <= REL, (name, dev)


@pytest.mark.integration
@pytest.mark.parametrize("engine", ["fmpy", "ecospy", "libcosimpy"])
def test_engines_are_jacobi(engine_runs, engine):
    """pto_control(t_k+1) is the law of the engine's own p1(t_k) - p2(t_k) at every sample
    (a Gauss-Seidel order would feed u_k+1 or dp_k+1 into the step from t_k instead)."""
    from bagwec.validation.cosim import controller_consistent

    ds = engine_runs[engine]
    assert controller_consistent(ds, _law(LATCHING)) == 0
    u = ds["pto_control"].values
    latched = float(np.mean(u == 0.0))
    print(f"{engine}: latched {latched:.1%} of the samples")
    assert 0.05 < latched < 0.8


@pytest.mark.integration
def test_latching_changes_the_power(engine_runs, strip_fmus, tmp_path):
    """Sanity of the closed loop: the latched run's mean power differs from a run with the
    same on_control and no hold (the constant strategy), and both are positive."""
    from bagwec.config.runspec import SeaState
    from bagwec.fmu.controller import export_controller_fmu
    from bagwec.fmu.ssp import write_ssp
    from bagwec.validation.cosim import mean_power, run_fmpy

    ctrl = export_controller_fmu(tmp_path / "c.fmu", **{**LATCHING, "hold_time": 0.0}).path
    sea = SeaState(kind="regular", amplitude=0.01, period=1.4, ramp=5.0)
    ssp = write_ssp(tmp_path / "c.ssp", strip_fmus[2], ctrl, sea=sea, duration=25.0)
    const = run_fmpy(ssp)
    assert np.all(const["pto_control"].values == LATCHING["on_control"])
    p_const = mean_power(const, 1.4)
    p_latch = mean_power(engine_runs["fmpy"], 1.4)
    p_latch_right = mean_power(engine_runs["fmpy_right"], 1.4)
    print(f"mean power: constant {p_const:.4g} W, latching {p_latch:.4g} W (left samples), "
          f"{p_latch_right:.4g} W (right samples)")
    assert p_const > 0 and p_latch > 0
    assert abs(p_latch / p_const - 1) > 0.01


@pytest.mark.slow
def test_latching_power_matches_simulate_controlled(engine_runs):
    """The co-simulated latching run's mean power vs the nonlinear model's
    simulate_controlled (same case M strip model, sea, strategy) within 1 %, over the last
    10 periods. The co-simulation's mean is the average of the left and right samples of
    pto_power (the trapezoid rule over each interval with its own conductance; either alone
    differs by several % in a latched run at 0.01 s), simulate_controlled's from its
    cumulative PTO work."""
    from bagwec.timedomain.control import Strategy, simulate_controlled, window_mean_power
    from bagwec.timedomain.waves import RegularWave
    from bagwec.validation.cosim import mean_power
    from bagwec.workflow.case import assemble

    case = assemble(scenario_path("M"), hydro="strip")
    model = case.nonlinear
    g_nom = model.defaults["pto_conductance"]
    strategy = Strategy.latching(g_on=LATCHING["on_control"] * g_nom,
                                 hold_s=LATCHING["hold_time"], control_interval_s=DT)
    wave = RegularWave(amplitude=0.01, period=1.4, ramp_duration=5.0)
    res = simulate_controlled(model, wave=wave, strategy=strategy, duration=25.0, rtol=1e-8,
                              atol=1e-10, progress=False)
    p_ref = window_mean_power(res.dataset, window_s=14.0, period=1.4)["mean_power_W"]
    p_fmu = 0.5 * (mean_power(engine_runs["fmpy"], 1.4, n_periods=10)
                   + mean_power(engine_runs["fmpy_right"], 1.4, n_periods=10))
    print(f"latching mean power: co-simulation {p_fmu:.5g} W, simulate_controlled "
          f"{p_ref:.5g} W ({p_fmu / p_ref - 1:+.2%})")
    assert p_fmu == pytest.approx(p_ref, rel=0.01)


# ---------------------------------------------------------------- the CLI
@pytest.mark.parametrize("extra,text", [
    (["--g-on", "0"], "--g-on = 0.0: must be in (0, g_max"),
    (["--g-on", "1e-5", "--g-max", "-1"], "--g-max = -1.0: must be > 0"),
    (["--g-on", "1e-3"], "--g-on = 0.001: must be in (0, g_max = 2.57"),
    (["--g-on", "1e-5", "--hold", "3"], "--hold = 3.0: must be in [0, 2 T = 2.8]"),
    (["--g-on", "1e-5", "--control-interval", "0.2"],
     "--control-interval = 0.2: must be in (0, T/10 = 0.14]"),
    (["--g-on", "1e-5", "--period", "0.1"], "--period = 0.1: must be in [0.5, 10]"),
    (["--g-on", "1e-5", "--hs", "0.1"], "--hs = 0.1: a jonswap option"),
    (["--g-on", "1e-5", "--duration", "0"], "--duration = 0.0: must be > 0"),
])
def test_cli_bad_input(tmp_path, capsys, extra, text):
    out = tmp_path / "s.ssp"
    status = main(["export-ssp", str(scenario_path("M")), "--hydro", "strip", "--strategy",
                   "latching", "--wave", "regular", "--amplitude", "0.01", "--period", "1.4",
                   *extra, "-o", str(out)])
    err = capsys.readouterr().err
    assert status == 2, err
    assert text in err
    assert not out.exists()


def test_cli_constant_with_hold_is_bad_input(tmp_path, capsys):
    status = main(["export-ssp", str(scenario_path("M")), "--hydro", "strip", "--strategy",
                   "constant", "--g-on", "1e-5", "--hold", "0.1", "--wave", "regular",
                   "-o", str(tmp_path / "s.ssp")])
    assert status == 2
    assert "the constant strategy has no hold time" in capsys.readouterr().err


@pytest.mark.integration
def test_cli_writes_a_runnable_ssp(tmp_path, capsys):
    import json

    from bagwec.validation.cosim import controller_consistent, run_fmpy

    out = tmp_path / "s.ssp"
    status = main(["export-ssp", str(scenario_path("M")), "--hydro", "strip", "--strategy",
                   "declutching", "--g-on", "2e-5", "--hold", "0.1", "--wave", "regular",
                   "--amplitude", "0.01", "--period", "1.4", "--duration", "5",
                   "--optimisation=-O1", "--json", "-o", str(out)])
    summary = json.loads(capsys.readouterr().out)
    assert status == 0
    assert summary["free_s"] == 0.1 and summary["strategy"] == "declutching"
    g_nom = summary["g_nominal_m3_per_s_Pa"]
    ctrl = summary["controller"]
    assert ctrl["on_control"] == pytest.approx(2e-5 / g_nom, rel=1e-15)
    assert ctrl["special_control"] == pytest.approx(summary["g_max_m3_per_s_Pa"] / g_nom)
    ds = run_fmpy(out)
    assert ds.sizes["time"] == 501
    assert controller_consistent(ds, _law(ctrl)) == 0


@pytest.mark.integration
def test_jonswap_ssp_in_three_engines(strip_fmus, controller_fmu, tmp_path):
    """A JONSWAP sea (Integer parameters wave_mode 1 and seed in the .ssv) reaches the WEC
    in every engine (each runner checks every parameter value after initialisation) and the
    engines agree (state outputs across samplings, 10 s)."""
    pytest.importorskip("ecospy")
    pytest.importorskip("libcosimpy")
    from bagwec.config.runspec import SeaState
    from bagwec.fmu.ssp import read_ssp, write_ssp
    from bagwec.validation.cosim import run_ecospy, run_fmpy, run_libcosimpy

    sea = SeaState(kind="jonswap", hs=0.02, tp=1.6, gamma=3.3, seed=5, ramp=3.0)
    ssp = write_ssp(tmp_path / "js.ssp", strip_fmus[2], controller_fmu, sea=sea, duration=10.0)
    assert read_ssp(ssp).parameters["wec"]["seed"] == ("Integer", 5)
    ref = run_fmpy(ssp)
    for run in (run_ecospy(ssp), run_libcosimpy(ssp)):
        for name in ("p1", "p2", "z_float", "pto_control"):
            dev = np.max(np.abs(run[name].values - ref[name].values)) / np.ptp(ref[name].values)
            assert dev <= REL, (run.attrs["engine"], name, dev)


@pytest.mark.slow
def test_engines_agree_bem_case_m(controller_fmu, tmp_path):
    """Case M with its BEM database (the FMU of bagwec export-ssp's default), latching,
    regular wave 1 cm, T 1.4 s, 30 s: libcosimpy and ecospy equal the fmpy master of the
    same sampling within 1e-6 of each output's range."""
    pytest.importorskip("ecospy")
    pytest.importorskip("libcosimpy")
    from bagwec.config.runspec import SeaState
    from bagwec.fmu.ssp import write_ssp
    from bagwec.validation.cosim import run_ecospy, run_fmpy, run_libcosimpy
    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import export_case

    wec = export_case(assemble(scenario_path("M")), tmp_path / "M.fmu").path
    sea = SeaState(kind="regular", amplitude=0.01, period=1.4, ramp=7.0)
    ssp = write_ssp(tmp_path / "M.ssp", wec, controller_fmu, sea=sea, duration=30.0)
    pairs = ((run_libcosimpy(ssp), run_fmpy(ssp)),
             (run_ecospy(ssp), run_fmpy(ssp, sampling="right")))
    for run, ref in pairs:
        dev = {v: float(np.max(np.abs(run[v].values - ref[v].values)) / np.ptp(ref[v].values))
               for v in ref.data_vars}
        print(f"BEM case M, {run.attrs['engine']}: " + ", ".join(f"{k} {v:.1e}"
                                                               for k, v in dev.items()))
        assert max(dev.values()) <= REL, dev
