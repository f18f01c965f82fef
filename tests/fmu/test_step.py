"""The Co-Simulation step (bagwec_step.c) and the doStep rules against Model Exchange.

Uses the session FMU of tests/fmu/test_export.py (case M, BEM database, radiation fit).
"""

import numpy as np
import pytest

from tests.fmu.test_export import _slave, _start, built  # noqa: F401  (session fixture)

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
    # the events add rows at the switching times: keep the last row of every grid time
    grid = np.arange(round(stop / dt) + 1) * dt
    t = res["time"]
    idx = [np.flatnonzero(np.abs(t - g) < 1e-9)[-1] for g in grid]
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


