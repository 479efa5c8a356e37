"""The example notebook (examples/notebook.py, a jupytext script) converted and executed in a
kernel of this venv's python, in tmp_path: no cell errors, its tables have the columns the text
promises, its figures are drawn, and it writes nothing outside tmp_path."""

from __future__ import annotations

import json
import sys

import pytest

from .helpers import ROOT

NOTEBOOK = ROOT / "examples" / "notebook.py"
KERNEL = "undulate-test"


@pytest.fixture
def kernel_env(tmp_path, monkeypatch):
    """A kernelspec of this python (sys.executable) found first on JUPYTER_PATH, and every
    folder jupyter and IPython write to moved under tmp_path."""
    spec = tmp_path / "jupyter" / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    (spec / "kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": KERNEL, "language": "python"})
    )
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("JUPYTER_DATA_DIR", str(tmp_path / "jupyter-data"))
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "jupyter-runtime"))
    monkeypatch.setenv("JUPYTER_CONFIG_DIR", str(tmp_path / "jupyter-config"))
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    return tmp_path


def _source_tree() -> set[str]:
    """The files of the checkout where a stray relative path would land (its top level,
    examples/ and results/)."""
    top = {p.name for p in ROOT.iterdir()}
    inside = {str(p) for d in ("examples", "results") for p in (ROOT / d).rglob("*")}
    return top | inside


def _cell(nb, tag: str):
    (cell,) = [c for c in nb.cells if tag in c.get("metadata", {}).get("tags", [])]
    return cell


def _text(cell) -> str:
    return "".join(
        out.get("data", {}).get("text/plain", "") for out in cell.outputs if "data" in out
    )


@pytest.mark.slow
def test_the_notebook_runs_and_shows_its_tables_and_figures(kernel_env):
    import jupytext
    from nbclient import NotebookClient

    work = kernel_env / "work"
    work.mkdir()
    before = _source_tree()
    nb = jupytext.read(NOTEBOOK)
    # nbclient raises CellExecutionError (the cell and its traceback) at the first failing cell
    NotebookClient(
        nb, timeout=600, kernel_name=KERNEL, resources={"metadata": {"path": str(work)}}
    ).execute()

    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.get("execution_count") for c in code)
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]

    frequency = _text(_cell(nb, "frequency-table"))
    for column in ("combination", "omega_rad_s", "status", "speed_mm_s", "cost_of_transport"):
        assert column in frequency
    assert "(3,3,3)" in frequency and "30.0" in frequency
    stiffness = _text(_cell(nb, "stiffness-table"))
    for column in ("k1_label", "k3_label", "speed_mm_s"):
        assert column in stiffness
    assert "['points', 'summary']" in "".join(
        o.get("text", "") for o in _cell(nb, "read-back").outputs
    )
    assert "speed_mm_s" in _text(_cell(nb, "metrics"))
    for tag in ("body-wave", "paths", "com-path"):
        assert any("image/png" in o.get("data", {}) for o in _cell(nb, tag).outputs), tag

    # everything it wrote is under its working folder (the two sweep folders)
    written = {p.relative_to(work).parts[0] for p in work.rglob("*")}
    assert written == {"notebook-results"}
    assert {p.name for p in (work / "notebook-results").iterdir()} == {"frequency", "stiffness"}
    assert _source_tree() == before
