"""``undulate reach``: the rank of each ordering's faster body over a scanned parameter box,
on a synthetic points table (a known speed surface) and through the CLI."""

from __future__ import annotations

import itertools

import pandas as pd
import pytest

from undulate.calibration.reach import reach
from undulate.calibration.targets import Targets


def table(a_values):
    """speed = 30 - (l0 - a)^2 - (l1 - 5)^2 - (l2 - 4)^2 on cardboard: (3,5,4) is the
    fastest body exactly when a rounds to 3."""
    rows = []
    for a in a_values:
        for n, (l0, l1, l2) in enumerate(itertools.product(range(1, 6), repeat=3)):
            speed = 30.0 - (l0 - a) ** 2 - (l1 - 5) ** 2 - (l2 - 4) ** 2
            rows.append(
                {"point": n, "substrate": "cardboard", "status": "ok", "speed_mm_s": speed,
                 "joints.0": l0, "joints.1": l1, "joints.2": l2, "x.a": a}
            )  # fmt: skip
    return pd.DataFrame(rows)


TARGETS = Targets.model_validate(
    {
        "observations": [
            {"kind": "order", "substrate": "cardboard", "faster": [3, 5, 4], "than": "grid",
             "sigma_mm_s": 1.0, "label": "optimum"},
            {"kind": "order", "substrate": "cardboard", "faster": [4, 4, 4],
             "than": [[3, 3, 3], [5, 5, 5]], "sigma_mm_s": 1.0, "label": "uniform"},
        ]
    }
)  # fmt: skip


def test_ranks_follow_the_speed_surface():
    result = reach(table([1.0, 2.0, 3.0, 4.0]), TARGETS)
    opt = result.table[result.table["observation"] == "optimum"].set_index("x.a")
    assert result.parameters == ["x.a"]
    assert list(opt["holds"]) == [False, False, True, False]
    assert opt.loc[3.0, "rank"] == 1 and opt.loc[3.0, "gap_mm_s"] == 0.0
    # at a = 1: 12 bodies within squared distance 3 of (1,5,4) are faster than (3,5,4)
    # (distance 4), and (1,3,4) and (1,5,2) tie with it but come first in the grid
    assert opt.loc[1.0, "fastest"] == "(1,5,4)" and opt.loc[1.0, "rank"] == 15
    assert opt.loc[1.0, "gap_mm_s"] == pytest.approx(4.0)  # 30 - (30 - 4)
    assert (opt["n_bodies"] == 125).all()
    uni = result.table[result.table["observation"] == "uniform"].set_index("x.a")
    assert uni.loc[4.0, "holds"] and uni.loc[4.0, "n_bodies"] == 3
    assert "optimum" in result.lines[1] and "1 of 4" in result.lines[1]


def test_progress_names_each_ordering_as_it_is_done():
    lines: list[str] = []
    result = reach(table([1.0, 2.0, 3.0, 4.0]), TARGETS, log=lines.append)
    # (4,4,4) beats (3,3,3) and (5,5,5) at a = 2, 3, 4 (at a = 1: 20 against 21 mm/s)
    assert lines == [
        "reach: ranking 2 orderings at 4 parameter points (500 of the sweep's 500 runs used)",
        "  ordering 1/2 (optimum): holds at 1 of 4 parameter points",
        "  ordering 2/2 (uniform): holds at 3 of 4 parameter points",
    ]
    assert result.table.groupby("observation", sort=False)["holds"].sum().tolist() == [1, 3]


def test_a_missing_body_never_holds():
    t = table([3.0])
    result = reach(t[t["joints.0"] != 1], TARGETS)
    opt = result.table[result.table["observation"] == "optimum"].iloc[0]
    assert opt["rank"] == 1 and opt["n_used"] == 100 and not opt["holds"]


def test_the_cli_writes_the_table_and_the_figure(tmp_path):
    from typer.testing import CliRunner

    from undulate.cli import app

    table([2.0, 3.0]).to_parquet(tmp_path / "points.parquet")
    (tmp_path / "t.yaml").write_text(
        "observations:\n"
        "  - {kind: order, substrate: cardboard, faster: [3, 5, 4], than: grid, sigma_mm_s: 1}\n"
    )
    out = CliRunner().invoke(app, ["reach", str(tmp_path), "-t", str(tmp_path / "t.yaml")])
    assert out.exit_code == 0, out.output
    assert (tmp_path / "reach.png").stat().st_size > 10_000
    assert len(pd.read_parquet(tmp_path / "reach.parquet")) == 2
    # progress on stderr: what is ranked, then each ordering as it is done
    assert "reach: ranking 1 orderings at 2 parameter points (250 of the sweep's 250 runs" in (
        out.stderr
    )
    assert "ordering 1/1 (" in out.stderr and "holds at 1 of 2 parameter points" in out.stderr
    bad = CliRunner().invoke(app, ["reach", str(tmp_path / "none"), "-t", str(tmp_path / "t.yaml")])
    assert bad.exit_code == 2 and "points.parquet" in bad.output
