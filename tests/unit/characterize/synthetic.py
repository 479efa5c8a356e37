"""Synthetic bench data made from known parameters plus seeded noise (no measurements)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from undulate import characterize as ch

# a 30 mm, 2 g PDMS-like joint specimen (docs/parameters.md)
LENGTH_M, MASS_KG, K_TRUE = 0.03, 0.002, 0.02
INERTIA = MASS_KG * LENGTH_M**2 / 3
SPEEDS = np.array([0.005, 0.01, 0.02, 0.03, 0.045, 0.06, 0.08, 0.1])
EXP_NORMAL = {"mu0": 0.45, "mu_inf": 0.85, "v_c_m_s": 0.02}
LINEAR_T = {"mu0": 0.03, "slope_s_per_m": 0.3}


def cantilever(seed: int, noise_N: float, k=K_TRUE, specimens=("A", "B", "C"), scales=None):
    rng = np.random.default_rng(seed)
    scales = scales or [1.0] * len(specimens)
    v = np.tile(np.linspace(0.001, 0.006, 6), len(specimens))
    labels = np.repeat(np.array(specimens), 6)
    slope = 3 * k / LENGTH_M**2
    f = np.repeat(scales, 6) * slope * v + rng.normal(0.0, noise_N, v.size)
    return f, v, labels


def free_decay(seed: int, noise: float, zeta=0.06, fs=1000.0, duration=0.5, offset=3e-4, hold=0.0):
    rng = np.random.default_rng(seed)
    wn = math.sqrt(K_TRUE / INERTIA)
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0.0, duration, 1 / fs)
    tr = np.clip(t - hold, 0.0, None)
    with np.errstate(under="ignore"):
        x = 0.004 * np.exp(-zeta * wn * tr) * np.cos(wd * tr)
    return t, x + offset + rng.normal(0.0, noise, t.size), wd


def pulls(seed: int, law: str, params: dict, noise: float, reps: int = 4, speeds=SPEEDS):
    rng = np.random.default_rng(seed)
    v = np.repeat(speeds, reps)
    return v, np.abs(ch.law_mu(law, params, v) + rng.normal(0.0, noise, v.size))


def write_csv(path: Path, header: str, rows) -> Path:
    path.write_text(header + "\n" + "\n".join(",".join(str(c) for c in r) for r in rows) + "\n")
    return path
