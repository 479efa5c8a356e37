"""`undulate characterize` commands: success, and exit code 2 with one error line on bad data."""

from __future__ import annotations

import pytest
import typer
from typer.testing import CliRunner

from tests.unit.characterize.synthetic import (
    EXP_NORMAL,
    K_TRUE,
    LENGTH_M,
    MASS_KG,
    cantilever,
    free_decay,
    pulls,
    write_csv,
)
from undulate.cli.characterize import app

runner = CliRunner()


def _cli(args):
    root = typer.Typer()
    root.add_typer(app, name="characterize")
    return runner.invoke(root, ["characterize", *map(str, args)])


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_cli_commands_succeed(tmp_path):
    f, v, labels = cantilever(13, noise_N=0.003)
    ps = write_csv(tmp_path / "s.csv", "force_N,deflection_m,specimen", zip(f, v, labels))
    r = _cli(["stiffness", ps, "--length", LENGTH_M, "--out", tmp_path / "s"])
    assert r.exit_code == 0, r.output
    assert "k = " in r.stdout and (tmp_path / "s" / "s.yaml").is_file()
    t, x, _ = free_decay(14, noise=2e-5)
    pd_ = write_csv(tmp_path / "d.csv", "time_s,displacement_m", zip(t, x))
    r = _cli(
        [
            "damping",
            pd_,
            "--stiffness",
            K_TRUE,
            "--mass",
            MASS_KG,
            "--length",
            LENGTH_M,
            "--out",
            tmp_path / "d",
        ]
    )
    assert r.exit_code == 0, r.output
    assert "zeta = " in r.stdout
    vv, mu = pulls(15, "exp_plateau", EXP_NORMAL, noise=0.01)
    pf = write_csv(tmp_path / "f.csv", "speed_m_s,mu", zip(vv, mu))
    r = _cli(
        ["friction", pf, "--direction", "normal", "--law", "exp_plateau", "--out", tmp_path / "f"]
    )
    assert r.exit_code == 0, r.output
    assert "chosen: exp_plateau (forced with --law)" in r.stdout


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"\x00\x01\x02garbage\xff",
        b"\xff\xfe\xfd\xfc",
        b"a,b,c\n1,2,3\n",
        b"time_s\nnot,a,number\n",
    ],
)
@pytest.mark.parametrize(
    "command",
    [
        ["stiffness", "--length", "0.03"],
        ["damping", "--stiffness", "0.02", "--mass", "0.002", "--length", "0.03"],
        ["friction", "--direction", "tangential"],
    ],
)
def test_cli_bad_files_exit_2_without_traceback(tmp_path, content, command):
    p = tmp_path / "bad.csv"
    p.write_bytes(content)
    r = _cli([command[0], p, *command[1:], "--out", tmp_path / "o"])
    assert r.exit_code == 2
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert "Traceback" not in r.output
    assert not (tmp_path / "o").exists()


def test_cli_reports_named_missing_columns_and_bad_options(tmp_path):
    p = write_csv(tmp_path / "f.csv", "speed_m_s,force_N", [(0.01, 0.1)])
    r = _cli(["friction", p, "--direction", "normal"])
    assert r.exit_code == 2 and "missing column(s) weight_N" in r.stderr
    r = _cli(["friction", p, "--direction", "sideways"])
    assert r.exit_code == 2 and "Traceback" not in r.output  # click's usage error
    r = _cli(["stiffness", p, "--length", "nan"])
    assert r.exit_code == 2 and "--length must be a positive" in r.stderr
    r = _cli(["stiffness", tmp_path / "missing.csv", "--length", "0.03"])
    assert r.exit_code == 2 and "not found" in r.stderr
