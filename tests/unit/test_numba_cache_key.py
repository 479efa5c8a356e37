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
