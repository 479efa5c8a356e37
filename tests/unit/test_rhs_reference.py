"""The jitted kernel matches the independent Newton-Euler reference on random states."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import load_experiment, packed, reference_model
from tests.reference_rhs import newton_euler
from undulate.physics.rhs import dynamics

TABLE_FRICTION = (
    "substrate.tangential={law: table, speed_m_s: [0.0, 0.01, 0.03, 0.08, 0.2], "
    "mu: [0.03, 0.04, 0.055, 0.06, 0.065]}"
)
LINEAR_FRICTION = "substrate.normal={law: linear, mu0: 0.5, slope_s_per_m: 2.0}"
# a lopsided measured-looking waveform: mean offset, phase lag, harmonics
_phase = np.linspace(0, 2 * np.pi, 48, endpoint=False)
_angle = 0.1 + 0.3 * np.sin(_phase - 0.7) + 0.05 * np.sin(3 * _phase)
TABLE_WAVE = (
    "actuation.waveform={shape: table, phase_rad: ["
    + ",".join(f"{v:.17g}" for v in _phase)
    + "], angle_rad: ["
    + ",".join(f"{v:.17g}" for v in _angle)
    + "]}"
)

# a different layout on every link: off-axis, unequal shares, one to three contacts
LOPSIDED = (
    "body.link_contacts=["
    "[{along_m: 0.01, across_m: 0.02, share: 0.6},"
    " {along_m: -0.015, across_m: -0.005, share: 0.4}],"
    "[{along_m: 0.0, across_m: 0.012, share: 1.0}],"
    "[{along_m: 0.02, across_m: -0.01, share: 0.3}, {along_m: -0.01, share: 0.3},"
    " {across_m: 0.025, share: 0.4}],"
    "[{along_m: -0.02, across_m: 0.018, share: 0.5}, {along_m: 0.02, across_m: 0.018, share: 0.5}],"
    "[{along_m: 0.005, across_m: -0.02, share: 1.0}]]"
)

CASES = {
    "absolute-default": (),
    "relative": ("actuation=relative",),
    "absolute-sine-table-friction": ("actuation.waveform={shape: sine}", TABLE_FRICTION),
    "relative-linear-friction": ("actuation=relative", LINEAR_FRICTION),
    "absolute-table-wave": (TABLE_WAVE,),
    "relative-table-wave-7-links": (
        "actuation=relative",
        TABLE_WAVE,
        "body.n_links=7",
        "joints=[1, 2, 3, 4, 5]",
    ),
    # contact points on every link (docs/model.md §5.1)
    "absolute-wheels": ("body=wheels",),
    "relative-wheels-table-friction": ("actuation=relative", "body=wheels", TABLE_FRICTION),
    "absolute-lopsided-contacts-per-link-linear-friction": (LOPSIDED, LINEAR_FRICTION),
    "relative-axial-contacts-7-links": (
        "actuation=relative",
        "body.n_links=7",
        "joints=[1, 2, 3, 4, 5]",
        "body.contacts=[{along_m: 0.02, share: 0.5}, {along_m: -0.02, share: 0.5}]",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_kernel_matches_newton_euler(case):
    exp = load_experiment(*CASES[case])
    p = packed(exp)
    model = reference_model(exp)
    rng = np.random.default_rng(1234)
    nf = exp.body.n_links + 1
    for _ in range(20):
        y = np.concatenate(
            [
                rng.normal(0, 0.05, 2),
                rng.normal(0, 0.6, nf - 2),  # positions [m], angles [rad]
                rng.normal(0, 0.05, 2),
                rng.normal(0, 3.0, nf - 2),  # rates [m/s], [rad/s]
            ]
        )
        t = rng.uniform(0, 2.0)
        ddq_fast, tau_fast = dynamics(t, y, p)
        ddq_ref, tau_ref = newton_euler(model, t, y)
        scale = max(1.0, np.max(np.abs(ddq_ref)))
        np.testing.assert_allclose(ddq_fast, ddq_ref, rtol=0, atol=1e-9 * scale)
        assert abs(tau_fast - tau_ref) <= 1e-9 * max(1.0, abs(tau_ref))


def test_damping_and_friction_are_on_in_the_comparison():
    """Guard: the cases above exercise nonzero damping and friction, and contact layouts."""
    exp = load_experiment()
    assert all(m.damping_N_m_s_per_rad > 0 for m in exp.joints)
    assert exp.substrate.normal.mu0 > 0 and exp.substrate.tangential.mu0 > 0
    for case in [c for c in CASES if "contacts" in c or "wheels" in c]:
        layouts = load_experiment(*CASES[case]).body.contact_layouts()
        assert layouts and all(any(c.along_m or c.across_m for c in lay) for lay in layouts)
