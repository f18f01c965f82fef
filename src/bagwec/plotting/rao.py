"""The paper's figure 10 layout of linear responses (``bagwec rao --plot``), and the one
capture-width panel with its two bounds (also drawn in a run folder's ``raos.png``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["plot_figure10", "figure10", "draw_capture_width", "capture_width_top"]

#: Label of the capture-width axis.
CAPTURE_WIDTH_LABEL = "capture width [m]"
_ABOVE = " (above the axes)"


def capture_width_top(curves, bounds) -> float:
    """Upper y limit of a capture-width panel [m].

    High enough for 1.3 times the largest device curve and for the lower envelope of the
    bounds, min(lambda/2pi, Budal), over the plotted periods (1.1 times its maximum, where
    the rising lambda/2pi bound meets the falling Budal bound): each bound is then on the
    axes wherever it is the one that binds. 1.0 if nothing is finite and positive.
    """
    finite = [np.asarray(c, dtype=float)[np.isfinite(c)] for c in curves]
    device = max((float(c.max()) for c in finite if c.size), default=0.0)
    stack = np.vstack([np.asarray(b, dtype=float) for b in bounds]) if bounds else None
    envelope = 0.0
    if stack is not None:
        low = np.where(np.isfinite(stack), stack, np.inf).min(axis=0)
        low = low[np.isfinite(low)]
        envelope = float(low.max()) if low.size else 0.0
    top = max(1.3 * device, 1.1 * envelope)
    return top if top > 0 else 1.0


def draw_capture_width(ax, period, capture_width, lambda_2pi, budal, *, others=(),
                       label: str = "device") -> float:
    """Capture width against period with the lambda/2pi and Budal bounds; returns the y top.

    ``others``: (values, label, plot kwargs) of further curves (e.g. the rigid-body
    reference). The y limit is `capture_width_top`; a bound that lies wholly above it over
    the plotted periods is still in the legend, marked "(above the axes)".
    """
    order = np.argsort(period)
    t = np.asarray(period, dtype=float)[order]
    cw = np.asarray(capture_width, dtype=float)[order]
    lam = np.asarray(lambda_2pi, dtype=float)[order]
    bud = np.asarray(budal, dtype=float)[order]
    rest = [(np.asarray(v, dtype=float)[order], name, kw) for v, name, kw in others]
    top = capture_width_top([cw] + [v for v, _, _ in rest], [lam, bud])
    ax.plot(t, cw, "k-", lw=1.4, label=label)
    for values, name, style in ((lam, r"bound $\lambda/2\pi$", dict(ls=":", color="tab:red")),
                                (bud, "Budal bound", dict(ls="-.", color="tab:purple"))):
        above = np.nanmin(values) > top
        ax.plot(t, values, lw=1.0, label=name + (_ABOVE if above else ""), **style)
    for values, name, kw in rest:
        ax.plot(t, values, label=name, **kw)
    ax.set_ylim(0, top)
    ax.set_xlabel("period [s]")
    ax.set_ylabel(CAPTURE_WIDTH_LABEL)
    return top


def figure10(datasets):
    """The figure-10 Figure (not written): one column per case; rows RAOs, pressure RAOs,
    phase difference, capture width with the lambda/2pi and Budal bounds."""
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
        ax.set_ylabel("heave RAO [m/m]")
        ax.legend(fontsize=7)
        ax = axes[1, j]
        ax.plot(t, ds["p1_rao"].values[order], "k-", label="p1 (V1)")
        ax.plot(t, ds["p2_rao"].values[order], "k--", label="p2 (V2)")
        ax.set_ylabel("pressure RAO [m of water / m]")
        ax.legend(fontsize=7)
        ax = axes[2, j]
        ax.plot(t, ds["pressure_phase_difference"].values[order], "k-")
        ax.set_ylabel("phase p1 - p2 [rad]")
        draw_capture_width(
            axes[3, j], ds["period"].values, ds["capture_width"].values,
            ds["bound_lambda_2pi"].values, ds["bound_budal"].values,
            others=[(ds["rigid_capture_width_resonance"].values, "rigid, B(res)",
                     dict(color="0.6")),
                    (ds["rigid_capture_width_optimal"].values, "rigid, optimal",
                     dict(ls="--", color="0.6"))])
        axes[3, j].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_figure10(datasets, path) -> Path:
    """Write `figure10` of ``datasets`` (`bagwec.frequency.response.response_dataset`
    results; ``bagwec rao --plot``) to ``path``; returns the file written."""
    return save_figure(figure10(datasets), path)
