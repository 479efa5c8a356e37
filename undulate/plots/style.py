"""Shared figure set-up so every figure looks like it belongs to the same report."""

from __future__ import annotations

from pathlib import Path
from typing import Any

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
    """matplotlib.pyplot on the Agg backend with the house style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(STYLE)
    return plt


def save(fig: Any, path: str | Path, tight: bool = True) -> Path:
    """Save a figure atomically and close it (``tight=False`` for figures laid out by hand:
    a tight bounding box costs a second full draw)."""
    from undulate.storage import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(
            tmp, format=path.suffix.lstrip(".") or "png", bbox_inches="tight" if tight else None
        )
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
