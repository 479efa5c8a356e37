"""Choosing among the discrete alternatives: the effort each one's search got, the held-out
claims before and after each fit, and the rule that picks the shipped alternative from both.

Every alternative is searched with the same settings (the same starts, the same evaluation
budget per start, the same number of whole-grid rounds); what each search used (evaluations,
runs requested and computed, starts) is recorded as its :class:`Effort`, because a search that
converges early, or whose grid checks find nothing to activate, uses less of the same budget.
The profiles and the refits from profile points are done for the chosen alternative only,
after the choice, and are recorded apart.

Held-out claims are judged by a :class:`HeldOutJudge`, given by the caller (the report layer
knows the claims; this layer does not): for each alternative at its initial values (before)
and at its fit (after). A claim is *lost* when it holds before and not after, *gained* the
other way round.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from undulate.calibration.problem import Problem


@dataclass
class Effort:
    """What a phase of one alternative's calibration used."""

    n_evaluations: int = 0  # distinct parameter vectors evaluated
    n_runs_requested: int = 0  # model runs asked for (stored ones included)
    n_runs_computed: int = 0  # of those, the ones not in the point store yet
    wall_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


class Counter:
    """Measures an :class:`Effort`: ``start`` before a phase, ``stop`` after it."""

    def __init__(self, evaluator: Any) -> None:
        self.evaluator = evaluator  # its run counters, if it keeps them (a stand-in may not)
        self._at = (0, 0, 0, 0.0)

    def _now(self, evaluations: Sequence[Any]) -> tuple[int, int, int, float]:
        return (
            len(evaluations),
            int(getattr(self.evaluator, "n_runs_requested", 0)),
            int(getattr(self.evaluator, "n_runs_computed", 0)),
            time.perf_counter(),
        )

    def start(self, evaluations: Sequence[Any] = ()) -> None:
        self._at = self._now(evaluations)

    def stop(self, evaluations: Sequence[Any] = ()) -> Effort:
        now = self._now(evaluations)
        return Effort(*(b - a for a, b in zip(self._at[:3], now[:3])), now[3] - self._at[3])


@dataclass
class Judgement:
    """The claims judged at one parameter vector: the report's records (``id``, ``verdict``,
    ``ours``, ...) and the runs it took."""

    records: list[dict[str, Any]]
    n_runs_requested: int = 0
    n_runs_computed: int = 0


class HeldOutJudge(Protocol):
    """Judges the claims a targets file does not encode, at one parameter vector of one
    alternative (``problem.choice``)."""

    mode: str  # what it judges: "grid" (claims on single-frequency studies) or "all"

    def held_out(self) -> list[str]:
        """The claim ids judged."""
        ...

    def targeted(self) -> list[str]:
        """The claim ids the targets encode (not judged: they are what was fitted)."""
        ...

    def __call__(self, problem: Problem, values: np.ndarray, *, store_dir: Path) -> Judgement:
        """The claims at ``values``, running in (and from) the point store ``store_dir``."""
        ...


@dataclass
class ClaimChange:
    """One held-out claim before and after a fit."""

    claim: str
    before: str  # verdict: holds, fails, inconclusive, no data
    after: str
    ours_before: Any = None
    ours_after: Any = None

    @property
    def lost(self) -> bool:
        return self.before == "holds" and self.after != "holds"

    @property
    def gained(self) -> bool:
        return self.before != "holds" and self.after == "holds"

    def as_dict(self) -> dict[str, Any]:
        return {
            "claim": self.claim,
            "before": self.before,
            "after": self.after,
            "ours_before": self.ours_before,
            "ours_after": self.ours_after,
            "lost": self.lost,
            "gained": self.gained,
        }


def compare(before: Judgement, after: Judgement) -> list[ClaimChange]:
    """Each claim of ``after`` with its verdict in ``before`` (``no data`` if missing)."""
    then = {r["id"]: r for r in before.records}
    out = []
    for r in after.records:
        b = then.get(r["id"], {})
        out.append(
            ClaimChange(
                r["id"], b.get("verdict", "no data"), r["verdict"], b.get("ours"), r["ours"]
            )
        )
    return out


@dataclass
class Search:
    """One alternative after its equal search (before any profile): the fit's statistics
    (:meth:`~undulate.calibration.fit.FitResult.information`) and the effort it used."""

    information: dict[str, float]
    effort: Effort
    n_starts: int  # starts run, grid rounds included

    @property
    def criterion(self) -> float:
        aicc = self.information["aicc"]
        return aicc if math.isfinite(aicc) else self.information["bic"]

    def as_dict(self) -> dict[str, Any]:
        return {
            **self.information,
            "criterion": self.criterion,
            "n_starts_run": self.n_starts,
            **self.effort.as_dict(),
        }


@dataclass
class HeldOut:
    """The held-out claims of one alternative: before and after its fit."""

    changes: list[ClaimChange] = field(default_factory=list)
    effort: Effort = field(default_factory=Effort)

    @property
    def lost(self) -> list[str]:
        return [c.claim for c in self.changes if c.lost]

    @property
    def gained(self) -> list[str]:
        return [c.claim for c in self.changes if c.gained]

    def counts(self) -> tuple[int, int, int]:
        """(holding before, holding after, judged)."""
        return (
            sum(c.before == "holds" for c in self.changes),
            sum(c.after == "holds" for c in self.changes),
            len(self.changes),
        )


RULE_AICC = "the lowest AICc (BIC where AICc is undefined)"
RULE_HELD_OUT = (
    "the lowest AICc (BIC where AICc is undefined) among the alternatives that lose no "
    "held-out claim; if every alternative loses one, the fewest lost, then the lowest AICc"
)


def choose(criteria: Sequence[float], lost: Sequence[Sequence[str]] | None) -> tuple[int, str]:
    """The index of the shipped alternative and why. ``criteria``: each alternative's AICc
    (or BIC) after its equal search; ``lost``: the held-out claims each one loses (None: no
    held-out claims were judged, the criterion alone decides)."""
    n = len(criteria)
    by_criterion = min(range(n), key=lambda i: (criteria[i], i))
    if lost is None:
        return by_criterion, RULE_AICC
    keep = [i for i in range(n) if not lost[i]]
    if keep:
        best = min(keep, key=lambda i: (criteria[i], i))
    else:
        best = min(range(n), key=lambda i: (len(lost[i]), criteria[i], i))
    return best, RULE_HELD_OUT


def choice_notes(
    labels: Sequence[str], criteria: Sequence[float], held: Sequence[HeldOut], best: int
) -> list[str]:
    """The summary's lines on the choice: an alternative passed over despite a lower
    criterion (and the claims it loses), and the claims the chosen one trades."""
    notes = []
    by_criterion = min(range(len(criteria)), key=lambda i: (criteria[i], i))
    if by_criterion != best:
        notes.append(
            f"not chosen: {labels[by_criterion]} has the lowest AICc "
            f"({_g(criteria[by_criterion])} against {_g(criteria[best])}) but loses held-out "
            f"claims: {', '.join(held[by_criterion].lost)}"
        )
    if held[best].lost:
        notes.append(
            f"TRADED: every alternative loses held-out claims; the chosen one loses "
            f"{', '.join(held[best].lost)}"
        )
    return notes


def _g(x: float) -> str:
    return f"{x:.5g}" if math.isfinite(x) else str(x)


__all__ = [
    "RULE_AICC",
    "RULE_HELD_OUT",
    "ClaimChange",
    "Counter",
    "Effort",
    "HeldOut",
    "HeldOutJudge",
    "Judgement",
    "Search",
    "choice_notes",
    "choose",
    "compare",
]
