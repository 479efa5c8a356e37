"""Pure numerical core: numpy/numba functions of float64 arrays and scalars only.

Nothing here imports config, I/O or plotting. Parameters reach the kernels as one packed
float64 vector whose layout is defined in :mod:`undulate.physics.layout`.

Numba's on-disk cache checks only the source file of each cached function, so a compiled
integrator would keep an inlined copy of an edited kernel from another file. To make that
impossible, the cache lives in a folder named by a hash of every source and data file of this
package (``*.py`` and the integrator's ``tableaux.json``; unless ``NUMBA_CACHE_DIR`` is set): any
edit to the physics starts a fresh cache.
"""

from __future__ import annotations

import os
from pathlib import Path

from undulate.digest import folder_digest


def source_digest() -> str:
    """A hash (16 hex digits) of every source and data file of this package
    (:func:`undulate.digest.kernel_digest`). It names the numba cache folder; the run cache
    records a digest of this and of the modules that drive a run
    (:func:`undulate.digest.physics_digest`), so a result made by other code is never used
    silently."""
    return folder_digest(Path(__file__).parent)


def _cache_dir() -> Path:
    name = f"numba-{source_digest()}"
    candidates = [
        Path(__file__).parent / "__pycache__" / name,
        Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "undulate" / name,
    ]
    for folder in candidates:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    return candidates[0]


if not os.environ.get("NUMBA_CACHE_DIR"):
    import numba

    CACHE_DIR = _cache_dir()
    numba.config.CACHE_DIR = str(CACHE_DIR)
else:
    CACHE_DIR = Path(os.environ["NUMBA_CACHE_DIR"])

# the compiled functions a run needs first: when their index files are in the cache, a run
# loads them (about a second) instead of compiling them (about 30 s)
_FIRST_COMPILED = ("integrator._advance", "rhs.sample_outputs")


def kernel_cached() -> bool:
    """Whether numba's cache holds the compiled integrator for these physics sources (if not,
    the first run compiles it, about 30 s on one core)."""
    try:
        return all(any(CACHE_DIR.rglob(f"{name}-*.nbi")) for name in _FIRST_COMPILED)
    except OSError:
        return False
