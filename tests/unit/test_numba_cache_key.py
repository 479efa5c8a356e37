"""The numba cache folder is named by every file the compiled code depends on."""

from __future__ import annotations

import shutil
from pathlib import Path

import undulate.physics as physics


def _copy_package(tmp_path: Path) -> Path:
    src = Path(physics.__file__).parent
    for pattern in ("*.py", "*.json"):
        for path in src.glob(pattern):
            shutil.copy(path, tmp_path / path.name)
    return tmp_path


def test_cache_key_changes_with_a_kernel_source_and_with_the_tableaux_data(tmp_path, monkeypatch):
    folder = _copy_package(tmp_path)
    monkeypatch.setattr(physics, "__file__", str(folder / "__init__.py"))
    before = physics.source_digest()
    assert physics.source_digest() == before  # stable while nothing changes

    data = folder / "tableaux.json"
    data.write_text(data.read_text() + "\n")
    after_data = physics.source_digest()
    assert after_data != before

    rhs = folder / "rhs.py"
    rhs.write_text(rhs.read_text() + "\n# edited\n")
    assert physics.source_digest() != after_data


def test_the_run_digest_covers_the_stop_rule_and_the_period_loop_but_not_the_numba_folder(
    tmp_path, monkeypatch
):
    from undulate import digest

    copies = []
    for path in digest.RUN_MODULES:
        shutil.copy(path, tmp_path / path.name)
        copies.append(tmp_path / path.name)
    monkeypatch.setattr(digest, "RUN_MODULES", tuple(copies))
    kernel, run = physics.source_digest(), digest.physics_digest()
    assert digest.kernel_digest() == kernel  # the numba folder's name is the kernel's digest
    assert run != kernel
    for copy in copies:  # assemble.py, simulation.py, steady.py: each one is in the digest
        copy.write_text(copy.read_text() + "\n# edited\n")
        assert digest.physics_digest() != run
        run = digest.physics_digest()
        assert physics.source_digest() == kernel  # the compiled kernel stays valid
