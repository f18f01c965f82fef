"""The one way bagwec makes and writes a figure: Agg backend, one dpi, tight bounding box.

Every plot (`bagwec.plotting.statics`, `.run`, `.radiation`, `.rao`, the scenario scripts)
gets pyplot from `pyplot()` and writes through `save_figure`, which creates the folder,
closes the figure and returns the path of the file.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["DPI", "pyplot", "save_figure"]

#: Resolution of every written figure [dots per inch].
DPI = 120


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, *, dpi: int = DPI) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix, e.g. .png), then close it.

    The bounding box is tight (``bbox_inches="tight"``); the parent folder is created. The
    figure is closed whether or not the write succeeds.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        File to write; must not be an existing folder.
    dpi : int
        Resolution [dots per inch], > 0.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If ``path`` is an existing folder, or ``dpi`` is not > 0.
    """
    plt = pyplot()
    try:
        path = Path(path)
        if path.is_dir():
            raise ValueError(f"path = {str(path)!r}: is a folder; give the file to write "
                             "(e.g. figure.png)")
        if not dpi > 0:
            raise ValueError(f"dpi = {dpi!r}: must be > 0")
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path
