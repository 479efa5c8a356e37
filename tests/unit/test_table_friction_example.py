"""The documented example of a tabulated (measured-style) friction law loads and runs."""

from __future__ import annotations

import math
from pathlib import Path

from undulate import config as cfg
from undulate import friction_laws

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "substrates" / "table_friction.yaml"


def test_table_friction_example_loads_and_runs():
    from undulate.metrics import compute_metrics
    from undulate.simulation import simulate

    exp = cfg.load_config(
        cfg.Experiment,
        cfg.CONFIG_ROOT / "experiments" / "simulate.yaml",
        [
            f"substrate={EXAMPLE.as_posix()}",
            "protocol.stop=fixed",
            "protocol.n_periods=3",
            "protocol.n_avg=2",
            "protocol.samples_per_period=40",
        ],
    )
    assert exp.substrate.name == "table_friction"
    for law in (exp.substrate.normal, exp.substrate.tangential):
        assert isinstance(law, cfg.TableLaw) and len(law.speed_m_s) == len(law.mu) >= 5
    assert friction_laws.mu_max(exp.substrate.normal) == max(exp.substrate.normal.mu)
    metrics = compute_metrics(simulate(exp), exp)
    assert math.isfinite(metrics.speed_mm_s) and metrics.speed_mm_s > 0.0


def test_the_readme_shows_the_example():
    readme = (ROOT / "README.md").read_text()
    assert "examples/substrates/table_friction.yaml" in readme and "law: table" in readme
