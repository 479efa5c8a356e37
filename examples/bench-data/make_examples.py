"""Regenerate the example bench-data files in this folder (seeded; run from anywhere).

    python examples/bench-data/make_examples.py

The "true" values below are what `undulate characterize` should recover (within its reported
standard errors). They are synthetic: a 30 mm, 2 g joint specimen of a PDMS-like material and a
made-up substrate ("foam mat"), chosen in the range of the paper-estimate parameter set.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from undulate.storage import write_text

HERE = Path(__file__).resolve().parent
SEED = 20230330

# joint specimen
LENGTH_M = 0.03
MASS_KG = 0.002
STIFFNESS_N_M_PER_RAD = 0.02
DAMPING_RATIO = 0.06
# substrate: normal exp_plateau, tangential linear (speeds in m/s)
NORMAL = {"mu0": 0.50, "mu_inf": 0.95, "v_c_m_s": 0.02}
TANGENTIAL = {"mu0": 0.035, "slope_s_per_m": 0.35}
WEIGHT_N = 0.0264 * 9.81  # one link of the default body
SPEEDS_M_S = [0.005, 0.01, 0.02, 0.03, 0.045, 0.06, 0.08, 0.1]


def cantilever(rng: np.random.Generator) -> str:
    slope = 3 * STIFFNESS_N_M_PER_RAD / LENGTH_M**2  # F = 3 k v / l^2
    lines = [
        "# synthetic cantilever test: 3 specimens, 6 loads each (make_examples.py)",
        "force_N,deflection_m,specimen",
    ]
    for name, scale in (("A", 0.97), ("B", 1.0), ("C", 1.03)):  # specimen-to-specimen scatter
        for deflection in np.linspace(0.001, 0.006, 6):
            force = scale * slope * deflection + rng.normal(0.0, 0.004)
            lines.append(f"{force:.5f},{deflection + rng.normal(0.0, 2e-5):.6f},{name}")
    return "\n".join(lines) + "\n"


def free_decay(rng: np.random.Generator) -> str:
    inertia = MASS_KG * LENGTH_M**2 / 3
    omega_n = math.sqrt(STIFFNESS_N_M_PER_RAD / inertia)
    omega_d = omega_n * math.sqrt(1 - DAMPING_RATIO**2)
    t = np.arange(0.0, 0.45, 1 / 1000.0)  # 1000 frames/s high-speed video
    released = t >= 0.02
    tr = np.where(released, t - 0.02, 0.0)
    x = 0.004 * np.exp(-DAMPING_RATIO * omega_n * tr) * np.cos(omega_d * tr)
    x = x + 0.0005 + rng.normal(0.0, 2e-5, t.size)  # rest offset of the tracker, tracking noise
    lines = [
        "# synthetic free-decay trace, tip tracked at 1000 frames/s, released at t = 0.02 s",
        "time_s,displacement_m",
    ]
    lines += [f"{a:.4f},{b:.7f}" for a, b in zip(t, x)]
    return "\n".join(lines) + "\n"


def friction(rng: np.random.Generator, mu_of_v, noise: float, what: str) -> str:
    lines = [f"# synthetic {what} friction test, 4 pulls per speed", "speed_m_s,force_N,weight_N"]
    for v in SPEEDS_M_S:
        for _ in range(4):
            mu = mu_of_v(v) + rng.normal(0.0, noise)
            lines.append(f"{v:g},{mu * WEIGHT_N:.5f},{WEIGHT_N:.5f}")
    return "\n".join(lines) + "\n"


def main() -> None:
    rng = np.random.default_rng(SEED)
    n = NORMAL
    t = TANGENTIAL
    files = {
        "cantilever.csv": cantilever(rng),
        "free_decay.csv": free_decay(rng),
        "friction_normal.csv": friction(
            rng,
            lambda v: n["mu_inf"] - (n["mu_inf"] - n["mu0"]) * math.exp(-v / n["v_c_m_s"]),
            0.02,
            "normal",
        ),
        "friction_tangential.csv": friction(
            rng, lambda v: t["mu0"] + t["slope_s_per_m"] * v, 0.002, "tangential"
        ),
    }
    for name, text in files.items():
        write_text(HERE / name, text)
        print(f"wrote {HERE / name} ({len(text.encode())} bytes)")


if __name__ == "__main__":
    main()
