"""Content hashes of resolved configs: :func:`config_hash` names run folders, sweep points and
sweep folders (every field counts, names and provenance tags included);
:func:`physics_content` is what the run cache keys a run by (only what changes the numbers)."""

from __future__ import annotations

import hashlib
import json
from typing import Any

from pydantic import BaseModel

# Fields that describe a value without changing it: names, stiffness labels, descriptions and
# provenance tags (``provenance``, a friction law's ``source``, ``<field>_source``). Two configs
# that differ only in these give the same simulation, so the run cache leaves them out.
DESCRIPTIVE_FIELDS = frozenset(
    {"name", "label", "description", "provenance", "source", "uncertainty"}
)


def config_hash(config: BaseModel) -> str:
    """Content hash (sha256, hex) of a resolved config, independent of key order."""
    text = json.dumps(config.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def physics_content(doc: Any) -> Any:
    """A resolved config's JSON dump without its descriptive fields (:data:`DESCRIPTIVE_FIELDS`
    and every ``*_source``), at any depth: what a simulation's numbers depend on."""
    if isinstance(doc, dict):
        return {
            k: physics_content(v)
            for k, v in doc.items()
            if k not in DESCRIPTIVE_FIELDS and not k.endswith("_source")
        }
    if isinstance(doc, list):
        return [physics_content(v) for v in doc]
    return doc
