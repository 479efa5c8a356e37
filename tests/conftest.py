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
    from tests.reference_rhs import Law, Model

    def law(spec):
        if spec.law == "constant":
            return Law("constant", (spec.mu0,))
        if spec.law == "linear":
            return Law("linear", (spec.mu0, spec.slope_s_per_m))
        if spec.law == "exp_plateau":
            return Law("exp_plateau", (spec.mu0, spec.mu_inf, spec.v_c_m_s))
        return Law("table", (np.array(spec.speed_m_s), np.array(spec.mu)))

    wave = exp.actuation.waveform
    return Model(
        lengths=np.array(exp.body.lengths_m()),
        masses=np.array(exp.body.masses_kg()),
        inertias=np.array(exp.body.inertias_kg_m2()),
        stiffness=np.array([m.stiffness_N_m_per_rad for m in exp.joints]),
        damping=np.array([m.damping_N_m_s_per_rad for m in exp.joints]),
        amplitude=exp.actuation.amplitude_rad,
        omega=exp.actuation.omega_rad_s,
        wave=wave.shape,
        beta=getattr(wave, "beta", 0.0),
        relative=exp.actuation.mode == "relative",
        normal=law(exp.substrate.normal),
        tangential=law(exp.substrate.tangential),
        eps=exp.substrate.eps_m2_s2,
        g=exp.gravity_m_s2,
        wave_table=(np.array(wave.phase_rad), np.array(wave.angle_rad)) if wave.shape == "table" else None,
    )


def packed(exp: cfg.Experiment) -> np.ndarray:
    from undulate.assemble import pack_parameters

    return pack_parameters(
        body=exp.body, joints=exp.joints, actuation=exp.actuation, substrate=exp.substrate,
        gravity_m_s2=exp.gravity_m_s2,
    )
