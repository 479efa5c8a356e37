"""Optimal stiffness profiles of bodies with different numbers of links (the N-link study of
``make nlink``): a table and a figure from the folders of ``undulate optimize`` studies that
varied ``joints.*.stiffness_N_m_per_rad``.

Joint ``j`` (1 = tail-most) sits at the head end of link ``j``, at ``j / N`` of the body length
from the tail tip for equal links. The paper's law for 5 links, ``k1 <= k2 > k3``, says the
head-side joint is softer than the stiffest joint and the stiffest is not at the head side;
for ``N`` links the table asks the same (``head_side_softer_than_stiffest``), and records
where along the body the stiffest joint sits and which joints ended at a bound of the search.

Run as ``python -m undulate.studies.profiles DIR... --out DIR``.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from undulate import storage
from undulate.config.loader import read_yaml
from undulate.plots.style import pyplot, save

STIFFNESS = "stiffness_N_m_per_rad"
AT_BOUND_REL = 0.01  # a value within 1 % (in log range) of a bound is "at the bound"


def profile_rows(folder: Path) -> list[dict[str, Any]]:
    """One row per passive joint of the best design of one optimisation folder."""
    best = json.loads((folder / "best.json").read_text())
    study = read_yaml(folder / "study.yaml")
    n_links = int(study["experiment"]["body"]["n_links"])
    bounds = {v["path"]: (v["low"], v["high"]) for v in study["variables"] if "low" in v}
    opt = best["optima"][0]
    ks = []
    for j in range(n_links - 2):
        path = f"joints.{j}.{STIFFNESS}"
        value = opt["values"].get(path)
        ks.append(math.nan if value is None else float(value))
    k_max = max(ks)
    rows = []
    for j, k in enumerate(ks):
        low, high = bounds.get(f"joints.{j}.{STIFFNESS}", (math.nan, math.nan))
        span = math.log(high / low) if low > 0 and high > low else math.nan
        rows.append(
            {
                "n_links": n_links,
                "seed": int(best.get("seed", 0)),
                "joint": j + 1,
                "position_from_tail": (j + 1) / n_links,
                STIFFNESS: k,
                "at_lower_bound": bool(math.log(k / low) <= AT_BOUND_REL * span),
                "at_upper_bound": bool(math.log(high / k) <= AT_BOUND_REL * span),
                "is_stiffest": bool(k == k_max),
                "speed_mm_s": opt["speed_mm_s"],
                "tight_speed_mm_s": (opt.get("tight") or {}).get("speed_mm_s", math.nan),
                "head_side_softer_than_stiffest": bool(ks[-1] < k_max),
                "stiffest_joint": int(ks.index(k_max)) + 1,
                "n_evaluations": best["n_evaluations"],
            }
        )
    return rows


def profiles(folders: Sequence[Path], out_dir: Path) -> Any:
    """The table (``nlink_profiles.parquet``) and figure (``nlink_profiles.png``)."""
    table = pd.DataFrame([r for f in folders for r in profile_rows(Path(f))])
    out_dir = storage.ensure_writable_dir(out_dir)
    storage.write_parquet(
        out_dir / "nlink_profiles.parquet",
        table,
        {"folders": [str(f) for f in folders], "units": storage.column_units(list(table))},
    )
    plot_profiles(table, out_dir / "nlink_profiles.png")
    return table


def plot_profiles(table: Any, path: Path) -> Path:
    """Optimal stiffness against position along the body, one line per number of links."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.5))
    colours: dict[int, Any] = {}
    for (n, seed), sub in table.groupby(["n_links", "seed"]):
        speed = sub["speed_mm_s"].iloc[0]
        style = "o-" if seed == table["seed"].min() else "o--"
        (line,) = ax.plot(
            sub["position_from_tail"],
            sub[STIFFNESS],
            style,
            color=colours.get(n),
            label=f"N = {n}, seed {seed}: {speed:.1f} mm/s",
        )
        colours[n] = line.get_color()
        bound = sub["at_lower_bound"] | sub["at_upper_bound"]
        ax.plot(
            sub["position_from_tail"][bound],
            sub[STIFFNESS][bound],
            "s",
            ms=9,
            mfc="none",
            color=line.get_color(),
        )
    ax.set_yscale("log")
    ax.set_xlabel("joint position from the tail tip [fraction of the body length]; head at 1")
    ax.set_ylabel("optimal stiffness [N m/rad]")
    ax.set_title(
        "Optimal joint stiffness per number of links (square: at a search bound)", fontsize=10
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return save(fig, path)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    table = profiles(args.folders, args.out)
    with_units = table[["n_links", "seed", "joint", "position_from_tail", STIFFNESS, "speed_mm_s"]]
    print(with_units.to_string(index=False))


if __name__ == "__main__":
    main()
