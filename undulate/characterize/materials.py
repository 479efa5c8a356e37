"""Joint materials from bench tests: ``characterize_stiffness`` and ``characterize_damping``.

Each entry point checks its options, then hands a bench test (:class:`CantileverTest`,
:class:`FreeDecayTest`) to :func:`undulate.characterize.workflow.characterize`, which writes a
material YAML that validates against :class:`undulate.config.Material`, a figure and
``fit.json``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from undulate.characterize.damping import DampingFit, fit_damping
from undulate.characterize.numerics import positive_option
from undulate.characterize.reader import BenchData, Kind
from undulate.characterize.stiffness import StiffnessFit, fit_stiffness
from undulate.characterize.workflow import (
    BenchTest,
    CharacterizeResult,
    Document,
    FitT,
    characterize,
    load_reference,
    output_name,
    plus_minus,
    show_number,
    show_pm,
    significant,
)
from undulate.config import Material
from undulate.errors import DataError
from undulate.plots.characterize import plot_damping, plot_stiffness


@dataclass(frozen=True)
class _MaterialTest(BenchTest[FitT]):
    model: ClassVar[str] = "material"

    def schema(self) -> type:
        return Material


# --------------------------------------------------------------------------- stiffness
@dataclass(frozen=True)
class CantileverTest(_MaterialTest[StiffnessFit]):
    """``characterize stiffness``: a cantilever test, with the damping to write alongside."""

    kind: ClassVar[Kind] = "stiffness"

    @staticmethod
    def result_line(fit: dict[str, Any]) -> str:
        k = show_pm(fit.get("stiffness_N_m_per_rad"), fit.get("stiffness_se_N_m_per_rad"))
        return (
            f"k = {k} N m/rad, R^2 {show_number(fit.get('r2'), '.4f')}, "
            f"{fit.get('n_points')} points (l = {show_number(fit.get('length_m'), 'g')} m)"
        )

    length_m: float
    damping_N_m_s_per_rad: float

    @property
    def damping_given(self) -> bool:
        return self.damping_N_m_s_per_rad > 0

    def options(self) -> Sequence[tuple[str, Any]]:
        return [
            ("--length", self.length_m),
            ("--damping", self.damping_N_m_s_per_rad if self.damping_given else None),
            ("--name", self.name),
        ]

    def fit(self, data: BenchData) -> StiffnessFit:
        cols = data.columns
        return fit_stiffness(
            cols["force_N"],
            cols["deflection_m"],
            length_m=self.length_m,
            specimen=cols.get("specimen"),
            lines=data.lines,
        )

    def document(self, data: BenchData, fit: StiffnessFit) -> Document:
        doc = {
            "name": self.name,
            "label": None,
            "stiffness_N_m_per_rad": significant(fit.stiffness_N_m_per_rad),
            "stiffness_source": "fitted",
            "damping_N_m_s_per_rad": float(self.damping_N_m_s_per_rad),
            "damping_source": "measured" if self.damping_given else "estimated",
            "uncertainty": {"stiffness_N_m_per_rad": significant(fit.stiffness_se_N_m_per_rad, 3)},
        }
        stats = {"r2": fit.r2, "n_points": float(fit.n_points)}
        note = (
            f"cantilever test, l = {fit.length_m:g} m, k = F l^2 / (3 v(l)) fitted through "
            "the origin"
        )
        return Document(doc, stats, note)

    def _damping_line(self) -> str:
        if self.damping_given:
            return f"damping_N_m_s_per_rad = {self.damping_N_m_s_per_rad:g} given with --damping"
        return (
            "damping_N_m_s_per_rad = 0.0 is the default of --damping: NOT measured; "
            "run `undulate characterize damping ... --into` this file to measure it"
        )

    def subject(self) -> str:
        return f"Joint material '{self.name}'"

    def results(self, fit: StiffnessFit) -> str:
        k = plus_minus(fit.stiffness_N_m_per_rad, fit.stiffness_se_N_m_per_rad)
        return f".\nk = {k} N m/rad (R^2 = {fit.r2:.4f}, {fit.n_points} points).\n" + (
            self._damping_line()
        )

    def figure(self, path: Path, data: BenchData, fit: StiffnessFit) -> Path:
        k = plus_minus(fit.stiffness_N_m_per_rad, fit.stiffness_se_N_m_per_rad)
        return plot_stiffness(
            path,
            deflection_m=data.columns["deflection_m"],
            force_N=data.columns["force_N"],
            specimen=data.columns.get("specimen"),
            slope_N_per_m=fit.slope_N_per_m,
            specimen_slopes={
                s.specimen: s.stiffness_N_m_per_rad * 3 / fit.length_m**2 for s in fit.specimens
            },
            label=f"fit: k = {k} N m/rad, R² = {fit.r2:.4f}",
            title=f"Cantilever test: {self.name} (l = {1000 * fit.length_m:g} mm)",
        )

    def summary(self, data: BenchData, fit: StiffnessFit) -> Sequence[str]:
        k = plus_minus(fit.stiffness_N_m_per_rad, fit.stiffness_se_N_m_per_rad)
        lines = [
            f"stiffness of '{self.name}' from {data.path.as_posix()} ({fit.n_points} points"
            + (f", {len(fit.specimens)} specimens)" if fit.specimens else ")"),
            f"  k = {k} N m/rad   R^2 = {fit.r2:.4f}   (l = {fit.length_m:g} m)",
        ]
        if fit.specimens:
            lines.append(
                "  per specimen: "
                + ", ".join(
                    f"{s.specimen} "
                    f"{plus_minus(s.stiffness_N_m_per_rad, s.stiffness_se_N_m_per_rad)}"
                    for s in fit.specimens
                )
            )
        lines.append(f"  {self._damping_line()}")
        return lines


def characterize_stiffness(
    *,
    data_path: str | Path,
    length_m: float,
    damping_N_m_s_per_rad: float = 0.0,
    name: str | None = None,
    out_dir: str | Path | None = None,
) -> CharacterizeResult:
    """Cantilever data -> material YAML, ``stiffness.png`` and ``fit.json`` in ``out_dir``."""
    data_path = Path(data_path)
    name = output_name(name, data_path)
    length_m = positive_option("--length", length_m)
    if not (math.isfinite(damping_N_m_s_per_rad) and damping_N_m_s_per_rad >= 0):
        raise DataError(
            f"--damping must be a non-negative finite number (got {damping_N_m_s_per_rad})"
        )
    test = CantileverTest(data_path, name, length_m, damping_N_m_s_per_rad)
    return characterize(test, out_dir=out_dir)


# --------------------------------------------------------------------------- damping
@dataclass(frozen=True)
class FreeDecayTest(_MaterialTest[DampingFit]):
    """``characterize damping``: a free-decay trace, optionally into an existing material."""

    kind: ClassVar[Kind] = "damping"

    @staticmethod
    def result_line(fit: dict[str, Any]) -> str:
        zeta = show_pm(fit.get("damping_ratio"), fit.get("damping_ratio_se"))
        b = show_pm(fit.get("damping_N_m_s_per_rad"), fit.get("damping_se_N_m_s_per_rad"))
        return (
            f"zeta = {zeta}, b = {b} N m s/rad over {fit.get('cycles')} cycles, damped "
            f"frequency {show_number(fit.get('damped_frequency_hz'), '.4g')} Hz"
        )

    mass_kg: float
    length_m: float
    stiffness_N_m_per_rad: float
    into: str | Path | None
    cycles: int | None
    base: Any  # the --into Material, or None

    def options(self) -> Sequence[tuple[str, Any]]:
        return [
            ("--stiffness", self.stiffness_N_m_per_rad if self.into is None else None),
            ("--mass", self.mass_kg),
            ("--length", self.length_m),
            ("--into", self.into),
            ("--cycles", self.cycles),
            ("--name", self.name),
        ]

    def fit(self, data: BenchData) -> DampingFit:
        column = "displacement_m" if "displacement_m" in data.columns else "angle_rad"
        return fit_damping(
            data.columns["time_s"],
            data.columns[column],
            stiffness_N_m_per_rad=self.stiffness_N_m_per_rad,
            mass_kg=self.mass_kg,
            length_m=self.length_m,
            cycles=self.cycles,
            signal_column=column,
        )

    def document(self, data: BenchData, fit: DampingFit) -> Document:
        stats = {
            "log_decrement": fit.log_decrement,
            "log_decrement_fit": fit.log_decrement_fit,
            "damping_ratio": fit.damping_ratio,
            "r2_log_fit": fit.log_fit_r2,
            "cycles": float(fit.cycles),
            "damped_frequency_hz": fit.damped_frequency_hz,
        }
        note = (
            f"free decay over {fit.cycles} cycles; b = 2 zeta sqrt(k I), I = m l^2/3 "
            f"(m = {fit.mass_kg:g} kg, l = {fit.length_m:g} m, k = "
            f"{fit.stiffness_N_m_per_rad:g} N m/rad)"
        )
        uncertainty = {"damping_N_m_s_per_rad": significant(fit.damping_se_N_m_s_per_rad, 3)}
        base = self.base
        if base is not None:
            doc = base.model_dump(mode="json")
            old = base.provenance
            note += f"; other fields from {self.into}" + (
                f" (stiffness data {old.data_file}, sha256 {old.data_sha256})"
                if old.data_file
                else ""
            )
            uncertainty = {**(base.uncertainty or {}), **uncertainty}
            doc.update(
                name=self.name,
                damping_N_m_s_per_rad=significant(fit.damping_N_m_s_per_rad),
                damping_source="fitted",
            )
        else:
            doc = {
                "name": self.name,
                "label": None,
                "stiffness_N_m_per_rad": float(self.stiffness_N_m_per_rad),
                "stiffness_source": "measured",
                "damping_N_m_s_per_rad": significant(fit.damping_N_m_s_per_rad),
                "damping_source": "fitted",
            }
        doc["uncertainty"] = uncertainty
        return Document(doc, stats, note)

    def subject(self) -> str:
        return f"Joint material '{self.name}': damping"

    def results(self, fit: DampingFit) -> str:
        b = plus_minus(fit.damping_N_m_s_per_rad, fit.damping_se_N_m_s_per_rad)
        zeta = plus_minus(fit.damping_ratio, fit.damping_ratio_se)
        source = (
            f"Other fields from {self.into}."
            if self.base is not None
            else "stiffness_N_m_per_rad as given with --stiffness."
        )
        return f".\nb = {b} N m s/rad (zeta = {zeta}, {fit.cycles} cycles).\n{source}"

    def figure(self, path: Path, data: BenchData, fit: DampingFit) -> Path:
        return plot_damping(
            path,
            time_s=data.columns["time_s"],
            signal=data.columns[fit.signal_column] - fit.offset,
            signal_column=fit.signal_column,
            peak_times_s=fit.peak_times_s,
            peak_values=fit.peak_values,
            trough_times_s=fit.trough_times_s,
            trough_values=fit.trough_values,
            amplitudes=fit.amplitudes,
            log_fit_intercept=fit.log_fit_intercept,
            log_fit_slope=-fit.log_decrement_fit,
            log_decrement=fit.log_decrement,
            title=f"Free decay: {self.name}  "
            f"(zeta = {plus_minus(fit.damping_ratio, fit.damping_ratio_se)}, "
            f"f_d = {fit.damped_frequency_hz:.4g} Hz)",
        )

    def summary(self, data: BenchData, fit: DampingFit) -> Sequence[str]:
        return (
            f"damping of '{self.name}' from {data.path.as_posix()} ({fit.cycles} cycles, "
            f"{fit.signal_column})",
            (
                f"  log decrement = {plus_minus(fit.log_decrement, fit.log_decrement_se)} "
                f"(log-amplitude fit: "
                f"{plus_minus(fit.log_decrement_fit, fit.log_decrement_fit_se)}, "
                f"R^2 = {fit.log_fit_r2:.4f})"
            ),
            (
                f"  zeta = {plus_minus(fit.damping_ratio, fit.damping_ratio_se)}   "
                f"b = {plus_minus(fit.damping_N_m_s_per_rad, fit.damping_se_N_m_s_per_rad)} "
                f"N m s/rad   (I = {fit.inertia_kg_m2:.3g} kg m^2)"
            ),
            (
                f"  damped frequency {fit.damped_frequency_hz:.4g} Hz "
                f"({fit.damped_omega_rad_s:.4g} rad/s); sqrt(k/I) = "
                f"{fit.model_omega_rad_s:.4g} rad/s"
            ),
        )


def characterize_damping(
    *,
    data_path: str | Path,
    mass_kg: float,
    length_m: float,
    stiffness_N_m_per_rad: float | None = None,
    into: str | Path | None = None,
    cycles: int | None = None,
    name: str | None = None,
    out_dir: str | Path | None = None,
) -> CharacterizeResult:
    """Free-decay trace -> material YAML, ``damping.png`` and ``fit.json`` in ``out_dir``.

    ``into`` (a shipped material name or a path) is the material whose damping is replaced;
    its other fields are kept and its stiffness is used when ``stiffness_N_m_per_rad`` is not
    given. The input file is never modified: the updated material goes to ``out_dir``.
    """
    data_path = Path(data_path)
    mass_kg = positive_option("--mass", mass_kg)
    length_m = positive_option("--length", length_m)
    if stiffness_N_m_per_rad is not None:
        stiffness_N_m_per_rad = positive_option("--stiffness", stiffness_N_m_per_rad)
    base = load_reference(Material, "materials", "--into", into) if into is not None else None
    if stiffness_N_m_per_rad is None:
        if base is None:
            raise DataError(
                "give the specimen stiffness with --stiffness K, or a material with --into"
            )
        stiffness_N_m_per_rad = base.stiffness_N_m_per_rad
    elif base is not None and not math.isclose(
        stiffness_N_m_per_rad, base.stiffness_N_m_per_rad, rel_tol=1e-6
    ):
        raise DataError(
            f"--stiffness {stiffness_N_m_per_rad:g} differs from the stiffness of {into} "
            f"({base.stiffness_N_m_per_rad:g} N m/rad); omit --stiffness to use the material's "
            "value"
        )
    name = output_name(name if name is not None or base is None else base.name, data_path)
    test = FreeDecayTest(
        data_path, name, mass_kg, length_m, stiffness_N_m_per_rad, into, cycles, base
    )
    return characterize(test, out_dir=out_dir)
