"""Where a referenced config comes from: a shipped name, a path to a file, or a stiffness label.

A reference to a substrate, material, actuation or body is either a shipped name
(``configs/<kind>/<name>.yaml``, package data found with importlib.resources) or a path to a
``.yaml`` file, so files written by ``undulate characterize`` plug in directly. A joint material
may also be given by its stiffness label (``1`` .. ``5``). ``UNDULATE_CONFIG_DIR`` replaces the
shipped folder.
"""

from __future__ import annotations

import csv
import functools
import io
import os
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationInfo

from undulate.config.loader import read_text, read_yaml
from undulate.errors import ConfigError


def _shipped_config_root() -> Path:
    """The shipped configs: package data of ``undulate.configs`` (the top-level ``configs/`` of
    the source tree, mapped by ``pyproject.toml``), wherever undulate is installed."""
    root = resources.files("undulate.configs")
    if not isinstance(root, Path):  # a zip import; pip installs are always unpacked
        raise ConfigError(
            f"shipped configs are not on the file system ({root}); set UNDULATE_CONFIG_DIR"
        )
    return root


CONFIG_ROOT = Path(os.environ.get("UNDULATE_CONFIG_DIR") or _shipped_config_root())
SHIPPED_KINDS = ("substrates", "materials", "actuation", "body", "experiments")
# Named parameter sets: the shipped configs themselves are paper-estimate; another set is a
# folder configs/parameter_sets/<name>/ holding <kind>/<name>.yaml files that replace the
# shipped ones of the same name (the others stay paper-estimate's). An experiment selects one
# with ``parameter_set: <name>`` (or ``--set parameter_set=<name>``).
DEFAULT_PARAMETER_SET = "paper-estimate"
PARAMETER_SETS_DIR = "parameter_sets"


def parameter_sets() -> list[str]:
    """Names of the shipped parameter sets, the default first."""
    folder = CONFIG_ROOT / PARAMETER_SETS_DIR
    extra = sorted(p.name for p in folder.iterdir() if p.is_dir()) if folder.is_dir() else []
    return [DEFAULT_PARAMETER_SET, *(n for n in extra if n != DEFAULT_PARAMETER_SET)]


def check_parameter_set(name: str) -> str:
    """``name`` if it is a shipped parameter set, else a ValueError listing them."""
    if name not in parameter_sets():
        raise ValueError(f"unknown parameter set {name!r}; allowed: {', '.join(parameter_sets())}")
    return name


def shipped_names(kind: str) -> list[str]:
    """Names of the shipped configs of one kind (``substrates``, ``materials``, ...)."""
    folder = CONFIG_ROOT / kind
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def _reference_path(
    kind: str, name: str, base_dir: Path, parameter_set: str = DEFAULT_PARAMETER_SET
) -> Path:
    if name.endswith((".yaml", ".yml")) or os.sep in name or "/" in name:
        path = Path(name).expanduser()
        candidates = [path] if path.is_absolute() else [Path.cwd() / path, base_dir / path]
        for c in candidates:
            if c.is_file():
                return c
        raise ValueError(f"{kind[:-1] if kind.endswith('s') else kind} file not found: {name}")
    if parameter_set != DEFAULT_PARAMETER_SET:
        in_set = CONFIG_ROOT / PARAMETER_SETS_DIR / parameter_set / kind / f"{name}.yaml"
        if in_set.is_file():
            return in_set
    path = CONFIG_ROOT / kind / f"{name}.yaml"
    if not path.is_file():
        allowed = ", ".join(shipped_names(kind)) or "(none shipped)"
        singular = {"substrates": "substrate", "materials": "material"}.get(kind, kind)
        raise ValueError(
            f"unknown {singular} {name!r}; allowed: {allowed}, or a path to a .yaml file"
        )
    return path


def _load_reference(kind: str, name: str, info: ValidationInfo | None) -> dict[str, Any]:
    base_dir = Path(((info.context if info else None) or {}).get("base_dir", "."))
    data = getattr(info, "data", None)
    chosen = data.get("parameter_set") if isinstance(data, dict) else None
    if not isinstance(chosen, str):
        chosen = DEFAULT_PARAMETER_SET
    path = _reference_path(kind, name, base_dir, chosen)
    try:
        doc = read_yaml(path)
    except ConfigError as exc:
        raise ValueError(str(exc)) from None
    wave = doc.get("waveform")
    if kind == "actuation" and isinstance(wave, dict) and isinstance(wave.get("file"), str):
        # a waveform file is relative to the actuation file that names it
        wave["file"] = str((path.parent / wave["file"]).resolve())
    return doc


def resolve_reference(kind: str, value: Any, info: ValidationInfo | None) -> Any:
    """A shipped name or a path becomes the referenced document; anything else passes through."""
    if isinstance(value, str):
        return _load_reference(kind, value, info)
    return value


@functools.lru_cache(maxsize=4)
def _materials_by_label(root: Path = CONFIG_ROOT) -> dict[int, str]:
    labels: dict[int, str] = {}
    for name in shipped_names("materials"):
        label = read_yaml(root / "materials" / f"{name}.yaml").get("label")
        if isinstance(label, int):
            labels[label] = name
    return labels


def stiffness_labels() -> list[int]:
    """The stiffness labels of the shipped materials, in order (``1`` .. ``5``)."""
    return sorted(_materials_by_label())


def resolve_material(value: Any, info: ValidationInfo | None) -> Any:
    """A stiffness label (int), a material name or path, or an inline mapping."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        labels = _materials_by_label()
        if value not in labels:
            allowed = ", ".join(str(k) for k in sorted(labels))
            raise ValueError(f"unknown stiffness label {value}; allowed labels: {allowed}")
        return _load_reference("materials", labels[value], info)
    return resolve_reference("materials", value, info)


def read_waveform_csv(path: Path) -> tuple[list[float], list[float]]:
    """The samples of a waveform CSV (columns ``phase_rad,angle_rad``); a problem is a ValueError
    (raised inside validation, it becomes a field error of the waveform)."""
    if not path.is_file():
        raise ValueError(f"waveform file not found: {path}")
    try:
        text = read_text(path, "waveform CSV")
    except ConfigError as exc:
        raise ValueError(str(exc)) from None
    rows = list(csv.DictReader(io.StringIO(text, newline="")))
    if not rows or not {"phase_rad", "angle_rad"} <= set(rows[0]):
        raise ValueError(f"{path}: needs columns phase_rad,angle_rad")
    try:
        return [float(r["phase_rad"]) for r in rows], [float(r["angle_rad"]) for r in rows]
    except ValueError as exc:
        raise ValueError(f"{path}: non-numeric value ({exc})") from None
