"""How paths are shown to a user: relative to the working directory when they are under it.

Every message and printed report names files through :func:`display_path`, so a path reads the
same everywhere (``results/simulate/...``, not ``/home/me/project/results/simulate/...``) and a
name that is not valid UTF-8 is shown with its bytes escaped instead of crashing the print.
"""

from __future__ import annotations

import os
from pathlib import Path


def relative_to_cwd(path: str | Path) -> Path:
    """``path`` relative to the working directory if it lies under it, else as given.

    Symlinks are not resolved (the path keeps meaning what the user typed), so the result names
    the same file from the same working directory.
    """
    path = Path(path)
    try:
        cwd = Path.cwd()
    except OSError:  # the working directory was deleted
        return path
    absolute = Path(os.path.abspath(path))
    if absolute == cwd:
        return Path(".")
    if absolute.is_relative_to(cwd):
        return absolute.relative_to(cwd)
    return path


def printable(text: str) -> str:
    r"""``text`` with undecodable file-name bytes written as ``\xff`` (safe to print)."""
    return os.fsencode(text).decode("utf-8", "backslashreplace")


def display_path(path: str | Path) -> str:
    """The path as messages and reports show it: relative under the cwd, printable."""
    return printable(str(relative_to_cwd(path)))
