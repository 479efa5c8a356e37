"""The layering of docs/architecture.md holds: the import-linter contracts of pyproject.toml
pass, every top-level module has a layer, and every import inside a function says why it is
there (``# lazy: <reason>``)."""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import undulate

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = Path(undulate.__file__).parent
LAZY = "# lazy:"


def test_import_contracts_are_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run(
        [str(lint), "--no-cache", "--no-logo"],
        check=False,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


def test_every_top_level_module_has_a_layer():
    """A new module or package cannot escape the layering by being left out of it."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (layers,) = [c["layers"] for c in config["contracts"] if c["type"] == "layers"]
    placed = {m.strip() for layer in layers for m in layer.split("|")}
    found = {
        f"undulate.{p.stem if p.is_file() else p.name}"
        for p in PACKAGE.iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    }
    assert found - placed == set(), "modules without a layer in pyproject.toml"
    assert placed - found == set(), "layers naming modules that do not exist"


def function_imports(source: str) -> list[tuple[int, str]]:
    """The imports inside functions of ``source`` without a ``# lazy: <reason>`` comment on
    their first or last line: (line number, the import's text)."""
    lines = source.splitlines()
    found = set()
    for fn in ast.walk(ast.parse(source)):
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.Import | ast.ImportFrom):
                first, last = lines[node.lineno - 1], lines[node.end_lineno - 1]
                if not any(line.partition(LAZY)[2].strip() for line in (first, last)):
                    found.add((node.lineno, first.strip()))
    return sorted(found)


def test_the_scan_finds_an_unexplained_function_import_and_accepts_an_explained_one():
    source = (
        "def f():\n"
        "    import json\n"
        "    import math  # lazy: optional\n"
        "    from os import (  # lazy: start-up\n"
        "        path,\n"
        "    )\n"
        "    import re  # lazy:\n"
    )
    assert function_imports(source) == [(2, "import json"), (7, "import re  # lazy:")]


def test_every_import_inside_a_function_says_why():
    """Imports belong at module level; one inside a function is there for a cost (matplotlib,
    scipy, numba kernels at CLI start-up) or an optional dependency, and says so."""
    missing = [
        f"{path.relative_to(ROOT)}:{line}: {text}"
        for path in sorted(PACKAGE.rglob("*.py"))
        for line, text in function_imports(path.read_text())
    ]
    assert missing == [], "imports inside functions without '# lazy: <reason>':\n" + "\n".join(
        missing
    )
