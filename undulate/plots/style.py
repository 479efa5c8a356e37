"""Shared figure set-up so every figure looks like it belongs to the same report."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from undulate.storage import atomic_path

STYLE = {
    "figure.dpi": 110,
    "savefig.dpi": 130,
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
}
"""The house style of every undulate figure (matplotlib rcParams)."""


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend with the house style; in a Jupyter kernel (which
    asks for its inline backend through ``MPLBACKEND``) the inline backend, also Agg-based,
    stays, so that the figure functions show their figures in a notebook."""
    import matplotlib  # lazy: matplotlib at the first figure

    if "inline" not in os.environ.get("MPLBACKEND", ""):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib at the first figure

    plt.rcParams.update(STYLE)
    return plt


def save(fig: Any, path: str | Path, tight: bool = True) -> Path:
    """Save a figure atomically and close it (``tight=False`` for figures laid out by hand:
    a tight bounding box costs a second full draw)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(
            tmp, format=path.suffix.lstrip(".") or "png", bbox_inches="tight" if tight else None
        )
    import matplotlib.pyplot as plt  # lazy: matplotlib at the first figure

    plt.close(fig)
    return path


@dataclass
class FigureInfo:
    """What a figure shows, for tests and for readers of the code: the data each panel draws,
    the axis limits chosen, the legend entries and the notes written into the figure."""

    data: dict[str, Any] = field(default_factory=dict)
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    legend: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def legend_entries(fig: Any) -> list[str]:
    """Every legend text of a figure (axes legends first, then figure legends), in order."""
    legends = [ax.get_legend() for ax in fig.axes] + list(fig.legends)
    return [t.get_text() for leg in legends if leg is not None for t in leg.get_texts()]


def nice_factor(ratio: float) -> float:
    """The largest of 1, 2, 5, 10, 20, 50, ... not above ``ratio`` (at least 1): a lateral
    exaggeration a reader can take in at a glance."""
    if not math.isfinite(ratio) or ratio <= 1.0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(ratio))
    return max(m * decade for m in (1.0, 2.0, 5.0) if m * decade <= ratio)


def joint_name(j: int, n_links: int) -> str:
    """``joint 1 (tail side)``: joint ``j`` (1 = tail-most) of a chain of ``n_links`` links;
    joint ``n_links - 1`` carries the servo."""
    if j == n_links - 1:
        where = "servo"
    elif j == 1:
        where = "tail side"
    elif j == n_links - 2:
        where = "head side"
    elif n_links == 5:
        where = "middle"
    else:
        where = "passive"
    return f"joint {j} ({where})"
