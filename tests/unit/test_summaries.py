"""Summaries, peaks, ranks and 'best' on small hand-made tables: every finished point with its
error bound, leads decided only beyond the bounds, bodies kept apart by content, forward-speed
peaks only."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from undulate import config as cfg
from undulate import sweeps
from undulate.show import describe_run
from undulate.sweeps.kinds import get_kind

ROOT = Path(__file__).resolve().parents[2]


def stiffness_table(speeds: dict[tuple[int, int, int], tuple]) -> pd.DataFrame:
    """A stiffness table: ``(k1, k2, k3) labels -> (speed, status[, steady_error_mm_s])``;
    label L has stiffness L. Without errors the table has no ``steady_error_mm_s`` column."""
    rows = []
    for i, (labels, (speed, status, *err)) in enumerate(speeds.items()):
        row = {
            "point": i,
            "substrate": "cardboard",
            "combination": "(" + ",".join(map(str, labels)) + ")",
            "omega_rad_s": 15.7,
            "status": status,
            "message": "solver failed" if status == "failed" else "",
            "speed_mm_s": speed if status != "failed" else np.nan,
        }
        for j, lab in enumerate(labels, start=1):
            row[f"k{j}_label"] = lab
            row[f"k{j}_stiffness_N_m_per_rad"] = float(lab)
            row[f"k{j}_material"] = f"material{lab}"
            row[f"k{j}_material_hash"] = f"hash{lab}"
        k = labels
        row["law_k1_le_k2_gt_k3"] = k[0] <= k[1] > k[2]
        if err:
            row["steady_error_mm_s"] = err[0]
        rows.append(row)
    return pd.DataFrame(rows)


SPEEDS = {
    (1, 1, 1): (15.0, "ok", 0.004),
    (5, 5, 5): (8.0, "ok", 0.004),
    (1, 5, 1): (40.0, "not_converged", 0.5),  # fastest, within 0.5 mm/s of its steady state
    (3, 5, 4): (20.0, "ok", 0.004),
    (5, 1, 5): (np.nan, "failed"),
}


def test_stiffness_summary_ranks_every_finished_point_with_its_bound():
    s = sweeps.stiffness_summary(stiffness_table(SPEEDS)).iloc[0]
    assert s["optimum"] == "(1,5,1)" and s["optimum_speed_mm_s"] == 40.0
    assert s["optimum_error_mm_s"] == 0.5 and s["optimum_decided"] and s["optimum_rival"] is None
    assert s["best_uniform"] == "(1,1,1)" and s["gain_over_uniform_pct"] == pytest.approx(500 / 3)
    assert s["best_uniform_decided"] and s["best_uniform_error_mm_s"] == 0.004
    assert (s["n_used"], s["n_left_out"], s["n_not_converged"], s["n_failed"]) == (4, 1, 1, 1)
    assert s["n_unsettled_used"] == 1 and s["law_top5"] == 2


def test_an_unsettled_rival_within_its_bound_leaves_the_optimum_undecided():
    close = {**SPEEDS, (1, 5, 1): (19.8, "not_converged", 0.5)}  # 19.3 to 20.3: may be faster
    s = sweeps.stiffness_summary(stiffness_table(close)).iloc[0]
    assert s["optimum"] == "(3,5,4)" and not s["optimum_decided"]
    assert s["optimum_rival"] == "(1,5,1)" and s["best_uniform_decided"]
    lines = get_kind("sweep-stiffness").report_lines(stiffness_table(close), pd.DataFrame([s]))
    assert "cardboard: optimum (3,5,4) not decided: (1,5,1) may be as fast" in lines[-1]
    far = {**SPEEDS, (1, 5, 1): (12.0, "not_converged", 0.5)}  # far below: changes nothing
    s = sweeps.stiffness_summary(stiffness_table(far)).iloc[0]
    assert s["optimum"] == "(3,5,4)" and s["optimum_decided"] and s["optimum_rival"] is None
    # no estimate (NaN) is an infinite bound: it may be anything
    unknown = {**SPEEDS, (1, 5, 1): (12.0, "not_converged", np.nan)}
    s = sweeps.stiffness_summary(stiffness_table(unknown)).iloc[0]
    assert s["optimum"] == "(3,5,4)" and s["optimum_rival"] == "(1,5,1)"
    # a table from before the column: ok runs exact, unsettled ones unbounded
    old = {k: v[:2] for k, v in far.items()}
    s = sweeps.stiffness_summary(stiffness_table(old)).iloc[0]
    assert s["optimum"] == "(3,5,4)" and not s["optimum_decided"]
    assert s["best_uniform"] == "(1,1,1)" and s["best_uniform_decided"]


def test_the_fixed_protocol_summary_ranks_its_unsettled_runs_as_before():
    """With stop: fixed nearly every run is not_converged (20 periods are not inside the
    budget); the summary still names the fastest body, the best uniform one and the law
    counts by speed (as the release before the budget did), and says how sure each is."""
    fixed = {
        (5, 5, 4): (24.38, "not_converged", 0.02),
        (4, 5, 4): (24.30, "not_converged", 0.08),  # within the two bounds
        (3, 5, 4): (23.0, "not_converged", 0.02),
        (1, 1, 1): (15.82, "not_converged", 0.03),
        (4, 4, 4): (15.10, "ok", 0.001),
        (5, 1, 5): (0.45, "not_converged", 0.03),
    }
    s = sweeps.stiffness_summary(stiffness_table(fixed)).iloc[0]
    assert (s["optimum"], s["optimum_speed_mm_s"]) == ("(5,5,4)", 24.38)
    assert (s["best_uniform"], s["best_uniform_speed_mm_s"]) == ("(1,1,1)", 15.82)
    assert s["gain_over_uniform_pct"] == pytest.approx(100 * (24.38 / 15.82 - 1))
    assert s["law_top5"] == 3 and s["n_used"] == 6 and s["n_unsettled_used"] == 5
    assert not s["optimum_decided"] and s["optimum_rival"] == "(4,5,4)"
    assert s["best_uniform_decided"]


def test_uniform_means_one_material_not_one_stiffness():
    """Two materials of equal stiffness (another damping) on a body do not make it uniform."""
    t = stiffness_table({(3, 3, 3): (10.0, "ok"), (1, 1, 1): (9.0, "ok")})
    mixed = t.iloc[0].copy()
    mixed[["point", "combination", "speed_mm_s"]] = [2, "(a,b,a)", 12.0]
    mixed[["k1_material_hash", "k2_material_hash", "k3_material_hash"]] = ["a", "b", "a"]
    t = pd.concat([t, mixed.to_frame().T], ignore_index=True)
    t["speed_mm_s"] = t["speed_mm_s"].astype(float)
    s = sweeps.stiffness_summary(t).iloc[0]
    assert s["optimum"] == "(a,b,a)" and s["best_uniform"] == "(3,3,3)"


def frequency_table(curves: dict[str, list[tuple[float, float, str]]], combo: str = "(3,3,3)"):
    """Curves keyed by body hash, all shown under one combination name (as labels would)."""
    rows = []
    for body, pts in curves.items():
        for omega, speed, status in pts:
            rows.append(
                {
                    "point": len(rows),
                    "substrate": "cardboard",
                    "combination": combo,
                    "body_hash": body,
                    "omega_rad_s": omega,
                    "status": status,
                    "speed_mm_s": speed,
                }
            )
    return pd.DataFrame(rows)


def test_curves_are_keyed_by_body_not_by_name():
    """Two smooth curves sharing a name would zig-zag into false peaks if they were merged."""
    omegas = [10.0, 12.0, 14.0, 16.0, 18.0]
    a = [(w, s, "ok") for w, s in zip(omegas, [10, 12, 14, 12, 10])]  # one peak, at 14
    b = [(w, s, "ok") for w, s in zip(omegas, [9, 10, 11, 12, 13])]  # rising: no peak
    peaks = sweeps.frequency_peaks(frequency_table({"A": a, "B": b}))
    assert peaks[["body_hash", "omega_rad_s", "speed_mm_s"]].values.tolist() == [["A", 14.0, 14]]
    assert peaks["is_curve_maximum"].all() and peaks["n_curve_points"].tolist() == [5]


def test_peaks_use_unsettled_points_with_their_bounds_and_skip_backward_maxima():
    curve = [
        (10.0, 5.0, "ok"),
        (12.0, 80.0, "not_converged"),  # a spike with no estimate of its error
        (14.0, 6.0, "ok"),
        (16.0, 9.0, "ok"),
        (18.0, 7.0, "ok"),
        (20.0, -9.0, "ok"),
        (22.0, -7.5, "ok"),  # a local maximum below zero: slowest backward motion
        (24.0, -8.0, "ok"),
        (26.0, 1.0, "failed"),
    ]
    peaks = sweeps.frequency_peaks(frequency_table({"A": curve})).set_index("omega_rad_s")
    assert peaks.index.tolist() == [12.0, 16.0] and (peaks["speed_mm_s"] > 0).all()
    spike, pk = peaks.loc[12.0], peaks.loc[16.0]
    assert spike["is_curve_maximum"] and not spike["maximum_decided"]
    assert not spike["decided"] and spike["error_mm_s"] == np.inf  # no estimate: unbounded
    assert pk["decided"] and not pk["is_curve_maximum"] and pk["neighbours_adjacent"]
    assert (pk["n_curve_points"], pk["n_unsettled"], pk["n_left_out"]) == (8, 1, 1)
    # with an error bound it is a decided maximum
    t = frequency_table({"A": curve})
    t["steady_error_mm_s"] = [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, np.nan]
    spike = sweeps.frequency_peaks(t).set_index("omega_rad_s").loc[12.0]
    assert spike["decided"] and spike["maximum_decided"] and spike["error_mm_s"] == 2.0


def test_a_peak_next_to_a_left_out_point_says_so():
    curve = [(10.0, 5.0, "ok"), (12.0, 6.0, "ok"), (14.0, 1.0, "failed"), (16.0, 4.0, "ok")]
    pk = sweeps.frequency_peaks(frequency_table({"A": curve})).iloc[0]
    assert pk["omega_rad_s"] == 12.0 and not pk["neighbours_adjacent"]


def test_the_report_names_every_curve_even_without_a_curve_maximum_peak():
    """A curve whose highest point is at an end of the grid still has its highest peak
    reported (flagged), and a curve without any peak is named, not silently dropped."""
    from undulate.sweeps.kinds import get_kind

    omegas = [10.0, 12.0, 14.0, 16.0, 18.0, 20.0]
    a = [(w, s, "ok") for w, s in zip(omegas, [10, 12, 11, 13, 15, 17])]  # peak at 12, max at end
    b = [(w, s, "ok") for w, s in zip(omegas, [9, 10, 11, 12, 13, 14])]  # rising: no peak
    c = [(w, s, "ok") for w, s in zip(omegas, [9, 10, 14, 12, 13, 11])]  # peak 14 = maximum
    table = frequency_table({"A": a, "B": b, "C": c})
    lines = get_kind("sweep-frequency").report_lines(table, sweeps.frequency_peaks(table))
    assert lines[0].startswith("highest forward-speed peak per curve")
    assert len(lines) == 4  # one line per curve
    assert lines[1].endswith("12.00: 12.00  (the curve is higher at an end)")
    assert lines[2].endswith("no forward-speed peak among its used points")
    assert lines[3].endswith("14.00: 14.00")


# --------------------------------------------------------------------------- whole tables
def small_sweep(tmp_path: Path, materials: list) -> tuple[cfg.StiffnessSweep, list]:
    doc = cfg.read_yaml(ROOT / "configs" / "experiments" / "sweep_stiffness.yaml")
    doc.update(substrates=["cardboard"], materials=materials)
    sweep = cfg.validate(cfg.StiffnessSweep, doc, base_dir=tmp_path)
    return sweep, sweeps.stiffness_points(sweep)


def fake_rows(points, speed, status=lambda pt: "ok") -> dict:
    return {
        pt.run_key: {"speed_mm_s": speed(pt), "status": status(pt), "message": "", "n_rhs_evals": 1}
        for pt in points
    }


def damped_pdms(tmp_path: Path, damping: float = 2.0e-4) -> Path:
    text = (ROOT / "configs" / "materials" / "pdms.yaml").read_text()
    path = tmp_path / "pdms.yaml"
    path.write_text(text.replace("2.19e-05", repr(damping)))
    return path


def test_ranks_use_every_finished_point(tmp_path):
    _, points = small_sweep(tmp_path, [1, 5])
    speed = {pt.key: float(i) for i, pt in enumerate(points)}
    top, broken = points[-1].key, points[0].key  # fastest, but not settled; failed
    rows = fake_rows(
        points,
        lambda pt: speed[pt.key],
        lambda pt: "not_converged" if pt.key == top else ("failed" if pt.key == broken else "ok"),
    )
    t = sweeps.build_table(points, rows, "h")
    assert t.loc[t["config_hash"] == top, "rank"].item() == 1
    assert pd.isna(t.loc[t["config_hash"] == broken, "rank"].item())
    assert sorted(t["rank"].dropna()) == list(range(1, 8))


def test_same_name_other_damping_is_another_body(tmp_path):
    _, points = small_sweep(tmp_path, [3, str(damped_pdms(tmp_path))])
    t = sweeps.build_table(points, fake_rows(points, lambda pt: 10.0), "h")
    assert t["combination"].nunique() == 8 and t["body_hash"].nunique() == 8
    assert set(t["k1_damping_N_m_s_per_rad"]) == {2.19e-05, 2.0e-04}
    assert t["k1_material_hash"].nunique() == 2
    shown = sorted(set(t["k1_material"]))
    assert len(shown) == 2 and all(s.startswith("pdms#") for s in shown)
    assert sweeps.shared_names(t) == {"pdms": shown}
    assert "2 different materials are named 'pdms'" in sweeps._shared_names_note(t)
    assert sweeps.stiffness_summary(t)["shared_material_names"].iloc[0].startswith("2 different")


def test_distinct_names_and_labels_stay_short(tmp_path):
    _, points = small_sweep(tmp_path, [1, 5])
    t = sweeps.build_table(points, fake_rows(points, lambda pt: 10.0), "h")
    assert set(t["combination"]) >= {"(1,1,1)", "(1,5,1)", "(5,5,5)"}
    assert set(t["k2_material"]) == {"dragon_skin_10", "flexible_80a"}
    assert sweeps.shared_names(t) == {} and sweeps._shared_names_note(t) == ""


def test_report_and_show_say_how_they_used_the_points(tmp_path):
    t = stiffness_table(SPEEDS)
    result = sweeps.SweepResult(
        kind="sweep-stiffness",
        out_dir=tmp_path,
        table=t,
        extra=sweeps.stiffness_summary(t),
        n_computed=5,
        n_reused=0,
        wall_time_s=1.0,
    )
    report = result.report()
    assert "use 1 not_converged points" in report and "steady_error_mm_s" in report
    assert "leave out 1 failed points" in report and "(1,5,1)" in report

    t.to_parquet(tmp_path / "points.parquet")
    shown = describe_run(tmp_path)
    assert "best         cardboard: (1,5,1) 40.00 mm/s" in shown
    assert "uses 1 not_converged points" in shown and "not decided" not in shown
    close = stiffness_table({**SPEEDS, (1, 5, 1): (19.8, "not_converged", 0.5)})
    close.to_parquet(tmp_path / "points.parquet")
    shown = describe_run(tmp_path)
    assert "cardboard: (3,5,4) 20.00 mm/s (not decided: (1,5,1) may be as fast)" in shown
