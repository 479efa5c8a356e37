"""The body: a planar chain of rigid links (docs/model.md §1) and where each link touches the
ground (docs/model.md §5.1)."""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import Field, SerializerFunctionWrapHandler, model_serializer, model_validator

from undulate.config.schema.base import Model, Provenance, Tag

Length = Annotated[float, Field(ge=1e-4, le=1e3, description="[m]")]
Mass = Annotated[float, Field(ge=1e-6, le=1e3, description="[kg]")]
Inertia = Annotated[float, Field(ge=1e-15, le=1e3, description="[kg m^2]")]

MAX_CONTACTS_PER_LINK = 8  # a module has two wheels; eight bounds the kernel's work per link
SHARE_SUM_TOLERANCE = 1e-9  # the shares of a link sum to 1 within this (decimal fractions)
# The bend at which neighbouring modules would touch (estimated: a right angle); a run whose
# joints bend further is outside the model, which has no contact between links
DEFAULT_MAX_BEND_RAD = 0.5 * math.pi


class Contact(Model):
    """A point where a link touches the ground, in the link frame from the link's centre, and
    the share of the link's weight it carries (docs/model.md §5.1)."""

    along_m: float = Field(
        0.0, ge=-1.0, le=1.0, description="along the link axis, towards the head [m]"
    )
    across_m: float = Field(
        0.0, ge=-1.0, le=1.0, description="across the axis, to the link's left (+n) [m]"
    )
    share: float = Field(gt=0.0, le=1.0, description="share of the link's weight [-]")
    source: Tag = "estimated"


Layout = Annotated[list[Contact], Field(min_length=1, max_length=MAX_CONTACTS_PER_LINK)]


class Body(Model):
    """The chain of links (docs/model.md §1). Give totals (uniform split) or per-link lists.

    Contacts (docs/model.md §5.1): ``contacts`` is one layout for every link, ``link_contacts``
    one layout per link (tail first); give at most one. Without either, each link touches the
    ground at its centre with its whole weight, and neither field is written to the dump, so
    config hashes stay what they were before contact layouts existed.

    ``max_bend_rad`` is the largest joint bend the model holds for: the links have no contact
    with each other, so a run whose window bends a joint further (a folded body, its links
    crossing) is ``not_converged`` with no error bound, and a converged run from rest stops
    soon after it folds (docs/model.md §8). At its default it is not written to the dump
    either.
    """

    n_links: int = Field(5, ge=3, le=50)
    total_length_m: Length | None = None
    total_mass_kg: Mass | None = None
    link_lengths_m: list[Length] | None = None
    link_masses_kg: list[Mass] | None = None
    link_inertias_kg_m2: list[Inertia] | None = Field(
        None, description="centroidal inertias; default uniform rod m l^2 / 12"
    )
    contacts: Layout | None = Field(
        None, description="one contact layout for every link; default one contact at the centre"
    )
    link_contacts: list[Layout] | None = Field(
        None, description="a contact layout per link, tail first"
    )
    max_bend_rad: float = Field(
        DEFAULT_MAX_BEND_RAD,
        ge=0.05,
        le=100.0,
        description=(
            "largest joint bend the model holds for: beyond it neighbouring modules would touch "
            "(a large value turns the check off) [rad]"
        ),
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
        for name in ("link_lengths_m", "link_masses_kg", "link_inertias_kg_m2", "link_contacts"):
            values = getattr(self, name)
            if values is not None and len(values) != self.n_links:
                raise ValueError(f"{name} has {len(values)} entries; n_links is {self.n_links}")
        if self.contacts is not None and self.link_contacts is not None:
            raise ValueError("give at most one of contacts (every link) or link_contacts")
        layouts = self.contact_layouts()
        if layouts is not None:
            field = "contacts" if self.contacts is not None else "link_contacts.{i}"
            for i, (layout, length) in enumerate(zip(layouts, self.lengths_m(), strict=True)):
                where = field.format(i=i)
                total = sum(c.share for c in layout)
                if abs(total - 1.0) > SHARE_SUM_TOLERANCE:
                    raise ValueError(
                        f"{where}: the shares sum to {total:.12g}; allowed: 1 "
                        f"(within {SHARE_SUM_TOLERANCE:g}), each link carries its whole weight"
                    )
                for k, c in enumerate(layout):
                    if abs(c.along_m) > 0.5 * length:
                        raise ValueError(
                            f"{where}.{k}.along_m: {c.along_m:g} m lies off link {i + 1}; "
                            f"allowed: {-0.5 * length:g} <= value <= {0.5 * length:g} "
                            "(half its length)"
                        )
        return self

    @model_serializer(mode="wrap")
    def _leave_out_the_centre_contacts(self, handler: SerializerFunctionWrapHandler) -> Any:
        # the defaults (one contact at each centre, the right-angle bend) are not written, so
        # that every resolved config, hash and stored row stays what it was before they existed
        data = handler(self)
        if isinstance(data, dict):
            for name in ("contacts", "link_contacts"):
                if data.get(name, 0) is None:
                    data.pop(name)
            if data.get("max_bend_rad") == DEFAULT_MAX_BEND_RAD:
                data.pop("max_bend_rad")
        return data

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

    def contact_layouts(self) -> list[list[Contact]] | None:
        """The contact layout of each link (tail first), or None for the default: one contact
        at each link's centre carrying its whole weight."""
        if self.link_contacts is not None:
            return [list(layout) for layout in self.link_contacts]
        if self.contacts is not None:
            return [list(self.contacts)] * self.n_links
        return None
