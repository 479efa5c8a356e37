"""Regenerate the synthetic example trials of examples/tracks/ (docs/experiments.md).

    python examples/tracks/make_synthetic.py

Runs the default experiment (configs/experiments/simulate.yaml, about 5 s once compiled) and
films the last 5.2 drive periods of its link centres with the synthetic cameras of
``undulate.tracks.synthetic.EXAMPLE_TRIALS`` (noise, dropped frames, tilted camera, pixel
scale). The files are synthetic: not measurements of a robot.
"""

from __future__ import annotations

import math
from pathlib import Path

from undulate import config as cfg
from undulate.runs import trajectory_frame
from undulate.simulation import simulate
from undulate.tracks.synthetic import write_example_set

HERE = Path(__file__).resolve().parent


def main() -> None:
    experiment = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
    frame = trajectory_frame(simulate(experiment))
    period = 2.0 * math.pi / experiment.actuation.omega_rad_s
    for path in write_example_set(HERE, frame, period):
        print(f"{path.relative_to(HERE.parent.parent)}  {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
