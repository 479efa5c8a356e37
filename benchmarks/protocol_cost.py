"""Where a study's integration work goes: ``python benchmarks/protocol_cost.py RESULTS_DIR ...``.

Reads finished ``undulate reproduce`` folders (``results/paper``, ``results/paper-calibrated``)
and reports, per study and over the whole folder: the runs, the share labelled converged
(``ok``) and ``not_converged``, the periods integrated (median, 90th percentile, most), the
right-hand-side evaluations (total, and the share spent on ``not_converged`` runs) and the
summed run wall time. A run that several studies share (the same ``config_hash``) counts once,
in the first study that lists it, so the totals are the work the folder cost. It then splits
the folder's evaluations by run class (drive frequency, and slow bodies: |speed| < 2 mm/s) to
name the runs that need the time.

Reads only; writes the report to stdout and, with ``--json PATH``, to that file.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

SLOW_MM_S = 2.0
OMEGA_BANDS = ((0.0, 5.0), (5.0, 20.0), (20.0, 35.0), (35.0, 1e9))


def study_rows(folder: Path):
    """The run rows of every study under ``folder``, one frame, each row with its study."""
    import pandas as pd

    order = [p.parent.name for p in sorted(folder.glob("*/points.parquet"))]
    log = folder / "reproduce.json"
    if log.is_file():  # the manifest's order: a shared run counts in the study that ran it
        order = [
            s["folder"] for s in json.loads(log.read_text())["studies"] if s["folder"] in order
        ]
    frames = []
    for name in order:
        frame = pd.read_parquet(folder / name / "points.parquet")
        frame["study"] = name
        frames.append(frame)
    rows = pd.concat(frames, ignore_index=True)
    return rows.drop_duplicates(subset="config_hash", keep="first")


def summary(rows) -> dict:
    """The cost figures of a set of runs."""
    n = len(rows)
    nc = rows["status"] == "not_converged"
    evals = float(rows["n_rhs_evals"].sum())
    periods = rows["periods_integrated"]
    return {
        "runs": n,
        "converged_share": float((rows["status"] == "ok").mean()) if n else 0.0,
        "not_converged_share": float(nc.mean()) if n else 0.0,
        "periods_median": float(periods.median()) if n else 0.0,
        "periods_p90": float(periods.quantile(0.9)) if n else 0.0,
        "periods_max": int(periods.max()) if n else 0,
        # the work against the fixed 20 periods of before, in periods (evaluations per period
        # differ between runs, so this is a guide, not the evaluations' ratio)
        "periods_per_fixed_20": float(periods.sum()) / (20 * n) if n else 0.0,
        "rhs_evals_total": evals,
        "rhs_evals_not_converged_share": float(rows.loc[nc, "n_rhs_evals"].sum()) / evals
        if evals
        else 0.0,
        "wall_s": float(rows["wall_time_s"].sum()),
    }


def classes(rows) -> dict:
    """The folder's evaluations split by drive frequency band and by slow bodies."""
    evals = float(rows["n_rhs_evals"].sum())
    out = {}
    slow = rows["speed_mm_s"].abs() < SLOW_MM_S
    for lo, hi in OMEGA_BANDS:
        band = (rows["omega_rad_s"] >= lo) & (rows["omega_rad_s"] < hi)
        for name, mask in (("slow", band & slow), ("other", band & ~slow)):
            part = rows[mask]
            if part.empty:
                continue
            key = f"omega {lo:g}-{hi:g} rad/s, {name}" if hi < 1e9 else f"omega >= {lo:g}, {name}"
            out[key] = summary(part) | {"rhs_evals_share": float(part["n_rhs_evals"].sum()) / evals}
    return out


def report(folder: Path) -> dict:
    rows = study_rows(folder)
    studies = {name: summary(part) for name, part in rows.groupby("study", sort=False)}
    return {
        "folder": str(folder),
        "studies": studies,
        "all": summary(rows),
        "classes": classes(rows),
    }


def markdown(result: dict) -> str:
    lines = [
        f"### {result['folder']}",
        "",
        "| study | runs | converged | not_converged | periods median / 90 % / max "
        "| periods / 20 | rhs evals | on not_converged | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in [*result["studies"].items(), ("all", result["all"])]:
        lines.append(
            f"| {name} | {s['runs']} | {s['converged_share']:.0%} | {s['not_converged_share']:.0%}"
            f" | {s['periods_median']:.0f} / {s['periods_p90']:.0f} / {s['periods_max']}"
            f" | {s['periods_per_fixed_20']:.1f} | {s['rhs_evals_total'] / 1e6:.1f} M"
            f" | {s['rhs_evals_not_converged_share']:.0%}"
            f" | {s['wall_s']:.0f} |"
        )
    lines += ["", "| run class | runs | not_converged | periods median / max | share of evals |"]
    lines.append("|---|---|---|---|---|")
    for name, s in result["classes"].items():
        lines.append(
            f"| {name} | {s['runs']} | {s['not_converged_share']:.0%}"
            f" | {s['periods_median']:.0f} / {s['periods_max']} | {s['rhs_evals_share']:.0%} |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", type=Path, nargs="+")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = parser.parse_args()
    results = [report(folder) for folder in args.folders]
    for result in results:
        print(markdown(result))
        print()
    if args.json is not None:
        from undulate.storage import write_json

        write_json(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
