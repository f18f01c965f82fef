"""Heat maps of a power matrix (``bagwec power-matrix``): mean power and capture-width ratio.

Energy period on x, Hm0 on y, one tile per cell; a cell whose status is not "ok" is grey,
crossed, and labelled with the validity limit that stopped it.
"""

from __future__ import annotations

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["plot_power_matrix"]


def _edges(centres: np.ndarray) -> np.ndarray:
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        half = 0.05 * c[0]
        return np.array([c[0] - half, c[0] + half])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def plot_power_matrix(ds, path):
    """Write the two heat maps of a power-matrix dataset to ``path``; returns the path."""
    plt = pyplot()
    te, hm0 = ds["te"].values, ds["hm0"].values
    status = ds["status"].values
    failing = status != "ok"
    panels = [("power_nonlinear", "mean power, nonlinear model [W]"),
              ("capture_width_ratio", "capture-width ratio P / (J B) [-]")]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    for ax, (name, title) in zip(axes, panels):
        values = np.ma.masked_invalid(ds[name].values)
        mesh = ax.pcolormesh(_edges(te), _edges(hm0), values, cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax)
        big = len(te) * len(hm0) <= 200
        for i, h in enumerate(hm0):
            for j, t in enumerate(te):
                if failing[i, j]:
                    ax.add_patch(plt.Rectangle(
                        (_edges(te)[j], _edges(hm0)[i]), _edges(te)[j + 1] - _edges(te)[j],
                        _edges(hm0)[i + 1] - _edges(hm0)[i], facecolor="0.8",
                        edgecolor="0.4", hatch="xx", lw=0.5))
                    if big:
                        ax.text(t, h, str(status[i, j])[:14], ha="center", va="center",
                                fontsize=6, color="k")
                elif big and np.isfinite(ds[name].values[i, j]):
                    ax.text(t, h, f"{ds[name].values[i, j]:.3g}", ha="center", va="center",
                            fontsize=6, color="w")
        ax.set_xlabel("energy period Te [s]")
        ax.set_ylabel("significant wave height Hm0 [m]")
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"case {ds.attrs['case']}: {ds.attrs['spectrum']} (gamma "
                 f"{ds.attrs['gamma']:g}), {ds.sizes['seed']} seed(s) x "
                 f"{ds.attrs['window_s']:g} s; hatched: a validity limit reached",
                 fontsize=10)
    return save_figure(fig, path)
