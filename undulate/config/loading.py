"""Reading a config: a YAML file, its ``--set`` overrides, its references, one validation."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from undulate.config.assign import Assignment, apply, assignments
from undulate.config.errors import format_validation_error
from undulate.config.loader import read_yaml
from undulate.config.overrides import apply_overrides
from undulate.config.schema.base import Model
from undulate.errors import ConfigError


def validate(
    model: type[Model], doc: dict[str, Any], source: str = "", base_dir: Path | None = None
) -> Any:
    """Validate a raw document; any problem becomes one :class:`ConfigError`."""
    try:
        return model.model_validate(doc, context={"base_dir": str(base_dir or Path.cwd())})
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source, model)) from None
    except RecursionError:
        raise ConfigError(f"invalid configuration {source}: document nested too deeply") from None


def load_config(model: type[Model], path: str | Path, overrides: list[str] | None = None) -> Any:
    """Read a YAML file, apply ``--set`` overrides, resolve references and validate."""
    path = Path(path)
    doc = read_yaml(path)
    doc = apply_overrides(doc, overrides or [], path.parent)
    return validate(model, doc, source=f"({path})", base_dir=path.parent)


def experiment_at(
    base: Model, values: Mapping[str, Any] | Iterable[Assignment], base_dir: Path | None = None
) -> Any:
    """``base`` (a validated config) with the values assigned (:func:`undulate.config.assign
    .apply`), validated again by its model: a value it refuses is one :class:`ConfigError`
    naming the field and its allowed range."""
    items = assignments(values)
    if not items:
        return base
    doc = apply(base.model_dump(mode="json"), items, base_dir)
    return validate(type(base), doc, source="(varied values)", base_dir=base_dir)
