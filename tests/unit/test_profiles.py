"""The N-link study's profile table from optimisation folders (undulate.studies.profiles)."""

from __future__ import annotations

import json

import pandas as pd

from undulate import storage
from undulate.studies.profiles import profiles


def _folder(path, n_links, ks, speed):
    path.mkdir()
    values = {f"joints.{j}.stiffness_N_m_per_rad": k for j, k in enumerate(ks)}
    best = {
        "n_evaluations": 24,
        "optima": [{"values": values, "speed_mm_s": speed, "tight": {"speed_mm_s": speed}}],
    }
    (path / "best.json").write_text(json.dumps(best))
    variables = [{"path": p, "low": 1e-3, "high": 1.0, "scale": "log"} for p in values]
    storage.write_yaml(
        path / "study.yaml", {"variables": variables, "experiment": {"body": {"n_links": n_links}}}
    )
    return path


def test_profiles_table_and_law(tmp_path):
    a = _folder(tmp_path / "n5", 5, [0.05, 0.2, 0.01], 25.0)
    b = _folder(tmp_path / "n7", 7, [0.01, 0.02, 0.05, 0.1, 1.0], 20.0)
    table = profiles([a, b], tmp_path / "out")
    assert list(table["n_links"]) == [5] * 3 + [7] * 5
    assert list(table["position_from_tail"][:3]) == [0.2, 0.4, 0.6]
    five, seven = table[table["n_links"] == 5], table[table["n_links"] == 7]
    assert five["head_side_softer_than_stiffest"].all() and five["stiffest_joint"].iloc[0] == 2
    assert not seven["head_side_softer_than_stiffest"].any()
    assert list(seven["at_upper_bound"]) == [False] * 4 + [True]
    stored = pd.read_parquet(tmp_path / "out" / "nlink_profiles.parquet")
    pd.testing.assert_frame_equal(stored, table)
    assert (tmp_path / "out" / "nlink_profiles.png").is_file()
