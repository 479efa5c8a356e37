"""Pydantic validation errors flattened to one ``field.path: message`` line per problem.

A range error also says what is allowed (``allowed: 0 < value <= 1000``), read from the field's
constraints; an unknown field, the known ones it most likely meant (``did you mean
omega_rad_s?``); union tags (``exp_plateau``, ``trapezoid``) are left out of the field path.
"""

from __future__ import annotations

import contextlib
import typing
from typing import Any

import annotated_types as at
from pydantic import BaseModel, ValidationError

from undulate.config.loader import short_repr
from undulate.config.schema.actuation import Waveform
from undulate.config.schema.base import model_classes, variant_tags, walk_types
from undulate.config.schema.friction import FrictionLaw
from undulate.errors import did_you_mean

# pydantic puts the tag of a union member in an error's location ('exp_plateau', 'trapezoid');
# the field path a user reads leaves it out
_UNION_TAGS = frozenset(variant_tags(FrictionLaw) + variant_tags(Waveform))
_BOUND_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}


def _walk(root: type[BaseModel], loc: tuple[Any, ...]) -> tuple[list[Any], Any]:
    """The model class(es) that the field at ``loc`` belongs to (several: a union) and the
    field's info; ``([], None)`` when ``loc`` leaves the models."""
    classes: list[Any] = [root]  # the model class(es) the next part belongs to (several: a union)
    info = None
    for part in loc:
        if isinstance(part, int):
            continue  # a list index: same item type
        owner = [c for c in classes if part in c.model_fields]
        if not owner:
            # a union tag ('exp_plateau', 'trapezoid'): keep the member class it names
            tag = info.discriminator if info is not None else None
            classes = [
                c
                for c in classes
                if tag in c.model_fields and part in typing.get_args(c.model_fields[tag].annotation)
            ]
            if not classes:
                return [], None
            continue
        info = owner[0].model_fields[part]
        classes = model_classes(info.annotation)
    return classes, info


def not_one_of(option: str, value: str, allowed: list[str] | tuple[str, ...]) -> str:
    """``--method: 'morri' is not one of morris, sobol; did you mean morris?``"""
    found = did_you_mean(value, list(allowed))
    hint = f"; did you mean {' or '.join(found)}?" if found else ""
    return f"{option}: {value!r} is not one of {', '.join(allowed)}{hint}"


def _suggest(root: type[BaseModel], loc: tuple[Any, ...]) -> str:
    """``"; did you mean omega_rad_s?"`` for an unknown field at ``loc`` ('' if nothing close)."""
    if not loc or not isinstance(loc[-1], str):
        return ""
    classes, _ = _walk(root, loc[:-1])
    known = sorted({f for c in classes for f in c.model_fields})
    found = did_you_mean(loc[-1], known)
    return f"; did you mean {' or '.join(found)}?" if found else ""


def _field_bounds(root: type[BaseModel], loc: tuple[Any, ...]) -> str:
    """``"allowed: 0 < value <= 1000"`` for the constrained number field at ``loc`` ('' if none)."""
    _, info = _walk(root, loc)
    if info is None:
        return ""
    nested = [m for a in walk_types(info.annotation) for m in getattr(a, "__metadata__", ())]
    metadata = (
        list(info.metadata) + nested + [x for m in nested for x in getattr(m, "metadata", ())]
    )
    lo = next((f"{m.gt:g} < " for m in metadata if isinstance(m, at.Gt)), None) or next(
        (f"{m.ge:g} <= " for m in metadata if isinstance(m, at.Ge)), ""
    )
    hi = next((f" < {m.lt:g}" for m in metadata if isinstance(m, at.Lt)), None) or next(
        (f" <= {m.le:g}" for m in metadata if isinstance(m, at.Le)), ""
    )
    return f"; allowed: {lo}value{hi}" if lo or hi else ""


def format_validation_error(
    exc: ValidationError, source: str, model: type[BaseModel] | None = None
) -> str:
    """Flatten a pydantic error to ``field.path: message; allowed: ... (got value)`` lines."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = ".".join(_loc_part(p) for p in err["loc"] if not _is_union_tag(p)) or "(top level)"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] in _BOUND_ERRORS and model is not None:
            # the range is a courtesy; never let it hide the error
            with contextlib.suppress(Exception):
                msg += _field_bounds(model, tuple(err["loc"]))
        if err["type"] == "extra_forbidden" and model is not None:
            with contextlib.suppress(Exception):  # so is the suggestion
                msg += _suggest(model, tuple(err["loc"]))
        got = err.get("input")
        shown = (
            ""
            if isinstance(got, (dict, list)) or err["type"] == "missing"
            else f" (got {short_repr(got)})"
        )
        lines.append(f"  {loc}: {msg}{shown}")
    head = f"invalid configuration {source}" if source else "invalid configuration"
    return head + ":\n" + "\n".join(dict.fromkeys(lines))


def _loc_part(part: Any) -> str:
    text = str(part)
    return text if text.isprintable() and text.strip() == text and text else repr(text)


def _is_union_tag(part: Any) -> bool:
    return isinstance(part, str) and part in _UNION_TAGS
