"""Grids of simulations: the points of a sweep, the parallel runner, failed points, resumption.

One module per concern; kinds of study (stiffness, frequency) are a registry:

- :mod:`~undulate.sweeps.grid`: ``Point``, the grids of the shipped kinds, the memory check
- :mod:`~undulate.sweeps.execution`: ``ExecutionSettings``, one point in a worker, warm-up,
  interrupts, executors
- :mod:`~undulate.sweeps.cache`: the run cache (key, physics digest, raw results, metrics on
  read), the record schema, quarantine, the folder lock
- :mod:`~undulate.sweeps.tables`: the points table, its columns, display names, body identity
- :mod:`~undulate.sweeps.progress`: progress on stderr
- :mod:`~undulate.sweeps.batch`: the Evaluator, a batch of points through the run cache
  (every study's rows)
- :mod:`~undulate.sweeps.kinds`: the kinds of study, each with its points, summary table,
  figures and report lines (a new kind is added there)
- :mod:`~undulate.sweeps.runner`: ``run_sweep``, resumption, ``SweepResult``

Every name below is importable from ``undulate.sweeps``; it is loaded on first use, so that
importing the kinds (as the CLI does to list its commands) stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "grid": (
        "MEMORY_SHARE",
        "POINT_BYTES_PER_JSON_BYTE",
        "Point",
        "available_memory_bytes",
        "check_grid_memory",
        "frequency_points",
        "make_point",
        "stiffness_points",
    ),
    "execution": (
        "BACKENDS",
        "DASK_CONNECT_TIMEOUT_S",
        "ExecutionSettings",
        "PARENT_POLL_S",
        "Interrupts",
        "run_point",
        "warm_up_kernels",
    ),
    "cache": (
        "RUN_FORMAT",
        "STATUSES",
        "BadRun",
        "RunCache",
        "StoredRun",
        "folder_lock",
        "physics_digest",
        "run_key",
        "run_problem",
        "run_schema",
    ),
    "tables": (
        "BOUND_COLUMN",
        "JOINT_COLUMN",
        "ORDERING_RULE",
        "SHORT_HASH",
        "TIMING_COLUMNS",
        "UNSETTLED_NOTE",
        "USED",
        "USED_DEFAULT",
        "USED_WITH_UNCONVERGED",
        "Lead",
        "MaterialNames",
        "body_hash",
        "build_table",
        "combination_name",
        "comparable",
        "error_bound_mm_s",
        "faster",
        "lead",
        "material_hash",
        "shared_names",
        "shared_names_note",
        "speed_range",
        "used_runs",
        "used_statuses",
    ),
    "progress": ("Progress",),
    "batch": (
        "Computed",
        "SweepInterrupted",
        "compute_points",
        "evaluate",
        "point_of",
        "resumable",
    ),
    "kinds": ("KINDS", "SweepKind", "get_kind"),
    "kinds.stiffness": ("stiffness_summary",),
    "kinds.frequency": ("PEAK_COLUMNS", "frequency_peaks"),
    "runner": (
        "PointsFailed",
        "status_counts",
        "SweepResult",
        "default_out_dir",
        "points_digest",
        "run_sweep",
        "sweep_from_config",
    ),
}
_WHERE = {name: (module, name) for module, names in _HOMES.items() for name in names}
_WHERE["_shared_names_note"] = ("tables", "shared_names_note")  # its name before the split
_SUBMODULES = {"batch", "cache", "execution", "grid", "kinds", "progress", "runner", "tables"}

__all__ = sorted(n for n in _WHERE if not n.startswith("_"))


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module, attr = _WHERE[name]
    value = getattr(importlib.import_module(f"{__name__}.{module}"), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBMODULES})
