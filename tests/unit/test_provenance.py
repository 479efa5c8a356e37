"""provenance.json says whether the installed versions are the locked ones."""

from __future__ import annotations

from importlib import resources

from undulate import provenance

LOCK = """# header comment
# python: 3.11.7
numpy==2.4.6
PyYAML==6.0.4
typing_extensions==4.16.0
pytest==9.2.0
"""


def test_parse_lock_reads_pins_with_canonical_names_and_the_python_line():
    pins, python = provenance.parse_lock(LOCK)
    assert pins == {
        "numpy": "2.4.6",
        "pyyaml": "6.0.4",
        "typing-extensions": "4.16.0",
        "pytest": "9.2.0",
    }
    assert python == "3.11.7"


def test_lock_status_matches_when_installed_versions_are_the_locked_ones():
    installed = {"numpy": "2.4.6", "pyyaml": "6.0.4", "typing-extensions": "4.16.0", "x": "1"}
    status = provenance.lock_status(lock_text=LOCK, installed=installed, required=["numpy"])
    assert status["matches"] is True
    assert status["differs"] == {}
    assert status["not_installed"] == ["pytest"]  # a test tool absent from a plain install


def test_lock_status_names_every_package_whose_version_differs():
    installed = {"numpy": "2.4.5", "pyyaml": "6.0.4", "typing-extensions": "4.16.0"}
    status = provenance.lock_status(lock_text=LOCK, installed=installed, required=["numpy"])
    assert status["matches"] is False
    assert status["differs"] == {"numpy": {"locked": "2.4.6", "installed": "2.4.5"}}


def test_only_the_runtime_dependencies_count_not_pip_setuptools_or_the_test_tools():
    lock = LOCK + "pip==26.3\nsetuptools==84.2.1\n"
    installed = {
        "numpy": "2.4.6",
        "pyyaml": "6.0.4",
        "typing-extensions": "4.16.0",
        "pip": "24.0",  # the README's pip recipe: whatever pip and setuptools the venv has
        "setuptools": "70.0",
        "pytest": "8.0",  # another test tool's version
    }
    status = provenance.lock_status(
        lock_text=lock,
        installed=installed,
        required=["numpy", "pyyaml"],
        runtime={"numpy", "pyyaml", "typing-extensions"},
    )
    assert status["matches"] is True and status["differs"] == {}
    assert sorted(status["differs_not_runtime"]) == ["pip", "pytest", "setuptools"]
    installed["typing-extensions"] = "4.0"  # needed by a runtime dependency: it counts
    status = provenance.lock_status(
        lock_text=lock,
        installed=installed,
        required=["numpy", "pyyaml"],
        runtime={"numpy", "pyyaml", "typing-extensions"},
    )
    assert status["matches"] is False and list(status["differs"]) == ["typing-extensions"]


def test_the_runtime_closure_follows_the_installed_metadata_without_extras_or_tools():
    closure = provenance.runtime_closure(provenance.runtime_requirements())
    assert {"numba", "llvmlite", "pandas", "pydantic", "pydantic-core"} <= closure
    assert not {"pip", "setuptools", "pytest", "hypothesis", "ruff"} & closure


def test_lock_status_does_not_match_when_a_runtime_dependency_is_missing_or_unlocked():
    installed = {"pyyaml": "6.0.4", "scipy": "1.0"}
    status = provenance.lock_status(
        lock_text=LOCK, installed=installed, required=["numpy", "scipy"]
    )
    assert status["matches"] is False
    assert status["required_not_installed_or_not_locked"] == ["numpy", "scipy"]


def test_the_shipped_lock_is_package_data_and_pins_every_runtime_dependency():
    lock = resources.files("undulate") / provenance.LOCK_FILE
    pins, python = provenance.parse_lock(lock.read_text())
    assert python is not None
    required = provenance.runtime_requirements()
    assert "numba" in required
    assert [name for name in required if name not in pins] == []
    for tool in ("pip", "setuptools", "wheel"):  # the bootstrap pins these too
        assert tool in pins


def test_provenance_record_carries_the_lock_status():
    record = provenance.describe(command=["x"], config_hash="h", integrator="i", started="s")
    assert record["lock"]["available"] is True
    assert set(record["lock"]) >= {"matches", "differs", "not_installed", "python"}
