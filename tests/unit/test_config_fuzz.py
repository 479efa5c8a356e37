"""Property-based tests: any config document, override or YAML text ends in a valid config or
in one readable ConfigError naming a field - never another exception, never a hang."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from undulate import config as cfg
from undulate.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "configs" / "experiments"
BASE = {
    name: cfg.read_yaml(EXPERIMENTS / f"{name}.yaml")
    for name in ("simulate", "sweep_stiffness", "sweep_frequency")
}
MODELS = {
    "simulate": cfg.Experiment,
    "sweep_stiffness": cfg.StiffnessSweep,
    "sweep_frequency": cfg.FrequencySweep,
}
# the resolved simulate document: every nested field is reachable by mutation
RESOLVED = cfg.load_config(cfg.Experiment, EXPERIMENTS / "simulate.yaml").model_dump(mode="json")

FUZZ = settings(max_examples=60, deadline=5000, suppress_health_check=[HealthCheck.too_slow])

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 0.0, -0.0, 1e308, -1e308, 1e-320]),
    st.text(max_size=12),
    st.sampled_from(["cardboard", "granite", "3", "1e-8", "default", "../nope.yaml"]),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=8,
)


# plain JSON (which is YAML) for documents written as text
json_values = st.recursive(
    st.one_of(
        st.booleans(),
        st.integers(-(10**6), 10**6),
        st.floats(allow_nan=False, allow_infinity=False),
        st.text("abcxyz _-", max_size=6),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text("abc", max_size=3), inner, max_size=2)
    ),
    max_leaves=6,
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _mutate(doc, data):
    doc = copy.deepcopy(doc)
    paths = [p for p in _paths(doc) if p]
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        parent = doc
        try:
            for part in path[:-1]:
                parent = parent[part]
            action = data.draw(st.sampled_from(["replace", "delete", "extra"]))
            if action == "replace":
                parent[path[-1]] = data.draw(values)
            elif action == "delete" and isinstance(parent, dict):
                parent.pop(path[-1], None)
            elif isinstance(parent, dict):
                parent[data.draw(st.text(min_size=1, max_size=8))] = data.draw(values)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier mutation removed or replaced this branch
    return doc


def _check(model, doc):
    try:
        obj = cfg.validate(model, doc, source="(fuzz)", base_dir=EXPERIMENTS)
    except ConfigError as exc:
        text = str(exc)
        assert text.startswith("invalid configuration")
        body = [ln for ln in text.splitlines()[1:] if ln.strip()]
        assert body and all(":" in ln for ln in body), text
        return None
    # accepted: it must be a complete, finite, self-consistent config
    dumped = obj.model_dump(mode="json")
    assert model.model_validate(dumped) == obj
    return obj


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
@FUZZ
@given(data=st.data(), name=st.sampled_from(sorted(BASE)))
def test_mutated_experiment_documents(data, name):
    _check(MODELS[name], _mutate(BASE[name], data))


@FUZZ
@given(data=st.data())
def test_mutated_resolved_documents(data):
    obj = _check(cfg.Experiment, _mutate(RESOLVED, data))
    if obj is not None:
        body = obj.body
        assert body.n_links >= 3 and len(obj.joints) == body.n_links - 2
        assert all(math.isfinite(v) and v > 0 for v in body.lengths_m() + body.masses_kg())
        assert obj.substrate.eps_m2_s2 > 0


@FUZZ
@given(
    labels=st.lists(
        st.one_of(st.integers(-3, 9), st.text(max_size=5), st.none(), st.floats()), max_size=6
    )
)
def test_label_triples(labels):
    doc = {**BASE["simulate"], "joints": labels}
    obj = _check(cfg.Experiment, doc)
    if obj is not None:
        assert [m.label for m in obj.joints] == labels


def _assert_bounded(obj):
    """An accepted experiment finishes in bounded time and memory (issue 9)."""
    proto = obj.protocol
    simulated_s = proto.n_periods * 2 * math.pi / obj.actuation.omega_rad_s
    assert simulated_s <= 1e8 and proto.n_periods * proto.samples_per_period < 10**6 + 1


@FUZZ
@example(key="actuation.omega_rad_s", raw="1e-300")  # ran the full 120 s time limit
@example(key="protocol.samples_per_period", raw="100000")  # 2e6 samples allocated
@example(key="x", raw="[" * 500 + "]" * 500)  # RecursionError
@example(key="x", raw="&a [*a]")
@given(
    key=st.sampled_from(
        [
            "actuation.omega_rad_s",
            "protocol.samples_per_period",
            "body.n_links",
            "substrate.eps_m2_s2",
            "joints",
            "joints.1",
            "protocol.n_avg",
            "solver.rtol",
            "substrate.normal.mu0",
            "body.total_mass_kg",
            "actuation.waveform",
            "nope.deeper",
            "joints.7.name",
            "substrate",
        ]
    ),
    raw=st.one_of(
        st.text(max_size=20),
        st.sampled_from(
            [
                "nan",
                ".nan",
                ".inf",
                "-1",
                "0",
                "1e400",
                "[1,2]",
                "{a: 1}",
                "[",
                "3",
                "cardboard",
                "2.5e-3",
            ]
        ),
    ),
)
def test_set_overrides(key, raw):
    try:
        doc = cfg.apply_overrides(BASE["simulate"], [f"{key}={raw}"], EXPERIMENTS)
    except ConfigError as exc:
        assert "--set" in str(exc)
        return
    obj = _check(cfg.Experiment, doc)
    if obj is not None:
        _assert_bounded(obj)


@FUZZ
@example(start=1.0, stop=50.0, step=1e-320)  # count() raised OverflowError
@example(start=1.0, stop=1000.0, step=999.0000005)  # values() passed stop: 1000.0000005
@example(start=0.02265179219836082, stop=1.0, step=1.0)  # values() fell below start (make fuzz)
@given(start=st.floats(), stop=st.floats(), step=st.floats())
def test_omega_grids(start, stop, step):
    doc = {"start_rad_s": start, "stop_rad_s": stop, "step_rad_s": step}
    grid = _check(cfg.OmegaGrid, doc)
    if grid is not None:
        values = grid.values()
        assert 1 <= len(values) == grid.count() <= 10_000
        assert all(start <= v <= stop for v in values)
        for v in values:
            cfg.Actuation(amplitude_rad=0.5, omega_rad_s=v)


@FUZZ
@example(key="materials", first=[1], second=[1, 5])  # the last value won silently
@given(
    # keys that YAML reads as strings ('on', 'no', 'null' are not)
    key=st.from_regex(r"[a-z_]{1,12}", fullmatch=True).filter(lambda k: cfg.parse_yaml(k) == k),
    first=json_values,
    second=json_values,
)
def test_duplicate_keys_are_refused(tmp_path_factory, key, first, second):
    import json

    path = tmp_path_factory.mktemp("dup") / "doc.yaml"
    path.write_text(f"{key}: {json.dumps(first)}\n{key}: {json.dumps(second)}\n")
    with pytest.raises(ConfigError, match=f"duplicate key '{key}' at lines 1 and 2"):
        cfg.read_yaml(path)


@FUZZ
@given(
    text=st.one_of(
        st.text(max_size=200),
        st.binary(max_size=200).map(lambda b: b.decode("latin-1")),
        st.sampled_from(
            [
                "joints: [3, 5",
                "substrate: : :",
                "- a\n- b",
                "{",
                "x: !!python/object:os.system ls",
                "\t:",
                "a: &x [*x]",
                "joints: [3,5,4]\nbody: {n_links: 2.5}",
            ]
        ),
    )
)
@example(text="x: \udcff\n")  # written as byte 0xff: UnicodeDecodeError
@example(text="x: " + "[" * 500 + "]" * 500)  # RecursionError
def test_arbitrary_yaml_text(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("yaml") / "doc.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    try:
        cfg.load_config(cfg.Experiment, path)
    except ConfigError as exc:
        assert str(exc)


@pytest.mark.parametrize(
    "doc",
    [
        {"n_links": 2, "total_length_m": 0.3, "total_mass_kg": 0.1},
        {"n_links": 5, "total_length_m": 0.0, "total_mass_kg": 0.1},
        {"n_links": 5, "total_length_m": 0.3, "total_mass_kg": -0.1},
        {"n_links": 5, "total_length_m": 0.3, "link_masses_kg": [0.1, 0.1]},
        {"n_links": 5, "total_length_m": float("nan"), "total_mass_kg": 0.1},
        {"n_links": 5, "total_length_m": 1e300, "total_mass_kg": 0.1},
    ],
)
def test_named_body_errors(doc):
    with pytest.raises(ConfigError) as info:
        cfg.validate(cfg.Body, doc)
    assert "n_links" in str(info.value) or "total_" in str(info.value) or "link_" in str(info.value)


@settings(
    max_examples=25,
    deadline=10_000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    text=st.one_of(
        st.text(max_size=80),
        st.sampled_from(["joints: [3, 5", "substrate: 7\njoints: x", "body: [1]"]),
    )
)
def test_cli_rejects_broken_config_files_with_exit_2(tmp_path, text):
    from typer.testing import CliRunner

    from undulate.cli import app

    path = tmp_path / "broken.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    result = CliRunner().invoke(
        app, ["simulate", "--config", str(path), "--out", str(tmp_path / "run")]
    )
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: ") and "Traceback" not in result.output
