"""The base of every config model, and the provenance tags that say where each value comes from.

Every number carries its unit in its field name (SI throughout). Models forbid unknown keys,
reject NaN/inf and do not coerce strings to numbers.
"""

from __future__ import annotations

import re
import typing
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator
from pydantic.fields import FieldInfo

Tag = Literal["published", "derived", "estimated", "measured", "fitted"]

# A name that becomes part of a file name (figures per substrate, calibrated and characterized
# configs): one path component of safe characters, so no '/', '\\', NUL or '..' can lead a write
# outside the command's folder (docs/security.md)
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$"


def check_unique(names: list[str], message: str) -> None:
    """ValueError ``message`` (its ``{}`` the names, sorted) if a name stands more than once
    in ``names``: a model validator's check of its items' names."""
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(message.format(", ".join(twice)))


def check_name(value: str) -> str:
    """``value`` if it is a safe name (:data:`NAME_PATTERN`, no ``..``), else a ValueError."""
    if re.fullmatch(NAME_PATTERN[1:-1], value) is None or ".." in value:
        raise ValueError(
            "not a safe name: it becomes part of file names, so it must match "
            f"{NAME_PATTERN} (letters, digits and . _ -, at most 64) and not contain '..'"
        )
    return value


SafeName = Annotated[str, AfterValidator(check_name)]


class Model(BaseModel):
    """Base of all config models: strict, immutable, no unknown keys, finite numbers only."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)

    @model_validator(mode="after")
    def _check_value_tags(self) -> Model:
        provenance = getattr(self, "provenance", None)
        if isinstance(provenance, Provenance):
            for key in provenance.values:
                _check_field_path(self, key)
        return self


# ---------------------------------------------------------------- provenance of every value
class Provenance(Model):
    """Where a set of values comes from.

    ``source`` summarises the file (the least certain of its values); ``values`` tags single
    values by their field path in the file (``waveform.beta``, ``link_masses_kg``), including
    values the model fills in when a field is left out (a uniform split, rod inertias). Values
    with their own ``*_source`` field (materials, ``eps_source``) or inside a friction law (its
    ``source``) are tagged there; :func:`value_sources` collects every tag of a config.
    """

    source: Tag = Field(
        "estimated", description="published | derived | estimated | measured | fitted"
    )
    note: str = ""
    values: dict[str, Tag] = Field(
        default_factory=dict, description="per-value tags: field path in this file -> tag"
    )
    data_file: str | None = None
    data_sha256: str | None = None
    created_by: str | None = None
    fit_statistics: dict[str, float] | None = None


def _check_field_path(model: BaseModel, key: str) -> bool:
    """Whether a tag's field path names a value of ``model``; False for a field of another
    variant of a waveform or friction law (a tag left by ``--set waveform={shape: sine}``);
    an error for a path that names no field at all."""
    current: Any = model
    holder: FieldInfo | None = None  # the field that holds ``current``
    parts = key.split(".")
    for i, part in enumerate(parts):
        fields = type(current).model_fields if isinstance(current, BaseModel) else {}
        if part not in fields or part == "provenance":
            # a waveform or friction law (a tagged union): the field may belong to another variant
            variants = model_classes(holder.annotation) if holder and holder.discriminator else []
            if any(part in v.model_fields for v in variants):
                return False
            allowed = ", ".join(f for f in fields if f != "provenance") or "none"
            raise ValueError(
                f"provenance.values: {key!r} names no field of this file "
                f"({part!r} not among: {allowed})"
            )
        holder = fields[part]
        current = getattr(current, part)
        if i < len(parts) - 1 and not isinstance(current, BaseModel):
            raise ValueError(f"provenance.values: {key!r}: {part!r} has no fields")
    return True


def value_sources(model: BaseModel, prefix: str = "") -> dict[str, str]:
    """Every provenance tag of a config, keyed by dotted field path (list items by index):
    ``provenance.values`` entries, ``<name>_source`` fields (tagging ``<name>_*`` values) and a
    friction law's ``source`` (tagging its coefficients)."""
    tags: dict[str, str] = {}
    fields = type(model).model_fields
    provenance = getattr(model, "provenance", None)
    sources = {n[: -len("_source")]: getattr(model, n) for n in fields if n.endswith("_source")}
    own_source = getattr(model, "source", None) if "source" in fields else None
    for name in fields:
        if name == "provenance" or name == "source" or name.endswith("_source"):
            continue
        value = getattr(model, name)
        path = prefix + name
        if isinstance(value, BaseModel):
            tags.update(value_sources(value, path + "."))
        elif isinstance(value, list) and value and isinstance(value[0], BaseModel):
            for i, item in enumerate(value):
                tags.update(value_sources(item, f"{path}.{i}."))
        elif isinstance(value, list) and value and isinstance(value[0], list):
            for i, row in enumerate(value):
                for k, item in enumerate(row):
                    if isinstance(item, BaseModel):
                        tags.update(value_sources(item, f"{path}.{i}.{k}."))
        stem = name.split("_", 1)[0]
        if stem in sources:
            tags[path] = sources[stem]
        elif own_source is not None and value is not None and not isinstance(value, str):
            tags[path] = own_source
    if isinstance(provenance, Provenance):
        tags.update(
            {
                prefix + key: tag
                for key, tag in provenance.values.items()
                if _check_field_path(model, key)
            }
        )
    return tags


def model_classes(annotation: Any) -> list[type[BaseModel]]:
    """The model classes an annotation names (the members of a union, a list's item type)."""
    return [a for a in walk_types(annotation) if isinstance(a, type) and issubclass(a, BaseModel)]


def walk_types(annotation: Any) -> list[Any]:
    """An annotation and every type argument inside it, depth first."""
    out = [annotation]
    for arg in typing.get_args(annotation):
        out.extend(walk_types(arg))
    return out


def variant_tags(union: Any) -> tuple[str, ...]:
    """The tags of a tagged union (``FrictionLaw``, ``Waveform``): each member's discriminator
    value, in member order."""
    (discriminator,) = {m.discriminator for m in typing.get_args(union)[1:] if m.discriminator}
    return tuple(
        tag
        for member in model_classes(union)
        for tag in typing.get_args(member.model_fields[discriminator].annotation)
    )
