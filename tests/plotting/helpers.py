"""Facts about matplotlib Figures the plotting tests check (no pixels compared)."""

from __future__ import annotations

import re

#: A unit in brackets at the end of an axis label, e.g. "capture width [m]".
UNIT = re.compile(r"\[[^\]]+\]$")
#: Axis labels naming a quantity without a unit (none so far).
UNITLESS: set[str] = set()


def legend_labels(ax) -> list[str]:
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


def labelled_lines(ax) -> dict:
    """{label: Line2D} of the lines of an axes that carry a label."""
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def axis_labels_without_unit(fig) -> list[str]:
    """Every non-empty x/y label of the figure that does not end in a bracketed unit."""
    bad = []
    for ax in fig.axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if label and label not in UNITLESS and not UNIT.search(label):
                bad.append(label)
    return bad


def visible_fraction(line, ax) -> float:
    """Fraction of a line's finite points inside the axes' y limits."""
    import numpy as np

    y = np.asarray(line.get_ydata(), dtype=float)
    y = y[np.isfinite(y)]
    lo, hi = ax.get_ylim()
    return float(np.mean((y >= lo) & (y <= hi))) if y.size else 0.0
