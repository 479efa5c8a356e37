"""How a body is spelled for a user: its joints' stiffness labels (or material names).

A string function of plain values, below both the configs and the figures, so that tables,
figures, summaries and error messages spell a body the same way without the figures importing
the config models.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable
from typing import Any


def body_label(parts: Iterable[Any]) -> str:
    """A body as its joints' stiffness labels (or material names), tail to head: ``(3,5,4)``.

    The one spelling of a body in tables, figures, summaries and error messages; integers (numpy
    ones too) are written as integers."""
    shown = (str(int(p)) if isinstance(p, numbers.Integral) else str(p) for p in parts)
    return "(" + ",".join(shown) + ")"
