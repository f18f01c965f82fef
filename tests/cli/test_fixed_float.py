"""``bagwec fixed-float``: bad input (exit 2, before any BEM) and one short run end to end."""

from __future__ import annotations

import json

import pytest

from bagwec.cli.main import main
from tests.conftest import SCENARIOS

CASE_M = str(SCENARIOS / "case_M.toml")


@pytest.fixture(autouse=True)
def _own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))


@pytest.mark.parametrize("options, message", [
    (["--top-depth", "0.2"], "--top-depth = 0.2: fixed_float.top_depth = 0.2: must be in "
     "(0.3602, 1.11) [m] (the float's cone must cut the water line"),
    (["--top-depth", "1.5"], "--top-depth = 1.5: fixed_float.top_depth = 1.5: must be in"),
    (["--tanks", "1+x"], "tanks = '1+x': must be 'n1+n2'"),
    (["--tanks", "0+3"], "Case.tanks_v1 = 0: must be >= 1"),
    (["--tubes", "0"], "--tubes = 0: must be >= 1"),
    (["--points", "2"], "--points = 2: must be in 3..200"),
    (["--plot", "x.unknown"], "--plot = 'x.unknown': suffix '.unknown' is not a figure format"),
])
def test_bad_input_exits_2_naming_the_option(options, message, capsys):
    status = main(["fixed-float", CASE_M, "--quiet", *options])
    err = capsys.readouterr().err
    assert status == 2, err
    assert message in err, err


@pytest.mark.slow
def test_short_run_json_and_plot(tmp_path, capsys):
    """Three points of the deflation with the coarse mesh (about a minute): keys with units,
    the figure written, the period between the deflation's ends the longest."""
    plot = tmp_path / "ff.png"
    status = main(["fixed-float", CASE_M, "--quiet", "--points", "3", "--json",
                   "--plot", str(plot)])
    out = json.loads(capsys.readouterr().out)
    assert status == 0
    assert plot.stat().st_size > 10_000
    from bagwec.cli.fixed_float import JSON_KEYS

    assert list(out) == list(JSON_KEYS)
    for key in ("bag_volume_L", "pressure_m", "natural_period_s", "peak_response_m_per_N",
                "static_stiffness_N_per_m"):
        assert len(out[key]) == 3
    v, t = out["bag_volume_L"], out["natural_period_s"]
    assert v[0] > v[1] > v[2] == pytest.approx(2.5)
    assert t[1] > max(t[0], t[2])  # the middle of the deflation: the longest period
    assert out["rises_then_falls"] is True
    assert out["tanks"] == "1+3" and out["tubes"] == 9 and out["top_depth_m"] == 1.0
    assert 1.1 < out["deflated_natural_period_s"] < 1.3
