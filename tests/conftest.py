"""Shared fixtures: configs, the reference model built from a config, floating-point traps, and
the hypothesis profiles.

Hypothesis profiles (``UNDULATE_HYPOTHESIS_PROFILE``, default ``ci``):

- ``ci`` (``make test``, CI): derandomized, no example database, so every run of the suite draws
  exactly the same examples (a test's examples depend only on its source) and a red run is a
  reproducible failure, never bad luck.
- ``fuzz`` (``make fuzz``): random examples, ``FUZZ_FACTOR`` times as many for every property
  test, including those with an explicit ``max_examples``; a failure prints the
  ``@reproduce_failure`` blob and ``make fuzz`` prints the seed of the whole run.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from undulate import config as cfg

FUZZ_FACTOR = 20
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
# the example counts are scaled per test in pytest_collection_modifyitems, not here: a profile's
# max_examples would not reach the tests that name their own
settings.register_profile("fuzz", derandomize=False, database=None, print_blob=True)
HYPOTHESIS_PROFILE = os.environ.get("UNDULATE_HYPOTHESIS_PROFILE", "ci")
# loaded here, before the test modules are imported, so that their settings(...) objects inherit it
settings.load_profile(HYPOTHESIS_PROFILE)

ROOT = Path(__file__).resolve().parent.parent
SIMULATE_YAML = ROOT / "configs" / "experiments" / "simulate.yaml"


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under the fuzz profile, multiply every property test's example count by FUZZ_FACTOR."""
    if HYPOTHESIS_PROFILE != "fuzz":
        return
    for item in items:
        test = getattr(item, "obj", None)
        if not getattr(test, "is_hypothesis_test", False):
            continue
        if getattr(test, "_undulate_fuzz_scaled", False):
            continue  # a parametrized test: one function object, several items
        # hypothesis reads this attribute when the test runs (no public API scales a test that
        # names its own max_examples); a missing attribute stops the run instead of under-fuzzing
        own = getattr(test, "_hypothesis_internal_use_settings", None)
        if own is None:
            raise pytest.UsageError(
                f"make fuzz: cannot read the hypothesis settings of {item.nodeid}"
            )
        test._hypothesis_internal_use_settings = settings(
            own, max_examples=FUZZ_FACTOR * own.max_examples
        )
        test._undulate_fuzz_scaled = True


@pytest.fixture(autouse=True)
def _raise_on_float_errors():
    old = np.seterr(all="raise", under="ignore")  # underflow is benign (scipy nextafter at t = 0)
    yield
    np.seterr(**old)


def load_experiment(*overrides: str) -> cfg.Experiment:
    return cfg.load_config(cfg.Experiment, SIMULATE_YAML, list(overrides))


def reference_model(exp: cfg.Experiment):
    """The reference implementation's model, built straight from the config objects."""
    from tests.reference_rhs import model_from_experiment

    return model_from_experiment(exp)


def packed(exp: cfg.Experiment) -> np.ndarray:
    from undulate.assemble import pack_parameters

    return pack_parameters(
        body=exp.body,
        joints=exp.joints,
        actuation=exp.actuation,
        substrate=exp.substrate,
        gravity_m_s2=exp.gravity_m_s2,
    )


def build_fingerprint() -> dict[str, str]:
    """What decides the last bit of a compiled run: the machine, numba, numpy and Python (numba
    compiles for the host and calls its libm). Stored baselines record it."""
    import numba  # lazy: only the baseline tests need it

    return {
        "machine": platform.machine(),
        "numba": numba.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
