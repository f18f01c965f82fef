"""The figure of ``bagwec control --plot``: g(t), p1 - p2 and the float motion.

`control_figure` draws the last two periods of a controlled run (and of the best constant
conductance in the same sea, dashed, when given): the PTO conductance g(t) (piecewise
constant, drawn as steps), the pressure difference p1 - p2 and the float heave.
"""

from __future__ import annotations

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["control_figure", "plot_control"]


def _last(ds, span):
    t = ds["time"].values
    keep = t >= t[-1] - span - 1e-9
    return ds.isel(time=np.flatnonzero(keep))


def control_figure(ds, period: float, *, reference=None, title: str = ""):
    """Three stacked axes over the last two periods: g [m3/(s Pa)], p1 - p2 [Pa], z_float [m].

    Parameters
    ----------
    ds : xarray.Dataset
        A controlled run (`bagwec.timedomain.control.simulate_controlled`): ``time``,
        ``pto_conductance``, ``p1``, ``p2``, ``z_float``.
    period : float
        Wave period (Tp for an irregular sea) [s].
    reference : xarray.Dataset, optional
        The constant-conductance run of the same sea, drawn dashed.
    """
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    runs = [(ds, "controlled", "-", "tab:blue")]
    if reference is not None:
        runs.append((reference, "best constant g", "--", "0.4"))
    for run, label, style, color in runs:
        part = _last(run, 2 * period)
        t = part["time"].values
        axes[0].step(t, part["pto_conductance"].values * 1e6, where="post", ls=style,
                     color=color, label=label)
        axes[1].plot(t, part["p1"].values - part["p2"].values, ls=style, color=color,
                     label=label)
        axes[2].plot(t, part["z_float"].values * 1e3, ls=style, color=color, label=label)
    axes[0].set_ylabel("g [1e-6 m3/(s Pa)]")
    axes[1].set_ylabel("p1 - p2 [Pa]")
    axes[2].set_ylabel("float heave [mm]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    if title:
        axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def plot_control(ds, path, period: float, *, reference=None, title: str = ""):
    """Write `control_figure` to ``path``; returns the path."""
    return save_figure(control_figure(ds, period, reference=reference, title=title), path)
