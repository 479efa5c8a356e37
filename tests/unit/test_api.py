"""The Python API (undulate.api, re-exported by undulate): each function on a short protocol,
against what its command gives; bad input is a domain error naming what is wrong."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pandas as pd
import pytest
from typer.testing import CliRunner

import undulate
from undulate import api, storage
from undulate.cli import app
from undulate.errors import ConfigError, StorageError

SHORT = {
    "protocol.stop": "fixed",
    "protocol.n_periods": 4,
    "protocol.n_avg": 2,
    "protocol.samples_per_period": 25,
}
SHORT_TEXTS = [f"{k}={v}" for k, v in SHORT.items()]


def plain(metrics: dict) -> dict:
    """Metrics as JSON gives them back (storage.canonical_json: NaN, the missing steady-state
    estimate of a short fixed run, as null), so that equal runs compare equal."""
    return json.loads(storage.canonical_json(metrics))


def test_import_undulate_loads_no_heavy_module_and_names_the_api():
    code = (
        "import sys, undulate\n"
        "heavy = [m for m in ('numpy', 'pandas', 'numba', 'undulate.api') if m in sys.modules]\n"
        "print(heavy, sorted(undulate.__all__))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    heavy, names = out.stdout.split("] ")
    assert heavy == "["
    for name in ("simulate", "sweep_stiffness", "read_results", "calibrate", "optimize"):
        assert f"'{name}'" in names
    assert set(api.__all__) <= set(undulate.__all__)
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        undulate.simulat  # noqa: B018


def test_load_experiment_applies_overrides_as_set_does(tmp_path):
    mapping = undulate.load_experiment(overrides={**SHORT, "joints": [3, 3, 3]})
    texts = undulate.load_experiment(overrides=[*SHORT_TEXTS, "joints=[3,3,3]"])
    assert mapping == texts
    assert mapping.protocol.n_periods == 4
    assert [j.name for j in mapping.joints] == ["pdms"] * 3


def test_bad_input_is_a_config_error_naming_the_field(tmp_path):
    with pytest.raises(ConfigError, match="omega_rad_s"):
        undulate.load_experiment(overrides={"actuation.omega_rad_s": -1.0})
    with pytest.raises(ConfigError, match="overrides"):
        undulate.load_experiment(overrides="protocol.n_periods=4")
    with pytest.raises(ConfigError, match="cannot read config file"):
        undulate.load_experiment(tmp_path / "missing.yaml")
    experiment = undulate.load_experiment(overrides=SHORT)
    with pytest.raises(ConfigError, match="give config as a path"):
        undulate.simulate(experiment, out_dir=tmp_path / "run")
    with pytest.raises(ConfigError, match="max_power_W"):
        undulate.optimize(["joints.0.stiffness_N_m_per_rad=1e-3:1:log"], max_power_W=0.0)


def test_simulate_gives_the_metrics_of_undulate_simulate(tmp_path):
    out = tmp_path / "cli"
    args = ["simulate", "--out", str(out)]
    for text in SHORT_TEXTS:
        args += ["--set", text]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    written = json.loads((out / "summary.json").read_text())["metrics"]

    in_memory = undulate.simulate(overrides=SHORT)
    assert in_memory.run_dir is None
    assert plain(in_memory.metrics.as_dict()) == plain(written)
    # the same run with a folder: the folder of the command, read back by read_results
    folder = undulate.simulate(overrides=SHORT, out_dir=tmp_path / "api", figures=False)
    assert plain(folder.metrics.as_dict()) == plain(in_memory.metrics.as_dict())
    pd.testing.assert_frame_equal(folder.trajectory, in_memory.trajectory)
    results = undulate.read_results(tmp_path / "api")
    assert results.kind == "simulate"
    pd.testing.assert_frame_equal(results["trajectory"], in_memory.trajectory)
    metrics = results["metrics"]
    assert len(metrics) == 1
    assert metrics["speed_mm_s"].iloc[0] == in_memory.metrics.speed_mm_s
    assert in_memory.summary()["speed_mm_s"] == in_memory.metrics.speed_mm_s
    n_links = in_memory.experiment.body.n_links
    assert {"time_s", "x_com_m", "y_com_m", "tau_N_m", f"theta{n_links}_rad"} <= set(
        in_memory.trajectory
    )
    assert f"theta{n_links + 1}_rad" not in in_memory.trajectory
    assert len(in_memory.trajectory) == 4 * 25 + 1


def test_simulate_an_experiment_object_with_overrides_assigned_to_it():
    base = undulate.load_experiment(overrides=SHORT)
    faster = undulate.simulate(base, overrides={"actuation.omega_rad_s": 12.0})
    assert faster.experiment.actuation.omega_rad_s == 12.0
    direct = undulate.simulate(overrides={**SHORT, "actuation.omega_rad_s": 12.0})
    assert plain(faster.metrics.as_dict()) == plain(direct.metrics.as_dict())


def test_sweep_stiffness_writes_a_resumable_folder_read_back_as_tables(tmp_path):
    out = tmp_path / "stiffness"
    overrides = {**SHORT, "materials": [3, 5]}
    first = undulate.sweep_stiffness(
        overrides=overrides, substrates=["cardboard"], out_dir=out, n_jobs=1, figures=False
    )
    assert len(first.table) == 2**3 and first.n_computed == 8 and first.n_failed == 0
    assert {"speed_mm_s", "status", "substrate", "cost_of_transport"} <= set(first.table)
    again = undulate.sweep_stiffness(
        overrides=overrides, substrates=["cardboard"], out_dir=out, n_jobs=1, figures=False
    )
    assert again.n_computed == 0 and again.n_reused == 8
    results = undulate.read_results(out)
    assert results.kind == "sweep-stiffness"
    pd.testing.assert_frame_equal(results["points"], first.table)
    assert set(results.tables) == {"points", "summary"}
    with pytest.raises(KeyError, match="has no table 'peaks'"):
        results["peaks"]


def test_sweep_frequency_and_a_field_grid(tmp_path):
    freq = undulate.sweep_frequency(
        overrides={
            **SHORT,
            "omega.start_rad_s": 8.0,
            "omega.stop_rad_s": 16.0,
            "omega.step_rad_s": 4.0,
            "joint_sets": [[3, 3, 3]],
        },
        substrates=["cardboard"],
        out_dir=tmp_path / "freq",
        n_jobs=1,
        figures=False,
    )
    assert sorted(freq.table["omega_rad_s"]) == [8.0, 12.0, 16.0]
    assert {"omega_rad_s", "speed_mm_s", "is_curve_maximum"} <= set(freq.extra)
    tables = undulate.read_results(tmp_path / "freq").tables
    assert set(tables) == {"points", "peaks"}
    pd.testing.assert_frame_equal(tables["points"], freq.table)
    assert list(tables["peaks"]) == list(freq.extra)

    grid = undulate.sweep(
        ["joints.1=1,5"], overrides=SHORT, out_dir=tmp_path / "grid", n_jobs=1, figures=False
    )
    assert len(grid.table) == 2
    # the grid's second body is the default (3,5,4) body with joint 1 set to label 1
    one = grid.table.iloc[0]
    direct = undulate.simulate(overrides={**SHORT, "joints": [3, 1, 4]})
    assert one["speed_mm_s"] == pytest.approx(direct.metrics.speed_mm_s, rel=1e-12)
    assert undulate.read_results(tmp_path / "grid").kind == "sweep"


def test_optimize_one_generation(tmp_path):
    result = undulate.optimize(
        ["joints.*.stiffness_N_m_per_rad=1e-3:1:log"],
        overrides=SHORT,
        budget=6,
        popsize=6,
        snap_materials=False,
        allow_unconverged=True,
        out_dir=tmp_path / "opt",
        n_jobs=1,
        figures=False,
    )
    assert result.n_evaluations == 6 and result.n_generations == 1
    trials = undulate.read_results(tmp_path / "opt")["trials"]
    assert len(trials) == 6
    assert "speed_mm_s" in trials
    best = result.best["optima"][0]
    assert best["speed_mm_s"] == pytest.approx(trials["speed_mm_s"].max())


def test_calibrate_a_friction_plateau_from_a_speed(tmp_path):
    truth = undulate.simulate(overrides={**SHORT, "substrate.tangential.mu_inf": 0.07})
    targets = tmp_path / "targets.yaml"
    targets.write_text(
        textwrap.dedent(
            f"""\
            observations:
              - {{kind: speed, substrate: cardboard, joints: [3, 5, 4],
                 value_mm_s: {truth.metrics.speed_mm_s!r}, sigma_mm_s: 0.1}}
            parameters:
              - {{name: mu_t, paths: [substrate.tangential.mu_inf], low: 0.02, high: 0.2,
                 scale: log, initial: 0.08}}
            """
        )
    )
    result = undulate.calibrate(
        targets,
        overrides=SHORT,
        n_starts=1,
        max_nfev=15,
        profiles=False,
        grid_rounds=0,
        out_dir=tmp_path / "fit",
        n_jobs=1,
        figures=False,
    )
    assert result.out_dir == tmp_path / "fit"
    tables = undulate.read_results(tmp_path / "fit")
    (row,) = tables["parameters"].itertuples()
    assert row.parameter == "mu_t" and row.best
    assert row.estimate == pytest.approx(0.07, rel=1e-3)
    assert (tables["evaluations"]["chi2"] >= 0).all()


def test_read_results_refuses_what_it_cannot_read(tmp_path):
    with pytest.raises(StorageError, match="is not a folder"):
        undulate.read_results(tmp_path / "missing")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("hello")
    with pytest.raises(StorageError, match="not a folder undulate wrote"):
        undulate.read_results(tmp_path / "other")
    run = tmp_path / "run"
    undulate.simulate(overrides=SHORT, out_dir=run, figures=False)
    (run / "trajectory.parquet").write_bytes(b"not parquet")
    with pytest.raises(StorageError, match="cannot be read as a table"):
        undulate.read_results(run)


def test_a_failed_call_leaves_its_folder_marked_failed(tmp_path, monkeypatch):
    import undulate.runs
    from undulate import storage
    from undulate.errors import IntegrationError

    def fail(experiment):
        raise IntegrationError("the solver gave up at t = 0.1 s")

    monkeypatch.setattr(undulate.runs, "simulate", fail)
    with pytest.raises(IntegrationError, match="gave up"):
        undulate.simulate(overrides=SHORT, out_dir=tmp_path / "run")
    manifest = storage.read_manifest(tmp_path / "run")
    assert manifest.status == "failed" and "gave up" in manifest.message
    with pytest.raises(StorageError, match=r"not finished \(failed\)"):
        undulate.read_results(tmp_path / "run")
    monkeypatch.undo()  # the same call again replaces the failed run
    run = undulate.simulate(overrides=SHORT, out_dir=tmp_path / "run", overwrite=True)
    assert undulate.read_results(run.run_dir).kind == "simulate"
