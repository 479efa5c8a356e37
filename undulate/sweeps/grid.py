"""The points of a sweep: one resolved experiment per grid position, and the memory check that
refuses a grid too large to describe before any of it is built."""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from undulate import config as cfg
from undulate.sweeps.cache import run_key


@dataclass(frozen=True)
class Point:
    """One simulation of a sweep: where it sits in the grid and its resolved experiment.

    ``key`` is the experiment's config hash (every field: the ``config_hash`` column of the
    tables); ``run_key`` is its key in the run cache (the physics only: points that differ in
    names or provenance tags alone share one run).
    """

    index: int
    substrate: str
    materials: tuple[cfg.Material, ...]
    omega_rad_s: float
    experiment: dict[str, Any]
    key: str
    # the point's coordinates beyond its body and drive frequency, by name (a field grid's
    # config paths): a column each of the points table; empty for the kinds whose axes are
    # the joint materials and the drive frequency
    coords: dict[str, Any] = field(default_factory=dict)

    @cached_property
    def run_key(self) -> str:
        return run_key(self.experiment)


def make_point(
    index: int,
    settings: cfg.RunSettings,
    substrate: cfg.Substrate,
    materials: Iterable[cfg.Material],
    omega_rad_s: float | None = None,
) -> Point:
    """The point at ``index``: the sweep's run settings on this substrate and joint materials,
    at ``omega_rad_s`` if given (else the sweep's actuation frequency)."""
    actuation = settings.actuation
    if omega_rad_s is not None:
        actuation = cfg.Actuation.model_validate(
            {**actuation.model_dump(mode="json"), "omega_rad_s": omega_rad_s}
        )
    materials = tuple(materials)
    exp = cfg.Experiment(
        substrate=substrate,
        joints=list(materials),
        actuation=actuation,
        body=settings.body,
        gravity_m_s2=settings.gravity_m_s2,
        protocol=settings.protocol,
        solver=settings.solver,
    )
    return Point(
        index=index,
        substrate=substrate.name,
        materials=materials,
        omega_rad_s=actuation.omega_rad_s,
        experiment=exp.model_dump(mode="json"),
        key=cfg.config_hash(exp),
    )


# Memory of one Point per byte of its experiment's JSON: the dicts, strings and floats of a
# model dump take about 1.7 times their JSON text (measured: 6.4 KB for 3.7 KB of JSON).
POINT_BYTES_PER_JSON_BYTE = 1.75
MEMORY_SHARE = 0.5  # the point descriptions may take at most this share of available memory


def available_memory_bytes() -> int:
    """Memory this process can still take without swapping (Linux MemAvailable), else the
    physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_grid_memory(n_points: int, first: Point) -> None:
    """Refuse, before building it, a grid whose point descriptions would not fit in memory."""
    per_point = POINT_BYTES_PER_JSON_BYTE * len(json.dumps(first.experiment))
    need, have = n_points * per_point, available_memory_bytes()
    if need > MEMORY_SHARE * have:
        raise cfg.ConfigError(
            f"the grid has {n_points} points; their descriptions alone would need about "
            f"{_size(need)} of memory ({per_point / 1e3:.1f} KB each), more than "
            f"{MEMORY_SHARE:.0%} of the {_size(have)} available: sweep fewer substrates, "
            "materials or frequencies at a time"
        )


def _size(n_bytes: float) -> str:
    return f"{n_bytes / 1e9:.1f} GB" if n_bytes >= 1e9 else f"{n_bytes / 1e6:.0f} MB"


def stiffness_points(sweep: cfg.StiffnessSweep) -> list[Point]:
    """Every combination of the sweep's materials over the passive joints, per substrate."""
    n_joints = sweep.body.n_links - 2
    n_points = len(sweep.substrates) * len(sweep.materials) ** n_joints
    first = (sweep.materials[0],) * n_joints
    check_grid_memory(n_points, make_point(0, sweep, sweep.substrates[0], first))
    combos = list(itertools.product(sweep.materials, repeat=n_joints))
    return [
        make_point(i, sweep, s, combo)
        for i, (s, combo) in enumerate(itertools.product(sweep.substrates, combos))
    ]


def frequency_points(sweep: cfg.FrequencySweep) -> list[Point]:
    """Substrates x joint sets x drive frequencies."""
    omegas = sweep.omega.values()
    n_points = len(sweep.substrates) * len(sweep.joint_sets) * len(omegas)
    first = make_point(0, sweep, sweep.substrates[0], sweep.joint_sets[0], omegas[0])
    check_grid_memory(n_points, first)
    grid = itertools.product(sweep.substrates, sweep.joint_sets, omegas)
    return [make_point(i, sweep, s, js, w) for i, (s, js, w) in enumerate(grid)]
