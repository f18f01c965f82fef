"""plotting.statics: the trajectory figure draws the scenario's own case wherever it lives."""

from __future__ import annotations

import pytest

from bagwec.plotting.save import pyplot
from bagwec.plotting.statics import trajectory_figure
from tests.conftest import SCENARIOS, load_case, solve_equilibrium
from tests.plotting.helpers import axis_labels_without_unit, labelled_lines, legend_labels


@pytest.fixture(scope="module")
def traj():
    from bagwec.statics.trajectory import trajectory

    return trajectory(load_case("M").device)


def test_a_case_alone_is_drawn_and_the_title_says_so(traj, tmp_path):
    eq = solve_equilibrium("M")
    fig = trajectory_figure(traj, scenario_dir=tmp_path, case=eq)  # no case files there
    ax, ax2 = fig.axes
    assert list(labelled_lines(ax2)) == ["M: 11.16 L"]
    assert ax2.get_title() == "mean bag shape of case M"
    assert "M (middle)" in legend_labels(ax)
    star = labelled_lines(ax)["M (middle)"]
    assert star.get_marker() == "*"
    assert list(star.get_xdata()) == [pytest.approx(eq.pressure_m)] * 2
    assert axis_labels_without_unit(fig) == []
    pyplot().close(fig)


def test_the_case_files_beside_it_are_added_once(traj):
    fig = trajectory_figure(traj, scenario_dir=SCENARIOS, case=solve_equilibrium("M"))
    shapes = list(labelled_lines(fig.axes[1]))
    assert shapes[0] == "M: 11.16 L (this file)"
    assert sorted(s.split(":")[0] for s in shapes) == ["L", "M", "M1", "M2", "M3", "U"]
    assert "this file" in fig.axes[1].get_title()
    pyplot().close(fig)


def test_a_deflated_case_is_drawn_but_not_put_on_the_trajectory(traj, tmp_path):
    fig = trajectory_figure(traj, scenario_dir=tmp_path, case=solve_equilibrium("deflated"))
    ax, ax2 = fig.axes
    assert list(labelled_lines(ax2)) == [
        "deflated: 0.00 L, not on the trajectory (no bag pressure)"]
    assert not any(label.startswith("deflated") for label in legend_labels(ax))
    pyplot().close(fig)


def test_nothing_to_draw_is_said(traj, tmp_path):
    fig = trajectory_figure(traj, scenario_dir=tmp_path)
    assert fig.axes[1].get_title() == "no case to draw"
    pyplot().close(fig)


def test_cli_trajectory_plot_of_a_case_file_outside_scenarios(tmp_path, monkeypatch):
    """`bagwec trajectory --plot` of a file with no case files beside it (issue 15)."""
    from bagwec.cli.main import main
    from bagwec.plotting import statics

    text = (SCENARIOS / "case_M.toml").read_text()
    own = tmp_path / "mine.toml"
    own.write_text(text.replace('device = "device.toml"',
                                f'device = "{(SCENARIOS / "device.toml").as_posix()}"')
                   .replace('name = "M"', 'name = "mine"'))
    drawn = []
    real_save = statics.save_figure

    def keep(fig, path):
        drawn.append([labelled_lines(ax) for ax in fig.axes])
        return real_save(fig, path)

    monkeypatch.setattr(statics, "save_figure", keep)
    assert main(["trajectory", str(own), "--plot", str(tmp_path / "t.png")]) == 0
    assert (tmp_path / "t.png").stat().st_size > 0
    (left, right), = drawn
    assert list(right) == ["mine: 11.16 L"]
    assert "mine (middle)" in left
