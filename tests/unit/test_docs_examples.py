"""The command examples of the README and docs/ survive zsh: an argument with brackets or a
star (a YAML list, a wildcard path) is quoted, since zsh takes it for a file pattern."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# an option's value written as PATH=VALUE, up to the next space or backtick
ARGUMENT = re.compile(r"(?:--set|--vary|--grid|-s)\s+([^\s`|]+)")


def unquoted_patterns(text: str) -> list[str]:
    return [
        a
        for a in ARGUMENT.findall(text)
        if re.search(r"[][*?]", a)
        and not a.startswith(("'", '"'))
        and "=" in a
        and not a.split("=")[0].isupper()  # a synopsis (PATH=LOW:HIGH[:log]), not an example
    ]


def test_the_check_finds_an_unquoted_list_and_accepts_a_quoted_one():
    assert unquoted_patterns("$ undulate simulate --set joints=[3,5,4]") == ["joints=[3,5,4]"]
    assert unquoted_patterns("$ undulate simulate --set 'joints=[3,5,4]'") == []
    assert unquoted_patterns("--vary 'joints.*.stiffness_N_m_per_rad=1e-3:1:log'") == []


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_examples_quote_their_patterns(path):
    assert unquoted_patterns(path.read_text()) == []
