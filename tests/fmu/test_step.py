"""The Co-Simulation step (bagwec_step.c) and the doStep rules against Model Exchange.

Uses the session FMU of tests/fmu/test_export.py (case M, BEM database, radiation fit).
"""

import numpy as np
import pytest

from tests.fmu.test_export import (  # noqa: F401  (session fixtures)
    _slave,
    _start,
    built,
    built_common_pole,
)

pytest.importorskip("fmpy")
pytestmark = pytest.mark.integration


def _me_with_control(built, history, stop, dt, start, names):  # noqa: F811
    """Model Exchange in fmpy at rtol 1e-9 with the piecewise-constant pto_control history
    [(t, value), ...] (steps as repeated times: fmpy stops the integrator there)."""
    from fmpy import simulate_fmu

    rows = [(0.0, history[0][1])]
    for t, v in history[1:]:
        rows += [(t, rows[-1][1]), (t, v)]
    rows.append((stop, rows[-1][1]))
    signal = np.array(rows, dtype=[("time", float), ("pto_control", float)])
    res = simulate_fmu(built["path"], fmi_type="ModelExchange", stop_time=stop,
                       output_interval=dt, start_values=start, input=signal, output=names,
                       relative_tolerance=1e-9)
    # the events add rows at the switching times: keep the first (before the switch, as the
    # Co-Simulation outputs read before setting the next control)
    grid = np.arange(round(stop / dt) + 1) * dt
    t = res["time"]
    idx = [np.flatnonzero(np.abs(t - g) < 1e-9)[0] for g in grid]
    return {"time": grid, **{k: res[k][idx] for k in names}}


def _cs_with_control(built, history, stop, dt, start, names):  # noqa: F811
    fmu, vr, messages, _cb = _slave(built)
    _start(fmu, vr, start)
    changes = dict((round(t / dt), v) for t, v in history)
    out = [fmu.getReal([vr[k] for k in names])]
    for i in range(round(stop / dt)):
        if i in changes:
            fmu.setReal([vr["pto_control"]], [changes[i]])
        fmu.doStep(i * dt, dt)
        out.append(fmu.getReal([vr[k] for k in names]))
    fmu.terminate()
    fmu.freeInstance()
    return np.array(out)


def test_pto_control_pulse_up_and_down_relinearises(built):  # noqa: F811
    """pto_control 1 -> 20 -> 1 (and 1 -> 0 -> 1): after the pulse the step goes back to the
    Jacobian of the nominal conductance. With L kept at the pulse's conductance (the former
    criterion relinearised only upwards) the mean power afterwards was 75 % low."""
    names = ["z_float", "p1", "pto_power"]
    start = {"wave_amplitude": 0.01, "wave_period": 1.5, "ramp_time": 3.0}
    stop, dt = 14.0, 0.05
    for history in ([(0.0, 1.0), (4.0, 20.0), (6.0, 1.0)],
                    [(0.0, 1.0), (4.0, 0.0), (6.0, 1.0)]):
        me = _me_with_control(built, history, stop, dt, start, names)
        cs = _cs_with_control(built, history, stop, dt, start, names)
        late = me["time"] >= 9.0 - 1e-9
        p_me, p_cs = np.mean(me["pto_power"][late]), np.mean(cs[late, 2])
        assert abs(p_cs / p_me - 1) < 0.01, (history, p_cs, p_me)
        for j, name in enumerate(names[:2]):
            err = np.max(np.abs(cs[:, j] - me[name])) / np.max(np.abs(me[name]))
            assert err < 0.01, (name, history, err)




def _error(fmu, messages, call, *words):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Error

    with pytest.raises(FMICallException) as err:
        call()
    assert err.value.status == fmi2Error
    assert all(w in messages[-1][2] for w in words), messages[-1]


def test_do_step_rules(built):  # noqa: F811
    """doStep beyond the stop time, with a non-finite or negative communication point or
    step size, or one needing more than BW_MAX_SUBSTEPS sub-steps: fmi2Error with a message
    (a NaN communication point returned fmi2Discard, 1e12 s hung, 1e18 s overflowed)."""
    import time

    fmu, vr, messages, _cb = _slave(built)
    fmu.setupExperiment(startTime=0.0, stopTime=1.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.5)
    nan, inf = float("nan"), float("inf")
    _error(fmu, messages, lambda: fmu.doStep(nan, 0.05), "fmi2DoStep", "not finite")
    _error(fmu, messages, lambda: fmu.doStep(inf, 0.05), "not finite")
    _error(fmu, messages, lambda: fmu.doStep(-1.0, 0.05), "differs from the FMU time")
    for h in (nan, inf, -0.05, 0.0):
        _error(fmu, messages, lambda: fmu.doStep(0.5, h), "communicationStepSize")
    _error(fmu, messages, lambda: fmu.doStep(0.5, 0.6), "beyond the stop time 1")
    fmu.doStep(0.5, 0.5)  # up to the stop time exactly
    fmu.freeInstance()
    fmu, vr, messages, _cb = _slave(built)
    _start(fmu, vr)
    t0 = time.perf_counter()
    for h in (1e12, 1e18, 1e300):
        _error(fmu, messages, lambda: fmu.doStep(0.0, h), "sub-steps", "allowed")
    assert time.perf_counter() - t0 < 1.0
    fmu.doStep(0.0, 0.05)  # the refused calls changed nothing
    fmu.freeInstance()


def test_stiff_fallback_is_bounded(tmp_path):
    """The stiff fallback of the step (RODAS3 with the Jacobian at the current state, far
    from the equilibrium) takes at most BW_ROS_MAX_STEPS tries per sub-step, then fmi2Error
    with a message naming the interval. Built with BW_ROS_MAX_STEPS = 1 (its first try, the
    whole sub-step, must pass), a wave far too big for the device reaches the fallback
    before its validity limit (seen: at 0.9 s) and fails there; the default build runs the
    same wave to the validity limit (1.1 s, fmi2Discard)."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Discard, fmi2Error

    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import export_case
    from tests.conftest import scenario_path
    from tests.fmu.conftest import LIMIT_WAVE

    case = assemble(scenario_path("M"), hydro="strip")
    ends = {}
    for name, flags in (("bounded", "-DBW_ROS_MAX_STEPS=1"), ("default", "-O0")):
        fmu_ref = {"path": str(export_case(case, tmp_path / f"{name}.fmu",
                                           optimisation=flags).path)}
        fmu, vr, messages, _cb = _slave(fmu_ref)
        _start(fmu, vr, reals=LIMIT_WAVE)
        h = 0.025
        with pytest.raises(FMICallException) as err:
            for i in range(400):
                fmu.doStep(i * h, h)
        ends[name] = (err.value.status, i * h, messages[-1][2])
        fmu.freeInstance()
    status, t, message = ends["bounded"]
    assert status == fmi2Error, ends
    assert "stiff fallback needed more than 1 tries in" in message, message
    assert f"[{t:.9g}," in message, message
    status, t_limit, message = ends["default"]
    assert status == fmi2Discard and "validity limit" in message, ends
    assert t < t_limit


def test_model_exchange_limit_logged_once(built):  # noqa: F811
    """A validity limit left in Model Exchange is logged once, although both
    fmi2CompletedIntegratorStep and the event update (fmi2NewDiscreteStates) report it
    (twice before)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    md = read_model_description(built["path"])
    folder = built.setdefault("unzipped", extract(built["path"]))
    _cs, _vr, messages, cb = _slave(built)  # for its logger and callbacks
    fmu = FMU2Model(guid=md.guid, unzipDirectory=folder,
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    fmu.instantiate(callbacks=cb)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    n = md.numberOfContinuousStates
    from ctypes import c_double

    buf = (c_double * n)()
    fmu.fmi2GetContinuousStates(fmu.component, buf, n)
    x = np.array(buf[:])
    x[0] += 50.0  # draught far out: a validity limit
    fmu.fmi2SetContinuousStates(fmu.component, (c_double * n)(*x), n)
    before = len(messages)
    _enter, terminate = fmu.completedIntegratorStep()
    assert terminate
    fmu.enterEventMode()
    info = fmu.newDiscreteStates()
    assert info[1]  # terminateSimulation
    logged = [m for m in messages[before:] if "validity limit" in m[2]]
    assert len(logged) == 1, messages[before:]
    fmu.freeInstance()
    _cs.freeInstance()


def test_serialized_state_restores_into_a_fresh_instance(built):  # noqa: F811
    """The serialised FMU state holds the parameters and the sea: deserialised into a fresh
    instance (no parameter set, not initialised) it continues bit for bit; another FMU's
    state or a damaged buffer is refused with a message."""
    from fmpy.fmi1 import FMICallException

    names = ("z_float", "p1", "tension", "eta")
    start = {"wave_amplitude": 0.0, "hs": 0.03, "tp": 1.4, "gamma": 2.0, "ramp_time": 4.0,
             "wave_duration": 600.0, "wave_dt": 0.2, "step_size": 0.02,
             "pto_conductance": 2e-5}
    for ints in ({"wave_mode": 1, "seed": 7}, {"wave_mode": 0}):
        fmu, vr, _m, _cb = _slave(built, "a")
        _start(fmu, vr, {**start, "wave_amplitude": 0.01} if ints["wave_mode"] == 0 else start,
               ints)
        for i in range(60):
            fmu.doStep(i * 0.05, 0.05)
        fmu.setReal([vr["pto_control"]], [0.5])
        blob = fmu.serializeFMUstate(fmu.getFMUstate())
        first = [fmu.doStep(3.0 + i * 0.05, 0.05) or fmu.getReal([vr[k] for k in names])
                 for i in range(60)]
        fresh, _, messages, _cb2 = _slave(built, "b")
        state = fresh.deSerializeFMUstate(blob)
        fresh.setFMUstate(state)
        again = [fresh.doStep(3.0 + i * 0.05, 0.05) or fresh.getReal([vr[k] for k in names])
                 for i in range(60)]
        assert np.array_equal(np.array(first), np.array(again)), ints
        # a damaged buffer, a truncated one, another FMU's (other GUID)
        bad = bytearray(blob)
        bad[len(bad) // 2] ^= 0x55
        for data, words in ((bytes(bad), "corrupt"), (blob[:-8], "bytes"),
                            (blob.replace(b"{", b"[", 1), "another FMU")):
            with pytest.raises(FMICallException):
                fresh.deSerializeFMUstate(data)
            assert words in messages[-1][2], messages[-1]
        for f in (fmu, fresh):
            f.freeInstance()


def test_declared_ranges_are_accepted_by_initialisation(built):  # noqa: F811
    """Every parameter at the min and at the max of its modelDescription range (the others
    at their defaults) passes fmi2ExitInitializationMode and a step, in the regular-wave
    and the JONSWAP mode: the declared ranges are what the FMU accepts (wave_period 0.1 s
    and 100 s, tp 0.1 s and wave_duration 1e7 s were declared and refused before)."""
    from fmpy import read_model_description

    md = read_model_description(built["path"])
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    assert len(params) == 12
    failed = []
    for v in params:
        for bound in (v.min, v.max):
            value = int(bound) if v.type == "Integer" else float(bound)
            for mode in ((0, 1) if v.name != "wave_mode" else (value,)):
                fmu, vr, messages, _cb = _slave(built)
                reals = {} if v.type == "Integer" else {v.name: value}
                ints = {"wave_mode": mode, **({v.name: value} if v.type == "Integer" else {})}
                try:
                    _start(fmu, vr, reals, ints)
                    fmu.doStep(0.0, 0.05)
                except Exception:  # noqa: BLE001  (collected, reported below)
                    failed.append((v.name, value, mode, messages[-1][2] if messages else ""))
                fmu.freeInstance()
    assert not failed, failed


def test_jonswap_grid_is_built_at_initialisation(built):  # noqa: F811
    """The JONSWAP grid is computed in fmi2ExitInitializationMode: no doStep pays for it
    (before, the first doStep built the whole grid, 0.2-0.55 s, and every B knots a
    refill cost 6-205 ms). CPU time of the thread per call, robust to a busy machine."""
    import time

    fmu, vr, _messages, _cb = _slave(built)
    fmu.setupExperiment(startTime=0.0, stopTime=120.0)
    fmu.enterInitializationMode()
    fmu.setInteger([vr["wave_mode"]], [1])
    fmu.setReal([vr[k] for k in ("hs", "tp", "wave_duration", "wave_dt", "ramp_time")],
                [0.03, 1.5, 600.0, 0.01, 2.0])  # blocks of ~29 s: refills before
    fmu.exitInitializationMode()
    h, cost = 0.05, []
    for i in range(round(120.0 / h)):
        t0 = time.thread_time()
        fmu.doStep(i * h, h)
        cost.append(time.thread_time() - t0)
    fmu.freeInstance()
    cost = np.array(cost)
    assert cost[0] < 3e-3 and cost.max() < 3e-3, (cost[0], cost.max(), np.median(cost))


def test_accuracy_at_amplitude_against_model_exchange(built):  # noqa: F811
    """Regular wave A = 5 cm, T = 1.4 s at the default step: mean power within 1 %, heave
    amplitudes within 1 %, p1 and tension within 2 % (max error over the steady state, as
    a fraction of the amplitude) of Model Exchange at rtol 1e-9. The fixed ETD2RK step was
    3.4 % (power), 5.9 % (p1) and 8.9 % (tension) off; the embedded error test halves the
    steps where the nonlinearity is large."""
    from fmpy import simulate_fmu

    names = ["z_float", "z_bottom", "p1", "tension", "pto_power"]
    kw = {"stop_time": 30.0, "output_interval": 0.05, "output": names,
          "start_values": {"wave_amplitude": 0.05, "wave_period": 1.4, "ramp_time": 5.0}}
    me = simulate_fmu(built["path"], fmi_type="ModelExchange", relative_tolerance=1e-9, **kw)
    cs = simulate_fmu(built["path"], fmi_type="CoSimulation", **kw)
    assert len(cs) == len(me)
    late = me["time"] >= 20.0
    power = np.mean(cs["pto_power"][late]) / np.mean(me["pto_power"][late]) - 1
    assert abs(power) < 0.01, power
    for name, tol in (("z_float", 0.01), ("z_bottom", 0.01), ("p1", 0.02), ("tension", 0.02)):
        ref, got = me[name][late], cs[name][late]
        err = np.max(np.abs(got - ref)) / (0.5 * np.ptp(ref))
        assert err < tol, (name, err)


# ------------------------------------------------------------ accuracy (issue 12, Build 1)
# Co-Simulation at the default step against Model Exchange (CVode rtol 1e-9) with the
# metric of benchmarks/fmu_accuracy.py (loaded from there: one definition of the errors):
# mean power as the absorbed energy and heave amplitudes within 1 %, p1, p2 and tension
# within 2 % of the amplitude, over the last four periods, communication step 0.025 s.

#: largest regular-wave amplitude [m] at which Model Exchange runs valid to the end
#: (benchmarks/fmu_accuracy.py, bisection to 2 mm: valid at it, invalid 1.25 mm above),
#: measured on the databases with the Haskind excitation (`bagwec.hydro.bem.haskind_excitation`;
#: U 2.0 s, M and L moved by 1-4 mm against the BEM's own excitation) and with the radiation
#: fit made on the responses (issue 13: U 1.0 s -1.25 mm, U 1.4 s +1.25 mm, M 2.0 s +2.5 mm,
#: L 1.0 s -3.75 mm, L 2.0 s +1.25 mm; U 1.4 s at the former value + 2 mm ran valid, which
#: failed the check above it). The fit moves these limits (M at 1.38 s: 110.0 mm with the
#: common-pole fit, 103.8 mm with the spectral-factor fit, scenarios/linear_vs_nonlinear.py),
#: so the tests that use the table run the FMUs of the fit it was measured with,
#: ``radiation_fit = "common-pole"`` (`case_fmus`), not the default; with the default,
#: 2026-12-25, L 1.0 s and 2.0 s ran valid above the table and U 1.4 s left the valid range
#: at 90 % of it
RADIATION_FIT_OF_A_MAX = "common-pole"
A_MAX = {("U", 1.0): 0.11625, ("U", 1.4): 0.09875, ("U", 2.0): 0.11625,
         ("M", 1.0): 0.1125, ("M", 1.4): 0.0875, ("M", 2.0): 0.12125,
         ("L", 1.0): 0.09, ("L", 1.4): 0.04375, ("L", 2.0): 0.07375}


def _accuracy_module():
    import importlib.util

    from tests.conftest import REPO

    spec = importlib.util.spec_from_file_location(
        "fmu_accuracy", REPO / "benchmarks" / "fmu_accuracy.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def case_fmus(built_common_pole, tmp_path_factory):  # noqa: F811
    """{case: FMU path}: U and L exported like M (BEM database), all three with the radiation
    fit `A_MAX` was measured with (`RADIATION_FIT_OF_A_MAX`)."""
    from bagwec.fmu.export import export_fmu
    from bagwec.workflow.case import assemble
    from tests.conftest import reference_path, scenario_path

    assert built_common_pole["method"] == RADIATION_FIT_OF_A_MAX
    paths = {"M": built_common_pole["path"]}
    folder = tmp_path_factory.mktemp("case_fmus")
    for case in ("U", "L"):
        model = assemble(scenario_path(case), hydro="bem", database=reference_path(case),
                         radiation_method=RADIATION_FIT_OF_A_MAX).nonlinear
        paths[case] = str(folder / f"case_{case}.fmu")
        export_fmu(model, paths[case], model_identifier=f"bagwec_{case}")
    return paths


def _assert_accurate(acc, path, amplitude, period, control=None):
    stop, dt = acc.duration(period), 0.025
    start = {"wave_amplitude": amplitude, "wave_period": period, "ramp_time": acc.RAMP}
    me = acc.model_exchange(path, start, stop, dt, control=control)
    assert me is not None, "Model Exchange left the valid range"
    cs = acc.co_simulation(path, start, stop, dt, control=control)
    err = acc.compare(cs, me, stop - 4 * period, stop, dt)
    assert not acc.misses(err), {k: f"{v:+.2%}" for k, v in err.items()}


def _assert_accurate_under(acc, path, amplitude, history, period=1.4, dt=0.025):
    """`_assert_accurate` with the pto_control ``history`` of `fmu_accuracy.histories`
    switching from t = 8 T (a communication point)."""
    stop = acc.duration(period)
    control = acc.histories(period, round(8 * period / dt) * dt, stop, dt)[history]
    _assert_accurate(acc, path, amplitude, period, control)


@pytest.mark.slow
@pytest.mark.parametrize("case,period", [
    ("U", 1.0), ("U", 1.4), ("U", 2.0), ("M", 1.0), ("M", 1.4),
    # M 2.0 s (90 % = 10.68 cm): tension 2.15 % before the two-sided output envelopes, 1.37 %
    ("M", 2.0), ("L", 1.0), ("L", 1.4), ("L", 2.0)])
def test_accuracy_at_90_percent_of_the_largest_valid_amplitude(case_fmus, case, period):
    """Regular waves at 90 % of the largest amplitude at which Model Exchange runs valid.
    The table is checked to be within 2 mm of this machine's limit: of the amplitudes
    1.25 mm above it (the bisection's invalid bracket) and 2 mm above it, not both run
    valid. The limit is ragged, so no single point above it is invalid everywhere: on a
    fresh install (numpy 2.4.6, scipy 1.17.1, 2026-12-24) U T 1.0 s ran valid at +1.25 mm and
    invalid at +2 mm, L T 1.0 s the reverse (a former check at +2 mm alone failed there),
    and validity at the edge also depends on the output interval (L T 1.0 s at +2 mm:
    valid with 0.05 s, invalid with 0.025 s). These passed before the output error test as
    well (689f398, except M T 1.4 s); the misses reported then (M 11 cm T 1.0 s, M 12 cm
    T 2.0 s, L 7 cm T 2.0 s) lie above 90 % of the largest valid amplitude (10.1, 10.6,
    6.5 cm)."""
    acc = _accuracy_module()
    a_max = A_MAX[case, period]
    stop = acc.duration(period)
    above = [acc.model_exchange(case_fmus[case], {"wave_amplitude": a_max + d,
                                                  "wave_period": period,
                                                  "ramp_time": acc.RAMP}, stop, 0.05)
             for d in (0.00125, 0.002)]
    assert any(run is None for run in above), f"valid at {a_max} + 1.25 mm and + 2 mm"
    _assert_accurate(acc, case_fmus[case], acc._down(0.9 * a_max), period)


@pytest.mark.slow
@pytest.mark.parametrize("period", [1.0, 1.4, 2.0])
def test_accuracy_small_wave_case_u(case_fmus, period):
    """Case U, 1 cm: on 689f398 p1 3.3 % and tension 2.9 % off at T 1.0 s (the absolute
    test on the scaled states missed the error of the small p1; the output test sees it);
    on 375d7f9 z_float 1.44 % off at T 1.4 s (the output test's amplitude scale, the
    envelope of the linearised outputs |C (x - x0)|, overstated the outputs; it is now half
    the sum of the envelopes of the outputs' own excursions above and below equilibrium)."""
    _assert_accurate(_accuracy_module(), case_fmus["U"], 0.01, period)


@pytest.mark.slow
@pytest.mark.parametrize("history", ["step up 1 -> 3", "step down 1 -> 0.3",
                                     "latching 0/1 every T/2"])
@pytest.mark.parametrize("amplitude", [0.01, 0.043])
def test_accuracy_under_pto_control_histories(case_fmus, history, amplitude):
    """Case M, T 1.4 s, 1 cm and half the largest valid amplitude: pto_control stepping up,
    down, and switching 0/1 every half period from t = 8 T. The mean power is compared as
    the absorbed energy (the power jumps at a switch; the switching times are
    communication points in both runs: a switch a rounding error before one made Model
    Exchange record that point after the switch, the former 0.5-56 % "power error")."""
    _assert_accurate_under(_accuracy_module(), case_fmus["M"], amplitude, history)


@pytest.mark.slow
@pytest.mark.parametrize("history,amplitude", [("step up 1 -> 3", 0.01),
                                               ("step down 1 -> 0.3", 0.0487)])
def test_accuracy_under_pto_control_histories_case_u(case_fmus, history, amplitude):
    """Case U, T 1.4 s, pto_control stepping up at 1 cm and down at half the largest valid
    amplitude (4.87 cm). On 375d7f9 z_float was 1.06 % off (step up) and p1 2.33 %, tension
    2.69 % (step down): the output test's amplitude scale, the envelope of the linearised
    outputs |C (x - x0)|, overstated the outputs and loosened the test."""
    _assert_accurate_under(_accuracy_module(), case_fmus["U"], amplitude, history)


@pytest.mark.slow
def test_reference_model_exchange_equals_an_independent_integrator(case_fmus):
    """The reference of these tests at a large amplitude under a pto_control step: Model
    Exchange of the FMU (fmpy's CVode on the FMU's C, rtol 1e-9) against the Python CasADi
    model under CasADi's CVODES (rtol 1e-10; the switch an integrator restart), case U,
    T 1.4 s, 90 % of the largest valid amplitude (8.77 cm), pto_control 1 -> 3 at 8 T.
    Measured: below 0.005 % in every quantity; Model Exchange at rtol 1e-6 is 0.07 % off in
    tension and at 1e-5 0.83 % (benchmarks/fmu_references.py), so the misses of
    Co-Simulation there (fmu/c/README.md, "Not met") are not errors of the reference."""
    import importlib.util

    from bagwec.workflow.case import assemble
    from tests.conftest import REPO, reference_path, scenario_path

    spec = importlib.util.spec_from_file_location(
        "fmu_references", REPO / "benchmarks" / "fmu_references.py")
    ref_module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ref_module)
    acc = _accuracy_module()
    period, dt, amplitude = 1.4, 0.025, acc._down(0.9 * A_MAX["U", 1.4])
    stop = acc.duration(period)
    control = acc.histories(period, round(8 * period / dt) * dt, stop, dt)["step up 1 -> 3"]
    model = assemble(scenario_path("U"), hydro="bem", database=reference_path("U"),
                     radiation_method=RADIATION_FIT_OF_A_MAX).nonlinear
    ref, limits, _t, _wall = ref_module.cvodes_reference(model, amplitude, period, stop, dt,
                                                         control, 1e-10, 1e-10, 0.0)
    assert np.all(limits >= 0)  # valid all along
    start = {"wave_amplitude": amplitude, "wave_period": period, "ramp_time": acc.RAMP}
    me = acc.model_exchange(case_fmus["U"], start, stop, dt, control=control)
    assert me is not None
    err = acc.compare(me, ref_module.communication_points(ref, dt), stop - 4 * period, stop, dt)
    assert all(abs(v) < 2e-4 for v in err.values()), {k: f"{v:+.3%}" for k, v in err.items()}


@pytest.mark.slow
@pytest.mark.parametrize("case,history", [("U", "step up 1 -> 3"), ("U", "step down 1 -> 0.3"),
                                          ("M", "step up 1 -> 3"),
                                          ("M", "latching 0/1 every T/2"),
                                          ("L", "step up 1 -> 3"),
                                          ("L", "latching 0/1 every T/2")])
def test_accuracy_under_pto_control_histories_at_90_percent(case_fmus, case, history):
    """pto_control histories at 90 % of the largest valid amplitude (T 1.4 s; U 8.77 cm,
    M 7.87 cm, L 3.93 cm) where Model Exchange stays valid (fmu/c/README.md). U stepping up
    was 5.17 % off in tension before the stage test of the step (the outputs at its two
    stages), 1.47 % with it (gated; 1.06 % ungated). M stepping up (tension 82.4 %, p1
    4.95 %) and latching (tension 7.37 %) missed the target on f1494aa, before the stiff
    fallback of the step (RODAS3 with the Jacobian at the current state, bagwec_step.c).
    L stepping up at 3.93 cm leaves the valid range: it is run at half the amplitude
    (2.18 cm)."""
    acc = _accuracy_module()
    fraction = 0.5 if (case, history) == ("L", "step up 1 -> 3") else 0.9
    _assert_accurate_under(acc, case_fmus[case], acc._down(fraction * A_MAX[case, 1.4]), history)
