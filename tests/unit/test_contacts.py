"""Contact points per link (docs/model.md §5.1).

- The default (one contact at each link's centre, share 1) is the physics of main to the last
  bit, checked two ways: (1) in this process, the default's centre path against the same layout
  given explicitly, which goes through the contact path of the kernel; (2) against numbers
  recorded from main's code (commit 306d239) before contact points existed, in
  ``data/contacts_main_baseline.json``: config hashes of the shipped configs, ``dynamics`` at
  seeded random states and two short default runs, made by the functions ``_config_hashes``,
  ``_dynamics_rows`` and ``_short_run`` below (``python -m tests.unit.test_contacts`` prints
  them again).
- A link spinning on two axial contacts (``+-d``) or two lateral ones (``+-w/2``) decelerates at
  ``m g mu_n d / I`` or ``m g mu_t (w/2) / I``.
- Mirror symmetry: the mirrored layout under the mirrored drive gives the mirrored motion.
- The schema's errors are one line each, naming the field, the value and what is allowed.

The work-energy balance with contacts is in test_servo.py (POWER_CASES), the comparison with the
reference rhs in test_rhs_reference.py.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import build_fingerprint, load_experiment, packed
from undulate import config as cfg
from undulate.errors import ConfigError
from undulate.physics import layout as L
from undulate.physics.rhs import dynamics

BASELINE = json.loads((Path(__file__).parent / "data" / "contacts_main_baseline.json").read_text())
SHORT = ("protocol.stop=fixed", "protocol.n_periods=4", "protocol.n_avg=2")
DYNAMICS_CASES = {
    "absolute": (),
    "relative": ("actuation=relative",),
    "relative-7": ("actuation=relative", "body.n_links=7", "joints=[1, 2, 3, 4, 5]"),
}
RUN_CASES = {"absolute": (), "relative": ("actuation=relative",)}
CENTRE = "body.contacts=[{share: 1.0}]"
# the shipped experiments stop when converged; main integrated 20 periods (stop: fixed)
FIXED = ["protocol.stop=fixed"]  # the default layout, given explicitly


def _same_build() -> bool:
    """Whether this is the build the stored numbers were recorded on. numba compiles for the
    host and calls its libm, so another machine or library version may differ in the last bit;
    there the stored numbers are compared to 1e-12 instead (the in-process comparisons of
    this file stay exact everywhere)."""
    return build_fingerprint() == BASELINE["fingerprint"]


def _assert_stored(values: list[float], stored_hex: list[str]) -> None:
    stored = [float.fromhex(h) for h in stored_hex]
    if _same_build():
        assert [v.hex() for v in values] == stored_hex
    else:
        np.testing.assert_allclose(values, stored, rtol=1e-12, atol=1e-300)


# ---------------------------------------------------------------- what was recorded from main
def _config_hashes() -> dict[str, str]:
    from undulate.sweeps.grid import frequency_points, stiffness_points

    sim = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
    out = {}
    for sub in ("cardboard", "cloth", "panel", "pomc"):
        exp = cfg.load_config(cfg.Experiment, sim, [f"substrate={sub}", *FIXED])
        out[f"simulate/{sub}"] = cfg.config_hash(exp)
    calibrated = cfg.load_config(cfg.Experiment, sim, ["parameter_set=paper-calibrated", *FIXED])
    out["simulate/paper-calibrated"] = cfg.config_hash(calibrated)
    relative = cfg.load_config(cfg.Experiment, sim, ["actuation=relative", *FIXED])
    out["simulate/relative"] = cfg.config_hash(relative)
    sweep = cfg.load_config(cfg.StiffnessSweep, sim.parent / "sweep_stiffness.yaml", FIXED)
    out["sweep_stiffness"] = cfg.config_hash(sweep)
    first = cfg.Experiment.model_validate(stiffness_points(sweep)[0].experiment)
    out["sweep_stiffness/point0"] = cfg.config_hash(first)
    for name in ("sweep_frequency", "sweep_frequency_fig13"):
        sweep = cfg.load_config(cfg.FrequencySweep, sim.parent / f"{name}.yaml", FIXED)
        out[name] = cfg.config_hash(sweep)
        first = cfg.Experiment.model_validate(frequency_points(sweep)[0].experiment)
        out[f"{name}/point0"] = cfg.config_hash(first)
    body = cfg.load_config(cfg.Body, cfg.CONFIG_ROOT / "body" / "default.yaml")
    out["body/default"] = cfg.config_hash(body)
    return out


def _dynamics_rows(*overrides: str) -> list[list[float]]:
    """``(ddq, tau)`` at five seeded random states."""
    exp = load_experiment(*overrides)
    p = packed(exp)
    rng = np.random.default_rng(1234)
    nf = exp.body.n_links + 1
    rows = []
    for _ in range(5):
        y = np.concatenate(
            [
                rng.normal(0, 0.05, 2),
                rng.normal(0, 0.6, nf - 2),
                rng.normal(0, 0.05, 2),
                rng.normal(0, 3.0, nf - 2),
            ]
        )
        t = rng.uniform(0, 2.0)
        ddq, tau = dynamics(t, y, p)
        rows.append([float(v) for v in [*ddq, tau]])
    return rows


def _short_run(*overrides: str) -> dict:
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    exp = load_experiment(*SHORT, *overrides)
    traj = simulate(exp)
    return {
        "final_q": [float(v) for v in traj.q[-1]],
        "q_sha256": hashlib.sha256(np.ascontiguousarray(traj.q).tobytes()).hexdigest(),
        "tau_sha256": hashlib.sha256(np.ascontiguousarray(traj.tau_N_m).tobytes()).hexdigest(),
        "speed_mm_s": float(compute_metrics(traj, exp).speed_mm_s),
        "traj": traj,
    }


# ---------------------------------------------------------------- the default is main's physics
def test_shipped_config_hashes_are_mains():
    assert _config_hashes() == BASELINE["config_hashes"]


def test_the_default_contacts_are_not_dumped():
    body = load_experiment().body
    assert body.contact_layouts() is None
    dump = body.model_dump(mode="json")
    assert "contacts" not in dump and "link_contacts" not in dump
    wheels = load_experiment("body=wheels").body.model_dump(mode="json")
    assert len(wheels["contacts"]) == 2  # a layout that is given is written


@pytest.mark.parametrize("case", list(DYNAMICS_CASES))
def test_default_dynamics_equal_mains(case):
    rows = _dynamics_rows(*DYNAMICS_CASES[case])
    for row, stored in zip(rows, BASELINE["dynamics"][case], strict=True):
        _assert_stored(row, stored)


@pytest.mark.parametrize("case", list(DYNAMICS_CASES))
def test_explicit_centre_contact_dynamics_are_the_defaults_bit_for_bit(case):
    explicit = packed(load_experiment(*DYNAMICS_CASES[case], CENTRE))
    o = int(explicit[L.I_CONTACTS])
    assert explicit[o + L.CON_N_LAYOUT] > 0  # the contact path of the kernel is taken
    default = _dynamics_rows(*DYNAMICS_CASES[case])
    given = _dynamics_rows(*DYNAMICS_CASES[case], CENTRE)
    assert [[v.hex() for v in r] for r in given] == [[v.hex() for v in r] for r in default]


@pytest.mark.parametrize("case", list(RUN_CASES))
def test_default_run_equals_mains_and_the_explicit_centre_contacts(case):
    default = _short_run(*RUN_CASES[case])
    stored = BASELINE["runs"][case]
    _assert_stored(default["final_q"], stored["final_q"])
    _assert_stored([default["speed_mm_s"]], [stored["speed_mm_s"]])
    if _same_build():
        assert default["q_sha256"] == stored["q_sha256"]
        assert default["tau_sha256"] == stored["tau_sha256"]
    per_link = "body.link_contacts=[" + ",".join(["[{share: 1.0}]"] * 5) + "]"
    for layout in (CENTRE, per_link):
        given = _short_run(*RUN_CASES[case], layout)
        assert given["traj"].q.tobytes() == default["traj"].q.tobytes()
        assert given["traj"].dq.tobytes() == default["traj"].dq.tobytes()
        assert given["traj"].tau_N_m.tobytes() == default["traj"].tau_N_m.tobytes()
        assert given["speed_mm_s"] == default["speed_mm_s"]


def test_wheels_change_the_motion():
    """Guard: the contact path is not the centre path in disguise."""
    a = _dynamics_rows()
    b = _dynamics_rows("body=wheels")
    assert np.max(np.abs(np.subtract(a, b))) > 1e-3 * np.max(np.abs(a))


# ---------------------------------------------------------------- a spinning link
def _spinning_link(layout: str, mu_n: float, mu_t: float, omega0: float):
    """A 3-link chain whose tail link (26.4 g, 57.4 mm) spins about its centre; the other two
    links weigh 1 mg each, joined by a free joint (the lightest spring, no damper) to a locked
    head: they follow without loading it (their forces are 4e-5 of its own). Constant friction,
    eps = 1e-12 (m/s)^2, so the sign is sharp at the contacts' speeds (cm/s)."""
    m, length = 0.0264, 0.0574
    exp = load_experiment(
        f"body={{n_links: 3, link_lengths_m: [{length}, {length}, {length}], "
        f"link_masses_kg: [{m}, 1.0e-6, 1.0e-6]{layout}}}",
        "joints=[{name: free, stiffness_N_m_per_rad: 1.0e-9, damping_N_m_s_per_rad: 0.0}]",
        f"substrate.normal={{law: constant, mu0: {mu_n}}}",
        f"substrate.tangential={{law: constant, mu0: {mu_t}}}",
        "substrate.eps_m2_s2=1.0e-12",
        "actuation.amplitude_rad=0.0",
    )
    nf = 4
    y0 = np.zeros(2 * nf)
    y0[nf + 1] = -0.5 * length * omega0  # tail tip: the centre is at rest, the link spins
    y0[nf + 2] = omega0
    return exp, y0, m * length**2 / 12.0


def _spin_rates(exp, y0, t_end):
    """Times, the tail link's angular rate and its centre's velocity (2 x samples), from the
    compiled integrator at tight tolerances."""
    from undulate.simulation import integrate

    t = np.linspace(0.0, t_end, 40)
    solver = exp.solver.model_copy(update={"rtol": 1e-10, "atol": 1e-12})
    ys, _, _ = integrate(packed(exp), y0, t, solver)
    nf = len(y0) // 2
    theta, omega = ys[:, 2], ys[:, nf + 2]
    half = 0.5 * exp.body.lengths_m()[0]
    centre = ys[:, nf : nf + 2].T + half * omega * np.array([-np.sin(theta), np.cos(theta)])
    return t, omega, centre


@pytest.mark.parametrize("kind", ["axial", "lateral"])
def test_a_spinning_link_decelerates_at_the_analytic_rate(kind):
    mu_n, mu_t, omega0, d, w = 0.6, 0.07, 8.0, 0.02, 0.03
    if kind == "axial":  # two contacts on the axis at +-d: normal friction, arm d
        points = [f"{{along_m: {d}, share: 0.5}}", f"{{along_m: {-d}, share: 0.5}}"]
    else:  # two wheels across the axis at +-w/2: tangential friction, arm w/2
        points = [f"{{across_m: {w / 2}, share: 0.5}}", f"{{across_m: {-w / 2}, share: 0.5}}"]
    layout = ", contacts: [" + ", ".join(points) + "]"
    exp, y0, inertia = _spinning_link(layout, mu_n, mu_t, omega0)
    m, g, half = 0.0264, exp.gravity_m_s2, 0.5 * 0.0574
    couple = m * g * (mu_n * d if kind == "axial" else mu_t * w / 2)  # [N m]
    rate = couple / inertia  # [rad/s^2]
    t_end = 0.8 * omega0 / rate
    t, omega, centre = _spin_rates(exp, y0, t_end)
    assert omega[-1] < 0.25 * omega0  # most of the spin is braked away
    # what the light links can do: their friction (and, ten times smaller, their inertia)
    # pulls on the spinning link's end, half a length from its centre; twice that bounds the
    # error of the deceleration
    light = 2 * 1.0e-6 * g * max(mu_n, mu_t) * half  # [N m]
    tol = 2 * light / couple  # relative; 2.2e-4 (axial) and 2.5e-3 (lateral)
    slope = np.polyfit(t, omega, 1)[0]
    assert abs(-slope / rate - 1.0) < tol, (-slope, rate)
    np.testing.assert_allclose(omega, omega0 - rate * t, rtol=0, atol=tol * rate * t_end)
    # the two contacts' forces cancel: the centre stays (almost) at rest
    assert np.max(np.abs(centre)) < 1e-4 * half * omega0


def test_a_link_spinning_on_its_centre_feels_no_couple():
    """The contrast: with the default contact the spin is not braked (only the light links'
    drag acts on it)."""
    exp, y0, _ = _spinning_link("", 0.6, 0.07, 8.0)
    _, omega, _ = _spin_rates(exp, y0, 0.05)
    assert np.max(np.abs(omega - 8.0)) < 1e-3 * 8.0


# ---------------------------------------------------------------- mirror symmetry
LOPSIDED = [
    "[{along_m: 0.01, across_m: 0.02, share: 0.6}, {along_m: -0.015, across_m: -0.005,"
    " share: 0.4}]",
    "[{along_m: 0.0, across_m: 0.012, share: 1.0}]",
    "[{along_m: 0.02, across_m: -0.01, share: 0.3}, {along_m: -0.01, across_m: 0.0, share: 0.3},"
    " {along_m: 0.0, across_m: 0.025, share: 0.4}]",
    "[{along_m: -0.02, across_m: 0.018, share: 0.5}, {along_m: 0.02, across_m: 0.018, share: 0.5}]",
    "[{along_m: 0.005, across_m: -0.02, share: 1.0}]",
]


def _mirrored(layout: str) -> str:
    """The layout reflected in the link axis: every ``across_m`` changes sign."""
    import re

    return re.sub(
        r"across_m: (-?)([0-9.]+)", lambda m: f"across_m: {'' if m[1] else '-'}{m[2]}", layout
    )


@pytest.mark.parametrize("mode", ["absolute", "relative"])
def test_the_mirrored_layout_under_the_mirrored_drive_gives_the_mirrored_motion(mode):
    from undulate.simulation import simulate

    base = ("protocol.stop=fixed", "protocol.n_periods=4", "protocol.n_avg=2") + (
        ("actuation=relative",) if mode == "relative" else ()
    )
    layout = "body.link_contacts=[" + ",".join(LOPSIDED) + "]"
    mirror = "body.link_contacts=[" + ",".join(_mirrored(x) for x in LOPSIDED) + "]"
    a = simulate(load_experiment(*base, layout))
    amplitude = load_experiment().actuation.amplitude_rad
    b = simulate(load_experiment(*base, mirror, f"actuation.amplitude_rad={-amplitude!r}"))
    sign = np.ones(a.q.shape[1])
    sign[1:] = -1.0  # u2 and every angle change sign, u1 does not
    np.testing.assert_allclose(b.q, a.q * sign, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.tau_N_m, -a.tau_N_m, rtol=0, atol=1e-9)
    # not vacuous: the lopsided layout steers, so the same drive on its mirror differs
    c = simulate(load_experiment(*base, mirror))
    assert np.max(np.abs(c.q - a.q)) > 1e-4


# ---------------------------------------------------------------- the kernel block
def test_the_contact_block_round_trips_and_holds_the_layout():
    exp = load_experiment("body=wheels")
    p = packed(exp)
    assert L.pack(**L.unpack(p)).tobytes() == p.tobytes()
    block = L.unpack(p)["contacts"]
    assert block["n_layout"] == 5 and block["n_points"] == 10
    assert block["count"].tolist() == [2.0] * 5
    assert block["across"].tolist() == [0.02, -0.02] * 5
    assert block["share"].tolist() == [0.5] * 10
    default = L.unpack(packed(load_experiment()))["contacts"]
    assert default["n_layout"] == 0 and default["share"].size == 0


def test_pack_refuses_counts_that_do_not_add_up():
    fields = L.unpack(packed(load_experiment("body=wheels")))
    fields["contacts"]["count"] = np.array([2.0, 2.0, 2.0, 2.0, 1.0])
    with pytest.raises(ValueError, match="add up to 9, not 10"):
        L.pack(**fields)


def test_wheels_are_tagged_estimated():
    body = cfg.load_config(cfg.Body, cfg.CONFIG_ROOT / "body" / "wheels.yaml")
    tags = cfg.value_sources(body)
    contact_tags = {k: v for k, v in tags.items() if k.startswith("contacts.")}
    assert len(contact_tags) == 6 and set(contact_tags.values()) == {"estimated"}
    assert body.provenance.source == "estimated"


# ---------------------------------------------------------------- bad layouts
@pytest.mark.parametrize(
    "value, shown",
    [
        (
            "body.contacts=[{share: 0.5}, {across_m: 0.01, share: 0.4}]",
            "body: contacts: the shares sum to 0.9; allowed: 1 (within 1e-09)",
        ),
        (
            "body.contacts=[{along_m: 0.04, share: 1.0}]",
            "body: contacts.0.along_m: 0.04 m lies off link 1; allowed: -0.0287 <= value <= 0.0287",
        ),
        (
            "body.link_contacts=[[{share: 1.0}], [{share: 1.0}], [{share: 1.0}], [{share: 1.0}],"
            " [{share: 0.5}]]",
            "body: link_contacts.4: the shares sum to 0.5",
        ),
        ("body.contacts=[{share: 0.0}]", "body.contacts.0.share: "),
        ("body.contacts=[{share: 1.5}]", "allowed: 0 < value <= 1 (got 1.5)"),
        ("body.contacts=[{across_m: 2.0, share: 1.0}]", "allowed: -1 <= value <= 1 (got 2.0)"),
        ("body.contacts=[]", "body.contacts: List should have at least 1 item"),
        (
            "body.contacts=[" + ",".join(["{share: 0.1}"] * 9) + "]",
            "body.contacts: List should have at most 8 items",
        ),
        (
            "body.link_contacts=[[{share: 1.0}]]",
            "body: link_contacts has 1 entries; n_links is 5",
        ),
        (
            "body.contacts=[{share: 1.0}]",  # together with link_contacts below
            "body: give at most one of contacts (every link) or link_contacts",
        ),
    ],
)
def test_a_bad_layout_is_one_line_naming_field_value_and_range(value, shown):
    overrides = [value]
    if "at most one" in shown:
        overrides.append("body.link_contacts=[" + ",".join(["[{share: 1.0}]"] * 5) + "]")
    with pytest.raises(ConfigError) as info:
        load_experiment(*overrides)
    message = str(info.value)
    assert shown in message, message
    assert "Traceback" not in message


if __name__ == "__main__":  # print the numbers the stored baseline holds
    rows = {
        c: [[v.hex() for v in r] for r in _dynamics_rows(*o)] for c, o in DYNAMICS_CASES.items()
    }
    runs = {}
    for c, o in RUN_CASES.items():
        run = _short_run(*o)
        runs[c] = {
            "final_q": [v.hex() for v in run["final_q"]],
            "q_sha256": run["q_sha256"],
            "tau_sha256": run["tau_sha256"],
            "speed_mm_s": run["speed_mm_s"].hex(),
        }
    fingerprint = build_fingerprint()
    print(
        json.dumps(
            {
                "config_hashes": _config_hashes(),
                "dynamics": rows,
                "runs": runs,
                "fingerprint": fingerprint,
            },
            indent=1,
        )
    )
