"""The built wheel is the complete program: installed outside the source tree, it simulates,
sweeps and characterises from any folder.

The wheel is built from a copy of the sources without network (the locked setuptools of the test
environment, no build isolation) and installed with ``--no-deps`` into a fresh virtual
environment whose only link to the test environment is a ``.pth`` line naming its site-packages:
the dependencies are found there, while that folder's own ``.pth`` files (among them the editable
finder that maps ``undulate`` to this checkout) are not processed, so ``import undulate`` can only
find the wheel. Every command runs in a temporary working directory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
# the steady-state stop, short and inside a loose budget: the default body is converged (the
# estimate counts the present drift over 75 periods, so 12 periods meet only a loose budget)
SHORT = [
    *("--set", "protocol.min_periods=5", "--set", "protocol.max_periods=12"),
    *("--set", "protocol.n_avg=2", "--set", "protocol.steady_rtol=0.1"),
]
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


def _run(cmd: list[str | Path], cwd: Path, env: dict[str, str], timeout: float = 600.0):
    proc = subprocess.run(
        [str(c) for c in cmd],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert proc.returncode == 0, f"{cmd} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _build_wheel(tmp: Path) -> Path:
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    for name in ("undulate", "configs"):
        shutil.copytree(ROOT / name, src / name, ignore=IGNORE)
    dist = tmp / "dist"
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--wheel-dir",
            dist,
            src,
        ],
        cwd=tmp,
        env=dict(os.environ),
    )
    (wheel,) = dist.glob("undulate-*.whl")
    return wheel


def test_pyproject_lists_every_package_under_undulate():
    listed = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    found = {
        ".".join(p.parent.relative_to(ROOT).parts)
        for p in (ROOT / "undulate").rglob("__init__.py")
        if "__pycache__" not in p.parts
    }
    # the folders of data files, listed so that setuptools does not warn it would ignore them:
    # each file's folder, up to its first part that is not a Python name (paper-calibrated)
    data = {"undulate.report.templates"}
    for f in (ROOT / "configs").rglob("*"):
        if f.is_file() and f.parent != ROOT / "configs":
            parts = f.parent.relative_to(ROOT).parts
            n = next((i for i, part in enumerate(parts) if not part.isidentifier()), len(parts))
            data.add(".".join(("undulate", *parts[:n])))
    assert found | {"undulate.configs"} | data == set(listed)


@pytest.mark.slow
def test_wheel_installed_outside_the_tree_simulates_sweeps_and_characterizes(tmp_path):
    wheel = _build_wheel(tmp_path)
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    shipped = {
        "undulate/configs/" + p.relative_to(ROOT / "configs").as_posix()
        for p in (ROOT / "configs").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    assert shipped - names == set(), "shipped configs missing from the wheel"
    assert "undulate/requirements.lock" in names
    # developer tools stay in the source tree
    assert not any(n.startswith(("tests/", "benchmarks/")) for n in names)
    assert "undulate/bench.py" not in names

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp_path, env=dict(os.environ))
    python = venv / "bin" / "python"
    site = Path(
        subprocess.check_output(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], text=True
        ).strip()
    )
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "undulate_test_dependencies.pth").write_text("\n".join(sorted(deps)) + "\n")
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "UNDULATE_CONFIG_DIR", "VIRTUAL_ENV", "PYTHONHOME")
    }
    env["MPLBACKEND"] = "Agg"
    work = tmp_path / "work"
    work.mkdir()
    _run(
        [python, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", wheel],
        cwd=work,
        env=env,
    )

    where = _run(
        [
            python,
            "-c",
            "import json, sys, undulate, undulate.config as c; print(json.dumps({"
            "'file': undulate.__file__, 'configs': str(c.CONFIG_ROOT), 'path': sys.path,"
            "'finders': [repr(f) for f in sys.meta_path]}))",
        ],
        cwd=work,
        env=env,
    )
    info = json.loads(where.stdout)
    assert Path(info["file"]).is_relative_to(site), info["file"]
    assert Path(info["configs"]).is_relative_to(site), info["configs"]
    assert not any("editable" in f.lower() for f in info["finders"]), info["finders"]
    # the source tree is not on the path; only the dependency folders of the test venv are
    in_tree = {p for p in info["path"] if p and Path(p).resolve().is_relative_to(ROOT)}
    assert in_tree <= {str(Path(d).resolve()) for d in deps} | deps, in_tree

    undulate = venv / "bin" / "undulate"
    _run([undulate, "simulate", *SHORT, "--out", "sim"], cwd=work, env=env)
    summary = json.loads((work / "sim" / "summary.json").read_text())
    assert summary["status"] == "ok"
    lock = json.loads((work / "sim" / "provenance.json").read_text())["lock"]
    assert lock["available"] is True  # the lock travels with the wheel

    _run(
        [
            undulate,
            "sweep-stiffness",
            "--substrate",
            "cardboard",
            "--n-jobs",
            "1",
            *SHORT,
            "--set",
            "body.n_links=3",
            "--set",
            "materials=[1,5]",
            "--out",
            "sweep",
        ],
        cwd=work,
        env=env,
    )
    points = pd.read_parquet(work / "sweep" / "points.parquet")
    assert len(points) == 2
    assert set(points["status"]) <= {"ok", "not_converged"}

    shutil.copytree(ROOT / "examples" / "bench-data", work / "bench-data")
    _run(
        [
            undulate,
            "characterize",
            "stiffness",
            "bench-data/cantilever.csv",
            "--length",
            "0.03",
            "--name",
            "demo_joint",
            "--out",
            "char",
        ],
        cwd=work,
        env=env,
    )
    assert (work / "char" / "demo_joint.yaml").is_file()
