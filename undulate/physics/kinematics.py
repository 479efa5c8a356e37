"""Vectorised kinematics of sampled trajectories (docs/model.md §2): joint points, centres, energy.

Arrays of full coordinates ``q`` have shape ``(samples, N + 2)``: ``(u1, u2, theta_1..theta_N)``.
"""

from __future__ import annotations

import numpy as np


def joint_points(q: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """``p_0 .. p_N`` (tail tip to head tip), shape ``(samples, N + 1, 2)`` [m]."""
    th = q[:, 2:]
    steps = lengths * np.stack([np.cos(th), np.sin(th)], axis=-1).transpose(2, 0, 1)  # (2, s, N)
    cum = np.concatenate([np.zeros((2, q.shape[0], 1)), np.cumsum(steps, axis=2)], axis=2)
    return (cum + q[:, :2].T[:, :, None]).transpose(1, 2, 0)


def centres(q: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Link centres ``c_1 .. c_N``, shape ``(samples, N, 2)`` [m]."""
    p = joint_points(q, lengths)
    return 0.5 * (p[:, :-1] + p[:, 1:])


def centre_velocities(q: np.ndarray, dq: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Link-centre velocities, shape ``(samples, N, 2)`` [m/s]."""
    th, dth = q[:, 2:], dq[:, 2:]
    step = lengths * dth  # (s, N)
    nx, ny = -np.sin(th), np.cos(th)
    joint_vx = dq[:, :1] + np.concatenate(
        [np.zeros((q.shape[0], 1)), np.cumsum(step * nx, axis=1)[:, :-1]], axis=1
    )
    joint_vy = dq[:, 1:2] + np.concatenate(
        [np.zeros((q.shape[0], 1)), np.cumsum(step * ny, axis=1)[:, :-1]], axis=1
    )
    return np.stack([joint_vx + 0.5 * step * nx, joint_vy + 0.5 * step * ny], axis=-1)


def centre_of_mass(q: np.ndarray, lengths: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Centre of mass, shape ``(samples, 2)`` [m]."""
    return np.einsum("snk,n->sk", centres(q, lengths), masses) / masses.sum()
