"""Experiments as data end to end: a simulation filmed by a synthetic camera (noise, dropped
frames, tilt, pixel scale), imported back by ``undulate track import``, gives the simulation's
speed within 1 % and amplitudes within 5 %; bad files are one line and exit 2 with nothing
written; ``undulate compare`` and ``undulate track metrics`` on the result."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from typer.testing import CliRunner

from undulate.cli import app
from undulate.cli.support import EXPERIMENTS_DIR
from undulate.runs import run_simulation
from undulate.tracks import synthetic as syn
from undulate.tracks.trial import file_sha256

N_PERIODS = 10
EXPORTS = 5.2  # periods filmed: the last ones of the run, past its transient


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run"
    result = run_simulation(
        config_path=EXPERIMENTS_DIR / "simulate.yaml",
        overrides=["protocol.stop=fixed", f"protocol.n_periods={N_PERIODS}"],
        out_dir=out,
        figures=False,
    )
    return result, pd.read_parquet(out / "trajectory.parquet")


@pytest.fixture(scope="module")
def exports(run, tmp_path_factory):
    result, frame = run
    period = result.metrics.period_s
    folder = tmp_path_factory.mktemp("exports")
    t_end = float(frame["time_s"].iloc[-1])
    window = {"t_start_s": t_end - EXPORTS * period, "duration_s": EXPORTS * period}
    files = {}
    for k, (fmt, writer) in enumerate(syn.WRITERS.items()):
        camera = syn.Camera(seed=10 + k, tilt_rad=math.radians(-9.0 + 11.0 * k))
        csv = writer(folder / f"{fmt}.csv", frame, camera, **window)
        extra = {"frame_rate_hz": camera.frame_rate_hz} if fmt == "deeplabcut" else {}
        yaml = folder / f"{fmt}.yaml"
        yaml.write_text(
            syn.track_yaml(
                body="default", n_links=5, camera=camera, substrate="cardboard", extra=extra
            )
        )
        files[fmt] = (csv, yaml)
    return files


@pytest.mark.parametrize("fmt", list(syn.WRITERS))
def test_round_trip_gives_the_simulations_speed_and_amplitudes(run, exports, tmp_path, fmt):
    result, _ = run
    csv, yaml = exports[fmt]
    out = tmp_path / "trial"
    r = invoke("track", "import", csv, "--spec", yaml, "--out", out)
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    m = summary["metrics"]
    sim = result.metrics
    assert m["speed_mm_s"] == pytest.approx(sim.speed_mm_s, rel=0.01)
    for i, amp in enumerate(sim.link_amplitudes_mm, start=1):
        assert m[f"amplitude_c{i}_mm"] == pytest.approx(amp, rel=0.05), i
    assert m["stride_length_mm"] == pytest.approx(sim.stride_length_mm, rel=0.01)
    assert m["period_s"] == pytest.approx(sim.period_s, rel=0.005)  # estimated
    assert m["n_periods"] == 5 and m["speed_se_mm_s"] > 0
    # the camera's corruption was seen and undone
    cleaning = summary["cleaning"]
    assert cleaning["n_points_filled"] > 0
    if fmt == "deeplabcut":
        assert cleaning["n_points_below_likelihood"] > 0 and cleaning["y_axis_flipped"]
    # tidy like a run: same column names, units, provenance with the source's sha256
    frame = pd.read_parquet(out / "trajectory.parquet")
    assert {"time_s", "x_c1_m", "y_c5_m", "x_com_m", "y_com_m"} <= set(frame.columns)
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["kind"] == "trial" and prov["source_sha256"] == file_sha256(csv)
    assert sorted(p.name for p in out.iterdir()) == [
        "manifest.json",
        "provenance.json",
        "summary.json",
        "trajectory.parquet",
        "trial.yaml",
    ]


def _bad(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


GOOD_ROWS = "".join(f"{k / 100},m{i},{k},{i}\n" for k in range(50) for i in range(1, 6))


@pytest.mark.parametrize(
    ("case", "text", "message"),
    [
        ("wrong columns", "t,marker,x_px,y_px\n0,m1,1,1\n", "needs the columns"),
        (
            "non-monotonic",
            "time_s,marker,x_px,y_px\n" + GOOD_ROWS + "0.2,m1,1,1\n",
            "not increasing",
        ),
        (
            "marker missing",
            "time_s,marker,x_px,y_px\n" + GOOD_ROWS.replace(",m5,", ",m6,"),
            "'m5' of the track YAML is not in the file",
        ),
        (
            "marker missing throughout",
            "time_s,marker,x_px,y_px\n"
            + GOOD_ROWS
            + "".join(f"{k / 100},m9,,\n" for k in range(50)),
            None,
        ),
    ],
)
def test_bad_files_end_in_one_line_and_exit_2(exports, tmp_path, case, text, message):
    _, yaml = exports["plain"]
    out = tmp_path / "trial"
    path = _bad(tmp_path, text)
    if message is None:  # a marker named in the YAML with no position in any row
        yaml_text = yaml.read_text().replace("name: m5", "name: m9")
        yaml = tmp_path / "spec.yaml"
        yaml.write_text(yaml_text)
        message = "'m9' is missing in every frame"
    r = invoke("track", "import", path, "--spec", yaml, "--out", out)
    assert r.exit_code == 2, r.output
    assert r.output.count("\n") == 1 and r.output.startswith("error: ") and message in r.output
    assert "Traceback" not in r.output
    assert not out.exists() and not list(tmp_path.glob(".trial.*"))


def test_missing_scale_and_ten_million_rows_are_refused(exports, tmp_path):
    csv, yaml = exports["kinovea"]
    no_scale = tmp_path / "spec.yaml"
    no_scale.write_text(
        "".join(ln for ln in yaml.read_text().splitlines(True) if not ln.startswith("scale:"))
    )
    r = invoke("track", "import", csv, "--spec", no_scale, "--out", tmp_path / "a")
    assert r.exit_code == 2 and "no scale" in r.output and r.output.count("\n") == 1
    huge = tmp_path / "huge.csv"
    with huge.open("wb") as fh:
        fh.write(b"time_s,marker,x_px,y_px\n")
        fh.write(b"0\n" * 10_000_000)
    r = invoke("track", "import", huge, "--spec", yaml, "--out", tmp_path / "b")
    assert r.exit_code == 2 and "more than" in r.output and r.output.count("\n") == 1
    huge.unlink()
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_compare_and_trial_set(run, exports, tmp_path):
    result, _ = run
    trials = []
    for fmt in ("kinovea", "plain"):
        csv, yaml = exports[fmt]
        trials.append(tmp_path / fmt)
        assert invoke("track", "import", csv, "--spec", yaml, "--out", trials[-1]).exit_code == 0
    r = invoke("compare", trials[0], result.run_dir, "--out", tmp_path / "cmp")
    assert r.exit_code == 0, r.output
    assert {p.name for p in (tmp_path / "cmp").iterdir()} == {
        "compare.png",
        "compare.csv",
        "compare.json",
        "manifest.json",
        "provenance.json",
    }
    rows = pd.read_csv(tmp_path / "cmp" / "compare.csv").set_index("metric")
    # same body, same motion: the speed difference is within 1 % and within its uncertainty
    assert abs(rows.loc["speed_mm_s", "relative_difference_pct"]) < 1.0
    assert abs(rows.loc["speed_mm_s", "z"]) < 3.0
    assert rows.loc["speed_mm_s", "difference_se"] > 0
    r = invoke("track", "metrics", *trials)
    assert r.exit_code == 0 and "mean of 2 trials" in r.output
    r = invoke("compare", tmp_path / "cmp", result.run_dir)
    assert r.exit_code == 2 and "not a trial folder" in r.output


def test_deeplabcut_needs_a_frame_rate_given_in_the_yaml_or_by_fps(exports, tmp_path):
    csv, yaml = exports["deeplabcut"]
    no_rate = tmp_path / "spec.yaml"
    no_rate.write_text(
        "".join(ln for ln in yaml.read_text().splitlines(True) if "frame_rate_hz" not in ln)
    )
    r = invoke("track", "import", csv, "--spec", no_rate, "--out", tmp_path / "a")
    assert r.exit_code == 2 and "give frame_rate_hz" in r.output
    r = invoke("track", "import", csv, "--spec", no_rate, "--fps", "100", "--out", tmp_path / "b")
    assert r.exit_code == 0, r.output
    assert (
        json.loads((tmp_path / "b" / "summary.json").read_text())["cleaning"]["frame_rate_source"]
        == "given"
    )


def test_track_targets_writes_observations_calibrate_accepts(exports, tmp_path):
    from undulate.calibration.targets import load_targets

    trials = []
    for fmt in ("kinovea", "plain", "deeplabcut"):
        csv, yaml = exports[fmt]
        trials.append(tmp_path / fmt)
        assert invoke("track", "import", csv, "--spec", yaml, "--out", trials[-1]).exit_code == 0
    out = tmp_path / "targets.yaml"
    r = invoke(
        "track",
        "targets",
        *trials,
        "--substrate",
        "cardboard",
        "--joints",
        "[3, 5, 4]",
        "--out",
        out,
    )
    assert r.exit_code == 0, r.output
    targets, _ = load_targets(out)
    kinds = [(o.kind, getattr(o, "metric", "speed")) for o in targets.observations]
    assert kinds[0] == ("speed", "speed") and ("metric", "amplitude_link1_mm") in kinds
    speed = targets.observations[0]
    assert 0 < speed.sigma_mm_s < 0.5 and speed.joints == [3, 5, 4]
    r = invoke(
        "track", "targets", trials[0], "--substrate", "cardboard", "--joints", "3", "--out", out
    )
    assert r.exit_code == 2 and "give a YAML list" in r.output


@pytest.mark.parametrize(
    "command",
    [["track"], ["track", "import"], ["track", "metrics"], ["track", "targets"], ["compare"]],
    ids=" ".join,
)
def test_help_of_the_track_commands(command):
    r = invoke(*command, "--help")
    assert r.exit_code == 0 and "<bool>" not in r.output
    if command == ["track", "import"]:
        assert "[Hz]" in r.output


def test_a_non_empty_trial_folder_is_refused_before_any_work(exports, tmp_path):
    _, yaml = exports["plain"]
    out = tmp_path / "trial"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    r = invoke("track", "import", tmp_path / "missing.csv", "--spec", yaml, "--out", out)
    assert r.exit_code == 2 and "did not write (notes.txt)" in r.output  # not the missing file
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
