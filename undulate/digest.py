"""The physics digest: a hash of every source and data file of ``undulate/physics/``.

It is the identity of the physics: it names the numba cache folder (:mod:`undulate.physics`),
the run cache (:mod:`undulate.sweeps.cache`) records it with every stored run and every folder's
manifest records it (:mod:`undulate.storage`). It hashes the files without importing the
package, so that storage and the manifests never load the kernel or numba.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PHYSICS_DIR = Path(__file__).parent / "physics"


def folder_digest(folder: Path) -> str:
    """A hash (16 hex digits) of the names and bytes of the ``*.py`` and ``*.json`` files of
    ``folder`` (not its subfolders), in name order."""
    digest = hashlib.sha256()
    for path in sorted([*folder.glob("*.py"), *folder.glob("*.json")]):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def physics_digest() -> str:
    """The digest of the physics kernel's sources (the one its numba cache is named by)."""
    return folder_digest(PHYSICS_DIR)
