"""Equations of motion of the driven chain (model.md §6), closed form in minimal coordinates.

Notation (model.md §1-2, zero-based link index ``i = 0 .. N-1``, tail first):
full coordinates ``q = (u1, u2, theta_0 .. theta_{N-1})`` (``N + 2``); the head angle
``theta_{N-1}`` is prescribed by the servo, so the state holds the ``N + 1`` free coordinates and
their rates, ``y = (u1, u2, theta_0 .. theta_{N-2}, du1, du2, dtheta_0 .. dtheta_{N-2})``.

Link centre ``c_i = (u1, u2) + sum_k a_ik t_k`` with ``a_ik = l_k`` (k < i), ``l_i / 2`` (k = i),
0 (k > i). With ``W_k = m_k / 2 + sum_{i>k} m_i`` the kinetic energy gives the mass matrix

    M_uu = (sum m) I,   M_u,k = S_k n_k,  S_k = l_k W_k,
    M_jk = G_jk cos(theta_j - theta_k) + J_j delta_jk,
    G_jk = l_j l_k W_max(j,k) (j != k),  G_kk = l_k^2 (m_k / 4 + sum_{i>k} m_i),

and the forces ``f`` (everything but ``M ddq``):

    f_u = sum_k S_k dtheta_k^2 t_k + sum_i F_i,
    f_j = -sum_k G_jk sin(theta_j - theta_k) dtheta_k^2 + n_j . (l_j F_j / 2 + l_j sum_{i>j} F_i)
          + joint torques,

with ``F_i`` the friction force on link ``i`` (§5). The prescribed coordinate is eliminated by
``ddq = P x + e_L ddphi`` (``P`` the injection of the free coordinates; in relative mode
``theta_{N-1} = theta_{N-2} + phi`` adds column ``L`` to column ``N``), giving the
symmetric positive-definite system ``P^T M P x = P^T (f - M e_L ddphi)``. The servo couple is the
residual of the prescribed coordinate's equation, ``tau = (M ddq - f)_L``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from undulate.physics.actuation import drive
from undulate.physics.friction import friction_coefficient
from undulate.physics.layout import (
    I_ACT,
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
)


@njit(cache=True)
def full_coordinates(t: float, y: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Full ``q``, ``dq`` (``N + 2`` each) from the free state, and ``ddphi`` [rad/s^2]."""
    n = int(p[I_N])
    nf = n + 1
    phi, dphi, ddphi = drive(t, p, int(p[I_ACT]))
    q = np.empty(n + 2)
    dq = np.empty(n + 2)
    q[:nf] = y[:nf]
    dq[:nf] = y[nf:]
    if p[I_MODE] == MODE_RELATIVE:
        q[nf] = y[nf - 1] + phi
        dq[nf] = y[2 * nf - 1] + dphi
    else:
        q[nf] = phi
        dq[nf] = dphi
    return q, dq, ddphi


@njit(cache=True)
def _cholesky_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``a x = b`` for symmetric positive-definite ``a`` (overwrites ``a``)."""
    n = b.shape[0]
    for j in range(n):
        s = a[j, j]
        for k in range(j):
            s -= a[j, k] * a[j, k]
        if s <= 0.0:
            return np.full(n, np.nan)
        d = math.sqrt(s)
        a[j, j] = d
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    x = b.copy()
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= a[i, k] * x[k]
        x[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= a[k, i] * x[k]
        x[i] = s / a[i, i]
    return x


@njit(cache=True)
def dynamics(t: float, y: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, float]:
    """Full accelerations ``ddq`` (``N + 2``) and the servo couple ``tau`` [N m] at ``(t, y)``."""
    n = int(p[I_N])
    nf = n + 1
    L = n + 1  # index of the prescribed head angle in q
    g = p[I_G]
    eps = p[I_EPS]
    length = p[int(p[I_LEN]) : int(p[I_LEN]) + n]
    mass = p[int(p[I_MASS]) : int(p[I_MASS]) + n]
    inertia = p[int(p[I_INERTIA]) : int(p[I_INERTIA]) + n]
    stiff = p[int(p[I_STIFF]) : int(p[I_STIFF]) + n - 2]
    damp = p[int(p[I_DAMP]) : int(p[I_DAMP]) + n - 2]
    o_fn = int(p[I_FRIC_N])
    o_ft = int(p[I_FRIC_T])

    q, dq, ddphi = full_coordinates(t, y, p)
    th = q[2:]
    dth = dq[2:]
    ct = np.cos(th)
    st = np.sin(th)

    # mass below each link towards the head: tail_mass[k] = sum_{i>k} m_i
    tail_mass = np.empty(n)
    acc = 0.0
    for k in range(n - 1, -1, -1):
        tail_mass[k] = acc
        acc += mass[k]
    total_mass = acc

    m = np.zeros((n + 2, n + 2))
    f = np.zeros(n + 2)
    m[0, 0] = total_mass
    m[1, 1] = total_mass
    for k in range(n):
        s_k = length[k] * (0.5 * mass[k] + tail_mass[k])
        m[0, 2 + k] = -s_k * st[k]
        m[1, 2 + k] = s_k * ct[k]
        m[2 + k, 0] = m[0, 2 + k]
        m[2 + k, 1] = m[1, 2 + k]
        f[0] += s_k * dth[k] * dth[k] * ct[k]
        f[1] += s_k * dth[k] * dth[k] * st[k]
        for j in range(k + 1):
            if j == k:
                g_jk = length[k] * length[k] * (0.25 * mass[k] + tail_mass[k])
            else:
                g_jk = length[j] * length[k] * (0.5 * mass[k] + tail_mass[k])
            cjk = ct[j] * ct[k] + st[j] * st[k]  # cos(th_j - th_k)
            sjk = st[j] * ct[k] - ct[j] * st[k]  # sin(th_j - th_k)
            m[2 + j, 2 + k] = g_jk * cjk
            m[2 + k, 2 + j] = g_jk * cjk
            f[2 + j] -= g_jk * sjk * dth[k] * dth[k]
            if j != k:
                f[2 + k] += g_jk * sjk * dth[j] * dth[j]
        m[2 + k, 2 + k] += inertia[k]

    # friction at the link centres (model.md §5)
    fx = np.empty(n)
    fy = np.empty(n)
    vx = dq[0]
    vy = dq[1]
    for i in range(n):
        cx = vx - 0.5 * length[i] * dth[i] * st[i]
        cy = vy + 0.5 * length[i] * dth[i] * ct[i]
        vt = cx * ct[i] + cy * st[i]
        vn = -cx * st[i] + cy * ct[i]
        ft = -g * mass[i] * friction_coefficient(abs(vt), p, o_ft) * vt / math.sqrt(vt * vt + eps)
        fn = -g * mass[i] * friction_coefficient(abs(vn), p, o_fn) * vn / math.sqrt(vn * vn + eps)
        fx[i] = ft * ct[i] - fn * st[i]
        fy[i] = ft * st[i] + fn * ct[i]
        vx -= length[i] * dth[i] * st[i]
        vy += length[i] * dth[i] * ct[i]
    sx = 0.0  # sum of friction on links beyond i
    sy = 0.0
    for i in range(n - 1, -1, -1):
        lx = length[i] * (0.5 * fx[i] + sx)
        ly = length[i] * (0.5 * fy[i] + sy)
        f[2 + i] += -st[i] * lx + ct[i] * ly
        sx += fx[i]
        sy += fy[i]
    f[0] += sx
    f[1] += sy

    # passive joints j = 0 .. N-3 between links j and j+1 (model.md §4)
    for j in range(n - 2):
        torque = -stiff[j] * (th[j + 1] - th[j]) - damp[j] * (dth[j + 1] - dth[j])
        f[2 + j + 1] += torque
        f[2 + j] -= torque

    # eliminate the prescribed coordinate: P^T M P x = P^T (f - M e_L ddphi)
    a = np.empty((nf, nf))
    r = np.empty(nf)
    for i in range(nf):
        r[i] = f[i] - m[i, L] * ddphi
        for j in range(nf):
            a[i, j] = m[i, j]
    relative = p[I_MODE] == MODE_RELATIVE
    c = nf - 1  # theta_{N-2}, the coordinate the head follows in relative mode
    if relative:
        r[c] += f[L] - m[L, L] * ddphi
        for i in range(nf):
            a[i, c] += m[i, L]
        for j in range(nf):
            a[c, j] += m[L, j]
        a[c, c] += m[L, L]
    x = _cholesky_solve(a, r)

    ddq = np.empty(n + 2)
    ddq[:nf] = x
    ddq[L] = x[c] + ddphi if relative else ddphi
    tau = -f[L]
    for j in range(n + 2):
        tau += m[L, j] * ddq[j]
    return ddq, tau


@njit(cache=True)
def rhs(t: float, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``dy/dt`` of the free state (the function solve_ivp integrates)."""
    nf = y.shape[0] // 2
    ddq, _ = dynamics(t, y, p)
    dy = np.empty_like(y)
    dy[:nf] = y[nf:]
    dy[nf:] = ddq[:nf]
    return dy


@njit(cache=True)
def sample_outputs(ts: np.ndarray, ys: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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
