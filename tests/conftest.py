"""Shared fixtures: configs, the reference model built from a config, floating-point traps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undulate import config as cfg

ROOT = Path(__file__).resolve().parent.parent
SIMULATE_YAML = ROOT / "configs" / "experiments" / "simulate.yaml"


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
