"""plotting.save: the one figure writer, and the plots that moved onto it."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from bagwec.plotting.save import DPI, pyplot, save_figure

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _figure(width=2.0, height=1.0):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(width, height))
    ax.plot([0, 1], [0, 1])
    return fig


def test_save_figure_writes_png_creates_folder_and_closes(tmp_path):
    plt = pyplot()
    assert plt.get_backend().lower() == "agg"
    fig = _figure()
    path = save_figure(fig, tmp_path / "a" / "b" / "line.png")
    assert path == tmp_path / "a" / "b" / "line.png"
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert not plt.fignum_exists(fig.number)


def test_the_dpi_sets_the_pixel_size(tmp_path):
    plt = pyplot()
    heights = []
    for dpi in (DPI, 2 * DPI):
        fig = _figure(4.0, 3.0)
        heights.append(plt.imread(save_figure(fig, tmp_path / f"{dpi}.png", dpi=dpi)).shape[0])
    # tight bounding box: a little under 3 in x dpi, and twice as many pixels at twice the dpi
    assert 0.8 * 3 * DPI < heights[0] <= 3 * DPI
    assert heights[1] == pytest.approx(2 * heights[0], abs=2)


def test_a_folder_is_not_a_file_and_the_figure_is_closed_anyway(tmp_path):
    plt = pyplot()
    fig = _figure()
    with pytest.raises(ValueError, match=re.escape(f"path = '{tmp_path}': is a folder")):
        save_figure(fig, tmp_path)
    assert not plt.fignum_exists(fig.number)
    with pytest.raises(ValueError, match="dpi = 0: must be > 0"):
        save_figure(_figure(), tmp_path / "x.png", dpi=0)
    assert not (tmp_path / "x.png").exists()


def test_plot_fit_writes_through_save_figure(tmp_path):
    from bagwec.plotting.radiation import plot_fit
    from bagwec.timedomain import radiation as rad
    from bagwec.timedomain.vectorfit import section_response

    omega = np.linspace(0.3, 15.0, 120)
    alpha, beta, gamma = np.array([3.0]), np.array([16.0]), np.array([[[50.0]]])
    k = np.einsum("wk,kij->wij", section_response(omega, alpha, beta), gamma)
    a_inf = np.array([[80.0]])
    fit = rad.fit_radiation(omega, a_inf[None] + k.imag / omega[:, None, None], k.real, a_inf)
    path = plot_fit(fit, tmp_path / "fit" / "fit.png")
    assert path.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(ValueError, match="n_pairs = 0: must be an integer >= 1"):
        plot_fit(fit, tmp_path / "none.png", n_pairs=0)


def test_plot_figure10_from_committed_databases(tmp_path, scenario_dir):
    from bagwec.config.scenario import load_scenario
    from bagwec.frequency.response import scenario_response
    from bagwec.hydro.bem import load_database, reference_dir
    from bagwec.plotting.rao import plot_figure10

    w = 2 * math.pi / np.linspace(0.8, 2.5, 8)
    datasets = [scenario_response(load_scenario(scenario_dir / f"case_{name}.toml"),
                                  load_database(reference_dir() / f"hydro_{name}.nc"), w)
                for name in ("M", "L")]
    path = plot_figure10(datasets, tmp_path / "fig10.png")
    image = pyplot().imread(path)
    assert image.shape[1] > image.shape[0] * 0.5  # two columns side by side
    with pytest.raises(ValueError, match="datasets: must hold at least one"):
        plot_figure10([], tmp_path / "empty.png")
