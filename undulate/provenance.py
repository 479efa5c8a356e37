"""How a result was made: versions, git commit, command line, times, config hash, and whether
the installed versions are the ones locked in ``undulate/requirements.lock``."""

from __future__ import annotations

import datetime as dt
import platform
import re
import subprocess
from importlib import metadata, resources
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


LOCK_FILE = "requirements.lock"  # package data of undulate, written by make lock


def _canonical(name: str) -> str:
    """A distribution name as pip compares them (PEP 503): ``PyYAML`` and ``pyyaml`` are one."""
    return re.sub(r"[-_.]+", "-", name).lower()


def parse_lock(text: str) -> tuple[dict[str, str], str | None]:
    """The ``name==version`` pins of a lock file (canonical names) and its ``# python:`` line."""
    pins: dict[str, str] = {}
    python = None
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("# python:"):
            python = line.removeprefix("# python:").strip()
        elif line and not line.startswith("#") and "==" in line:
            name, _, version = line.partition("==")
            pins[_canonical(name)] = version.split(";")[0].strip()
    return pins, python


def installed_versions() -> dict[str, str]:
    """Every installed distribution (canonical name -> version), first on ``sys.path`` wins."""
    versions: dict[str, str] = {}
    for dist in metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            versions.setdefault(_canonical(name), dist.version)
    return versions


def runtime_requirements() -> list[str]:
    """Canonical names of undulate's own dependencies (no extras), from its installed metadata."""
    try:
        requires = metadata.requires("undulate") or []
    except metadata.PackageNotFoundError:
        return []
    names = []
    for req in requires:
        if "extra ==" in req:
            continue
        names.append(_canonical(re.split(r"[\s\[<>=!~;(]", req, maxsplit=1)[0]))
    return names


def _requirement_name(req: str) -> str:
    return _canonical(re.split(r"[\s\[<>=!~;(]", req.strip(), maxsplit=1)[0])


def runtime_closure(required: list[str]) -> set[str]:
    """``required`` and everything they need in turn (their installed metadata, extras left
    out): the packages a run of undulate imports from. pip, setuptools, wheel and the test
    tools are not in it unless a runtime dependency needs them."""
    seen: set[str] = set()
    todo = [_canonical(n) for n in required]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        try:
            requires = metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        todo += [_requirement_name(r) for r in requires if "extra ==" not in r.replace('"', "")]
    return seen


def lock_status(
    *,
    lock_text: str | None = None,
    installed: dict[str, str] | None = None,
    required: list[str] | None = None,
    runtime: set[str] | None = None,
) -> dict[str, Any]:
    """Whether the installed versions of undulate's runtime dependencies are the locked ones.

    ``matches`` is true when every locked package of the runtime (``runtime``, default
    :func:`runtime_closure` of ``required``) that is installed has its locked version and every
    runtime dependency of undulate is installed. Other locked packages that differ (pip,
    setuptools, the test tools) are listed in ``differs_not_runtime``, and locked packages that
    are absent (the test tools in a plain install) in ``not_installed``; neither counts against
    it.
    """
    if lock_text is None:
        lock = resources.files("undulate") / LOCK_FILE
        if not lock.is_file():
            return {"available": False, "note": f"no {LOCK_FILE} shipped with this installation"}
        lock_text = lock.read_text()
    pins, python = parse_lock(lock_text)
    installed = installed_versions() if installed is None else installed
    required = runtime_requirements() if required is None else required
    runtime = runtime_closure(required) if runtime is None else runtime
    all_differ = {
        name: {"locked": version, "installed": installed[name]}
        for name, version in sorted(pins.items())
        if name in installed and installed[name] != version
    }
    differs = {n: v for n, v in all_differ.items() if n in runtime}
    not_installed = sorted(name for name in pins if name not in installed)
    missing = sorted(name for name in required if name not in installed or name not in pins)
    return {
        "available": True,
        "file": f"undulate/{LOCK_FILE}",
        "matches": not differs and not missing,
        "compared": "the runtime dependencies of undulate and theirs",
        "differs": differs,
        "differs_not_runtime": {n: v for n, v in all_differ.items() if n not in runtime},
        "required_not_installed_or_not_locked": missing,
        "not_installed": not_installed,
        "python": {"locked": python, "installed": platform.python_version()},
    }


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
    *, command: list[str], started: str, config_hash: str = "", integrator: str = "", **extra: Any
) -> dict[str, Any]:
    """The provenance record written to every run folder (a folder that no simulation made,
    such as a trial or a comparison, has an empty ``config_hash`` and ``integrator``)."""
    return {
        "command": command,
        "config_hash": config_hash,
        "integrator": integrator,
        "undulate_version": undulate.__version__,
        "versions": dependency_versions(),
        "lock": lock_status(),
        "git_commit": git_commit(),
        "started": started,
        "finished": now_iso(),
        **extra,
    }
