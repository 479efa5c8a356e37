"""Inputs that ended in a traceback (or a silently wrong line) and are now one error line, exit
2, before any run (or, for material-name axes, a ranking): ``reach`` on material-name axes, on
a corrupt ``points.parquet`` and with
orderings of substrates the sweep lacks; ``sensitivity --output`` of a non-numeric column. And
``reach`` says how many bodies were really ranked (issue 22)."""

from __future__ import annotations

import itertools

import pandas as pd
import pytest

from .support import SHORT, files, refused, run

ORDER = "{kind: order, substrate: cardboard, faster: [3, 5, 4], than: grid, sigma_mm_s: 1}"


def _sweep(folder, bodies, substrate="cardboard"):
    rows = []
    for n, body in enumerate(bodies):
        row = {"point": n, "substrate": substrate, "status": "ok", "speed_mm_s": 10.0 + n}
        row.update({f"joints.{i}": j for i, j in enumerate(body)})
        row["x.a"] = 1.0
        rows.append(row)
    folder.mkdir(exist_ok=True)
    pd.DataFrame(rows).to_parquet(folder / "points.parquet")
    return folder


def _targets(tmp_path, *observations):
    path = tmp_path / "t.yaml"
    path.write_text("observations:\n" + "".join(f"  - {o}\n" for o in observations))
    return path


def test_reach_ranks_material_name_axes_without_a_traceback(tmp_path):
    sweep = _sweep(tmp_path / "s", [["pdms"] * 3, ["elastic_50a"] * 3])
    order = "{kind: order, substrate: cardboard, faster: [pdms, pdms, pdms],"
    order += " than: [[elastic_50a, elastic_50a, elastic_50a]], sigma_mm_s: 1}"
    code, output = run("reach", sweep, "-t", _targets(tmp_path, order))
    assert code == 0 and "Traceback" not in output, output
    assert "2 of 2" in output  # pdms is the slower of the two bodies here


@pytest.mark.parametrize("content", [b"PAR1 not really", b"", b"\x00" * 64])
def test_reach_refuses_a_corrupt_points_table(tmp_path, content):
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "points.parquet").write_bytes(content)
    line = refused("reach", tmp_path / "s", "-t", _targets(tmp_path, ORDER))
    assert "points.parquet" in line
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["points.parquet"]


def test_reach_refuses_a_table_that_is_not_a_sweeps(tmp_path):
    (tmp_path / "s").mkdir()
    pd.DataFrame({"a": [1]}).to_parquet(tmp_path / "s" / "points.parquet")
    line = refused("reach", tmp_path / "s", "-t", _targets(tmp_path, ORDER))
    assert "joints" in line or "column" in line


def test_reach_refuses_orderings_of_a_substrate_the_sweep_lacks(tmp_path):
    grid = [list(c) for c in itertools.product(range(1, 6), repeat=3)]
    sweep = _sweep(tmp_path / "s", grid)
    panel = ORDER.replace("cardboard", "panel")
    line = refused("reach", sweep, "-t", _targets(tmp_path, ORDER, panel))
    assert "observations 2 (panel)" in line and "cardboard" in line


def test_reach_says_how_many_bodies_it_really_ranked(tmp_path):
    bodies = [[1, 1, 1], [3, 5, 4], [5, 5, 5], [2, 2, 2]]  # (3,5,4) second fastest of four
    sweep = _sweep(tmp_path / "s", bodies)
    code, output = run("reach", sweep, "-t", _targets(tmp_path, ORDER))
    assert code == 0, output
    assert "3 of 4" in output and "of 125" not in output.split("\n")[1]
    assert "only 4 of its 125 bodies" in output


def test_sensitivity_refuses_a_non_numeric_output_before_any_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    vary = ["--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1:log"]
    for output in ("status", "config_hash", "converged", "no_such_column"):
        line = refused("sensitivity", *vary, *SHORT, "-n", "2", "--output", output, "--out", "o")
        assert output in line and "numeric run metric" in line
    assert not files(tmp_path)
