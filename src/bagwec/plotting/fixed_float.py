"""Paper figure 8: the cylinder's heave natural period against the bag pressure.

The curve of `bagwec.frequency.fixed_float.natural_period_curve` (float fixed, bag top
``top_depth`` below the water line) as a solid line with its points, the deflation order
marked by arrows, and the heave natural period of the deflated free device as horizontal
lines: the paper's measured 1.19 s (dashed) and the model's (dotted).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["fixed_float_figure", "plot_fixed_float"]


def fixed_float_figure(ds):
    """The figure-8 layout of one natural-period curve (`natural_period_curve` Dataset)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    p = ds["pressure"].values
    t = ds["natural_period"].values
    ax.plot(p, t, "-o", color="C0", ms=3.5, label="model, cylinder heave (float fixed)")
    for i in range(0, p.size - 1, max(1, p.size // 6)):
        ax.annotate("", xy=(p[i + 1], t[i + 1]), xytext=(p[i], t[i]),
                    arrowprops=dict(arrowstyle="->", color="C0", lw=0.8))
    measured = float(ds.attrs.get("paper_deflated_period_measured_s", np.nan))
    if np.isfinite(measured):
        ax.axhline(measured, color="k", ls="--", lw=1.0,
                   label=f"deflated free device, measured (paper) {measured:.2f} s")
    if "deflated_natural_period" in ds:
        model = float(ds["deflated_natural_period"])
        ax.axhline(model, color="0.4", ls=":", lw=1.0,
                   label=f"deflated free device, model {model:.3f} s")
    v = ds["bag_volume"].values
    ax.annotate(f"fullest {v[0]:.1f} L", (p[0], t[0]), textcoords="offset points",
                xytext=(-20, 6), fontsize=8)
    ax.annotate(f"near empty {v[-1]:.1f} L", (p[-1], t[-1]), textcoords="offset points",
                xytext=(6, -4), fontsize=8)
    i = int(np.argmax(t))
    ax.annotate(f"{t[i]:.3f} s at {v[i]:.1f} L", (p[i], t[i]), textcoords="offset points",
                xytext=(6, -2), fontsize=8)
    ax.set_xlabel("bag pressure [m of water]")
    ax.set_ylabel("heave natural period of the cylinder [s]")
    ax.set_title(f"float fixed, bag top {ds.attrs.get('top_depth_m', 1.0):g} m below the water "
                 f"line; tanks {ds.attrs.get('tanks', '?')}, {ds.attrs.get('tubes', '?')} tubes",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def plot_fixed_float(ds, path: Path) -> Path:
    """Write `fixed_float_figure` to ``path``; returns the path."""
    return save_figure(fixed_float_figure(ds), path)
