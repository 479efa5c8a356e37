"""The run cache's pieces: the key leaves out exactly the descriptive fields, raw arrays round-trip
bit for bit (and pack smaller than shuffled bytes) and a forged array is refused before it is
decompressed, metrics from a stored raw window equal those of the trajectory."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from undulate import config as cfg
from undulate.config.hashing import physics_content
from undulate.sweeps import cache


def _experiment(*overrides: str) -> cfg.Experiment:
    return cfg.load_config(
        cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml", list(overrides)
    )


def test_the_key_ignores_names_labels_and_tags_but_no_value():
    base = _experiment()
    renamed = _experiment(
        "joints.0.name=another_name",
        "joints.0.label=1",
        "substrate.name=renamed",
        "substrate.description=another text",
        "joints.0.stiffness_source=measured",
        "provenance.source=measured",
    )
    assert cfg.config_hash(renamed) != cfg.config_hash(base)
    assert cache.run_key(renamed) == cache.run_key(base)
    for change in (
        "joints.0.damping_N_m_s_per_rad=1e-4",
        "substrate.eps_m2_s2=0.002",
        "solver.rtol=1e-7",
        "protocol.n_avg=4",
        "actuation.omega_rad_s=10",
    ):
        assert cache.run_key(_experiment(change)) != cache.run_key(base), change


def test_physics_content_drops_descriptive_fields_at_any_depth():
    doc = {"name": "x", "a": [{"label": 3, "k": 1.0, "k_source": "measured"}], "provenance": {}}
    assert physics_content(doc) == {"a": [{"k": 1.0}]}


@pytest.mark.parametrize(
    "array",
    [
        np.linspace(0.0, 1.0, 101),
        np.random.default_rng(0).normal(size=(81, 7)),
        np.array([True, False, True]),
        np.array([np.nan, np.inf, -0.0, 5e-324]),
    ],
)
def test_arrays_round_trip_bit_for_bit(array):
    layout, payload = cache.encode_arrays({"a": array, "b": array[::-1]})
    back = cache.decode_arrays(layout, payload)
    for name, want in (("a", array), ("b", array[::-1])):
        assert back[name].dtype == want.dtype and back[name].shape == want.shape
        assert back[name].flags.c_contiguous  # as made: metric sums depend on the layout
        assert back[name].tobytes() == np.ascontiguousarray(want).tobytes()


def test_the_bit_differences_pack_a_smooth_window_smaller_than_shuffled_bytes():
    t = np.linspace(0.0, 1.0, 501)
    q = np.column_stack([np.sin(7 * t + k) * (1 + 0.1 * k) for k in range(7)])
    _, payload = cache.encode_arrays({"q": q})
    shuffled = zlib.compress(q.view(np.uint8).reshape(-1, 8).T.tobytes(), cache.ZLIB_LEVEL)
    assert len(payload) < 0.9 * len(shuffled)


def test_a_forged_array_is_refused():
    layout, payload = cache.encode_arrays({"a": np.zeros(10)})
    with pytest.raises(ValueError, match="other than the 80 bytes"):
        cache.decode_arrays(layout, zlib.compress(bytes(10**6)))  # a bomb: never inflated
    with pytest.raises(ValueError, match="other than the 80 bytes"):
        cache.decode_arrays(layout, payload + zlib.compress(b"more"))
    with pytest.raises(ValueError, match="exceed"):
        cache.decode_arrays([["a", "<f8", [1 << 40]]], payload)
    with pytest.raises(ValueError, match="dtype"):
        cache.decode_arrays([["a", "|O", [10]]], payload)
    with pytest.raises(ValueError, match="shape"):
        cache.decode_arrays([["a", "<f8", [True]]], payload)
    with pytest.raises(ValueError, match="repeated"):
        cache.decode_arrays([*layout, *layout], payload)
    with pytest.raises(ValueError, match="cannot be decoded"):
        cache.decode_arrays(layout, b"not zlib!")
    with pytest.raises(ValueError, match="not one of"):
        cache.encode_arrays({"a": np.zeros(3, dtype=object)})


def test_metrics_of_a_stored_window_equal_those_of_the_trajectory():
    from undulate import metrics
    from undulate.simulation import simulate

    exp = _experiment(
        "protocol.stop=fixed",
        "protocol.n_periods=4",
        "protocol.n_avg=2",
        "protocol.samples_per_period=25",
    )
    traj = simulate(exp)
    raw = metrics.window_of(traj, exp)
    stored = cache.check_raw(cache.decode_arrays(*cache.encode_arrays(raw.arrays())), 5)
    direct = metrics.compute_metrics(traj, exp).flat()
    again = metrics.metrics_of(stored, exp).flat()
    assert list(direct) == list(again)
    for k, v in direct.items():
        assert v == again[k] or (v != v and again[k] != again[k]), k  # NaN where NaN
    assert raw.q.shape == (2 * 25 + 1, 7)  # the window only, not the whole run
