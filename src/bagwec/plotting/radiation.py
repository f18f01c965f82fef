"""Plot of a radiation state-space fit against its BEM data (`bagwec.timedomain.radiation`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.plotting.save import pyplot, save_figure
from bagwec.timedomain.radiation import RadiationFit

__all__ = ["plot_fit", "fit_figure"]


def fit_figure(fit: RadiationFit, *, n_pairs: int = 4):
    """The Figure of `plot_fit` (not written): A(w) and B(w), fitted vs BEM.

    The pairs are the ``n_pairs`` largest by max_w |B_ij| (diagonal and off-diagonal).
    The dashed grey lines bound the band of the fit's error measure (``fit.report.band``).
    A_fit(w) = A_inf + Im K_fit(iw) / w and B_fit(w) = Re K_fit(iw).
    """
    if isinstance(n_pairs, bool) or int(n_pairs) != n_pairs or n_pairs < 1:
        raise ValueError(f"n_pairs = {n_pairs!r}: must be an integer >= 1")
    plt = pyplot()
    ss = fit.state_space
    n = ss.b.shape[1]
    w_dense = np.linspace(fit.omega[0], fit.omega[-1], 600)
    k_fit = ss.transfer(w_dense)
    scale = np.max(np.abs(fit.damping), axis=0)
    iu = np.triu_indices(n)
    order = np.argsort(scale[iu])[::-1][:n_pairs]
    fig, axes = plt.subplots(2, len(order), figsize=(3.2 * len(order), 5.5), squeeze=False)
    for col, idx in enumerate(order):
        i, j = iu[0][idx], iu[1][idx]
        label = f"{ss.dofs[i]} / {ss.dofs[j]}" if ss.dofs else f"{i}/{j}"
        ax_a, ax_b = axes[0, col], axes[1, col]
        ax_a.plot(fit.omega, fit.added_mass[:, i, j], "k.", ms=3, label="BEM")
        ax_a.plot(w_dense, ss.added_mass_inf[i, j] + k_fit[:, i, j].imag / w_dense, "r-",
                  label="fit")
        ax_b.plot(fit.omega, fit.damping[:, i, j], "k.", ms=3)
        ax_b.plot(w_dense, k_fit[:, i, j].real, "r-")
        for ax in (ax_a, ax_b):
            for k, edge in enumerate(fit.report.band):
                ax.axvline(edge, color="0.7", lw=0.8, ls="--",
                           label="error band" if (col, ax, k) == (0, ax_a, 0) else None)
        ax_a.set_title(label, fontsize=8)
        ax_b.set_xlabel("omega [rad/s]")
    axes[0, 0].set_ylabel("A [kg]")
    axes[1, 0].set_ylabel("B [kg/s]")
    axes[0, 0].legend(fontsize=7)
    r = fit.report
    fig.suptitle(f"order {r.order}, {r.n_states} states, max rel err {r.max_rel_error:.3g}, "
                 f"passivity margin {r.passivity_margin:.2g}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_fit(fit: RadiationFit, path, *, n_pairs: int = 4) -> Path:
    """Write `fit_figure` (A(w) and B(w), fitted vs BEM, of the ``n_pairs`` largest mode
    pairs) to ``path`` (PNG) by `save_figure`; returns the file."""
    return save_figure(fit_figure(fit, n_pairs=n_pairs), path)
