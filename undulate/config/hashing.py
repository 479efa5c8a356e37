"""The content hash that names a resolved config (run folders, sweep points, sweep folders)."""

from __future__ import annotations

import hashlib
import json

from pydantic import BaseModel


def config_hash(config: BaseModel) -> str:
    """Content hash (sha256, hex) of a resolved config, independent of key order."""
    text = json.dumps(config.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
