"""plotting.run: the run folder's figures say what they draw, with units on every axis.

Unit tests build `timeseries_figure` from synthetic time series (a duck-typed outcome);
the integration test inspects every figure of a real short run without FMU.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from bagwec.plotting.run import timeseries_figure
from bagwec.plotting.save import pyplot
from tests.conftest import SCENARIOS
from tests.plotting.helpers import (
    axis_labels_without_unit,
    labelled_lines,
    legend_labels,
    visible_fraction,
)

NAMES = ("eta", "z_top", "z_bottom", "p1", "p2", "pto_power")


def _series(scale=1.0):
    t = np.arange(0.0, 40.0, 0.05)
    return xr.Dataset({name: ("time", scale * (k + 1) * 1e-3 * np.sin(4 * t + k))
                       for k, name in enumerate(NAMES)}, coords={"time": t})


def _outcome(fmu, fmu_status):
    sea = SimpleNamespace(label="regular A 0.005 m T 1.4 s", kind="regular")
    s = SimpleNamespace(sea=sea, nonlinear=_series(), fmu=fmu, fmu_status=fmu_status)
    water = SimpleNamespace(rho_g=9810.0)
    return SimpleNamespace(scenario=SimpleNamespace(name="M", device=SimpleNamespace(
        water=water)), seas=[s])


def test_timeseries_without_fmu_does_not_claim_one():
    fig = timeseries_figure(_outcome(None, "not run"))
    title = fig._suptitle.get_text()
    assert "dashed" not in title and "FMU not run" in title
    assert "nonlinear model" in title
    for ax in fig.axes:
        labels = legend_labels(ax)
        assert labels and all(label.endswith(", nonlinear") for label in labels)
    assert axis_labels_without_unit(fig) == []
    pyplot().close(fig)
    # a failed FMU says why in the title
    fig = timeseries_figure(_outcome(None, "failed: gcc missing"))
    assert "FMU failed: gcc missing" in fig._suptitle.get_text()
    pyplot().close(fig)


def test_timeseries_fmu_lines_are_told_apart():
    fig = timeseries_figure(_outcome(_series(1.001), "ok"))
    assert "FMU (thin dashed/dotted" in fig._suptitle.get_text()
    heave = fig.axes[1]
    lines = labelled_lines(heave)
    assert legend_labels(heave) == list(lines)
    top_n, bot_n = lines["top (float), nonlinear"], lines["bottom (cylinder), nonlinear"]
    top_f, bot_f = lines["top (float), FMU"], lines["bottom (cylinder), FMU"]
    # the two FMU lines: different colour and dash; each unlike its nonlinear line
    assert top_f.get_color() != bot_f.get_color()
    assert top_f.get_linestyle() != bot_f.get_linestyle()
    for nl, fm in ((top_n, top_f), (bot_n, bot_f)):
        assert nl.get_color() != fm.get_color()
        assert nl.get_linestyle() == "-" and fm.get_linestyle() in ("--", ":")
        assert fm.get_linewidth() < nl.get_linewidth()  # thin on wide: both stay visible
        assert fm.get_zorder() >= nl.get_zorder()
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "wave elevation [mm]", "heave [mm]", "dynamic pressure [mm of water]", "PTO power [W]"]
    assert fig.axes[-1].get_xlabel() == "time [s]"
    # the last 30 s only, in mm
    assert top_n.get_xdata()[0] == pytest.approx(39.95 - 30.0, abs=0.06)
    assert np.max(np.abs(top_n.get_ydata())) == pytest.approx(2.0, rel=1e-3)
    pyplot().close(fig)


@pytest.fixture(scope="module")
def short_run_without_fmu(tmp_path_factory):
    from bagwec.workflow.run import run

    out = tmp_path_factory.mktemp("run_nofmu")
    return run(SCENARIOS / "default.toml", out, shorten=True, overrides={"fmu": False},
               stream=None, plots=False)


@pytest.mark.integration
def test_every_figure_of_a_run_without_fmu(short_run_without_fmu):
    from bagwec.plotting import run as plots
    from bagwec.plotting.radiation import fit_figure

    outcome = short_run_without_fmu
    assert outcome.seas[0].fmu is None
    figures = {"shape": plots.shape_figure(outcome), "raos": plots.raos_figure(outcome),
               "timeseries": plots.timeseries_figure(outcome),
               "spectra": plots.spectra_figure(outcome), "fit": fit_figure(outcome.fit)}
    for name, fig in figures.items():
        assert axis_labels_without_unit(fig) == [], name
        # nothing drawn or labelled as FMU; a title may only say that it did not run
        texts = [fig._suptitle.get_text() if fig._suptitle else ""]
        texts += [t for ax in fig.axes for t in legend_labels(ax) + [ax.get_title()]]
        texts = [t.replace("FMU not run", "") for t in texts]
        assert not any("FMU" in t or "fmu" in t for t in texts), (name, texts)
    cw = figures["raos"].axes[5]
    assert cw.get_ylabel() == "capture width [m]"
    lines = labelled_lines(cw)
    for bound in (r"bound $\lambda/2\pi$", "Budal bound"):
        assert 0 < visible_fraction(lines[bound], cw) < 1, bound
    assert "nonlinear model (FMU not run)" in figures["timeseries"]._suptitle.get_text()
    for fig in figures.values():
        pyplot().close(fig)
    files = plots.write_plots(outcome)
    assert sorted(files) == ["fit", "raos", "shape", "spectra", "timeseries_plot"]
    assert all(p.stat().st_size > 0 for p in files.values())
