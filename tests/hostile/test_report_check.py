"""``report --check`` checks every current claim with the claims' own tolerances, against an
expected file that is validated when read; ``report.md`` escapes HTML as ``index.html`` does.

Before the fix ``--check`` passed with an expected file whose ``claims`` was empty, lacked a
claim, set ``check_tolerance: 1e9`` or held ``our_value: NaN``; a non-numeric value was a
traceback; ``report.md`` kept raw ``<script>`` text (issue 22)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from undulate.errors import StorageError
from undulate.report import claims as claims_mod
from undulate.report.spec import load_claims

from .support import files, refused

HOSTILE = '<script>alert("x")</script><img src=x onerror=alert(1)><!-- c -->'


@pytest.fixture(scope="module")
def current() -> list[dict]:
    """Every shipped claim, evaluated (no tables: no data), one speed claim given a value."""
    records = claims_mod.evaluate_claims(claims=list(load_claims().claims), tables={})
    speed = next(r for r in records if r["test"] == "speed")
    speed["our_value"], speed["holds"] = 20.0, True
    return records


def _expected(tmp_path: Path, records: list[dict], raw: str | None = None) -> Path:
    path = tmp_path / "expected.json"
    path.write_text(raw if raw is not None else json.dumps({"claims": records}))
    return path


def _check(tmp_path, current, expected_records=None, raw=None):
    path = _expected(tmp_path, expected_records or [], raw)
    expected = claims_mod.read_expected(path)
    return claims_mod.check_claims(current=current, expected=expected)[0]


def test_the_check_passes_against_itself(tmp_path, current):
    assert _check(tmp_path, current, copy.deepcopy(current)) == []


def test_an_expected_file_lacking_a_claim_fails_the_check(tmp_path, current):
    expected = copy.deepcopy(current)
    gone = expected.pop(3)
    problems = _check(tmp_path, current, expected)
    assert problems == [
        f"{gone['id']}: evaluated, but not in the expected file (write it again with "
        "--write-expected)"
    ]


def test_the_tolerance_is_the_claims_not_the_expected_files(tmp_path, current):
    expected = copy.deepcopy(current)
    speed = next(r for r in expected if r["our_value"] is not None)
    speed["our_value"] = 21.0  # 5 % away: beyond the speed claims' 1 % check tolerance
    speed["check_tolerance"] = 1e9
    speed["check_tolerance_kind"] = "absolute"
    problems = _check(tmp_path, current, expected)
    assert len(problems) == 1 and "moved from 21 to 20" in problems[0] and "1 %" in problems[0]


@pytest.mark.parametrize(
    "raw,says",
    [
        ('{"claims": []}', "empty"),
        ("{}", "not a list"),
        ("[]", "not a list"),
        ('{"claims": [{"id": "a", "holds": true, "our_value": NaN}]}', "finite number"),
        ('{"claims": [{"id": "a", "holds": true, "our_value": "fast"}]}', "finite number"),
        ('{"claims": [{"id": "a", "holds": true, "our_value": Infinity}]}', "finite number"),
        ('{"claims": [{"id": "a", "holds": "yes"}]}', "holds"),
        ('{"claims": [{"id": "a", "holds": true}, {"id": "a", "holds": true}]}', "twice"),
        ('{"claims": [{"holds": true}]}', "no id"),
        ('{"claims": [{"id": "a", "holds": null, "ours": 5}]}', "ours"),
        ("not json", "not a claims file"),
    ],
)
def test_a_malformed_expected_file_is_refused(tmp_path, raw, says):
    with pytest.raises(StorageError, match="not a claims file") as err:
        claims_mod.read_expected(_expected(tmp_path, [], raw))
    assert says in str(err.value)


def test_report_check_refuses_a_malformed_expected_file_before_anything_else(tmp_path):
    bad = _expected(tmp_path, [], '{"claims": [{"id": "a", "holds": true, "our_value": NaN}]}')
    before = files(tmp_path)
    line = refused(
        "report", "--studies", tmp_path / "none", "--check", bad, "--out", tmp_path / "r"
    )
    assert "finite number" in line
    assert files(tmp_path) == before


def test_a_corrupt_reproduce_record_is_one_line(tmp_path):
    studies = tmp_path / "studies"
    studies.mkdir()
    for text in ("{}", "[1]", '{"manifest": 5, "studies": []}', "\x00\x01"):
        (studies / "reproduce.json").write_text(text)
        before = files(tmp_path)
        refused("report", "--studies", studies, "--out", tmp_path / "r")
        assert files(tmp_path) == before


def test_report_md_escapes_html_from_the_claims_and_the_manifest(current):
    from undulate.report.figures import Section
    from undulate.report.markdown import report_md

    record = {**current[0], "statement": HOSTILE, "note": HOSTILE, "id": HOSTILE, "ours": HOSTILE}
    sections = [Section("s", HOSTILE, HOSTILE, [], [record])]
    params = {
        "name": HOSTILE,
        "kind": HOSTILE,
        "counts": {HOSTILE: 1},
        "notes": [HOSTILE],
        "values": [
            {"group": HOSTILE, "name": HOSTILE, "value": HOSTILE, "unit": HOSTILE, "tag": HOSTILE}
        ],
    }
    compared = [{"label": HOSTILE, "parameter_set": {"name": HOSTILE}, "claims": [record]}]
    record["_compare"] = [{"ours": HOSTILE, "verdict": "holds"}]
    md = report_md(HOSTILE, params, {}, sections, compared)
    for tag in ("<script", "<img", "<!--", "</script"):
        assert tag not in md
    assert "&lt;script>" in md
    # plain comparisons stay readable
    assert report_md("k1 <= k2 > k3", params, {}, [], []).startswith("# k1 <= k2 > k3")
