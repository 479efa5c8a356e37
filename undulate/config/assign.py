"""Values at config paths: the one way a command sets a field of a config.

``--set``, ``sweep --grid``, ``optimize --vary``, ``sensitivity --vary``, ``calibrate --fit`` and
a targets file's ``set:`` and ``alternatives:`` all become :class:`Assignment` s (a path and a
plain YAML value) applied by :func:`apply` to the raw document, which is then validated by the
same models as a YAML file (docs/studies.md, "Config paths").

- **Path**: dotted parts, each a mapping key or a list index (``joints.0``, ``-1`` the last);
  ``*`` stands for every index of a list (``joints.*.stiffness_N_m_per_rad``). A part that goes
  through a reference (a shipped name, a path or a stiffness label) inlines the referenced file
  first, so any field of the resolved config can be set.
- **Value**: text is read as YAML with the loader's limits (:func:`parse_value`); a value is
  written back as text by one rule (:func:`value_text`), so that reading it gives it again.
- **Order**: ``body.n_links`` first, with the joint list resized to the new body
  (:func:`resize_joints`), then every other assignment in the order given; a ``*`` expands
  over the list as it is then (so over the joints of the resized body).
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from undulate.config.limits import MAX_NESTING
from undulate.config.loader import YamlRefused, parse_yaml, plain_data, short_repr
from undulate.config.resolution import resolve_material, resolve_reference
from undulate.errors import ConfigError

WILDCARD = "*"
N_LINKS = "body.n_links"
N_LINKS_RANGE = (3, 50)  # the body model's bounds: a count outside is refused by validation
# first path part -> the kind of config its references name
REFERENCE_KINDS = {
    "substrate": "substrates",
    "substrates": "substrates",
    "actuation": "actuation",
    "body": "body",
    "joints": "materials",
    "materials": "materials",
    "joint_sets": "materials",
}


@dataclass(frozen=True)
class Assignment:
    """``value`` (plain YAML data) at the dotted config ``path``; ``where`` names it in an
    error message (the option and text it came from)."""

    path: str
    value: Any
    where: str = ""

    @property
    def parts(self) -> list[str]:
        return self.path.split(".")

    def label(self) -> str:
        return self.where or f"{self.path}={short_repr(self.value)}"


def parse_path(path: str, where: str) -> str:
    """``path`` stripped, if it is one of the grammar (non-empty parts, ``*`` a whole part and
    not the first); a :class:`ConfigError` naming ``where`` otherwise."""
    path = path.strip()
    parts = path.split(".")
    if not path or not all(parts):
        raise ConfigError(f"{where}: empty part in config path {short_repr(path)}")
    if len(parts) > MAX_NESTING:  # no config is nested deeper than a YAML document may be
        raise ConfigError(f"{where}: a config path of {len(parts)} parts; at most {MAX_NESTING}")
    for part in parts:
        if part != part.strip() or any(c.isspace() for c in part):
            raise ConfigError(f"{where}: white space in config path {path!r}")
        if WILDCARD in part and part != WILDCARD:
            raise ConfigError(f"{where}: {part!r}: {WILDCARD} stands for a whole list index")
    if parts[0] == WILDCARD:
        raise ConfigError(f"{where}: {path!r} starts with {WILDCARD}; it stands for a list index")
    return path


def split_path(text: str, where: str, forms: str) -> tuple[str, str]:
    """``PATH=SPEC`` -> the checked path and the spec text (stripped)."""
    if "=" not in text:
        raise ConfigError(f"{where}: expected {forms}")
    path, spec = text.split("=", 1)
    return parse_path(path, where), spec.strip()


def parse_value(text: str, where: str) -> Any:
    """A value written as YAML (``12``, ``1e-3``, ``panel``, ``[3,5,4]``; empty: ``""``)."""
    try:
        value = parse_yaml(text) if text.strip() else ""
    except YamlRefused as exc:
        raise ConfigError(f"{where}: {exc.problem}") from None
    except yaml.YAMLError:
        raise ConfigError(f"{where}: value {short_repr(text)} is not valid YAML") from None
    return plain_data(value, where)


def parse_assignment(text: str, option: str = "--set") -> Assignment:
    """``"actuation.omega_rad_s=12"`` -> ``Assignment("actuation.omega_rad_s", 12)``."""
    where = f"{option} {short_repr(text)}"
    path, raw = split_path(text, where, "PATH=VALUE")
    return Assignment(path, parse_value(raw, where), where)


def value_text(value: Any) -> str:
    """A value as YAML text that :func:`parse_value` reads back as the same value: a name or a
    path as it is, a number exactly (``repr``: ``0.1``, ``1e-08``; an int stays an int), lists
    and mappings as JSON (a flow-style YAML subset)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{value!r} is not a finite number")
    if isinstance(value, str):
        try:
            same = parse_yaml(value) == value
        except yaml.YAMLError:
            same = False
        if same:
            return value
    return json.dumps(value, sort_keys=True, allow_nan=False)


def assignments(values: Mapping[str, Any] | Iterable[Assignment], where: str = "") -> list[Any]:
    """Assignments from ``path -> value`` (each path checked) or passed through."""
    if isinstance(values, Mapping):
        return [Assignment(parse_path(p, where or p), v, where) for p, v in values.items()]
    return list(values)


def repeated(items: Iterable[str]) -> list[str]:
    """The items given more than once, sorted (a path set twice, a name used twice)."""
    seen: set[str] = set()
    twice: set[str] = set()
    for item in items:
        (twice if item in seen else seen).add(item)
    return sorted(twice)


def resize_joints(joints: list[Any], n_joints: int) -> list[Any]:
    """The joint list of a body with ``n_joints`` passive joints: each new joint takes the
    material of the old joint at the same relative position from tail to head."""
    n_old = len(joints)
    return [
        copy.deepcopy(joints[min(int((j + 0.5) * n_old / n_joints), n_old - 1)])
        for j in range(n_joints)
    ]


def apply(
    doc: Mapping[str, Any],
    values: Mapping[str, Any] | Iterable[Assignment],
    base_dir: Path | None = None,
) -> dict[str, Any]:
    """A new document: ``doc`` (raw, or a resolved dump) with every assignment applied in the
    order of the module docstring. A path the document cannot take is a ConfigError naming the
    assignment."""
    out: dict[str, Any] = json.loads(json.dumps(doc))  # a deep copy of plain YAML data
    items = assignments(values)
    ordered = [a for a in items if a.path == N_LINKS] + [a for a in items if a.path != N_LINKS]
    base = base_dir or Path.cwd()
    for item in ordered:
        _assign(out, out, item.parts, item, base)
        if item.path == N_LINKS and _resizable(out.get("joints"), item.value):
            out["joints"] = resize_joints(out["joints"], item.value - 2)
    return out


def _resizable(joints: Any, n_links: Any) -> bool:
    """Whether a joint list can follow a new link count (a bad count is left to validation)."""
    whole = isinstance(n_links, int) and not isinstance(n_links, bool)
    in_range = whole and N_LINKS_RANGE[0] <= n_links <= N_LINKS_RANGE[1]
    return isinstance(joints, list) and bool(joints) and in_range


def expand_path(path: str, doc: Mapping[str, Any]) -> list[str]:
    """The paths a ``*`` path stands for in ``doc`` (a resolved dump): one per index of each
    list it stands in; ``[path]`` itself if it has no ``*``."""
    parts = path.split(".")
    if WILDCARD not in parts:
        return [path]
    star = parts.index(WILDCARD)
    prefix = ".".join(parts[:star])
    node = node_at(doc, prefix, name=path)
    if not isinstance(node, list) or not node:
        raise ConfigError(f"{path}: {prefix!r} is not a list to expand")
    rest = parts[star + 1 :]
    out: list[str] = []
    for i in range(len(node)):
        out += expand_path(".".join([*parts[:star], str(i), *rest]), doc)
    return out


def node_at(doc: Mapping[str, Any], path: str, *, name: str | None = None) -> Any:
    """The value at a dotted config path of a resolved config dump, or a ConfigError naming
    (``name``, default the path) the first part that is not there."""
    node: Any = doc
    for part in path.split("."):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, Mapping) and part in node:
            node = node[part]
        else:
            raise ConfigError(f"{name or path}: no such field in the experiment ({part!r})")
    return node


def number_at(doc: Mapping[str, Any], path: str, *, name: str | None = None) -> int | float:
    """:func:`node_at`, refused with a ConfigError unless it is a number."""
    node = node_at(doc, path, name=name)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ConfigError(f"{name or path}: not a number in the experiment (it is {node!r})")
    return node


class _Context:
    """Stands in for pydantic's ValidationInfo when resolving outside validation."""

    def __init__(self, base_dir: Path, parameter_set: Any = None) -> None:
        self.context = {"base_dir": str(base_dir)}
        self.data = {"parameter_set": parameter_set} if parameter_set is not None else {}


def _assign(doc: dict[str, Any], node: Any, parts: list[str], item: Assignment, base: Path) -> None:
    """Set ``parts`` below ``node`` (``doc`` is the whole document, for references)."""
    part, rest = parts[0], parts[1:]
    if part == WILDCARD:
        if not isinstance(node, list) or not node:
            raise ConfigError(
                f"{item.label()}: {WILDCARD} stands for every index of a list; here it is "
                f"{'an empty list' if isinstance(node, list) else 'a ' + type(node).__name__}"
            )
        for i in range(len(node)):
            _assign(doc, node, [str(i), *rest], item, base)
        return
    if not rest:
        _set_child(node, part, copy.deepcopy(item.value), item)
        return
    child = _get_child(node, part, item)
    kind = REFERENCE_KINDS.get(item.parts[0])
    if kind and isinstance(child, (str, int)) and not isinstance(child, bool):
        child = _inline_reference(kind, child, base, item, doc.get("parameter_set"))
    elif child is None:
        child = {}
    _set_child(node, part, child, item)
    _assign(doc, child, rest, item, base)


def _inline_reference(
    kind: str, ref: str | int, base_dir: Path, item: Assignment, parameter_set: Any = None
) -> Any:
    info: Any = _Context(base_dir, parameter_set)
    try:
        return (
            resolve_material(ref, info)
            if kind == "materials"
            else resolve_reference(kind, ref, info)
        )
    except ValueError as exc:
        raise ConfigError(f"{item.label()}: {exc}") from None


def _get_child(node: Any, part: str, item: Assignment) -> Any:
    if isinstance(node, dict):
        return node.get(part)
    if isinstance(node, list):
        return node[_index(node, part, item)]
    raise ConfigError(
        f"{item.label()}: cannot descend into {part!r} (its parent is a {type(node).__name__})"
    )


def _set_child(node: Any, part: str, value: Any, item: Assignment) -> None:
    if isinstance(node, dict):
        node[part] = value
    elif isinstance(node, list):
        node[_index(node, part, item)] = value
    else:
        raise ConfigError(f"{item.label()}: cannot set {part!r} on a {type(node).__name__}")


def _index(node: list[Any], part: str, item: Assignment) -> int:
    if not part.lstrip("-").isdigit() or not -len(node) <= int(part) < len(node):
        raise ConfigError(
            f"{item.label()}: {part!r} is not an index of a list of {len(node)} items"
        )
    return int(part)
