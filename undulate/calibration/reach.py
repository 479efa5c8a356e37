"""Can any parameter values make the targets' orderings hold? ``undulate reach`` reads a field
sweep (``undulate sweep``) whose axes are every joint of the stiffness grid (``joints.0`` ..,
stiffness labels) and some model parameters, and, at each parameter point, ranks the bodies of
each ``order`` observation of a targets file: the rank of its ``faster`` body among itself and
its ``than`` bodies (``grid``: the whole grid), the fastest of them and the gap.

An ordering that holds nowhere in the scanned box cannot be reached by a fit inside it (up to the
scan's resolution): the calibration's profiles say the same along each parameter, the scan says
it over the box at once. The sweep must be of the targets' experiment (the same ``--config`` and
``--set``); an observation's own ``set:`` overrides are not matched.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import config as cfg
from undulate import storage
from undulate.calibration.targets import OrderObservation, Targets, load_targets, observation_label
from undulate.errors import ConfigError, StorageError
from undulate.plots.calibration import plot_reach
from undulate.sweeps.tables import used_statuses

JOINT_AXIS = "joints."  # a body axis: joints.<i> (the other axes are parameters)


@dataclass(frozen=True)
class ReachResult:
    table: pd.DataFrame  # one row per order observation and parameter point
    parameters: list[str]  # the scan's parameter axes
    lines: list[str]  # the one-screen summary


def body_key(joints: Sequence[Any]) -> str:
    """A body as :func:`undulate.config.body_label` writes it: stiffness labels (a label column
    read from a table may hold floats) or material names and paths."""
    whole = [
        int(j) if isinstance(j, numbers.Real) and math.isfinite(j) and float(j).is_integer() else j
        for j in joints
    ]
    return cfg.body_label(whole)


def body_axes(columns: Sequence[str]) -> tuple[list[str], list[str]]:
    """The axes of a field sweep's table (its columns named by a config path, as
    :mod:`undulate.config.assign` reads them): the body axes ``joints.<i>`` in joint order, and
    the parameter axes (any other path, ``joints.*.x`` and ``joints.0.x`` too)."""
    axes = [c for c in columns if "." in c]
    body = [c for c in axes if c.startswith(JOINT_AXIS) and c[len(JOINT_AXIS) :].isdigit()]
    return sorted(body, key=lambda c: int(c[len(JOINT_AXIS) :])), [c for c in axes if c not in body]


def _shown(value: Any) -> str:
    return f"{value:.3g}" if isinstance(value, numbers.Real) else str(value)


def short_path(path: str) -> str:
    """``substrate.tangential.mu_inf`` -> ``tangential.mu_inf``: the last two parts."""
    return ".".join(path.split(".")[-2:])


def reach(
    table: pd.DataFrame,
    targets: Targets,
    include_unconverged: bool = False,
    log: Callable[[str], None] | None = None,
) -> ReachResult:
    """The rank table of every ``order`` observation of ``targets`` over the points table of
    a field sweep (columns ``joints.<i>`` and the parameter axes, named by config path).

    ``log`` receives a progress line before the orderings are ranked and one as each is done
    (orderings done of all, how many parameter points it holds at)."""
    joints, params = body_axes(list(table.columns))
    if not joints:
        raise ConfigError(
            "the sweep has no joints.<i> axes: scan the bodies too (--grid joints.0=1,2,3,4,5 ...)"
        )
    orders = [(n, o) for n, o in enumerate(targets.observations) if isinstance(o, OrderObservation)]
    if not orders:
        raise ConfigError("the targets file has no order observations to check")
    _check_table(table)
    swept = set(table["substrate"])
    lacking = [f"{n + 1} ({o.substrate})" for n, o in orders if o.substrate not in swept]
    if lacking:
        raise ConfigError(
            f"observations {', '.join(lacking)}: the sweep has no runs on that substrate "
            f"(it has {', '.join(sorted(map(str, swept)))}); sweep every substrate the "
            "orderings name (-s ...)"
        )
    used = table[table["status"].isin(used_statuses(include_unconverged))].copy()
    used["body"] = [body_key(b) for b in used[joints].itertuples(index=False)]
    if log is not None:
        n_at = len(used.groupby(params)) if params else 1
        log(
            f"reach: ranking {len(orders)} orderings at {n_at} parameter points "
            f"({len(used)} of the sweep's {len(table)} runs used)"
        )
    records = []
    for k, (n, obs) in enumerate(orders, 1):
        if len(obs.faster) != len(joints):
            raise ConfigError(
                f"observation {n + 1}: a body of {len(obs.faster)} joints; the sweep has "
                f"{len(joints)}"
            )
        label = observation_label(obs)
        sub = used[used["substrate"] == obs.substrate]
        faster = body_key(obs.faster)
        wanted = {faster, *(body_key(b) for b in obs.others())}
        sub = sub[sub["body"].isin(wanted)]
        groups = sub.groupby(params, sort=True) if params else [((), sub)]
        first = len(records)
        for raw_key, group in groups:
            key = raw_key if isinstance(raw_key, tuple) else (raw_key,)
            g = group.sort_values(["speed_mm_s", "point"], ascending=[False, True])
            bodies = list(g["body"])
            speeds = list(g["speed_mm_s"])
            rank = bodies.index(faster) + 1 if faster in bodies else math.nan
            own = speeds[bodies.index(faster)] if faster in bodies else math.nan
            records.append(
                {
                    "observation": label,
                    "substrate": obs.substrate,
                    **dict(zip(params, key)),
                    "faster": faster,
                    "rank": rank,
                    "n_bodies": len(wanted),
                    "n_used": len(bodies),
                    "holds": rank == 1 and len(bodies) == len(wanted),
                    "fastest": bodies[0],
                    "fastest_speed_mm_s": speeds[0],
                    "faster_speed_mm_s": own,
                    "gap_mm_s": speeds[0] - own,
                }
            )
        if log is not None:
            mine = records[first:]
            log(
                f"  ordering {k}/{len(orders)} ({label}): holds at "
                f"{sum(bool(r['holds']) for r in mine)} of {len(mine)} parameter points"
            )
    frame = pd.DataFrame.from_records(records)
    return ReachResult(frame, params, _lines(frame, params))


def _check_table(table: pd.DataFrame) -> None:
    """A points table of a field sweep (a ConfigError otherwise)."""
    missing = [c for c in ("point", "substrate", "status", "speed_mm_s") if c not in table]
    if missing:
        raise ConfigError(f"points.parquet lacks column {missing[0]}; is it a sweep's table?")
    if not pd.api.types.is_numeric_dtype(table["speed_mm_s"]):
        raise ConfigError("points.parquet: speed_mm_s is not numeric")


def _lines(frame: pd.DataFrame, params: list[str]) -> list[str]:
    lines = []
    if not len(frame):
        return ["no run of the orderings' bodies is in the sweep"]
    lines.append(
        f"{'ordering':<28} {'holds at':>10} {'best rank':>10} {'gap':>8}  fastest there / at"
    )
    for label, g in frame.groupby("observation", sort=False):
        best = g.sort_values(["rank", "gap_mm_s"]).iloc[0]
        at = ", ".join(f"{short_path(p)}={_shown(best[p])}" for p in params)
        lines.append(
            f"{label[:28]:<28} {int(g['holds'].sum()):>4} of {len(g):<3} "
            f"{best['rank']:>4.0f} of {best['n_used']:<3} {best['gap_mm_s']:>8.2f}  "
            f"{best['fastest']} / {at}"
        )
    for label, g in frame.groupby("observation", sort=False):
        fewest, wanted = int(g["n_used"].min()), int(g["n_bodies"].iloc[0])
        if fewest < wanted:
            lines.append(
                f"  {label}: only {fewest} of its {wanted} bodies have a run at some points; "
                "its rank there is among those, and it never holds there"
            )
    return lines


def run_reach(
    sweep_dir: str | Path,
    targets_path: str | Path,
    include_unconverged: bool = False,
    log: Callable[[str], None] | None = None,
) -> tuple[ReachResult, list[Path]]:
    """Read ``sweep_dir/points.parquet``, write ``reach.parquet``, ``reach.png`` and
    ``reach.txt`` beside it; return the result and the files. ``log``: see :func:`reach`."""
    folder = Path(sweep_dir)
    table_path = folder / "points.parquet"
    if folder.is_dir() and storage.folder_kind(folder) is not None:  # reach adds to sweeps only
        storage.check_addition(folder, "reach", "sweep folder")
    if not table_path.is_file():
        raise ConfigError(f"{folder}: no points.parquet (run undulate sweep into it first)")
    targets, sha = load_targets(targets_path)
    try:
        table = pd.read_parquet(table_path)
    except Exception as exc:  # pyarrow raises several kinds for a damaged file
        raise StorageError(
            f"{table_path}: not a readable points table ({type(exc).__name__}); "
            "run undulate sweep into the folder again"
        ) from None
    result = reach(table, targets, include_unconverged, log)
    meta = {
        "units": {"gap_mm_s": "mm/s", "fastest_speed_mm_s": "mm/s", "faster_speed_mm_s": "mm/s"},
        "targets_file": str(targets_path),
        "targets_sha256": sha,
        "note": "rank 1: the observation's faster body is the fastest of its bodies there",
    }
    written = [storage.write_parquet(folder / "reach.parquet", result.table, meta)]
    written.append(storage.write_text(folder / "reach.txt", "\n".join(result.lines) + "\n"))
    if len(result.table) and len(result.parameters) >= 1:
        labels = {p: short_path(p) for p in result.parameters}
        written.append(plot_reach(result, folder / "reach.png", labels))
    storage.add_to_manifest(  # the sweep's manifest lists what reach added
        folder,
        addition="reach",
        files=[p.name for p in written],
        inputs=[storage.hash_input("targets", sha, targets_path)],
    )
    return result, written
