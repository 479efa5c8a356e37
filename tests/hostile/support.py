"""What the hostile-input tests share: one CLI call in-process, the check that a refusal is one
``error:`` line with exit status 2, and a record of the files under a folder (to assert that
nothing was written outside the command's own folder)."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from tests.integration.helpers import SHORT  # the shortest protocol (re-exported)
from undulate.cli import app

__all__ = ["SHORT", "files", "new_files_outside", "refused", "run"]


def run(*args: str) -> tuple[int, str]:
    """Run the command line in-process: its exit code and output (stdout and stderr)."""
    result = CliRunner().invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception  # a traceback: let pytest show it
    return result.exit_code, result.output


def refused(*args: str) -> str:
    """The error of a command that must refuse its input with exit status 2, as one line.

    One ``error:`` line; a config error is the project's one error in its usual form, a heading
    ``error: invalid configuration (<file>):`` and one indented ``field: problem`` line per
    problem (the returned line joins them)."""
    code, output = run(*args)
    lines = output.strip().splitlines()
    assert code == 2, f"exit {code}, expected 2:\n{output}"
    assert lines and lines[0].startswith("error: "), f"not an error line:\n{output}"
    config_error = lines[0].startswith("error: invalid configuration") and lines[0].endswith(":")
    if config_error:
        assert len(lines) >= 2 and all(x.startswith("  ") for x in lines[1:]), output
    else:
        assert len(lines) == 1, f"not one error line:\n{output}"
    return " ".join(x.strip() for x in lines)


def files(root: Path) -> set[Path]:
    """Every file (and symlink) under ``root``."""
    return {p for p in Path(root).rglob("*") if not p.is_dir()}


def new_files_outside(root: Path, before: set[Path], *allowed: Path) -> set[Path]:
    """Files under ``root`` that were not in ``before`` and lie in none of ``allowed``."""
    return {p for p in files(root) - before if not any(p.is_relative_to(a) for a in allowed)}
