"""The body: a planar chain of rigid links (docs/model.md §1)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from undulate.config.schema.base import Model, Provenance

Length = Annotated[float, Field(ge=1e-4, le=1e3, description="[m]")]
Mass = Annotated[float, Field(ge=1e-6, le=1e3, description="[kg]")]
Inertia = Annotated[float, Field(ge=1e-15, le=1e3, description="[kg m^2]")]


class Body(Model):
    """The chain of links (docs/model.md §1). Give totals (uniform split) or per-link lists."""

    n_links: int = Field(5, ge=3, le=50)
    total_length_m: Length | None = None
    total_mass_kg: Mass | None = None
    link_lengths_m: list[Length] | None = None
    link_masses_kg: list[Mass] | None = None
    link_inertias_kg_m2: list[Inertia] | None = Field(
        None, description="centroidal inertias; default uniform rod m l^2 / 12"
    )
    provenance: Provenance = Provenance()

    @model_validator(mode="after")
    def _check_body(self) -> Body:
        for name, total, per_link in (
            ("length", self.total_length_m, self.link_lengths_m),
            ("mass", self.total_mass_kg, self.link_masses_kg),
        ):
            if (total is None) == (per_link is None):
                raise ValueError(
                    f"give exactly one of total_{name}_* or link_{name}*s_* (per-link list)"
                )
        for name in ("link_lengths_m", "link_masses_kg", "link_inertias_kg_m2"):
            values = getattr(self, name)
            if values is not None and len(values) != self.n_links:
                raise ValueError(f"{name} has {len(values)} entries; n_links is {self.n_links}")
        return self

    def lengths_m(self) -> list[float]:
        if self.link_lengths_m is not None:
            return list(self.link_lengths_m)
        return [self.total_length_m / self.n_links] * self.n_links  # type: ignore[operator]

    def masses_kg(self) -> list[float]:
        if self.link_masses_kg is not None:
            return list(self.link_masses_kg)
        return [self.total_mass_kg / self.n_links] * self.n_links  # type: ignore[operator]

    def inertias_kg_m2(self) -> list[float]:
        if self.link_inertias_kg_m2 is not None:
            return list(self.link_inertias_kg_m2)
        return [m * length * length / 12.0 for m, length in zip(self.masses_kg(), self.lengths_m())]
