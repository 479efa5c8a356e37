"""The parameter set of a reproduced study, as the report shows it: each value by its name
(the substrate, the material), with its unit and provenance tag, grouped (body, joint
materials, substrates, actuation, run protocol and solver).

The sweep config lists a material once per joint of each uniform joint set and a substrate by
its place in a list; here each material and substrate appears once, under its name, and the
defaults a config leaves out (``None``: the equal split of the body) are shown as the values
the model uses.
"""

from __future__ import annotations

import math
from typing import Any

# a config field's unit from its name's suffix (longest first); the name without it
UNIT_SUFFIXES = (
    ("_N_m_s_per_rad", "N m s/rad"),
    ("_N_m_per_rad", "N m/rad"),
    ("_kg_m2", "kg m^2"),
    ("_m2_s2", "m^2/s^2"),
    ("_m_s2", "m/s^2"),
    ("_rad_s", "rad/s"),
    ("_m_s", "m/s"),
    ("_kg", "kg"),
    ("_rad", "rad"),
    ("_m", "m"),
    ("_s", "s"),
)
SETTING = "setting"  # a protocol or solver choice: not a physical value, no provenance


def split_unit(field: str) -> tuple[str, str]:
    """``stiffness_N_m_per_rad`` -> ``("stiffness", "N m/rad")``; no suffix: ``(field, "")``."""
    for suffix, unit in UNIT_SUFFIXES:
        if field.endswith(suffix) and len(field) > len(suffix):
            return field[: -len(suffix)], unit
    return field, ""


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        shown = [_fmt(v) for v in value]
        if shown and all(s == shown[0] for s in shown):
            return f"{shown[0]} x {len(shown)}"
        return ", ".join(shown)
    return str(value)


def _row(group: str, name: str, field: str, value: Any, tag: str, note: str = "") -> dict:
    label, unit = split_unit(field)
    shown = _fmt(value)
    if unit == "rad" and isinstance(value, float):
        shown += f" ({math.degrees(value):.1f} deg)"
    return {
        "group": group,
        "name": f"{name} {label}".strip() if name else label,
        "field": field,
        "value": shown + (f" ({note})" if note else ""),
        "unit": unit,
        "tag": tag,
    }


def parameter_rows(sweep: Any, tags: dict[str, str]) -> list[dict[str, str]]:
    """The rows of the parameter table of a sweep config (``tags``: its
    :func:`undulate.config.value_sources`, dotted path -> tag)."""
    rows: list[dict[str, str]] = []
    body = sweep.body
    for field in ("n_links", "total_length_m", "total_mass_kg"):
        rows.append(_row("body", "", field, getattr(body, field), tags.get(f"body.{field}", "")))
    derived = {
        "link_lengths_m": (body.lengths_m(), "the equal split"),
        "link_masses_kg": (body.masses_kg(), "the equal split"),
        "link_inertias_kg_m2": (body.inertias_kg_m2(), "uniform rods, m l^2 / 12"),
    }
    for field, (value, default) in derived.items():
        given = getattr(body, field) is not None
        rows.append(
            _row("body", "", field, value, tags.get(f"body.{field}", ""), "" if given else default)
        )
    rows.append(_row("body", "", "gravity_m_s2", sweep.gravity_m_s2, tags.get("gravity_m_s2", "")))
    # a stiffness sweep lists its materials; a frequency sweep its joint sets (a material per
    # joint of each): each material once, by label and name
    if hasattr(sweep, "materials"):
        joints = [(f"materials.{i}", m) for i, m in enumerate(sweep.materials)]
    else:
        joints = [
            (f"joint_sets.{i}.{j}", joint)
            for i, joint_set in enumerate(getattr(sweep, "joint_sets", []))
            for j, joint in enumerate(joint_set)
        ]
    seen = set()
    for path, joint in joints:
        key = (joint.label, joint.name)
        if key in seen:
            continue
        seen.add(key)
        name = f"label {joint.label} ({joint.name})"
        for field in ("stiffness_N_m_per_rad", "damping_N_m_s_per_rad"):
            tag = tags.get(f"{path}.{field}", "")
            rows.append(_row("joint materials", name, field, getattr(joint, field), tag))
    for i, sub in enumerate(sweep.substrates):
        for direction in ("normal", "tangential"):
            law = getattr(sub, direction)
            for field in ("mu0", "mu_inf", "v_c_m_s"):
                if hasattr(law, field):
                    tag = tags.get(f"substrates.{i}.{direction}.{field}", "")
                    rows.append(
                        _row(
                            "substrates", f"{sub.name} {direction}", field, getattr(law, field), tag
                        )
                    )
        rows.append(
            _row(
                "substrates",
                sub.name,
                "eps_m2_s2",
                sub.eps_m2_s2,
                tags.get(f"substrates.{i}.eps_m2_s2", ""),
            )
        )
    act = sweep.actuation
    for field in ("amplitude_rad", "omega_rad_s", "mode"):
        rows.append(
            _row("actuation", "", field, getattr(act, field), tags.get(f"actuation.{field}", ""))
        )
    servo = getattr(act, "servo", None)
    if servo is not None:
        rows.append(
            _row("actuation", "servo", "model", servo.model, tags.get("actuation.servo.model", ""))
        )
    for field, value in act.waveform.model_dump(mode="json").items():
        tag = tags.get(f"actuation.waveform.{field}", "")
        rows.append(_row("actuation", "waveform", field, value, tag))
    for part in ("protocol", "solver"):
        for field, value in getattr(sweep, part).model_dump(mode="json").items():
            rows.append(_row(f"run {part}", "", field, value, tags.get(f"{part}.{field}", SETTING)))
    return rows
