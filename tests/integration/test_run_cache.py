"""The run cache: one key for the same physics whatever command built it, runs of other physics
never used silently, metrics computed on read (a new metric needs no simulation, a metric that
raises is no failed run), old stores retired once, and one error for a bad backend in every
command."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from undulate import config as cfg
from undulate import metrics, storage, sweeps
from undulate.sweeps import cache as run_cache
from undulate.sweeps.batch import evaluate
from undulate.sweeps.execution import ExecutionSettings

from ..conftest import SIMULATE_YAML
from .helpers import SHORT, run_cli

TINY = ["--set", "body.n_links=3", *SHORT]  # one passive joint
STIFFNESS = ["sweep-stiffness", *TINY, "--set", "materials=[1, 5]", "-s", "cardboard", "-j", "1"]
ONE = ExecutionSettings(n_jobs=1)


def stiffness(out: Path, *extra: str) -> tuple[pd.DataFrame, str]:
    code, output = run_cli(*STIFFNESS, "--out", str(out), *extra)
    assert code == 0, output
    return pd.read_parquet(out / "points.parquet"), output


def simulate_experiment(*overrides: str) -> cfg.Experiment:
    texts = [t for t in TINY if t != "--set"]
    return cfg.load_config(cfg.Experiment, SIMULATE_YAML, [*texts, "joints=[1]", *overrides])


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cache") / "ref"
    stiffness(out)
    return out


def copy_of(reference: Path, tmp_path: Path) -> Path:
    out = tmp_path / "sweep"
    shutil.copytree(reference, out)
    return out


# ------------------------------------------------------------------ physics digest
def test_a_run_of_other_physics_is_recomputed(reference, tmp_path, monkeypatch):
    out = copy_of(reference, tmp_path)
    monkeypatch.setattr(run_cache, "physics_digest", lambda: "0" * 16)  # a kernel fix later
    table, output = stiffness(out)
    assert "computed 2, reused 0" in output
    assert not table["stale"].any()
    for path in (out / "points").glob("*.run"):
        assert run_cache.record_header(path)["physics_digest"] == "0" * 16
    ref = pd.read_parquet(reference / "points.parquet")
    assert table["speed_mm_s"].tolist() == ref["speed_mm_s"].tolist()  # same kernel, same runs


def test_reuse_stale_uses_and_marks_runs_of_other_physics(reference, tmp_path, monkeypatch):
    out = copy_of(reference, tmp_path)
    monkeypatch.setattr(run_cache, "physics_digest", lambda: "0" * 16)
    table, output = stiffness(out, "--reuse-stale")
    assert "computed 0, reused 2" in output
    assert "2 points are stale" in output
    assert table["stale"].tolist() == [True, True]
    rows = evaluate([simulate_experiment()], ONE.but(reuse_stale=True), store_dir=out / "points")
    assert rows[0]["stale"] is True  # every table made from the run says so
    monkeypatch.undo()
    table, output = stiffness(out)  # this undulate's physics again: fresh, not stale
    assert "computed 0, reused 2" in output and not table["stale"].any()


def test_a_stop_rule_edit_makes_the_stored_runs_stale(reference, tmp_path, monkeypatch):
    from undulate import digest

    out = copy_of(reference, tmp_path)
    edited = []
    for path in digest.RUN_MODULES:  # this undulate, with one comment added to steady.py
        copy = tmp_path / path.name
        copy.write_text(path.read_text() + ("\n# edited\n" if path.name == "steady.py" else ""))
        edited.append(copy)
    monkeypatch.setattr(digest, "RUN_MODULES", tuple(edited))
    run_cache.physics_digest.cache_clear()
    try:
        table, output = stiffness(out, "--reuse-stale")
        assert "computed 0, reused 2" in output and table["stale"].tolist() == [True, True]
        table, output = stiffness(out)
        assert "computed 2, reused 0" in output and not table["stale"].any()
    finally:
        run_cache.physics_digest.cache_clear()


def test_without_reuse_stale_evaluate_recomputes_a_stale_run(reference, tmp_path, monkeypatch):
    out = copy_of(reference, tmp_path)
    exp = simulate_experiment()
    key = run_cache.run_key(exp)
    before = (out / "points" / f"{key}.run").read_bytes()
    monkeypatch.setattr(run_cache, "physics_digest", lambda: "f" * 16)
    rows = evaluate([exp], ONE, store_dir=out / "points")
    assert rows[0]["stale"] is False
    assert (out / "points" / f"{key}.run").read_bytes() != before


# ------------------------------------------------------------------ one key per physics
def test_the_same_physics_has_one_key_whichever_command_built_it(reference, tmp_path):
    from undulate.calibration.problem import SimulationEvaluator, Spec
    from undulate.sweeps.kinds import get_kind
    from undulate.sweeps.kinds.fields import field_sweep_config

    kind = get_kind("sweep-stiffness")
    texts = [t for t in TINY if t != "--set"]
    sweep = cfg.load_config(
        kind.config_model(),
        cfg.CONFIG_ROOT / "experiments" / "sweep_stiffness.yaml",
        [*texts, "materials=[1, 5]"],
    ).select_substrates(["cardboard"])
    stiffness_keys = [pt.run_key for pt in kind.points(sweep)]
    field = field_sweep_config(
        config_path=SIMULATE_YAML, overrides=[*texts, "joints=[1]"], grid=["joints.0=1,5"]
    )
    field_keys = [pt.run_key for pt in get_kind("sweep").points(field)]
    simulate = simulate_experiment()
    evaluator = SimulationEvaluator(base=simulate, store_dir=tmp_path / "unused")
    calibration = evaluator.experiment(Spec(substrate="cardboard", joints=(1,)))

    assert stiffness_keys == field_keys
    assert run_cache.run_key(simulate) == run_cache.run_key(calibration) == stiffness_keys[0]
    # the config hashes (run folders) still tell the commands' configs apart
    assert cfg.config_hash(simulate) != kind.points(sweep)[0].key

    # computed once: a field sweep and a calibration batch on the stiffness sweep's runs
    out = tmp_path / "field"
    (out / "points").mkdir(parents=True)
    for path in (reference / "points").glob("*.run"):
        shutil.copy(path, out / "points" / path.name)
    code, output = run_cli(
        "sweep", "-c", str(SIMULATE_YAML), *TINY, "--set", "joints=[1]", "-g", "joints.0=1,5",
        "-j", "1", "--out", str(out),
    )  # fmt: skip
    assert code == 0 and "computed 0, reused 2" in output, output
    evaluator = SimulationEvaluator(
        base=simulate, store_dir=copy_of(reference, tmp_path) / "points"
    )
    rows = evaluator([_request(Spec(substrate="cardboard", joints=(5,)))])
    assert evaluator.n_runs_computed == 0 and rows[0]["status"] in ("ok", "not_converged")


def _request(spec):
    from undulate.calibration.problem import Request

    return Request(spec=spec, assignments=())


# ------------------------------------------------------------------ metrics on read
def _double_speed(raw, experiment):
    return {"double_speed_mm_s": 2 * metrics.metrics_of(raw, experiment).speed_mm_s}


def test_a_new_metric_fills_its_column_with_no_simulation(reference, tmp_path, monkeypatch):
    out = copy_of(reference, tmp_path)
    extra = metrics.MetricSet(
        version=1, columns=lambda n: ["double_speed_mm_s"], compute=_double_speed
    )
    monkeypatch.setitem(metrics.METRIC_SETS, "double", extra)
    table, output = stiffness(out)
    assert "computed 0, reused 2" in output
    assert table["double_speed_mm_s"].tolist() == (2 * table["speed_mm_s"]).tolist()
    ref = pd.read_parquet(reference / "points.parquet")
    pd.testing.assert_frame_equal(
        table.drop(columns=["double_speed_mm_s", "wall_time_s"]),
        ref.drop(columns=["wall_time_s"]),
    )
    versions = [d for d in (out / "points" / "metrics").iterdir() if d.is_dir()]
    assert len(versions) == 2 and all(len(list(d.glob("*.json"))) == 2 for d in versions)


def _broken(raw, experiment):
    raise ZeroDivisionError("a bug in a metric")


def test_a_metric_that_raises_is_a_metric_error_not_a_failed_run(reference, tmp_path, monkeypatch):
    out = copy_of(reference, tmp_path)
    bad = metrics.MetricSet(version=1, columns=lambda n: ["broken"], compute=_broken)
    monkeypatch.setitem(metrics.METRIC_SETS, "broken", bad)
    code, output = run_cli(*STIFFNESS, "--out", str(out))
    assert code == 0, output  # no run failed
    assert "computed 0, reused 2" in output and "2 points have a metric error" in output
    table = pd.read_parquet(out / "points.parquet")
    assert table["status"].tolist() == ["metric_error"] * 2
    assert table["message"].str.contains("ZeroDivisionError: a bug in a metric").all()
    cache = run_cache.RunCache(out / "points")
    for key in cache.stored_keys():
        assert cache.read(key, n_links=3).run["status"] == "ok"  # the store holds no failure
    monkeypatch.undo()
    table, output = stiffness(out)  # the metric fixed: the same runs, their rows back
    assert "computed 0, reused 2" in output and "metric_error" not in set(table["status"])


def test_a_metric_error_is_not_a_failed_run_in_a_study(tmp_path, monkeypatch):
    bad = metrics.MetricSet(version=1, columns=lambda n: ["broken"], compute=_broken)
    monkeypatch.setitem(metrics.METRIC_SETS, "broken", bad)
    rows = evaluate([simulate_experiment()], ONE, store_dir=tmp_path / "points")
    assert rows[0]["status"] == "metric_error" and "speed_mm_s" not in rows[0]
    monkeypatch.undo()
    again = evaluate([simulate_experiment()], ONE, store_dir=tmp_path / "points")
    assert again[0]["status"] in ("ok", "not_converged") and again[0]["speed_mm_s"] is not None


# ------------------------------------------------------------------ old stores
def test_an_old_store_is_retired_once_with_one_warning(reference, tmp_path):
    out = copy_of(reference, tmp_path)
    for i, path in enumerate(sorted((out / "points").glob("*.run"))):
        old = {"config_hash": f"{i}" * 64, "format": "undulate-point/1", "row": {}}
        (out / "points" / (f"{i}" * 64 + ".json")).write_text(json.dumps(old))
        path.unlink()
    code, output = run_cli(*STIFFNESS, "--out", str(out))
    assert code == 0, output
    warnings = [line for line in output.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "undulate-point/1" in warnings[0], output
    assert "computed 2, reused 0" in output
    assert len(list((out / "points" / "legacy").glob("*.json"))) == 2
    code, output = run_cli(*STIFFNESS, "--out", str(out))
    assert code == 0 and "warning" not in output and "computed 0, reused 2" in output


# ------------------------------------------------------------------ one execution error
BAD_BACKEND = ["--backend", "lcoal"]


@pytest.mark.parametrize(
    "command",
    [
        ["sweep-stiffness", *TINY],
        ["sweep-frequency", *TINY],
        ["sweep", *TINY, "-g", "joints.0=1,5"],
        ["optimize", *TINY, "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1:log"],
        ["sensitivity", *TINY, "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1"],
        ["calibrate", "--targets", "missing.yaml", "--fit", "substrate.eps_m2_s2=1e-4:1e-2"],
        ["reproduce", "--only", "fig10"],
    ],
    ids=lambda c: c[0],
)
def test_a_typo_backend_is_one_error_line_in_every_command(command, tmp_path):
    code, output = run_cli(*command, *BAD_BACKEND, "--out", str(tmp_path / "out"))
    lines = output.strip().splitlines()
    assert code == 2, output
    assert lines == ["error: --backend: 'lcoal' is not one of: local, dask"], output
    assert not (tmp_path / "out").exists()  # refused before any work


def test_settings_are_checked_once_when_made():
    from undulate.errors import BackendError, ConfigError

    with pytest.raises(BackendError, match="'lcoal' is not one of"):
        ExecutionSettings(backend="lcoal")
    with pytest.raises(ConfigError, match="only used with --backend dask"):
        ExecutionSettings(scheduler="tcp://x:1")
    with pytest.raises(ConfigError, match="--n-jobs: must be at least 1"):
        ExecutionSettings(n_jobs=0)
    with pytest.raises(BackendError):
        ONE.but(backend="dsak")


def _as_v2(path: Path, stored: run_cache.StoredRun) -> Path:
    """Rewrite a record as the earlier format wrote it: one JSON document, arrays as shuffled
    zlib bytes in base64."""
    import base64
    import zlib

    def array(a):
        shuffled = a.reshape(-1).view("u1").reshape(-1, a.itemsize).T.tobytes()
        text = base64.b64encode(zlib.compress(shuffled, 9)).decode("ascii")
        return {"dtype": a.dtype.str, "shape": list(a.shape), "zlib_b64": text}

    body = {
        "format": "undulate-run/2",
        "run_key": stored.key,
        "physics_digest": stored.physics_digest,
        "undulate_version": "0.1.0",
        "run": stored.run,
        "raw": {k: array(a) for k, a in stored.raw.arrays().items()},
    }
    old = path.with_name(f"{stored.key}.run.json")
    old.write_text(json.dumps({**body, "sha256": storage.content_sha256(body)}, indent=2))
    path.unlink()
    return old


def test_a_store_of_the_earlier_run_format_is_converted_once(reference, tmp_path):
    out = copy_of(reference, tmp_path)
    cache = run_cache.RunCache(out / "points")
    old = [_as_v2(path, cache.read(key, 3)) for key, path in cache.paths().items()]
    assert sum(p.stat().st_size for p in old) > 1.4 * sum(
        p.stat().st_size for p in (reference / "points").glob("*.run")
    )  # the binary format is the smaller
    (out / "points.parquet").unlink()  # the tables are rebuilt from the converted runs
    table, output = stiffness(out)
    warnings = [line for line in output.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "undulate-run/2" in warnings[0], output
    assert "computed 0, reused 2" in output
    assert not list((out / "points").glob("*.run.json")) and cache.count() == 2
    ref = pd.read_parquet(reference / "points.parquet")
    pd.testing.assert_frame_equal(sweeps.comparable(table), sweeps.comparable(ref))
    _, output = stiffness(out)
    assert "warning" not in output and "computed 0, reused 2" in output
