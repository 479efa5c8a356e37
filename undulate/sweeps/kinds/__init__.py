"""The kinds of study a sweep can be, by command name.

A new kind is one module here (a :class:`~undulate.sweeps.kinds.base.SweepKind` subclass and
its summary) and one entry in ``KINDS`` below; the runner, the store and the CLI pick it up.
"""

from __future__ import annotations

from undulate.sweeps.kinds.base import SweepKind
from undulate.sweeps.kinds.fields import FieldsKind
from undulate.sweeps.kinds.frequency import FrequencyKind
from undulate.sweeps.kinds.stiffness import StiffnessKind

KINDS: dict[str, SweepKind] = {
    k.command: k for k in (StiffnessKind(), FrequencyKind(), FieldsKind())
}


def get_kind(command: str) -> SweepKind:
    """The kind run by ``command`` (``sweep-stiffness``, ``sweep-frequency``, ...)."""
    try:
        return KINDS[command]
    except KeyError:
        raise ValueError(f"unknown sweep kind {command!r}; known: {', '.join(KINDS)}") from None


__all__ = ["KINDS", "SweepKind", "get_kind"]
