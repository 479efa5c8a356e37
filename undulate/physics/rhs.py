"""Equations of motion of the driven chain (docs/model.md §6), closed form in minimal coordinates.

Notation (docs/model.md §1-2, zero-based link index ``i = 0 .. N-1``, tail first):
full coordinates ``q = (u1, u2, theta_0 .. theta_{N-1})`` (``N + 2``); the head angle
``theta_{N-1}`` is prescribed by the servo, so the state holds the ``N + 1`` free coordinates and
their rates, ``y = (u1, u2, theta_0 .. theta_{N-2}, du1, du2, dtheta_0 .. dtheta_{N-2})``,
then the servo's own states (:data:`undulate.physics.layout.SERVO_STATES`: ``phi`` for the
rate-limited servo, ``phi, dphi`` for the motor; docs/model.md §3.1), ``state_size(p)`` in all.

Link centre ``c_i = (u1, u2) + sum_k a_ik t_k`` with ``a_ik = l_k`` (k < i), ``l_i / 2`` (k = i),
0 (k > i). With ``W_k = m_k / 2 + sum_{i>k} m_i`` the kinetic energy gives the mass matrix

    M_uu = (sum m) I,   M_u,k = S_k n_k,  S_k = l_k W_k,
    M_jk = G_jk cos(theta_j - theta_k) + J_j delta_jk,
    G_jk = l_j l_k W_max(j,k) (j != k),  G_kk = l_k^2 (m_k / 4 + sum_{i>k} m_i),

and the forces ``f`` (everything but ``M ddq``):

    f_u = sum_k S_k dtheta_k^2 t_k + sum_i F_i,
    f_j = -sum_k G_jk sin(theta_j - theta_k) dtheta_k^2 + n_j . (l_j F_j / 2 + l_j sum_{i>j} F_i)
          + joint torques,

with ``F_i`` the friction force on link ``i`` (§5); contact points (§5.1) add their friction
couple ``C_i`` about the centre to ``f_i`` (the angles are absolute, so a couple on link ``i``
is a generalised force on ``theta_i`` alone). The prescribed coordinate is eliminated by
``ddq = P x + e_L ddphi`` (``P`` the injection of the free coordinates; in relative mode
``theta_{N-1} = theta_{N-2} + phi`` adds column ``L`` to column ``N``), giving the
symmetric positive-definite system ``P^T M P x = P^T (f - M e_L ddphi)``. The servo couple is the
residual of the prescribed coordinate's equation, ``tau = (M ddq - f)_L``.

The kernel (:func:`dynamics_into`) solves this without forming ``M``: the translational block
``(sum m) I`` is eliminated in closed form (Schur complement), which leaves the angle system about
the centre of mass, ``(H_jk cos(theta_j - theta_k) + J_j delta_jk)`` with constant
``H_jk = G_jk - S_j S_k / sum m``; after eliminating the prescribed angle, an ``(N - 1)``-square
Cholesky factorisation in place. It allocates nothing (scratch space is passed in), so the
compiled integrator calls it in a tight loop; :func:`dynamics` and :func:`rhs` are allocating
wrappers with the original signatures.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from undulate.physics.actuation import (
    RATE_SATURATION,
    drive,
    motor_torque,
    rate_limited,
)
from undulate.physics.friction import friction_coefficient
from undulate.physics.layout import (
    ACT_MAX_RATE,
    ACT_ROTOR,
    ACT_SERVO,
    CON_COUNT,
    CON_N_LAYOUT,
    CON_N_POINTS,
    I_ACT,
    I_CONTACTS,
    I_DAMP,
    I_EPS,
    I_FRIC_N,
    I_FRIC_T,
    I_G,
    I_INERTIA,
    I_LEN,
    I_MASS,
    I_MODE,
    I_N,
    I_STIFF,
    MODE_RELATIVE,
    SERVO_IDEAL,
    SERVO_MOTOR,
    SERVO_RATE_LIMITED,
    SERVO_STATE_COUNTS,
    SERVO_STATES,
    X_DPHI,
    X_PHI,
)


@njit(cache=True)
def servo_angle(t: float, y: np.ndarray, p: np.ndarray) -> tuple[float, float, float]:
    """The servo angle ``phi`` [rad] and its rate at ``(t, y)``, and ``phi''`` where it is known
    before the accelerations are solved (ideal: the command; rate_limited: closed form;
    motor: 0, it is one of the unknowns). ``phi`` is the head's world angle (absolute mode) or
    the servo joint's bend (relative)."""
    o = int(p[I_ACT])
    servo = p[o + ACT_SERVO]
    if servo == SERVO_IDEAL:
        return drive(t, p, o)
    base = 2 * (int(p[I_N]) + 1)
    if servo == SERVO_RATE_LIMITED:
        return rate_limited(t, y[base + X_PHI], p, o)
    return y[base + X_PHI], y[base + X_DPHI], 0.0


@njit(cache=True)
def full_coordinates(
    t: float, y: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """Full ``q``, ``dq`` (``N + 2`` each) from the state, and ``ddphi`` [rad/s^2] (0 for the
    motor servo, whose ``ddphi`` comes from :func:`dynamics`)."""
    n = int(p[I_N])
    nf = n + 1
    phi, dphi, ddphi = servo_angle(t, y, p)
    q = np.empty(n + 2)
    dq = np.empty(n + 2)
    q[:nf] = y[:nf]
    dq[:nf] = y[nf : 2 * nf]
    if p[I_MODE] == MODE_RELATIVE:
        q[nf] = y[nf - 1] + phi
        dq[nf] = y[2 * nf - 1] + dphi
    else:
        q[nf] = phi
        dq[nf] = dphi
    return q, dq, ddphi


# Scratch layout of dynamics_into / rhs_into, the one place it is defined: WORK_VECTORS vectors
# of N floats (offset W_* times N), then the N x N angle mass matrix about the centre of mass
# (row-major, lower triangle used), then the full accelerations ddq (N + 2) that rhs_into reads,
# then the time derivatives of the servo's own states (layout.SERVO_STATES; the unused ones are
# left as they are).
WORK_VECTORS = (
    "theta",  # angles theta_k
    "dtheta",  # rates
    "cos",  # cos theta_k
    "sin",  # sin theta_k
    "S",  # S_k = l_k (m_k / 2 + sum_{i>k} m_i)
    "Gkk",  # G_kk = l_k^2 (m_k / 4 + sum_{i>k} m_i)
    "fx",  # friction force on link k, x and y
    "fy",
    "couple",  # friction couple about link k's centre (contact points only)
    "ftheta",  # angle forces, then reduced by the translation
    "ddtheta",  # angular accelerations
)
W_TH = WORK_VECTORS.index("theta")
W_DTH = WORK_VECTORS.index("dtheta")
W_CT = WORK_VECTORS.index("cos")
W_ST = WORK_VECTORS.index("sin")
W_S = WORK_VECTORS.index("S")
W_GKK = WORK_VECTORS.index("Gkk")
W_FX = WORK_VECTORS.index("fx")
W_FY = WORK_VECTORS.index("fy")
W_CPL = WORK_VECTORS.index("couple")
W_FTH = WORK_VECTORS.index("ftheta")
W_DDTH = WORK_VECTORS.index("ddtheta")
W_MATRIX = len(WORK_VECTORS)  # the matrix starts at W_MATRIX * N


@njit(cache=True)
def work_ddq_offset(n_links: int) -> int:
    """Start of the ``ddq`` slice (``N + 2``) in the scratch vector, after the matrix."""
    return W_MATRIX * n_links + n_links * n_links


@njit(cache=True)
def work_servo_offset(n_links: int) -> int:
    """Start of the servo states' derivatives (``len(SERVO_STATES)``), after ``ddq``."""
    return work_ddq_offset(n_links) + n_links + 2


@njit(cache=True)
def work_size(n_links: int) -> int:
    """Length of the scratch vector that :func:`dynamics_into` and :func:`rhs_into` need."""
    return work_servo_offset(n_links) + len(SERVO_STATES)


@njit(cache=True)
def work_size_for_parameters(p: np.ndarray) -> int:
    """:func:`work_size` for the body of the packed parameters ``p``."""
    return work_size(int(p[I_N]))


@njit(cache=True)
def state_size(p: np.ndarray) -> int:
    """Length of the state: ``2 (N + 1)`` free coordinates and rates, then the servo's own
    (:func:`undulate.physics.layout.state_size`, the same count)."""
    n = int(p[I_N])
    return 2 * (n + 1) + SERVO_STATE_COUNTS[int(p[int(p[I_ACT]) + ACT_SERVO])]


@njit(cache=True)
def contact_friction(
    vt: float, vn: float, omega: float, weight: float, first: int, link: int, p: np.ndarray
) -> tuple[float, float, float]:
    """Friction on a link from its contact points (docs/model.md §5.1), in the link frame: the
    tangential and normal force [N] and the couple about the centre [N m].

    ``vt, vn`` are the centre's velocity components along ``t`` and ``n`` [m/s], ``omega`` the
    link's angular rate [rad/s], ``weight`` its weight [N], ``first`` the index of its first
    contact in the contact block. A contact at ``r = (a, b)`` (along, across) moves at the
    centre's velocity plus ``omega x r``, ``(vt - b omega, vn + a omega)``, carries
    ``share * weight``, and its force ``(ft, fn)`` has the moment ``a fn - b ft``.
    """
    o_c = int(p[I_CONTACTS])
    n_points = int(p[o_c + CON_N_POINTS])
    o_along = o_c + CON_COUNT + int(p[I_N])
    o_across = o_along + n_points
    o_share = o_across + n_points
    eps = p[I_EPS]
    o_fn = int(p[I_FRIC_N])
    o_ft = int(p[I_FRIC_T])
    # the sums start at -0.0, the identity of addition, so that one centre contact with share 1
    # gives the centre path's forces bit for bit
    ft = -0.0
    fn = -0.0
    couple = -0.0
    for k in range(first, first + int(p[o_c + CON_COUNT + link])):
        a = p[o_along + k]
        b = p[o_across + k]
        w = p[o_share + k] * weight
        vtk = vt - b * omega
        vnk = vn + a * omega
        ftk = -w * friction_coefficient(abs(vtk), p, o_ft) * vtk / math.sqrt(vtk * vtk + eps)
        fnk = -w * friction_coefficient(abs(vnk), p, o_fn) * vnk / math.sqrt(vnk * vnk + eps)
        ft += ftk
        fn += fnk
        couple += a * fnk - b * ftk
    return ft, fn, couple


@njit(cache=True)
def dynamics_into(
    t: float, y: np.ndarray, p: np.ndarray, ddq: np.ndarray, work: np.ndarray
) -> float:
    """Write the full accelerations ``ddq`` (``N + 2``) at ``(t, y)``; return the couple [N m].

    Allocation-free: every temporary lives in ``work`` (``work_size(N)`` floats, contents
    irrelevant); the servo states' derivatives are left at ``work_servo_offset(N)``. The
    translation is eliminated in closed form first: the rows ``u`` of ``M ddq = f`` read
    ``(sum m) ddu + sum_k S_k n_k ddtheta_k = f_u``; substituting ``ddu`` into the angle rows
    leaves the ``N x N`` system about the centre of mass (the Schur complement of the
    translational block, symmetric positive-definite)

        (H_jk cos(theta_j - theta_k) + J_j delta_jk) ddtheta_k = f_j - S_j n_j . f_u / sum m,
        H_jk = G_jk - S_j S_k / sum m.

    The prescribed head angle is eliminated from it as in the module docstring, the remaining
    ``(N - 1) x (N - 1)`` system is solved by Cholesky in place, and ``ddu`` follows from the
    translational rows. The servo couple is the residual of the head angle's row (the same as
    that of the full system, since ``ddu`` satisfies the translational rows). A matrix that is
    not positive-definite (non-finite state) gives NaN.

    The servo angle ``phi`` comes from :func:`servo_angle`. For the ``motor`` servo it is a
    degree of freedom: nothing is eliminated, the motor torque (:func:`motor_torque`) acts on
    the head link (absolute mode; and its reaction on link N-1 in relative mode, where the last
    coordinate is ``phi`` itself, ``theta_h = theta_c + phi``), the reflected rotor inertia adds
    to ``phi``'s diagonal, the ``N x N`` system is solved, and the couple returned is the motor
    torque.
    """
    n = int(p[I_N])
    nf = n + 1
    nt = n - 1  # free angles; the head angle (index h) is prescribed
    h = n - 1
    g = p[I_G]
    eps = p[I_EPS]
    o_len = int(p[I_LEN])
    o_mass = int(p[I_MASS])
    o_in = int(p[I_INERTIA])
    o_k = int(p[I_STIFF])
    o_b = int(p[I_DAMP])
    o_fn = int(p[I_FRIC_N])
    o_ft = int(p[I_FRIC_T])
    relative = p[I_MODE] == MODE_RELATIVE

    # scratch offsets into work (WORK_VECTORS; indexing, not views: views cost refcounting in
    # the hot loop)
    TH = W_TH * n
    DTH = W_DTH * n
    CT = W_CT * n
    ST = W_ST * n
    S = W_S * n
    GKK = W_GKK * n
    FX = W_FX * n
    FY = W_FY * n
    CPL = W_CPL * n
    FTH = W_FTH * n
    DDTH = W_DDTH * n
    MM = W_MATRIX * n

    o_act = int(p[I_ACT])
    motor = p[o_act + ACT_SERVO] == SERVO_MOTOR
    phi, dphi, ddphi = servo_angle(t, y, p)
    tau_m = motor_torque(t, phi, dphi, p, o_act)[0] if motor else 0.0
    for k in range(nt):
        work[TH + k] = y[2 + k]
        work[DTH + k] = y[nf + 2 + k]
    if relative:
        work[TH + h] = work[TH + h - 1] + phi
        work[DTH + h] = work[DTH + h - 1] + dphi
    else:
        work[TH + h] = phi
        work[DTH + h] = dphi
    for k in range(n):
        work[CT + k] = math.cos(work[TH + k])
        work[ST + k] = math.sin(work[TH + k])

    acc = 0.0  # mass of the links beyond k
    for k in range(n - 1, -1, -1):
        m_k = p[o_mass + k]
        l_k = p[o_len + k]
        work[S + k] = l_k * (0.5 * m_k + acc)
        work[GKK + k] = l_k * l_k * (0.25 * m_k + acc)
        acc += m_k
    inv_mt = 1.0 / acc

    # friction (docs/model.md §5), centre velocities walked along the chain: at the link centres
    # (the default), or at each link's contact points (§5.1, :func:`contact_friction`), whose
    # couples wait in CPL until the angle forces exist
    vx = y[nf]
    vy = y[nf + 1]
    o_c = int(p[I_CONTACTS])
    centre_only = p[o_c + CON_N_LAYOUT] == 0.0
    j = 0  # the current link's first contact
    for i in range(n):
        hl = 0.5 * p[o_len + i] * work[DTH + i]
        cx = vx - hl * work[ST + i]
        cy = vy + hl * work[CT + i]
        vt = cx * work[CT + i] + cy * work[ST + i]
        vn = -cx * work[ST + i] + cy * work[CT + i]
        w = g * p[o_mass + i]
        if centre_only:
            ft = -w * friction_coefficient(abs(vt), p, o_ft) * vt / math.sqrt(vt * vt + eps)
            fn = -w * friction_coefficient(abs(vn), p, o_fn) * vn / math.sqrt(vn * vn + eps)
        else:
            ft, fn, couple = contact_friction(vt, vn, work[DTH + i], w, j, i, p)
            work[CPL + i] = couple
            j += int(p[o_c + CON_COUNT + i])
        work[FX + i] = ft * work[CT + i] - fn * work[ST + i]
        work[FY + i] = ft * work[ST + i] + fn * work[CT + i]
        vx = cx - hl * work[ST + i]
        vy = cy + hl * work[CT + i]

    # f_u = sum_k S_k dtheta_k^2 t_k + sum_i F_i;
    # friction moments n_j . (l_j F_j / 2 + l_j sum_{i>j} F_i)
    fu0 = 0.0
    fu1 = 0.0
    sx = 0.0
    sy = 0.0
    for i in range(n - 1, -1, -1):
        w2 = work[S + i] * work[DTH + i] * work[DTH + i]
        fu0 += w2 * work[CT + i]
        fu1 += w2 * work[ST + i]
        l_i = p[o_len + i]
        lx = 0.5 * work[FX + i] + sx
        ly = 0.5 * work[FY + i] + sy
        work[FTH + i] = l_i * (work[CT + i] * ly - work[ST + i] * lx)
        sx += work[FX + i]
        sy += work[FY + i]
    if not centre_only:  # the contacts' friction couples (the angles are absolute)
        for i in range(n):
            work[FTH + i] += work[CPL + i]
    fu0 += sx
    fu1 += sy
    # passive joints j = 0 .. N-3 between links j and j+1 (docs/model.md §4)
    for j in range(n - 2):
        bend = work[TH + j + 1] - work[TH + j]
        bend_rate = work[DTH + j + 1] - work[DTH + j]
        torque = -p[o_k + j] * bend - p[o_b + j] * bend_rate
        work[FTH + j + 1] += torque
        work[FTH + j] -= torque

    # mass matrix about the centre of mass and the centripetal terms; G_jk = l_j S_k (j < k)
    for k in range(n):
        for j in range(k):
            cjk = work[CT + j] * work[CT + k] + work[ST + j] * work[ST + k]  # cos(th_j - th_k)
            sjk = work[ST + j] * work[CT + k] - work[CT + j] * work[ST + k]  # sin(th_j - th_k)
            g_jk = p[o_len + j] * work[S + k]
            work[FTH + j] -= g_jk * sjk * work[DTH + k] * work[DTH + k]
            work[FTH + k] += g_jk * sjk * work[DTH + j] * work[DTH + j]
            work[MM + k * n + j] = (g_jk - work[S + j] * work[S + k] * inv_mt) * cjk
        work[MM + k * n + k] = work[GKK + k] - work[S + k] * work[S + k] * inv_mt + p[o_in + k]
    for j in range(n):
        work[FTH + j] -= work[S + j] * (work[CT + j] * fu1 - work[ST + j] * fu0) * inv_mt

    c = nt - 1
    if motor:
        # phi is free: the motor torque on the head (and -tau on link c in relative mode, where
        # the coordinates are theta_0 .. theta_c, phi: P adds column h onto c and keeps it as
        # phi's, so row c gets (f_c - tau) + (f_h + tau) and phi's row f_h + tau)
        ns = n
        for i in range(n):
            work[DDTH + i] = work[FTH + i]
        work[DDTH + h] += tau_m
        if relative:
            work[DDTH + c] += work[FTH + h]
            for j in range(c):
                work[MM + c * n + j] += work[MM + h * n + j]
            work[MM + c * n + c] += 2.0 * work[MM + h * n + c] + work[MM + h * n + h]
            work[MM + h * n + c] += work[MM + h * n + h]
        work[MM + h * n + h] += p[o_act + ACT_ROTOR]
    else:
        # eliminate the prescribed angle: P^T M P x = P^T (f - M e_h ddphi); row h stays intact
        ns = nt
        for i in range(nt):
            work[DDTH + i] = work[FTH + i] - work[MM + h * n + i] * ddphi
        if relative:  # theta_h = theta_c + phi adds row/column h onto c (the last free angle)
            work[DDTH + c] += work[FTH + h] - work[MM + h * n + h] * ddphi
            for j in range(c):
                work[MM + c * n + j] += work[MM + h * n + j]
            work[MM + c * n + c] += 2.0 * work[MM + h * n + c] + work[MM + h * n + h]

    # Cholesky of the leading ns x ns block in place, forward and back substitution
    for j in range(ns):
        d = work[MM + j * n + j]
        for k in range(j):
            d -= work[MM + j * n + k] * work[MM + j * n + k]
        if not d > 0.0:
            for i in range(n + 2):
                ddq[i] = np.nan
            return np.nan
        d = math.sqrt(d)
        work[MM + j * n + j] = d
        for i in range(j + 1, ns):
            v = work[MM + i * n + j]
            for k in range(j):
                v -= work[MM + i * n + k] * work[MM + j * n + k]
            work[MM + i * n + j] = v / d
    for i in range(ns):
        v = work[DDTH + i]
        for k in range(i):
            v -= work[MM + i * n + k] * work[DDTH + k]
        work[DDTH + i] = v / work[MM + i * n + i]
    for i in range(ns - 1, -1, -1):
        v = work[DDTH + i]
        for k in range(i + 1, ns):
            v -= work[MM + k * n + i] * work[DDTH + k]
        work[DDTH + i] = v / work[MM + i * n + i]
    if motor:
        ddphi = work[DDTH + h]
        if relative:
            work[DDTH + h] = work[DDTH + c] + ddphi
    else:
        work[DDTH + h] = work[DDTH + nt - 1] + ddphi if relative else ddphi
    sv = work_servo_offset(n)
    work[sv + X_PHI] = dphi
    work[sv + X_DPHI] = ddphi

    # servo couple: residual of the head angle's row; translation from its two rows
    tau = -work[FTH + h]
    a0 = 0.0
    a1 = 0.0
    for k in range(n):
        tau += work[MM + h * n + k] * work[DDTH + k]
        a0 -= work[S + k] * work[ST + k] * work[DDTH + k]
        a1 += work[S + k] * work[CT + k] * work[DDTH + k]
        ddq[2 + k] = work[DDTH + k]
    ddq[0] = (fu0 - a0) * inv_mt
    ddq[1] = (fu1 - a1) * inv_mt
    return tau_m if motor else tau


@njit(cache=True)
def rhs_into(t: float, y: np.ndarray, p: np.ndarray, out: np.ndarray, work: np.ndarray) -> None:
    """Write ``dy/dt`` of the state into ``out``, allocation-free (:func:`dynamics_into`): the
    free coordinates' rates and accelerations, then the servo states' derivatives."""
    n = int(p[I_N])
    nf = n + 1
    o = work_ddq_offset(n)
    ddq = work[o : o + n + 2]
    dynamics_into(t, y, p, ddq, work)
    for i in range(nf):
        out[i] = y[nf + i]
        out[nf + i] = ddq[i]
    sv = work_servo_offset(n)
    for k in range(SERVO_STATE_COUNTS[int(p[int(p[I_ACT]) + ACT_SERVO])]):
        out[2 * nf + k] = work[sv + k]


@njit(cache=True)
def dynamics(t: float, y: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, float]:
    """Full accelerations ``ddq`` (``N + 2``) and the servo couple ``tau`` [N m] at ``(t, y)``."""
    n = int(p[I_N])
    ddq = np.empty(n + 2)
    work = np.empty(work_size(n))
    tau = dynamics_into(t, y, p, ddq, work)
    return ddq, tau


@njit(cache=True)
def rhs(t: float, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``dy/dt`` of the state (the function solve_ivp integrates)."""
    n = int(p[I_N])
    dy = np.empty_like(y)
    rhs_into(t, y, p, dy, np.empty(work_size(n)))
    return dy


@njit(cache=True)
def sample_outputs(
    ts: np.ndarray, ys: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Full ``q``, ``dq``, ``ddq`` (samples x (N + 2)) and ``tau`` at sampled states ``ys``."""
    n_s = ts.shape[0]
    n = int(p[I_N])
    qs = np.empty((n_s, n + 2))
    dqs = np.empty((n_s, n + 2))
    ddqs = np.empty((n_s, n + 2))
    taus = np.empty(n_s)
    for s in range(n_s):
        q, dq, _ = full_coordinates(ts[s], ys[s], p)
        ddq, tau = dynamics(ts[s], ys[s], p)
        qs[s] = q
        dqs[s] = dq
        ddqs[s] = ddq
        taus[s] = tau
    return qs, dqs, ddqs, taus


@njit(cache=True)
def servo_samples(
    ts: np.ndarray, ys: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The servo at sampled states: command ``phi_cmd`` [rad], achieved ``phi`` [rad] and its
    rate [rad/s], and whether it is saturated (1.0) or not (0.0): rate_limited while
    ``|phi'| >= RATE_SATURATION max_rate``, motor while the envelope clips the PD demand, the
    ideal servo never."""
    n_s = ts.shape[0]
    o = int(p[I_ACT])
    servo = p[o + ACT_SERVO]
    phi_cmd = np.empty(n_s)
    phi = np.empty(n_s)
    dphi = np.empty(n_s)
    saturated = np.zeros(n_s)
    for s in range(n_s):
        phi_cmd[s] = drive(ts[s], p, o)[0]
        phi[s], dphi[s], _ = servo_angle(ts[s], ys[s], p)
        if servo == SERVO_RATE_LIMITED:
            if abs(dphi[s]) >= RATE_SATURATION * p[o + ACT_MAX_RATE]:
                saturated[s] = 1.0
        elif servo == SERVO_MOTOR:
            tau, demand, _ = motor_torque(ts[s], phi[s], dphi[s], p, o)
            if tau != demand:
                saturated[s] = 1.0
    return phi_cmd, phi, dphi, saturated
