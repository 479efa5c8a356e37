"""The packed parameter vector round-trips through its one declarative layout.

Every shipped experiment (and the first point of every shipped sweep), a table friction law and
a table waveform are packed by ``assemble`` and unpacked by name: ``pack(**unpack(p))`` gives
``p`` back bit for bit, and the named fields hold what the config says.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import packed
from undulate import config as cfg
from undulate.physics import layout as L

ROOT = Path(__file__).resolve().parents[2]
SIMULATE = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
TABLE_FRICTION = (ROOT / "examples" / "substrates" / "table_friction.yaml").as_posix()
MEASURED_SERVO = (cfg.CONFIG_ROOT / "actuation" / "measured_servo.yaml").as_posix()


def _sweep_first_experiment(name: str) -> cfg.Experiment:
    from undulate.sweeps.grid import frequency_points, stiffness_points

    path = cfg.CONFIG_ROOT / "experiments" / f"{name}.yaml"
    if name.startswith("sweep_stiffness"):
        point = stiffness_points(cfg.load_config(cfg.StiffnessSweep, path))[0]
    else:
        point = frequency_points(cfg.load_config(cfg.FrequencySweep, path))[0]
    return cfg.Experiment.model_validate(point.experiment)


def _with(*overrides: str):
    return lambda: cfg.load_config(cfg.Experiment, SIMULATE, list(overrides))


EXPERIMENTS = {
    "simulate": lambda: cfg.load_config(cfg.Experiment, SIMULATE),
    "seven_links": lambda: cfg.load_config(
        cfg.Experiment, ROOT / "examples" / "experiments" / "seven_links.yaml"
    ),
    "table_friction": lambda: cfg.load_config(
        cfg.Experiment, SIMULATE, [f"substrate={TABLE_FRICTION}"]
    ),
    "measured_servo": lambda: cfg.load_config(
        cfg.Experiment, SIMULATE, [f"actuation={MEASURED_SERVO}"]
    ),
    "relative": lambda: cfg.load_config(cfg.Experiment, SIMULATE, ["actuation=relative"]),
    "body_wheels": _with("body=wheels"),
    **{name: _with(f"actuation={name}") for name in ("servo_rate_limited", "servo_motor")},
    **{f"substrate_{s}": _with(f"substrate={s}") for s in ("cardboard", "cloth", "panel", "pomc")},
    **{
        name: (lambda name=name: _sweep_first_experiment(name))
        for name in ("sweep_stiffness", "sweep_frequency", "sweep_frequency_fig13")
    },
}


def test_every_shipped_experiment_config_is_covered():
    shipped = {p.stem for p in (cfg.CONFIG_ROOT / "experiments").glob("*.yaml")}
    assert shipped <= set(EXPERIMENTS)


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_unpack_pack_round_trip(name):
    exp = EXPERIMENTS[name]()
    p = packed(exp)
    fields = L.unpack(p)
    again = L.pack(**fields)
    assert again.dtype == np.float64
    assert again.tobytes() == p.tobytes()

    n = exp.body.n_links
    assert fields["n_links"] == n
    assert fields["g"] == exp.gravity_m_s2
    assert fields["eps"] == exp.substrate.eps_m2_s2
    relative = exp.actuation.mode == "relative"
    assert fields["mode"] == (L.MODE_RELATIVE if relative else L.MODE_ABSOLUTE)
    np.testing.assert_array_equal(fields["lengths"], exp.body.lengths_m())
    np.testing.assert_array_equal(fields["masses"], exp.body.masses_kg())
    np.testing.assert_array_equal(fields["inertias"], exp.body.inertias_kg_m2())
    np.testing.assert_array_equal(
        fields["stiffness"], [m.stiffness_N_m_per_rad for m in exp.joints]
    )
    np.testing.assert_array_equal(fields["damping"], [m.damping_N_m_s_per_rad for m in exp.joints])
    act = fields["actuation"]
    assert act["amplitude"] == exp.actuation.amplitude_rad
    assert act["omega"] == exp.actuation.omega_rad_s
    # the blocks follow each other and the vector ends with the last: nothing is unaccounted for
    tangential = fields["friction_tangential"]
    o = int(p[L.I_FRIC_T])
    assert o + len(L.FRICTION.scalars) + 3 * int(tangential["n_tab"]) == int(p[L.I_CONTACTS])
    contacts = fields["contacts"]
    o = int(p[L.I_CONTACTS])
    size = len(L.CONTACTS.scalars) + int(contacts["n_layout"]) + 3 * int(contacts["n_points"])
    assert o + size == p.size
    layouts = exp.body.contact_layouts()
    assert contacts["n_layout"] == (0 if layouts is None else n)


def test_a_table_friction_law_unpacks_to_its_knots():
    exp = EXPERIMENTS["table_friction"]()
    fields = L.unpack(packed(exp))
    for side, law in (("normal", exp.substrate.normal), ("tangential", exp.substrate.tangential)):
        assert isinstance(law, cfg.TableLaw)
        block = fields[f"friction_{side}"]
        assert block["code"] == L.LAW_TABLE
        assert block["n_tab"] == len(law.speed_m_s)
        np.testing.assert_array_equal(block["x"], law.speed_m_s)
        np.testing.assert_array_equal(block["y"], law.mu)
        assert block["d"].shape == block["x"].shape


def test_a_table_waveform_unpacks_to_its_spline():
    exp = EXPERIMENTS["measured_servo"]()
    act = L.unpack(packed(exp))["actuation"]
    assert act["wave"] == L.WAVE_TABLE
    n_seg = int(act["n_seg"])
    assert n_seg >= 2 and act["breaks"].shape == (n_seg + 1,)
    assert act["coefficients"].shape == (4 * n_seg,)
    assert act["scale"] > 0.0
    assert np.all(np.diff(act["breaks"]) > 0.0)


def test_the_named_offsets_follow_the_field_tuples():
    assert len(L.HEADER_FIELDS) == L.HEADER
    assert (L.I_N, L.I_ACT, L.I_FRIC_T) == (0, 9, 11)
    assert L.ACTUATION.scalars[L.ACT_OMEGA] == "omega"
    assert L.FRICTION.scalars[L.FRIC_A] == "a"
    assert L.FRICTION.scalars[L.FRIC_N_TAB] == "n_tab"
    assert len(L.FRICTION.scalars) == L.FRIC_X
    assert len(L.ACTUATION.scalars) == L.ACT_BREAKS


def test_pack_block_refuses_unknown_fields_and_wrong_lengths():
    with pytest.raises(ValueError, match="unknown fields"):
        L.pack_block(L.FRICTION, {"code": L.LAW_CONSTANT, "mu0": 0.3})
    with pytest.raises(ValueError, match="the layout says"):
        L.pack_block(L.FRICTION, {"code": L.LAW_TABLE, "x": [0.0, 1.0], "y": [0.1], "d": [0, 0]})


@pytest.mark.parametrize("n", [3, 5, 7])
def test_the_scratch_layout_ends_with_ddq_and_the_servo_and_the_state_gives_its_size(n):
    from undulate.physics import rhs

    assert len(rhs.WORK_VECTORS) == rhs.W_MATRIX
    assert rhs.work_ddq_offset(n) == rhs.W_MATRIX * n + n * n
    assert rhs.work_servo_offset(n) == rhs.work_ddq_offset(n) + n + 2
    assert rhs.work_size(n) == rhs.work_servo_offset(n) + len(L.SERVO_STATES)
    exp = cfg.load_config(
        cfg.Experiment, SIMULATE, [f"body.n_links={n}", f"joints={[3] * (n - 2)}"]
    )
    p = packed(exp)
    assert rhs.work_size_for_parameters(p) == rhs.work_size(n)
    assert rhs.state_size(p) == L.state_size(p) == 2 * (n + 1)


@pytest.mark.parametrize("name", ["servo_rate_limited", "servo_motor"])
def test_a_servo_packs_its_code_and_fields_and_adds_its_states(name):
    exp = EXPERIMENTS[name]()
    p = packed(exp)
    act = L.unpack(p)["actuation"]
    servo = exp.actuation.servo
    n = exp.body.n_links
    if name == "servo_rate_limited":
        assert act["servo"] == L.SERVO_RATE_LIMITED
        assert (act["time_constant"], act["max_rate"]) == (
            servo.time_constant_s,
            servo.max_rate_rad_s,
        )
        assert L.state_size(p) == 2 * (n + 1) + 1
    else:
        assert act["servo"] == L.SERVO_MOTOR
        assert (act["kp"], act["kd"], act["stall_torque"], act["no_load_rate"]) == (
            servo.kp_N_m_per_rad,
            servo.kd_N_m_s_per_rad,
            servo.stall_torque_N_m,
            servo.no_load_rate_rad_s,
        )
        assert act["rotor_inertia"] == servo.rotor_inertia_kg_m2
        assert L.state_size(p) == 2 * (n + 1) + 2
