"""Joint materials: the torsional spring-damper of each passive joint (docs/model.md §4)."""

from __future__ import annotations

from pydantic import Field

from undulate.config.schema.base import Model, Provenance, SafeName, Tag


class Material(Model):
    """A joint material: torsional spring-damper (docs/model.md §4)."""

    name: SafeName
    label: int | None = Field(None, ge=1, le=5, description="stiffness rank 1 (softest) .. 5")
    stiffness_N_m_per_rad: float = Field(ge=1e-9, le=1e3)
    damping_N_m_s_per_rad: float = Field(ge=0.0, le=1e2)
    stiffness_source: Tag = "published"
    damping_source: Tag = "estimated"
    uncertainty: dict[str, float] | None = None
    provenance: Provenance = Provenance()
