"""The one place a validated config becomes kernel arrays (float64, SI).

See :mod:`undulate.physics.layout` for the layout of the packed parameter vector.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from undulate import friction_laws, waveforms
from undulate.config import (
    Actuation,
    Body,
    FrictionLaw,
    Material,
    MotorServo,
    RateLimitedServo,
    Servo,
    Substrate,
    TableWave,
)
from undulate.physics import layout as L


def friction_fields(law: FrictionLaw) -> dict[str, Any]:
    """Fields of the kernel block of one friction law (:data:`undulate.physics.layout.FRICTION`)."""
    return friction_laws.kernel_fields(law)


def friction_block(law: FrictionLaw) -> np.ndarray:
    """Kernel block of one friction law."""
    return L.pack_block(L.FRICTION, friction_fields(law))


def table_waveform_spline(wave: TableWave) -> tuple[object, float, float]:
    """Periodic cubic spline, phase shift and scale of a table waveform
    (:func:`undulate.waveforms.table_spline`)."""
    return waveforms.table_spline(wave)


def servo_fields(servo: Servo) -> dict[str, Any]:
    """The servo's fields of the drive's kernel block (docs/model.md §3.1); the ideal servo
    leaves them all 0, as they were before servo models existed."""
    if isinstance(servo, RateLimitedServo):
        return {
            "servo": L.SERVO_RATE_LIMITED,
            "time_constant": servo.time_constant_s,
            "max_rate": servo.max_rate_rad_s,
        }
    if isinstance(servo, MotorServo):
        return {
            "servo": L.SERVO_MOTOR,
            "kp": servo.kp_N_m_per_rad,
            "kd": servo.kd_N_m_s_per_rad,
            "stall_torque": servo.stall_torque_N_m,
            "no_load_rate": servo.no_load_rate_rad_s,
            "rotor_inertia": servo.rotor_inertia_kg_m2,
        }
    return {"servo": L.SERVO_IDEAL}


def actuation_fields(actuation: Actuation) -> dict[str, Any]:
    """Fields of the kernel block of the drive (:data:`undulate.physics.layout.ACTUATION`): the
    waveform's from its definition (:mod:`undulate.waveforms`), then the servo's."""
    return {
        "amplitude": actuation.amplitude_rad,
        "omega": actuation.omega_rad_s,
        **waveforms.wave_fields(actuation.waveform),
        **servo_fields(actuation.servo),
    }


def actuation_block(actuation: Actuation) -> np.ndarray:
    """Kernel block of the drive."""
    return L.pack_block(L.ACTUATION, actuation_fields(actuation))


def contact_fields(body: Body) -> dict[str, Any]:
    """Fields of the kernel block of the contacts (:data:`undulate.physics.layout.CONTACTS`):
    empty for the default (one contact at each centre, the kernel's centre path), else each
    link's contacts in the link frame, tail first (docs/model.md §5.1)."""
    layouts = body.contact_layouts()
    if layouts is None:
        return {}
    points = [c for layout in layouts for c in layout]
    return {
        "n_layout": len(layouts),
        "count": [len(layout) for layout in layouts],
        "along": [c.along_m for c in points],
        "across": [c.across_m for c in points],
        "share": [c.share for c in points],
    }


def pack_parameters(
    *,
    body: Body,
    joints: list[Material],
    actuation: Actuation,
    substrate: Substrate,
    gravity_m_s2: float,
) -> np.ndarray:
    """The packed float64 parameter vector of one run."""
    n = body.n_links
    if len(joints) != n - 2:
        raise ValueError(f"{len(joints)} joint materials for {n} links (need {n - 2})")
    return L.pack(
        n_links=n,
        mode=L.MODE_RELATIVE if actuation.mode == "relative" else L.MODE_ABSOLUTE,
        g=gravity_m_s2,
        eps=substrate.eps_m2_s2,
        lengths=body.lengths_m(),
        masses=body.masses_kg(),
        inertias=body.inertias_kg_m2(),
        stiffness=[mat.stiffness_N_m_per_rad for mat in joints],
        damping=[mat.damping_N_m_s_per_rad for mat in joints],
        actuation=actuation_fields(actuation),
        friction_normal=friction_fields(substrate.normal),
        friction_tangential=friction_fields(substrate.tangential),
        contacts=contact_fields(body),
    )
