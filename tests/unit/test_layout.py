"""The runtime package stands alone: nothing in undulate/ reaches into the test suite."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "undulate"


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_no_module_of_the_package_imports_or_loads_the_tests():
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                # a path into the tests ("tests" / "x.py", "tests/x.py"), not prose in a docstring
                names = ["tests"] if re.fullmatch(r"tests(/\S+\.py)?", node.value) else []
            else:
                continue
            if any(n == "tests" or n.startswith("tests.") for n in names):
                offenders.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    assert offenders == []
