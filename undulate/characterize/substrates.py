"""Substrates from bench tests: ``characterize_friction``.

The entry point checks its options, then hands a :class:`PullingTest` to
:func:`undulate.characterize.workflow.characterize`, which writes a substrate YAML that
validates against :class:`undulate.config.Substrate`, ``friction.png`` and ``fit.json``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from undulate.characterize.friction import (
    LAWS,
    FrictionFit,
    _law_value,
    fit_friction,
    friction_samples,
    law_mu,
)
from undulate.characterize.reader import BenchData, Kind
from undulate.characterize.workflow import (
    BenchTest,
    CharacterizeResult,
    Document,
    characterize,
    load_reference,
    output_name,
    plus_minus,
    show_number,
    show_pm,
    significant,
)
from undulate.config import Substrate
from undulate.errors import DataError
from undulate.plots.characterize import plot_friction

DIRECTIONS = ("normal", "tangential")


@dataclass(frozen=True)
class PullingTest(BenchTest[FrictionFit]):
    """``characterize friction``: pulls in one ``direction``, on top of a ``base`` substrate."""

    kind: ClassVar[Kind] = "friction"

    @staticmethod
    def result_line(fit: dict[str, Any]) -> str:
        best = fit.get("best")
        law = (fit.get("laws") or {}).get(best) or {}
        params, se = law.get("params") or {}, law.get("se") or {}
        values = ", ".join(f"{k} = {show_pm(v, se.get(k))}" for k, v in params.items())
        how = "forced with --law" if fit.get("forced") else "lowest AIC"
        return (
            f"{fit.get('direction')} friction: {best} ({how}): {values}; "
            f"R^2 {show_number(law.get('r2'), '.4f')}"
        )

    model: ClassVar[str] = "substrate"

    direction: str
    base: str | Path
    law: str | None
    base_substrate: Any  # the validated --base Substrate

    @property
    def other(self) -> str:
        return "tangential" if self.direction == "normal" else "normal"

    def schema(self) -> type:
        return Substrate

    def options(self) -> Sequence[tuple[str, Any]]:
        return [
            ("--direction", self.direction),
            ("--base", self.base),
            ("--law", self.law),
            ("--name", self.name),
        ]

    def fit(self, data: BenchData) -> FrictionFit:
        return fit_friction(data.columns["speed_m_s"], friction_samples(data), law=self.law)

    def document(self, data: BenchData, fit: FrictionFit) -> Document:
        best = fit.best_fit
        base = self.base_substrate
        law_doc: dict[str, Any] = {
            "law": best.law,
            **{k: significant(v) for k, v in best.params.items()},
            "source": "fitted",
            "uncertainty": {k: significant(v, 3) for k, v in best.se.items()},
        }
        doc = base.model_dump(mode="json")
        old = base.provenance
        note = (
            f"{self.direction} friction fitted ({best.law}, {fit.speeds_m_s.size} speeds); "
            f"{self.other} friction and eps from base substrate '{base.name}' ({self.base})"
        )
        if old.data_file:
            note += f", which was fitted from {old.data_file} (sha256 {old.data_sha256})"
        doc.update(
            name=self.name,
            description=f"{self.direction.capitalize()} friction fitted from {data.path.name}; "
            f"{self.other} from '{base.name}'.",
        )
        doc[self.direction] = law_doc
        return Document(doc, {"r2": best.r2, "aic": best.aic}, note)

    def review(self, fit: FrictionFit, validated: Any) -> FrictionFit:
        """Add a note when the substrate cannot propel a body (``mu_n <= mu_t``)."""
        notes = list(fit.notes)
        v_mid = float(np.median(fit.speeds_m_s))
        mu_n = _law_value(validated.normal, v_mid)
        mu_t = _law_value(validated.tangential, v_mid)
        if mu_n is not None and mu_t is not None and not mu_n > mu_t:
            notes.append(
                f"mu_n ({mu_n:.3g}) <= mu_t ({mu_t:.3g}) at {v_mid:g} m/s: this substrate cannot "
                "propel the body"
            )
        return replace(fit, notes=tuple(notes))

    def subject(self) -> str:
        return f"Substrate '{self.name}': {self.direction} friction"

    def results(self, fit: FrictionFit) -> str:
        best = fit.best_fit
        return (
            f"\n(law {best.law}, R^2 = {best.r2:.4f}, AIC = {best.aic:.2f}); {self.other} "
            f"friction and eps from '{self.base_substrate.name}'."
        )

    def figure(self, path: Path, data: BenchData, fit: FrictionFit) -> Path:
        grid = np.linspace(0.0, float(fit.speeds_m_s.max()) * 1.05, 200)
        curves = [
            (
                f"{f.law} (AIC {f.aic:.1f}, R² {f.r2:.3f})"
                if math.isfinite(f.r2)
                else f"{f.law} (AIC {f.aic:.1f})",
                grid,
                law_mu(f.law, f.params, grid),
                f.law == fit.best,
            )
            for f in fit.laws.values()
            if f.fitted
        ]
        return plot_friction(
            path,
            speed_m_s=fit.speed_m_s,
            mu=fit.mu,
            speeds_m_s=fit.speeds_m_s,
            mu_mean=fit.mu_mean,
            mu_std=fit.mu_std,
            curves=curves,
            ylabel=f"{self.direction} friction coefficient μ_{self.direction[0]} [-]",
            title=f"{self.direction.capitalize()} friction: {self.name}",
        )

    def summary(self, data: BenchData, fit: FrictionFit) -> Sequence[str]:
        lines = [
            f"{self.direction} friction of '{self.name}' from {data.path.as_posix()} "
            f"({fit.mu.size} samples at {fit.speeds_m_s.size} speeds)"
        ]
        for f in fit.laws.values():
            mark = "*" if f.law == fit.best else " "
            if f.fitted:
                params = ", ".join(f"{k} = {plus_minus(v, f.se[k])}" for k, v in f.params.items())
                lines.append(f" {mark} {f.law:<12} {params}   R^2 = {f.r2:.4f}   AIC = {f.aic:.2f}")
            else:
                lines.append(f"   {f.law:<12} not fitted: {f.message}")
        lines.append(
            f"  chosen: {fit.best} ({'forced with --law' if fit.forced else 'lowest AIC'}); "
            f"{self.other} friction from '{self.base_substrate.name}'"
        )
        return lines

    def record(self) -> dict[str, Any]:
        return {"direction": self.direction}


def characterize_friction(
    *,
    data_path: str | Path,
    direction: str,
    base: str | Path = "cardboard",
    law: str | None = None,
    name: str | None = None,
    out_dir: str | Path | None = None,
) -> CharacterizeResult:
    """Pulling tests -> substrate YAML, ``friction.png`` and ``fit.json`` in ``out_dir``.

    The fitted law replaces ``direction`` of the ``base`` substrate (a shipped name or a path);
    the other direction, ``eps`` and the description's context are kept.
    """
    if direction not in DIRECTIONS:
        raise DataError(f"--direction {direction!r}: allowed: normal, tangential")
    if law is not None and law not in LAWS:
        raise DataError(f"--law {law!r}: allowed: {', '.join(LAWS)}")
    data_path = Path(data_path)
    name = output_name(name, data_path)
    base_substrate = load_reference(Substrate, "substrates", "--base", base)
    test = PullingTest(data_path, name, direction, base, law, base_substrate)
    return characterize(test, out_dir=out_dir)
