"""plotting.rao: the capture-width panel with both bounds, and the figure-10 layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bagwec.plotting.rao import (
    CAPTURE_WIDTH_LABEL,
    capture_width_top,
    draw_capture_width,
    figure10,
)
from bagwec.plotting.save import pyplot
from tests.plotting.helpers import (
    axis_labels_without_unit,
    labelled_lines,
    legend_labels,
    visible_fraction,
)

LAMBDA = r"bound $\lambda/2\pi$"


def _bounds(period):
    lam = 9.81 * period**2 / (4 * math.pi**2)  # rising
    budal = 3.0 / period**3  # falling
    return lam, budal


def test_the_top_shows_the_lower_envelope_of_the_bounds():
    t = np.linspace(0.6, 3.0, 50)
    lam, budal = _bounds(t)
    device = 0.3 * np.exp(-((t - 1.3) / 0.3) ** 2)
    top = capture_width_top([device], [lam, budal])
    envelope = np.minimum(lam, budal)
    assert top == pytest.approx(1.1 * envelope.max())
    assert top > 1.3 * device.max()
    # a device curve above the bounds sets the top instead; nothing positive gives 1
    assert capture_width_top([10 * device], [lam, budal]) == pytest.approx(13 * device.max())
    assert capture_width_top([np.zeros(3)], []) == 1.0
    assert capture_width_top([np.array([np.nan, 0.2])], [np.array([np.inf, 0.1])]) == \
        pytest.approx(0.26)


def test_both_bounds_are_on_the_axes_where_they_bind():
    plt = pyplot()
    fig, ax = plt.subplots()
    t = np.linspace(0.6, 3.0, 50)
    lam, budal = _bounds(t)
    top = draw_capture_width(ax, t[::-1], 0.2 * np.ones(50), lam[::-1], budal[::-1])
    assert ax.get_ylim() == (0.0, top)
    assert ax.get_ylabel() == CAPTURE_WIDTH_LABEL == "capture width [m]"
    lines = labelled_lines(ax)
    assert set(lines) == {"device", LAMBDA, "Budal bound"}
    for name in (LAMBDA, "Budal bound"):
        assert visible_fraction(lines[name], ax) > 0.2, name
    assert np.all(np.diff(lines["device"].get_xdata()) > 0)  # drawn by increasing period
    plt.close(fig)


def test_a_bound_wholly_above_the_axes_says_so_in_its_label():
    plt = pyplot()
    fig, ax = plt.subplots()
    t = np.linspace(0.6, 3.0, 50)
    lam, _ = _bounds(t)
    draw_capture_width(ax, t, 0.1 * np.ones(50), lam, 100.0 + 0 * t)  # Budal far above
    ax.legend()
    assert "Budal bound (above the axes)" in legend_labels(ax)
    assert LAMBDA in legend_labels(ax)
    plt.close(fig)


def test_figure10_labels_units_and_bounds(scenario_dir):
    from bagwec.config.scenario import load_scenario
    from bagwec.frequency.response import scenario_response
    from bagwec.hydro.bem import load_database, reference_dir

    w = 2 * math.pi / np.linspace(0.6, 3.0, 60)
    datasets = [scenario_response(load_scenario(scenario_dir / f"case_{name}.toml"),
                                  load_database(reference_dir() / f"hydro_{name}.nc"), w)
                for name in ("M", "U")]
    fig = figure10(datasets)
    axes = np.array(fig.axes).reshape(4, 2)
    assert axis_labels_without_unit(fig) == []
    for ax in axes[3]:
        assert ax.get_ylabel() == "capture width [m]"
        lines = labelled_lines(ax)
        assert {"device", LAMBDA, "Budal bound", "rigid, optimal"} <= set(lines)
        # case M and U, 0.6-3 s: lambda/2pi binds at short periods, Budal at long ones
        for name in (LAMBDA, "Budal bound"):
            assert 0 < visible_fraction(lines[name], ax) < 1, name
    assert [ax.get_ylabel() for ax in axes[:, 0]] == [
        "heave RAO [m/m]", "pressure RAO [m of water / m]", "phase p1 - p2 [rad]",
        "capture width [m]"]
    pyplot().close(fig)
