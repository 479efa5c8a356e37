"""Ctrl-C and SIGTERM from the first moment of the ``undulate`` program.

Python handles SIGTERM by dying (exit -15) until someone installs a handler, and importing the
commands takes about a second; a SIGTERM sent to the whole process group then (as ``timeout``
and Slurm send it) ended the program without its one line and exit status 130. So while the
program starts, both signals are *held*: recorded, not acted on. When a command starts
(:func:`start_command`, called by :func:`undulate.cli.support.reports_errors`) a held signal
becomes a KeyboardInterrupt at once, and from then on SIGTERM raises KeyboardInterrupt as Ctrl-C
does; the sweeps narrow that further (:class:`undulate.sweeps.execution.Interrupts`).

This module imports nothing of undulate, so it can run before everything else. Holding starts
only in the ``undulate`` program itself (the console script or ``python -m undulate.cli``), never
in another program that imports :mod:`undulate.cli` (pytest, a notebook).
"""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_held: list[int] = []  # signals received while holding
_state = {"holding": False}


def _hold(signum: int, frame: Any) -> None:
    _held.append(signum)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def is_the_program(argv: list[str] | None = None) -> bool:
    """Whether this process was started as the ``undulate`` program: its interpreter's own
    command line (``sys.orig_argv``, or ``argv``) runs the console script or ``-m
    undulate.cli``. Not a process that imports :mod:`undulate.cli` (pytest, a notebook), nor a
    worker process started by multiprocessing, loky or dask (their command line is their own,
    though ``sys.argv`` may be copied from the parent)."""
    args = iter((sys.orig_argv if argv is None else argv)[1:])
    for arg in args:
        if arg == "-m":
            return next(args, "") == "undulate.cli"
        if arg == "-c":
            return False
        if arg in ("-X", "-W", "--check-hash-based-pycs"):  # an option with a value
            next(args, None)
        elif not arg.startswith("-"):  # the script
            return Path(arg).stem == "undulate"
    return False


def hold() -> None:
    """Hold SIGINT and SIGTERM until :func:`start_command` (only from the main thread)."""
    if _state["holding"] or threading.current_thread() is not threading.main_thread():
        return
    for s in SIGNALS:
        signal.signal(s, _hold)
    _state["holding"] = True


def start_command() -> None:
    """A command starts: SIGINT and SIGTERM raise KeyboardInterrupt from now on, and one held
    since the program started raises it now. Does nothing where nothing was held (a command run
    in-process by a test)."""
    if not _state["holding"]:
        return
    for s in SIGNALS:
        signal.signal(s, _interrupt)
    _state["holding"] = False
    if _held:
        _held.clear()
        raise HeldInterrupt


class HeldInterrupt(KeyboardInterrupt):
    """Ctrl-C or SIGTERM that arrived while the program started, before a command ran."""
