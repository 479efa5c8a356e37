"""``make test`` draws the same hypothesis examples on every run; ``make fuzz`` draws new ones, and
FUZZ_FACTOR times as many.

The probe is a real property test (a float printed by Python reads back from YAML as the same
float); when ``UNDULATE_DRAW_LOG`` names a file it also writes every example it is given there,
so two runs in fresh interpreters can be compared example by example.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import FUZZ_FACTOR
from undulate import config as cfg

ROOT = Path(__file__).resolve().parents[2]
LOG_ENV = "UNDULATE_DRAW_LOG"
PROBE_EXAMPLES = 30


@settings(max_examples=PROBE_EXAMPLES, deadline=None)
@given(
    # a field-like name (not a YAML 1.1 boolean such as "no" or "on")
    key=st.from_regex(r"[a-z]{1,8}_[a-z0-9_]{0,8}", fullmatch=True),
    value=st.floats(allow_nan=False, allow_infinity=False),
)
def test_yaml_reads_back_python_floats(key, value):
    log = os.environ.get(LOG_ENV)
    if log:
        with open(log, "a") as f:
            f.write(f"{key!r} {value!r}\n")
    assert cfg.parse_yaml(f"{key}: {value!r}") == {key: value}


def _draws(tmp_path: Path, name: str, profile: str | None) -> list[str]:
    """Run the probe in a fresh interpreter, as ``make test`` would, and return its examples."""
    log = tmp_path / f"{name}.log"
    env = {k: v for k, v in os.environ.items() if k != "UNDULATE_HYPOTHESIS_PROFILE"}
    env[LOG_ENV] = str(log)
    if profile is not None:
        env["UNDULATE_HYPOTHESIS_PROFILE"] = profile
    node = f"{Path(__file__).relative_to(ROOT)}::test_yaml_reads_back_python_floats"
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", node],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return log.read_text().splitlines()


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_default_profile_draws_the_same_examples_every_run(tmp_path):
    first = _draws(tmp_path, "first", None)
    second = _draws(tmp_path, "second", None)
    assert len(first) == PROBE_EXAMPLES
    assert first == second
    # the fuzz profile is random and scaled: its examples differ from the fixed ones, which also
    # shows that the comparison above can tell two runs apart
    fuzz = _draws(tmp_path, "fuzz", "fuzz")
    assert len(fuzz) == FUZZ_FACTOR * PROBE_EXAMPLES
    assert fuzz[:PROBE_EXAMPLES] != first
