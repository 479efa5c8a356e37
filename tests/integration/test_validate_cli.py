"""``undulate validate``: bad input is one error line and exit status 2, before any run."""

from __future__ import annotations

from typer.testing import CliRunner

from undulate.cli import app


def invoke(*args: object):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_bad_setting_under_test_is_one_line_exit_2(tmp_path):
    out = tmp_path / "v"
    result = invoke("validate", "--quick", "--out", out, "--set", "solver.rtol=7")
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: invalid configuration (--set, case ")
    assert "rtol" in result.output and "Traceback" not in result.output
    assert not out.exists()  # refused before any run or folder


def test_output_folder_that_is_a_file_is_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    result = invoke("validate", "--quick", "--out", blocker)
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: ") and len(result.output.splitlines()) == 1
