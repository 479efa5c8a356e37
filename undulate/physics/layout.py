"""Layout of the packed parameter vector ``p`` that every kernel takes.

One float64 vector keeps one compiled signature for every parameter set (no recompilation
across sweep points). The layout is declared once, below, as tuples of field names in order;
the offset constants the kernels read (``p[o + FRIC_A]``), :func:`pack` and :func:`unpack` are
all derived from them. Module-level integers are compile-time constants to numba, so a named
offset costs nothing in the kernel.

``p[:HEADER]`` (:data:`HEADER_FIELDS`) holds ``N`` (number of links), the actuation mode
(0 = absolute, ``theta_N = phi``; 1 = relative, ``theta_N - theta_{N-1} = phi``), ``g`` [m/s^2],
``eps`` (sign regularisation [(m/s)^2]) and the offsets of the variable-length blocks
(:data:`BODY_BLOCKS`): link lengths l [m], masses m [kg], inertias J [kg m^2] (N each), joint
stiffness k [N m/rad] and damping b [N m s/rad] (N - 2 each), the actuation block, the
normal and tangential friction-law blocks and the contact block.

A block (:class:`Block`) is its scalar fields, then its arrays, each ``factor * count + extra``
long for one of its scalar count fields (none when the count is 0):

* actuation (:data:`ACTUATION`): ``amplitude [rad], omega [rad/s], wave code, beta, s0, scale,
  n_seg``, the servo ``servo code, time_constant [s], max_rate [rad/s], kp [N m/rad],
  kd [N m s/rad], stall_torque [N m], no_load_rate [rad/s], rotor_inertia [kg m^2]``, then
  ``breaks`` (n_seg + 1) and ``coefficients`` (4 n_seg, scipy CubicSpline order ``c[k, i]``
  row-major). Wave codes: 0 trapezoid, 1 sine, 2 table (periodic cubic spline of the
  mean-removed samples, evaluated at ``s + s0`` and divided by ``scale``), 3 square (the
  trapezoid's formula with a large beta). Servo codes: 0 ideal, 1 rate_limited, 2 motor; each
  reads only its own fields (:mod:`undulate.waveforms` and ``assemble`` fill them in).

The state ``y`` the kernels integrate is ``2 (N + 1)`` free coordinates and rates, then the
servo's own states (:data:`SERVO_STATES`, :func:`n_servo_states`): ``phi`` (rate_limited), or
``phi, dphi`` (motor), at offsets :data:`X_PHI`, :data:`X_DPHI` after the free ones.
* friction law (:data:`FRICTION`): ``law code, a, b, c, n_tab``, then ``x, y, d`` (n_tab each).
  Law codes: 0 constant (a = mu0), 1 linear (a = mu0, b = slope [s/m]), 2 exp_plateau
  (a = mu0, b = mu_inf, c = v_c [m/s]), 3 table (PCHIP knots x [m/s], values y, derivatives d,
  held constant outside).
* contacts (:data:`CONTACTS`): ``n_layout, n_points``, then ``count`` (n_layout), ``along [m],
  across [m], share`` (n_points each, link by link, tail first). ``n_layout = 0`` (no arrays) is
  the default, one contact at each link's centre with the whole weight, and the kernel keeps its
  centre-friction path for it; otherwise ``n_layout = N`` and link ``i`` has ``count[i]``
  contacts in the link frame (docs/model.md §5.1).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Array:
    """An array field of a block: ``factor * c + extra`` floats for ``c = block[count] > 0``, and
    none for ``c = 0`` (no table)."""

    name: str
    count: str
    factor: int = 1
    extra: int = 0

    def length(self, count: int) -> int:
        return self.factor * count + self.extra if count > 0 else 0

    def count_of(self, size: int) -> int:
        return (size - self.extra) // self.factor if size > 0 else 0


@dataclass(frozen=True)
class Block:
    """A block of ``p``: scalar fields in order, then array fields in order."""

    scalars: tuple[str, ...]
    arrays: tuple[Array, ...] = ()

    def at(self, field: str) -> int:
        """Offset of a scalar field from the start of the block."""
        return self.scalars.index(field)

    def array_lengths(self, scalars: Mapping[str, float]) -> list[int]:
        return [a.length(int(scalars[a.count])) for a in self.arrays]


# -- the declarative description ---------------------------------------------------------------

BODY_BLOCKS = (
    "lengths",
    "masses",
    "inertias",
    "stiffness",
    "damping",
    "actuation",
    "friction_normal",
    "friction_tangential",
    "contacts",
)
HEADER_FIELDS = ("n_links", "mode", "g", "eps", *(f"offset_{b}" for b in BODY_BLOCKS))

ACTUATION = Block(
    scalars=(
        *("amplitude", "omega", "wave", "beta", "s0", "scale", "n_seg"),
        *("servo", "time_constant", "max_rate", "kp", "kd", "stall_torque", "no_load_rate"),
        "rotor_inertia",
    ),
    arrays=(Array("breaks", "n_seg", 1, 1), Array("coefficients", "n_seg", 4, 0)),
)
FRICTION = Block(
    scalars=("code", "a", "b", "c", "n_tab"),
    arrays=(Array("x", "n_tab"), Array("y", "n_tab"), Array("d", "n_tab")),
)

CONTACTS = Block(
    scalars=("n_layout", "n_points"),
    arrays=(
        Array("count", "n_layout"),
        Array("along", "n_points"),
        Array("across", "n_points"),
        Array("share", "n_points"),
    ),
)

MODE_ABSOLUTE, MODE_RELATIVE = 0.0, 1.0
WAVE_TRAPEZOID, WAVE_SINE, WAVE_TABLE, WAVE_SQUARE = 0.0, 1.0, 2.0, 3.0
SERVO_IDEAL, SERVO_RATE_LIMITED, SERVO_MOTOR = 0.0, 1.0, 2.0
# the servo's own states, appended to the free state in this order (docs/model.md §3.1): the
# servo angle phi for rate_limited, phi and its rate for motor; none for ideal
SERVO_STATES = ("phi", "dphi")
SERVO_STATE_COUNTS = (0, 1, 2)  # by servo code: ideal, rate_limited, motor
# the code of each friction law (by its config name) in a friction block; the kernel branch of
# each code is in undulate.physics.friction
LAW_CODES = {"constant": 0.0, "linear": 1.0, "exp_plateau": 2.0, "table": 3.0}
LAW_CONSTANT = LAW_CODES["constant"]
LAW_LINEAR = LAW_CODES["linear"]
LAW_EXP_PLATEAU = LAW_CODES["exp_plateau"]
LAW_TABLE = LAW_CODES["table"]

# -- named offsets, derived (what the kernels read) ------------------------------------------

HEADER = len(HEADER_FIELDS)
I_N = HEADER_FIELDS.index("n_links")
I_MODE = HEADER_FIELDS.index("mode")
I_G = HEADER_FIELDS.index("g")
I_EPS = HEADER_FIELDS.index("eps")
I_LEN = HEADER_FIELDS.index("offset_lengths")
I_MASS = HEADER_FIELDS.index("offset_masses")
I_INERTIA = HEADER_FIELDS.index("offset_inertias")
I_STIFF = HEADER_FIELDS.index("offset_stiffness")
I_DAMP = HEADER_FIELDS.index("offset_damping")
I_ACT = HEADER_FIELDS.index("offset_actuation")
I_FRIC_N = HEADER_FIELDS.index("offset_friction_normal")
I_FRIC_T = HEADER_FIELDS.index("offset_friction_tangential")
I_CONTACTS = HEADER_FIELDS.index("offset_contacts")

ACT_AMPLITUDE = ACTUATION.at("amplitude")
ACT_OMEGA = ACTUATION.at("omega")
ACT_WAVE = ACTUATION.at("wave")
ACT_BETA = ACTUATION.at("beta")
ACT_S0 = ACTUATION.at("s0")
ACT_SCALE = ACTUATION.at("scale")
ACT_N_SEG = ACTUATION.at("n_seg")
ACT_SERVO = ACTUATION.at("servo")
ACT_TIME_CONSTANT = ACTUATION.at("time_constant")
ACT_MAX_RATE = ACTUATION.at("max_rate")
ACT_KP = ACTUATION.at("kp")
ACT_KD = ACTUATION.at("kd")
ACT_STALL = ACTUATION.at("stall_torque")
ACT_NO_LOAD = ACTUATION.at("no_load_rate")
ACT_ROTOR = ACTUATION.at("rotor_inertia")
ACT_BREAKS = len(ACTUATION.scalars)  # breaks, then the coefficients right after them

X_PHI = SERVO_STATES.index("phi")  # offsets of the servo states after the 2 (N + 1) free ones
X_DPHI = SERVO_STATES.index("dphi")

FRIC_CODE = FRICTION.at("code")
FRIC_A = FRICTION.at("a")
FRIC_B = FRICTION.at("b")
FRIC_C = FRICTION.at("c")
FRIC_N_TAB = FRICTION.at("n_tab")
FRIC_X = len(FRICTION.scalars)  # x, then y and d right after it

CON_N_LAYOUT = CONTACTS.at("n_layout")
CON_N_POINTS = CONTACTS.at("n_points")
CON_COUNT = len(CONTACTS.scalars)  # count (N), then along, across and share (n_points each)


def n_servo_states(servo: float) -> int:
    """How many states the servo model of code ``servo`` adds to the free state (the kernels
    index :data:`SERVO_STATE_COUNTS` the same way)."""
    return SERVO_STATE_COUNTS[int(servo)]


def state_size(p: np.ndarray) -> int:
    """Length of the state ``y`` of the packed parameters ``p``: ``2 (N + 1)`` plus the servo's."""
    n = int(p[I_N])
    return 2 * (n + 1) + n_servo_states(p[int(p[I_ACT]) + ACT_SERVO])


# -- pure-numpy pack / unpack ------------------------------------------------------------------


def pack_block(block: Block, values: Mapping[str, Any]) -> np.ndarray:
    """One block as float64: scalar fields (0.0 when omitted; a count field defaults to its
    arrays' length), then the arrays (empty when omitted). Unknown names and arrays whose length
    disagrees with their count are errors."""
    names = set(block.scalars) | {a.name for a in block.arrays}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(f"unknown fields {unknown}; the block has {sorted(names)}")
    arrays = [np.asarray(values.get(a.name, ()), dtype=np.float64).ravel() for a in block.arrays]
    scalars = {name: float(values.get(name, 0.0)) for name in block.scalars}
    for spec, arr in zip(block.arrays, arrays, strict=True):
        if spec.count not in values:
            scalars[spec.count] = float(spec.count_of(arr.size))
    for spec, arr, n in zip(block.arrays, arrays, block.array_lengths(scalars), strict=True):
        if arr.size != n:
            raise ValueError(f"{spec.name} has {arr.size} values, the layout says {n}")
    head = np.array([scalars[name] for name in block.scalars], dtype=np.float64)
    return np.concatenate([head, *arrays])


def unpack_block(block: Block, p: np.ndarray, o: int) -> dict[str, Any]:
    """The block starting at ``p[o]`` by field name (arrays as copies)."""
    out: dict[str, Any] = {name: float(p[o + i]) for i, name in enumerate(block.scalars)}
    start = o + len(block.scalars)
    for spec, n in zip(block.arrays, block.array_lengths(out), strict=True):
        out[spec.name] = np.array(p[start : start + n], dtype=np.float64)
        start += n
    return out


def _body_sizes(n: int) -> dict[str, int]:
    return {"lengths": n, "masses": n, "inertias": n, "stiffness": n - 2, "damping": n - 2}


_STRUCTURED = {
    "actuation": ACTUATION,
    "friction_normal": FRICTION,
    "friction_tangential": FRICTION,
    "contacts": CONTACTS,
}


def pack(
    *,
    n_links: float,
    mode: float,
    g: float,
    eps: float,
    lengths: Any,
    masses: Any,
    inertias: Any,
    stiffness: Any,
    damping: Any,
    actuation: Mapping[str, Any],
    friction_normal: Mapping[str, Any],
    friction_tangential: Mapping[str, Any],
    contacts: Mapping[str, Any] | None = None,
) -> np.ndarray:
    """The packed vector: header, then the blocks of :data:`BODY_BLOCKS` in order.

    Takes exactly what :func:`unpack` returns (``pack(**unpack(p))`` gives ``p`` back); the
    header offsets are computed here. ``contacts`` omitted (or empty) is the default layout, one
    contact at each centre; given, it holds ``count`` (one per link), ``along``, ``across`` and
    ``share`` (:data:`CONTACTS`), and its counts must add up to its points.
    """
    n = int(n_links)
    given = {
        "lengths": lengths,
        "masses": masses,
        "inertias": inertias,
        "stiffness": stiffness,
        "damping": damping,
        "actuation": actuation,
        "friction_normal": friction_normal,
        "friction_tangential": friction_tangential,
        "contacts": contacts or {},
    }
    _check_contacts(given["contacts"], n)
    sizes = _body_sizes(n)
    header = {"n_links": float(n_links), "mode": float(mode), "g": float(g), "eps": float(eps)}
    blocks: list[np.ndarray] = []
    offset = HEADER
    for name in BODY_BLOCKS:
        if name in _STRUCTURED:
            block = pack_block(_STRUCTURED[name], given[name])
        else:
            block = np.asarray(given[name], dtype=np.float64).ravel()
            if block.size != sizes[name]:
                raise ValueError(f"{name}: {block.size} values for {n} links (need {sizes[name]})")
        header[f"offset_{name}"] = float(offset)
        offset += block.size
        blocks.append(block)
    head = np.array([header[field] for field in HEADER_FIELDS], dtype=np.float64)
    return np.concatenate([head, *blocks])


def _check_contacts(contacts: Mapping[str, Any], n: int) -> None:
    """A contact layout names every link and no point twice (the kernel walks it link by link)."""
    count = np.asarray(contacts.get("count", ()), dtype=np.float64).ravel()
    if count.size == 0:
        return
    points = np.asarray(contacts.get("share", ()), dtype=np.float64).size
    if count.size != n or np.any(count < 1) or np.any(count != np.round(count)):
        raise ValueError(f"contacts: count needs {n} positive integers (got {count.tolist()})")
    if int(count.sum()) != points:
        raise ValueError(f"contacts: the counts add up to {int(count.sum())}, not {points} points")


def unpack(p: np.ndarray) -> dict[str, Any]:
    """Every field of a packed vector by name, the keywords of :func:`pack`: header scalars (not
    the offsets), the body arrays, and the actuation and friction blocks as dicts
    (:func:`unpack_block`)."""
    scalars = [(i, f) for i, f in enumerate(HEADER_FIELDS) if not f.startswith("offset_")]
    out: dict[str, Any] = {field: float(p[i]) for i, field in scalars}
    sizes = _body_sizes(int(p[I_N]))
    for name in BODY_BLOCKS:
        o = int(p[HEADER_FIELDS.index(f"offset_{name}")])
        if name in _STRUCTURED:
            out[name] = unpack_block(_STRUCTURED[name], p, o)
        else:
            out[name] = np.array(p[o : o + sizes[name]], dtype=np.float64)
    return out
