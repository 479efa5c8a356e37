"""Config input that used to crash, hang or pass silently: each is now one line, exit status 2."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.integration.helpers import FEW_PERIODS
from undulate import config as cfg
from undulate.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "configs" / "experiments"
SMALL = ["--set", "materials=[1,5]", *FEW_PERIODS]


def _invoke(*args: str) -> tuple[int, str]:
    from undulate.cli import app

    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.output


def _one_error_line(output: str) -> str:
    lines = [ln for ln in output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), output
    assert "Traceback" not in output
    return lines[0]


@pytest.mark.parametrize(
    "content, problem",
    [
        (b"x: \xff\n", "not UTF-8 text (byte 0xff at offset 3)"),
        ("x: 1\n".encode("utf-16"), "the file is UTF-16"),
    ],
    ids=["latin1-byte", "utf16"],
)
def test_config_file_that_is_not_utf8_is_one_line(tmp_path, content, problem):
    path = tmp_path / "b.yaml"
    path.write_bytes(content)
    code, output = _invoke("simulate", "--config", str(path), "--out", str(tmp_path / "run"))
    assert code == 2
    line = _one_error_line(output)
    assert str(path) in line and problem in line and "UTF-8" in line, line


def test_set_value_nested_500_deep_is_one_line(tmp_path):
    value = "[" * 500 + "]" * 500
    code, output = _invoke("simulate", "--set", f"x={value}", "--out", str(tmp_path / "run"))
    assert code == 2
    line = _one_error_line(output)
    assert line.startswith("error: --set 'x=[[[") and "nested deeper than 100 levels" in line
    assert len(line) < 200, line


def test_file_nested_500_deep_names_file_and_line(tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("x: " + "[" * 500 + "]" * 500 + "\n")
    with pytest.raises(ConfigError, match=r"deep.yaml: line 1: nested deeper than 100 levels"):
        cfg.read_yaml(path)


def _laughs(levels: int) -> str:
    lines = ['a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    return "\n".join(lines) + "\n"


def test_billion_laughs_fails_within_a_second(tmp_path):
    # in a child with 1 GiB of address space and a timeout: the old loader expanded the
    # aliases (over 30 s and 2.2 GB) before anything looked at the document
    path = tmp_path / "laughs.yaml"
    path.write_text(_laughs(9))
    code = (
        "import resource, sys, time\n"
        "resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))\n"
        "from undulate import config\n"
        "start = time.perf_counter()\n"
        "try:\n"
        "    config.read_yaml(sys.argv[1])\n"
        "except config.ConfigError as exc:\n"
        "    print(f'{time.perf_counter() - start:.3f}', exc)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(path)],
        check=False,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr[-2000:]
    elapsed, _, message = done.stdout.strip().partition(" ")
    assert float(elapsed) < 1.0, done.stdout
    assert "expands to more than 100000 values" in message and "laughs.yaml" in message


def test_self_referencing_anchor_is_one_line(tmp_path):
    code, output = _invoke("simulate", "--set", "x=&a [*a]", "--out", str(tmp_path / "run"))
    assert code == 2
    assert "an anchor refers to itself" in _one_error_line(output)


def test_document_size_is_capped(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("# padding\n" * (cfg.MAX_DOCUMENT_BYTES // 10 + 1))
    with pytest.raises(ConfigError, match=r"big.yaml: larger than 262144 bytes"):
        cfg.read_yaml(path)
    with pytest.raises(ConfigError, match=r"longer than 262144 characters"):
        cfg.parse_override("x=" + "1" * (cfg.MAX_DOCUMENT_BYTES + 1))


# --------------------------------------------------------------------------- repeated inputs
def test_duplicate_key_names_the_key_and_both_lines(tmp_path):
    src = (EXPERIMENTS / "sweep_stiffness.yaml").read_text()
    assert "materials: [1, 2, 3, 4, 5]" in src
    path = tmp_path / "dup.yaml"
    path.write_text(src.replace("materials: [1, 2, 3, 4, 5]", "materials: [1]\nmaterials: [1, 5]"))
    first = src.splitlines().index(
        next(ln for ln in src.splitlines() if ln.startswith("materials"))
    )
    code, output = _invoke("sweep-stiffness", "--config", str(path), "--out", str(tmp_path / "o"))
    assert code == 2
    line = _one_error_line(output)
    assert f"duplicate key 'materials' at lines {first + 1} and {first + 2}" in line, line


def test_duplicate_nested_key_is_refused_but_merge_keys_still_override():
    with pytest.raises(yaml_error()) as info:
        cfg.parse_yaml("solver:\n  rtol: 1e-6\n  atol: 1e-9\n  rtol: 1e-8\n")
    assert "duplicate key 'rtol' at lines 2 and 4" in str(info.value)
    doc = cfg.parse_yaml("base: &b {rtol: 1e-6, atol: 1e-9}\nsolver: {<<: *b, rtol: 1e-8}\n")
    assert doc["solver"] == {"rtol": 1e-8, "atol": 1e-9}


def yaml_error() -> type[Exception]:
    import yaml

    return yaml.YAMLError


def test_repeated_substrate_option_is_refused_before_any_work(tmp_path):
    out = tmp_path / "sweep"
    code, output = _invoke(
        "sweep-stiffness", *SMALL, "-s", "cardboard", "-s", "cardboard", "--out", str(out)
    )
    assert code == 2
    assert "'cardboard' is selected twice" in _one_error_line(output)
    assert not out.exists()


def test_repeated_substrate_at_library_level():
    sweep = cfg.load_config(cfg.StiffnessSweep, EXPERIMENTS / "sweep_stiffness.yaml")
    with pytest.raises(ConfigError, match="'panel' is selected twice"):
        sweep.select_substrates(["panel", "cloth", "panel"])
    assert [s.name for s in sweep.select_substrates(["panel", "cloth"]).substrates] == [
        "panel",
        "cloth",
    ]


@pytest.mark.parametrize(
    "config, override, field, problem",
    [
        (
            "sweep_stiffness",
            "materials=[3, 1, pdms]",
            "materials",
            "item 2 repeats item 0 (pdms)",
        ),
        (
            "sweep_frequency",
            "joint_sets=[[1, 1, 1], [3, 5, 4], [dragon_skin_10, 1, 1]]",
            "joint_sets",
            "item 2 repeats item 0 (dragon_skin_10, dragon_skin_10, dragon_skin_10)",
        ),
        (
            "sweep_frequency",
            "substrates=[panel, cloth, panel]",
            "substrates",
            "substrate 'panel' is given twice (items 0 and 2)",
        ),
    ],
)
def test_repeated_grid_entries_are_refused(config, override, field, problem):
    model = cfg.StiffnessSweep if config == "sweep_stiffness" else cfg.FrequencySweep
    start = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        cfg.load_config(model, EXPERIMENTS / f"{config}.yaml", [override])
    lines = [ln.strip() for ln in str(info.value).splitlines()[1:] if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"{field}: {problem}"), str(info.value)
    assert time.perf_counter() - start < 2.0
