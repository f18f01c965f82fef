"""``bagwec control``: JSON keys and units, the plot, and every bad input (exit 2).

Run in-process through `bagwec.cli.main.main`. The bad inputs are refused before the
nonlinear model is built or any run made. The ``optimal`` strategy is the periodic bound of
`bagwec.timedomain.optimal`.
"""

from __future__ import annotations

import json
import math

import pytest

from bagwec.cli.main import main
from tests.conftest import SCENARIOS

CASE_M = str(SCENARIOS / "case_M.toml")
REGULAR = ["--wave", "regular", "--amplitude", "0.005", "--period", "2.0"]


def _run(capsys, *argv):
    status = main(["control", CASE_M, *argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("argv, fragments", [
    (["--strategy", "latching", *REGULAR, "--g-max", "0"], ["--g-max = 0.0", "> 0"]),
    (["--strategy", "latching", *REGULAR, "--g-max=-1e-5"], ["--g-max = -1e-05"]),
    (["--strategy", "latching", *REGULAR, "--g-on", "1e-3"],
     ["--g-on = 0.001", "must be in (0, g_max = 2.57576e-05]"]),
    (["--strategy", "constant", *REGULAR, "--g-on", "0"], ["--g-on = 0.0"]),
    (["--strategy", "latching", *REGULAR, "--hold", "4.5"],
     ["--hold = 4.5", "[0, 2 T = 4]"]),
    (["--strategy", "declutching", *REGULAR, "--free=-0.1"], ["--free = -0.1"]),
    (["--strategy", "latching", *REGULAR, "--free", "0.1"],
     ["--free = 0.1", "not a parameter of strategy latching"]),
    (["--strategy", "constant", *REGULAR, "--hold", "0.1"], ["--hold = 0.1", "constant"]),
    (["--strategy", "latching", *REGULAR, "--control-interval", "0.5"],
     ["--control-interval = 0.5", "(0, T / 10 = 0.2]"]),
    (["--strategy", "latching", *REGULAR, "--control-interval", "0"],
     ["--control-interval = 0.0"]),
    (["--strategy", "latching", "--wave", "regular", "--period", "12"],
     ["--period = 12.0", "must be in"]),
    (["--strategy", "latching", *REGULAR, "--hs", "0.02"], ["--hs", "regular"]),
    (["--strategy", "latching", *REGULAR, "--duration=-3"], ["--duration = -3.0"]),
    (["--strategy", "latching", *REGULAR, "--plot", "out.unknownsuffix"], ["--plot"]),
])
def test_bad_input_exits_2_with_a_clear_message(capsys, argv, fragments):
    status, _, err = _run(capsys, *argv)
    assert status == 2, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


def test_period_outside_the_bem_band_is_bad_input(tmp_path, capsys):
    """A database that stops at 4 rad/s: T = 1 s (6.3 rad/s) is outside its band."""
    import xarray as xr

    from tests.conftest import reference_path

    path = tmp_path / "narrow.nc"
    with xr.open_dataset(reference_path("M")) as ds:
        ds.sel(omega=ds["omega"].values[ds["omega"].values <= 4.0]).to_netcdf(path)
    status, _, err = _run(capsys, "--strategy", "constant", "--wave", "regular",
                          "--amplitude", "0.005", "--period", "1.0", "--database", str(path))
    assert status == 2, err
    assert "--period = 1: outside the BEM band" in err and "rad/s" in err


@pytest.mark.integration
def test_json_keys_units_and_plot(tmp_path, capsys):
    plot = tmp_path / "control.png"
    status, out, err = _run(capsys, "--strategy", "latching", *REGULAR, "--g-on", "2.5e-5",
                            "--hold", "0.36", "--duration", "14", "--json", "--plot",
                            str(plot))
    assert status == 0, err
    data = json.loads(out)
    for key in ("strategy", "mean_power_W", "reference_power_W", "gain", "status",
                "g_on_m3_per_s_Pa", "hold_s", "control_interval_s", "g_max_m3_per_s_Pa",
                "reference_g_m3_per_s_Pa", "linear_mean_power_W", "window_s", "tuned"):
        assert key in data, key
    assert data["strategy"] == "latching" and data["status"] == "ok"
    assert data["tuned"] == []
    assert data["g_on_m3_per_s_Pa"] == 2.5e-5 and data["hold_s"] == 0.36
    assert data["control_interval_s"] == 0.01
    assert math.isclose(data["gain"], data["mean_power_W"] / data["reference_power_W"])
    assert data["window_s"] == pytest.approx(6.0)  # whole periods of the second half
    assert data["gain"] > 1.2  # off resonance (T = 2 s): latching gains (1.66 at 1 cm)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.integration
def test_constant_default_is_the_best_constant_conductance(capsys):
    """Without --g-on the constant strategy is the reference itself: gain 1, said tuned."""
    status, out, err = _run(capsys, "--strategy", "constant", *REGULAR, "--duration", "8",
                            "--json")
    assert status == 0, err
    data = json.loads(out)
    assert data["tuned"] == ["g_on"]
    assert data["g_on_m3_per_s_Pa"] == data["reference_g_m3_per_s_Pa"]
    assert data["gain"] == 1.0


@pytest.mark.slow
def test_optimal_strategy_bounds_the_causal_ones(capsys):
    """The optimal periodic g(t) of a 5 mm wave at T = 2 s: at least the best constant
    conductance, at most the lambda/2pi bound, and status ok."""
    from bagwec.frequency.bounds import incident_power_flux, lambda_over_2pi_bound

    status, out, err = _run(capsys, "--strategy", "optimal", *REGULAR, "--duration", "20",
                            "--json")
    assert status == 0, err
    data = json.loads(out)
    assert data["strategy"] == "optimal" and data["status"] == "ok"
    assert data["mean_power_W"] >= 0.99 * data["reference_power_W"]
    omega = 2 * math.pi / 2.0
    bound = float(incident_power_flux(omega, 3.0, amplitude=0.005)
                  * lambda_over_2pi_bound(omega, 3.0))
    assert data["mean_power_W"] <= bound


@pytest.mark.slow
def test_optimal_bound_of_an_irregular_sea_over_its_own_window(capsys):
    """``--strategy optimal`` in a JONSWAP sea: the non-causal bound on [ramp + 10 s,
    duration] (here 1.5 s, 19 IPOPT iterations, ~45 s) against the best constant
    conductance over the SAME window from the same state (measured by the horizon test in
    tests/timedomain/test_optimal.py on this sea: gain 1.068 over the interior constant
    optimum; the constant here is the linear optimum at Tp, so the gain is at least that)."""
    status, out, err = _run(capsys, "--strategy", "optimal", "--wave", "jonswap", "--hs",
                            "0.01", "--tp", "1.6", "--seed", "3", "--ramp", "10",
                            "--duration", "21.5", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert data["strategy"] == "optimal" and data["status"] == "ok"
    assert data["window_s"] == pytest.approx(1.5)
    assert data["reference_power_W"] == data["horizon_reference_power_W"]
    assert data["gain"] >= 1.0


@pytest.mark.integration
def test_a_run_stopped_at_a_validity_limit_exits_1_and_says_which(capsys):
    """A 15 cm wave slackens the tendon within seconds (measured: tendon_slack in both the
    latched and the reference run): exit 1, the limit named, the status not "ok"."""
    status, out, err = _run(capsys, "--strategy", "latching", "--wave", "regular",
                            "--amplitude", "0.15", "--period", "1.4", "--ramp", "1.4",
                            "--duration", "6", "--g-on", "2.5e-5", "--hold", "0.2", "--json")
    assert status == 1, err
    data = json.loads(out)
    assert data["status"] == "limit" and data["limit"] == "tendon_slack"
    assert data["reference_status"] == "limit"
