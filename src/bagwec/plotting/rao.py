"""The paper's figure 10 layout of linear responses (``bagwec rao --plot``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["plot_figure10"]


def plot_figure10(datasets, path) -> Path:
    """Paper figure 10 layout: one column per case; rows RAOs, pressure RAOs, phase
    difference, capture width with the lambda/2pi and Budal bounds.

    ``datasets``: `bagwec.frequency.response.response_dataset` results (``bagwec rao``
    draws it with ``--plot``). Returns the file written.
    """
    if len(datasets) == 0:
        raise ValueError("datasets: must hold at least one response Dataset")
    plt = pyplot()
    ncol = len(datasets)
    fig, axes = plt.subplots(4, ncol, figsize=(3.6 * ncol, 10), squeeze=False, sharex=True)
    for j, ds in enumerate(datasets):
        t = ds["period"].values
        order = np.argsort(t)
        t = t[order]
        ax = axes[0, j]
        ax.plot(t, ds["top_rao"].values[order], "k-", label="top (float)")
        ax.plot(t, ds["bottom_rao"].values[order], "k--", label="bottom (cylinder)")
        pto = ("optimal PTO" if ds.attrs["optimal_pto"]
               else f"{ds.attrs['pto_tubes']} tubes")
        ax.set_title(f"case {ds.attrs['case']} ({ds.attrs['tanks']}, {pto})")
        ax.set_ylabel("RAO [m/m]")
        ax.legend(fontsize=7)
        ax = axes[1, j]
        ax.plot(t, ds["p1_rao"].values[order], "k-", label="V1")
        ax.plot(t, ds["p2_rao"].values[order], "k--", label="V2")
        ax.set_ylabel("pressure RAO [m/m]")
        ax.legend(fontsize=7)
        ax = axes[2, j]
        ax.plot(t, ds["pressure_phase_difference"].values[order], "k-")
        ax.set_ylabel("phase p1 - p2 [rad]")
        ax = axes[3, j]
        ax.plot(t, ds["capture_width"].values[order], "k-", label="device")
        ax.plot(t, ds["bound_lambda_2pi"].values[order], "k:", label=r"$\lambda/2\pi$")
        ax.plot(t, ds["bound_budal"].values[order], "k-.", lw=0.8, label="Budal")
        ax.plot(t, ds["rigid_capture_width_resonance"].values[order], color="0.6",
                label="rigid, B(res)")
        ax.plot(t, ds["rigid_capture_width_optimal"].values[order], "--", color="0.6",
                label="rigid, optimal")
        # high enough to show where the descending Budal bound enters
        top = max(1.3 * max(float(ds["capture_width"].max()),
                            float(ds["rigid_capture_width_optimal"].max())),
                  1.15 * float(ds["bound_budal"].min()))
        ax.set_ylim(0, top if top > 0 else 1.0)
        ax.set_ylabel("capture width [m]")
        ax.set_xlabel("period [s]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)
