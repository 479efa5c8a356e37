"""How a result was made: versions, git commit, command line, times, config hash."""

from __future__ import annotations

import datetime as dt
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

import undulate

DEPENDENCIES = (
    "numpy",
    "scipy",
    "numba",
    "pandas",
    "pyarrow",
    "pydantic",
    "joblib",
    "matplotlib",
    "typer",
)


def now_iso() -> str:
    return dt.datetime.now(dt.UTC).isoformat(timespec="seconds")


def dependency_versions() -> dict[str, str]:
    versions = {"python": platform.python_version(), "undulate": undulate.__version__}
    for name in DEPENDENCIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def git_commit() -> str | None:
    """Commit of the undulate source tree (with ``-dirty`` if modified), or None."""
    src = Path(undulate.__file__).resolve().parent.parent
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=src,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=src,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def describe(
    *, command: list[str], config_hash: str, integrator: str, started: str, **extra: Any
) -> dict[str, Any]:
    """The provenance record written to every run folder."""
    return {
        "command": command,
        "config_hash": config_hash,
        "integrator": integrator,
        "undulate_version": undulate.__version__,
        "versions": dependency_versions(),
        "git_commit": git_commit(),
        "started": started,
        "finished": now_iso(),
        **extra,
    }
