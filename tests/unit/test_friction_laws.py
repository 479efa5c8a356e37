"""Every friction law is one definition (undulate.friction_laws): its numpy mu(v), the
compiled kernel's branch, its maximum and its fit bounds must agree for each law of the
registry. A law added to the registry without an example here, or without a kernel branch,
fails these tests."""

from __future__ import annotations

import numpy as np
import pytest

from undulate import assemble
from undulate import characterize as ch
from undulate import config as cfg
from undulate import friction_laws as FL
from undulate.physics import layout as L
from undulate.physics.friction import friction_coefficient

EXAMPLES = {
    "constant": [{"law": "constant", "mu0": 0.31}],
    "linear": [
        {"law": "linear", "mu0": 0.2, "slope_s_per_m": 1.5},
        {"law": "linear", "mu0": 0.2, "slope_s_per_m": -3.0},  # clipped at zero above 0.067 m/s
    ],
    "exp_plateau": [
        {"law": "exp_plateau", "mu0": 0.1, "mu_inf": 0.45, "v_c_m_s": 0.02},
        {"law": "exp_plateau", "mu0": 0.5, "mu_inf": 0.2, "v_c_m_s": 0.3},  # decreasing
    ],
    "table": [
        {
            "law": "table",
            "speed_m_s": [0.0, 0.01, 0.05, 0.1, 0.3],
            "mu": [0.1, 0.3, 0.35, 0.3, 0.4],
        },
        {"law": "table", "speed_m_s": [0.02, 0.2], "mu": [0.25, 0.15]},
    ],
}
SPEEDS = np.concatenate([[0.0], np.geomspace(1e-6, 2.0, 400)])


def _law(doc):
    return cfg.Substrate.model_validate({"name": "s", "normal": doc, "tangential": doc}).normal


def test_every_law_has_examples_and_a_kernel_code():
    assert set(EXAMPLES) == set(FL.FRICTION_LAWS)
    assert set(L.LAW_CODES) == set(FL.FRICTION_LAWS)
    assert len(set(L.LAW_CODES.values())) == len(L.LAW_CODES)
    union = {m.model_fields["law"].annotation.__args__[0] for m in cfg.LAW_MODELS}
    assert union == set(FL.FRICTION_LAWS)
    for name, d in FL.FRICTION_LAWS.items():
        assert d.law == name and d.model.model_fields["law"].annotation.__args__[0] == name


@pytest.mark.parametrize("doc", [d for docs in EXAMPLES.values() for d in docs], ids=str)
def test_compiled_and_numpy_mu_agree(doc):
    law = _law(doc)
    p = assemble.friction_block(law)
    compiled = np.array([friction_coefficient(v, p, 0) for v in SPEEDS])
    numpy = FL.mu(law, SPEEDS)
    assert np.all(np.isfinite(compiled))
    np.testing.assert_allclose(compiled, numpy, rtol=1e-12, atol=1e-14)
    assert L.unpack_block(L.FRICTION, p, 0)["code"] == L.LAW_CODES[doc["law"]]


@pytest.mark.parametrize("doc", [d for docs in EXAMPLES.values() for d in docs], ids=str)
def test_maximum_bounds_mu_and_is_reached(doc):
    law = _law(doc)
    v_max = 0.5
    v = np.linspace(0.0, v_max, 2001)
    mu = FL.mu(law, v)
    top = FL.mu_max(law, v_max)
    assert np.all(mu <= top * (1 + 1e-12))
    if doc["law"] != "exp_plateau":  # the plateau is approached, never reached
        assert mu.max() == pytest.approx(top, rel=1e-9)


def test_an_unknown_code_is_nan_in_the_kernel():
    p = L.pack_block(L.FRICTION, {"code": 99.0, "a": 0.3})
    assert np.isnan(friction_coefficient(0.1, p, 0))


@pytest.mark.parametrize("name", FL.FITTED_LAWS)
def test_fit_bounds_lie_inside_the_config_bounds(name):
    """A fitted law always validates as a config: every start and bound is a legal value."""
    d = FL.FRICTION_LAWS[name]
    assert ch.PARAMETERS[name] == d.fitted_parameters
    v = np.array([0.005, 0.01, 0.02, 0.05, 0.1])
    mu = np.array([0.2, 0.25, 0.3, 0.32, 0.33])
    lower, upper, starts = d.fit_starts(v, mu)
    for corner in (lower, upper, *starts):
        doc = {"law": name, **dict(zip(d.fitted_parameters, corner))}
        _law(doc)  # raises if a value is outside the config's bounds
        assert all(lo <= x <= hi for x, lo, hi in zip(corner, lower, upper))


def test_characterize_fits_every_fitted_law():
    assert ch.LAWS == FL.FITTED_LAWS
    assert "table" in FL.FRICTION_LAWS and "table" not in FL.FITTED_LAWS
