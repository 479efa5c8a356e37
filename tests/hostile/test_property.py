"""Property tests over the path-like and size-like inputs of the commands: drawn names (in
configs and ``--name``), ``--out`` paths and sizes (``--popsize``, ``--samples``, ``--budget``,
seeds, fit starts and profile points, grid specs, animation frames and pixels). Every draw ends
in exit 0 or exit 2 with one error (the project's one ``error:`` line, or click's usage error
for a value its option type refuses), never a traceback, and never a file outside the folder
the command was given. Derandomized in ``make test``, random in ``make fuzz`` (conftest.py)."""

from __future__ import annotations

import json
import os
import shutil
import uuid
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from undulate import config as cfg
from undulate.errors import ConfigError

from .support import SHORT, files, run

PROPERTY = settings(
    max_examples=30,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
ROOT = Path(__file__).resolve().parents[2]
# names and path parts as someone else might write them: separators, dots, NUL, unicode
NAME_CHARS = st.sampled_from([*"aZ09._-/\\ \x00:*?<>|~$'\"", "..", "\u00e9", "\u202e"])
NAMES = st.one_of(
    st.lists(NAME_CHARS, max_size=12).map("".join),
    st.text(max_size=70),
    st.sampled_from(["../../x", "/etc/passwd", "..", ".", "a" * 64, "a" * 65, "ok_name"]),
)
HUGE = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, 2, 10**4, 10**6 + 1, 10**7, 2**30, 2**31, 2**32, 2**63, -1, -5]),
)


def _one_error(code: int, output: str) -> None:
    """Exit 0, or exit 2 with one error: an ``error:`` line (a config error may list its
    problems on indented lines), or click's usage error ending in one ``Error:`` line."""
    assert "Traceback" not in output, output
    assert code in (0, 2), f"exit {code}:\n{output}"
    if code == 0:
        return
    lines = [line for line in output.strip().splitlines() if line.strip()]
    if lines and lines[0].startswith("Usage:"):
        assert lines[-1].startswith("Error: ") and sum(x.startswith("Error") for x in lines) == 1
        return
    errors = [line for line in lines if line.startswith("error: ")]
    assert len(errors) == 1 and lines[-1] is not None, output
    start = lines.index(errors[0])
    assert all(x.startswith("  ") for x in lines[start + 1 :]), output


def _fresh(tmp_path: Path) -> tuple[Path, Path]:
    """A new command folder per example (hypothesis reuses tmp_path) and the files already
    under tmp_path."""
    cmd = tmp_path / f"cmd-{uuid.uuid4().hex[:8]}"
    cmd.mkdir()
    return cmd, files(tmp_path)


@PROPERTY
@given(name=NAMES)
def test_a_name_is_accepted_only_as_one_safe_path_component(name):
    doc = {**cfg.read_yaml(ROOT / "configs/substrates/cardboard.yaml"), "name": name}
    try:
        sub = cfg.validate(cfg.Substrate, doc, source="(drawn)")
    except ConfigError as exc:
        assert len(str(exc).splitlines()) == 2 and "name" in str(exc)
        return
    assert Path(sub.name).name == sub.name and ".." not in sub.name and "/" not in sub.name
    assert not os.path.isabs(sub.name) and sub.name.isascii() and "\x00" not in sub.name


STIFFNESS_CSV = "force_N,deflection_m\n0.01,0.001\n0.02,0.002\n0.03,0.0031\n"


@PROPERTY
@given(
    name=st.one_of(st.none(), NAMES),
    out=st.lists(NAMES, min_size=1, max_size=3),
    length=st.one_of(st.sampled_from(["0.03", "0", "-1", "nan", "inf", "1e308", "1e-320"])),
)
def test_characterize_writes_only_into_its_out_folder(tmp_path, name, out, length):
    cmd, before = _fresh(tmp_path)
    data = cmd / "data.csv"
    data.write_text(STIFFNESS_CSV)
    # the folder named is the user's choice: its parts never climb out of cmd here, so that
    # "outside cmd" can only be the command's doing
    parts = [c for p in out for c in p.split("/") if c not in ("", ".", "..")] or ["o"]
    if any("\x00" in p for p in parts):
        target = str(cmd) + "/" + "/".join(parts)  # a NUL in a path is refused, not a crash
    else:
        target = str(cmd.joinpath(*parts))
    args = ["characterize", "stiffness", data, "--length", length, "--out", target]
    code, output = run(*args, *([] if name is None else ["--name", name]))
    _one_error(code, output)
    new = files(tmp_path) - before - {data}
    if "\x00" not in target:
        allowed = Path(os.path.normpath(target))
        assert all(p.is_relative_to(allowed) for p in new), (new, allowed)
    assert all(p.is_relative_to(cmd) for p in new), new
    shutil.rmtree(cmd)


SIZE_COMMANDS = {
    "optimize --popsize": ["optimize", "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1:log"],
    "optimize --budget": ["optimize", "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1:log"],
    "optimize --seed": ["optimize", "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1:log"],
    "sensitivity --samples": ["sensitivity", "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1"],
    "sensitivity --seed": ["sensitivity", "--vary", "joints.0.stiffness_N_m_per_rad=1e-3:1"],
    "calibrate --n-starts": ["calibrate"],
    "calibrate --profile-points": ["calibrate"],
    "calibrate --seed": ["calibrate"],
}
TARGETS = """observations:
  - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 10.0, sigma_mm_s: 1.0}
parameters:
  - {name: mu_t, paths: [substrate.tangential.mu_inf], low: 0.02, high: 0.2, scale: log}
"""


def _valid_and_costly(option: str, value: int) -> bool:
    """A draw the command would accept and then run (the valid region has its own tests)."""
    limits = {
        "--popsize": (2, 10_000),
        "--budget": (1, 10**6),
        "--seed": (0, 2**32 - 2),
        "--samples": (2, 10**6 // 2),
        "--n-starts": (1, 1000),
        "--profile-points": (2, 1000),
    }
    low, high = limits[option]
    return low <= value <= high


@PROPERTY
@given(which=st.sampled_from(sorted(SIZE_COMMANDS)), value=HUGE)
def test_a_size_out_of_bounds_is_one_error_before_any_run(tmp_path, which, value):
    option = which.split(" ")[1]
    if _valid_and_costly(option, value):
        value = -value - 1 if value > 0 else 2**62  # keep to refusals: no run in a property
    cmd, before = _fresh(tmp_path)
    args = [*SIZE_COMMANDS[which], *SHORT, option, str(value), "--out", cmd / "out"]
    if args[0] == "calibrate":
        (cmd / "t.yaml").write_text(TARGETS)
        args += ["--targets", cmd / "t.yaml"]
    code, output = run(*args)
    _one_error(code, output)
    assert code == 2
    assert files(tmp_path) - before <= {cmd / "t.yaml"}  # refused before writing anything
    shutil.rmtree(cmd)


GRID_NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["1e-320", "5e-324", "1e308", "-0", "0", "1e9", "1000000000", "x", ""]),
    st.integers(min_value=-(10**12), max_value=10**12).map(str),
)


@PROPERTY
@given(
    form=st.sampled_from(["log:{a}:{b}:{c}", "{a}:{b}:{c}", "{a},{b},{c}", "log:{a}:{b}"]),
    a=GRID_NUMBERS,
    b=GRID_NUMBERS,
    c=GRID_NUMBERS,
)
def test_a_grid_spec_is_counted_and_checked_before_anything_runs(tmp_path, form, a, b, c):
    cmd, before = _fresh(tmp_path)
    spec = form.format(a=a, b=b, c=c)
    # a second axis that no experiment accepts: a valid first axis is refused there, so
    # nothing runs; what is tested is that the first axis never crashes or builds too much
    args = ["sweep", *SHORT, "--grid", f"gravity_m_s2={spec}", "--grid", "no.such.field=1,2"]
    code, output = run(*args, "--out", cmd / "out")
    _one_error(code, output)
    assert code == 2
    assert files(tmp_path) == before
    shutil.rmtree(cmd)


def _fake_run(folder: Path) -> Path:
    run_dir = folder / "run"
    run_dir.mkdir()
    cols = {"time_s": [0.0, 0.1, 0.2], "x_com_m": [0.0] * 3, "y_com_m": [0.0] * 3}
    cols.update({f"x_c{i}_m": [0.0] * 3 for i in range(3)})
    cols.update({f"x_p{j}_m": [0.01 * j] * 3 for j in range(4)})
    cols.update({f"y_p{j}_m": [0.0] * 3 for j in range(4)})
    pd.DataFrame(cols).to_parquet(run_dir / "trajectory.parquet")
    metrics = {"metrics": {"period_s": 1.0, "speed_mm_s": 1.0}}
    (run_dir / "summary.json").write_text(json.dumps(metrics))
    return run_dir


SMALL_OR_HUGE = st.one_of(st.integers(min_value=-5, max_value=130), HUGE)


@PROPERTY
@given(frames=SMALL_OR_HUGE, width=SMALL_OR_HUGE, height=SMALL_OR_HUGE, fps=SMALL_OR_HUGE)
def test_animate_sizes_are_bounded(tmp_path, frames, width, height, fps):
    cmd, _ = _fresh(tmp_path)
    run_dir = _fake_run(cmd)
    inputs = files(tmp_path)
    args = ["animate", run_dir, "--frames", frames, "--width", width, "--height", height]
    code, output = run(*args, "--fps", fps)
    _one_error(code, output)
    new = files(tmp_path) - inputs
    if code == 0:
        assert new == {run_dir / "animation.gif"}
    else:
        assert not new
    shutil.rmtree(cmd)


@pytest.mark.parametrize("value", ["-1", "0", "1e9", "abc"])
def test_the_property_helper_accepts_click_usage_errors(value):
    code, output = run("animate", "nowhere", "--frames", value)
    _one_error(code, output)
    assert code == 2
