"""FMI 3.0 at a validity limit of the model, as the FMI 2.0 FMU: Model Exchange is stopped by
fmi3CompletedIntegratorStep (needsCompletedIntegratorStep), Co-Simulation returns with
terminateSimulation, the state and lastSuccessfulTime at the last internal step inside the
limits, and earlyReturn when the importer allows it (FMI 3.0, fmi3DoStep)."""

import zipfile

import numpy as np
import pytest

from tests.fmu.conftest import LIMIT_WAVE

pytestmark = pytest.mark.integration


def _run(path, messages, **kw):
    from fmpy import simulate_fmu

    def logger(*args):  # FMI 2: (env, instance, status, category, message); FMI 3: no instance
        messages.append(args[-1].decode())

    return simulate_fmu(path, stop_time=30.0, start_values=LIMIT_WAVE, output=["z_float", "p1"],
                        logger=logger, **kw)


def test_fmi3_model_exchange_needs_completed_integrator_step(strip_fmus):
    """Before: no needsCompletedIntegratorStep, fmpy never called fmi3CompletedIntegratorStep
    and CVode failed (mxstep at 1.43 s) past the limit without a message."""
    with zipfile.ZipFile(strip_fmus[3]) as zf:
        xml = zf.read("modelDescription.xml").decode()
    me = xml[xml.index("<ModelExchange"):xml.index("/>", xml.index("<ModelExchange"))]
    assert 'needsCompletedIntegratorStep="true"' in me
    messages = []
    res = _run(strip_fmus[3], messages, fmi_type="ModelExchange", relative_tolerance=1e-9,
               output_interval=0.05)
    assert 1.0 < res["time"][-1] < 2.0
    assert any("validity limit float_submerged" in m for m in messages), messages
    # FMI 2.0 (event indicators) stops at the same limit, within a sample
    messages2 = []
    res2 = _run(strip_fmus[2], messages2, fmi_type="ModelExchange", relative_tolerance=1e-9,
                output_interval=0.05)
    assert abs(res2["time"][-1] - res["time"][-1]) <= 0.05 + 1e-9
    assert any("validity limit float_submerged" in m for m in messages2)


def test_fmi3_event_indicators_are_the_limits(strip_fmus):
    """The validity limits are FMI 3.0 event indicators (variables limit_<name>), as in FMI
    2.0: fmpy's CVode locates the crossing and stops where the FMI 2.0 run stops, with the
    same state (before: no event indicators)."""
    from fmpy import read_model_description

    from bagwec.fmu.description import VR
    from bagwec.timedomain.model import LIMIT_NAMES

    md = read_model_description(strip_fmus[3])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert [vr[f"limit_{n}"] for n in LIMIT_NAMES] == [VR["lim0"] + j
                                                      for j in range(len(LIMIT_NAMES))]
    assert [e.variable.name for e in md.eventIndicators] == [f"limit_{n}" for n in LIMIT_NAMES]
    kw = {"fmi_type": "ModelExchange", "relative_tolerance": 1e-9, "output_interval": 0.05,
          "record_events": True}
    runs = [_run(strip_fmus[v], [], **kw) for v in (2, 3)]
    assert runs[1]["time"][-1] == pytest.approx(runs[0]["time"][-1], abs=1e-9)
    for name in ("z_float", "p1"):
        assert np.allclose(runs[1][name], runs[0][name], rtol=1e-9, atol=0.0), name
    # the limit functions read as variables equal the indicators
    from fmpy import simulate_fmu

    res = simulate_fmu(strip_fmus[3], stop_time=0.5, output_interval=0.1,
                       output=["z_float"] + [f"limit_{n}" for n in LIMIT_NAMES])
    assert all(np.all(res[f"limit_{n}"] >= 0) for n in LIMIT_NAMES)


def test_fmi3_cosimulation_returns_at_the_last_valid_internal_step(strip_fmus):
    """Communication steps of 0.5 s (20 internal steps of 0.025 s): the run ends at the last
    internal step inside the limits (1.1 s, where steps of one internal step stop too) with
    that state. Before: lastSuccessfulTime was the start of the step (1.0 s), earlyReturn
    false, so fmpy recorded the state of 1.0 s at 1.5 s."""
    messages = []
    coarse = _run(strip_fmus[3], messages, fmi_type="CoSimulation", output_interval=0.5,
                  early_return_allowed=True)
    fine = _run(strip_fmus[2], [], fmi_type="CoSimulation", output_interval=0.025)
    # FMI 2.0, one internal step per communication step: fmpy records fmi2LastSuccessfulTime
    t_last = fine["time"][-1]
    assert 1.0 < t_last < 1.5
    assert coarse["time"][-1] == pytest.approx(t_last, abs=1e-9)
    for name in ("z_float", "p1"):  # 1e-9: the two time grids round apart (2e-12 seen)
        assert np.isclose(coarse[name][-1], fine[name][-1], rtol=1e-9, atol=0.0), name
    # one message, of the internal step
    limit = [m for m in messages if "validity limit" in m]
    assert len(limit) == 1 and f"terminated at {t_last:.9g} s" in limit[0], limit


def test_fmi3_do_step_flags(strip_fmus):
    """fmi3DoStep over the limit: fmi3OK, terminateSimulation, lastSuccessfulTime at the last
    valid internal step; earlyReturn only if the importer allowed it; then fmi3Terminate."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(strip_fmus[3])
    assert md.coSimulation.mightReturnEarlyFromDoStep
    unzipped = extract(strip_fmus[3])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    for allowed in (True, False):
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a")
        fmu.instantiate(earlyReturnAllowed=allowed)
        fmu.enterInitializationMode(startTime=0.0)
        fmu.setFloat64([vr[k] for k in LIMIT_WAVE], list(LIMIT_WAVE.values()))
        fmu.exitInitializationMode()
        event, terminate, early, last = fmu.doStep(0.0, 1.0)
        assert (event, terminate, early, last) == (False, False, False, 1.0)
        event, terminate, early, last = fmu.doStep(1.0, 1.0)
        assert terminate and not event and early == allowed, (event, terminate, early, last)
        assert 1.0 < last < 1.5
        fmu.terminate()
        fmu.freeInstance()
