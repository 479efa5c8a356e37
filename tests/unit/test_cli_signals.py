"""Ctrl-C and SIGTERM while the program starts (undulate.cli.signals): held only in the
``undulate`` program itself, released by every command as it starts. (The program killed in its
first second is tests/integration/test_group_sigterm.py.)"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import typer.main

from undulate.cli import app, signals
from undulate.cli.support import reports_errors

ROOT = Path(__file__).resolve().parents[2]
PY = "/venv/bin/python"


@pytest.mark.parametrize(
    ("argv", "program"),
    [
        ([PY, "/venv/bin/undulate", "sweep"], True),  # the console script
        ([PY, "-m", "undulate.cli", "sweep"], True),
        ([PY, "-X", "importtime", "-u", "-m", "undulate.cli"], True),
        ([PY, "-m", "pytest", "-k", "undulate.cli"], False),
        ([PY, "/venv/bin/pytest", "tests"], False),
        ([PY, "-c", "from multiprocessing.spawn import spawn_main; spawn_main()"], False),
        ([PY, "-m", "loky.backend.popen_loky_posix", "--process-name", "x"], False),
        ([PY, "-m", "distributed.cli.dask_worker", "tcp://h:1"], False),
        ([PY], False),
    ],
)
def test_only_the_program_itself_holds_signals(argv, program):
    assert signals.is_the_program(argv) is program


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code],
        check=False,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_importing_the_cli_elsewhere_leaves_the_signals_alone():
    done = _run(
        "import signal, undulate.cli\n"
        "print(signal.getsignal(signal.SIGTERM) is signal.SIG_DFL)\n"
        "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)\n"
    )
    assert done.stdout.split() == ["True", "True"], done


def test_a_held_signal_is_raised_when_the_command_starts():
    done = _run(
        "import os, signal\n"
        "from undulate.cli import signals\n"
        "signals.hold()\n"
        "os.kill(os.getpid(), signal.SIGTERM)\n"
        "print('alive')\n"
        "try:\n"
        "    signals.start_command()\n"
        "except signals.HeldInterrupt:\n"
        "    print('interrupted as the command started')\n"
        "signals.start_command()  # once only: nothing is held any more\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "except KeyboardInterrupt:\n"
        "    print('SIGTERM is Ctrl-C in the command')\n"
    )
    assert done.returncode == 0, done
    assert done.stdout.split("\n")[:3] == [
        "alive",
        "interrupted as the command started",
        "SIGTERM is Ctrl-C in the command",
    ], done


def _commands(command: Any, ctx: Any):
    if hasattr(command, "list_commands"):  # a group (typer's click, maybe not this click)
        for name in command.list_commands(ctx):
            yield from _commands(command.get_command(ctx, name), ctx)
    else:
        yield command


def test_every_command_starts_through_reports_errors():
    """A command that did not would run with Ctrl-C and SIGTERM held, deaf to both."""
    root = typer.main.get_command(app)
    wrapper = reports_errors(lambda: None).__code__
    commands = list(_commands(root, typer.Context(root)))
    assert len(commands) > 15
    for command in commands:
        chain, f = [], command.callback
        while f is not None:  # typer's own wrapper, then ours, then the command
            chain.append(f.__code__)
            f = getattr(f, "__wrapped__", None)
        assert wrapper in chain, command.name
