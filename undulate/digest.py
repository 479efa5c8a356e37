"""The physics digest: a hash of every source file that decides a run's numbers.

Those are every source and data file of ``undulate/physics/`` (the kernel) and the modules that
build and drive a run around it: ``assemble.py`` (the parameter vector), ``simulation.py`` (the
period loop) and ``steady.py`` (the stop rule). It is the identity of a run's result: the run
cache (:mod:`undulate.sweeps.cache`) records it with every stored run and compares it to find
stale records, and every folder's manifest records it (:mod:`undulate.storage`). The numba cache
folder is named by the kernel's digest alone (:func:`kernel_digest`,
:func:`undulate.physics.source_digest`): only the kernel is compiled, so a stop-rule edit keeps
the compiled kernel. It hashes the files without importing them, so that storage and the
manifests never load the kernel or numba.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

PHYSICS_DIR = Path(__file__).parent / "physics"
# The modules outside the kernel whose code changes what a run gives.
RUN_MODULES = tuple(
    Path(__file__).parent / name for name in ("assemble.py", "simulation.py", "steady.py")
)


def folder_digest(folder: Path) -> str:
    """A hash (16 hex digits) of the names and bytes of the ``*.py`` and ``*.json`` files of
    ``folder`` (not its subfolders), in name order."""
    digest = hashlib.sha256()
    for path in sorted([*folder.glob("*.py"), *folder.glob("*.json")]):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def kernel_digest() -> str:
    """The digest of the physics kernel's sources (the one its numba cache is named by)."""
    return folder_digest(PHYSICS_DIR)


def physics_digest() -> str:
    """A hash (16 hex digits) of the kernel's digest and the names and bytes of
    :data:`RUN_MODULES`: the digest every stored run and manifest records."""
    digest = hashlib.sha256(kernel_digest().encode())
    for path in RUN_MODULES:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]
