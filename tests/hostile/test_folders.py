"""Study folders from elsewhere, or of another kind: every command checks a folder's identity
before it writes, writes only its own files, and leaves a manifest that ``undulate show``
describes (issue 21 point 6, issue 22 "Data loss and mixing").

Each case of the issue is a test here; each failed before the manifests (shown in the closing
note of the change).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

from tests.integration.helpers import ROOT, SHORT, run_cli, settling
from tests.integration.paper_study import write_reduced_studies
from undulate import storage

BENCH = ROOT / "examples" / "bench-data"
TRACKS = ROOT / "examples" / "tracks"
TWO_POINTS = ["--grid", "actuation.omega_rad_s=10:20:10", "-s", "cardboard", "-j", "1"]
SECOND_AXIS = ["--grid", "substrate.eps_m2_s2=log:1e-4:1e-2:2"]
TARGETS = (
    "observations:\n"
    "  - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 20, sigma_mm_s: 1}\n"
    "  - {kind: speed, substrate: cardboard, joints: [1, 1, 1], value_mm_s: 10, sigma_mm_s: 1}\n"
)
MU = "substrate.tangential.mu_inf=0.02:0.2:log"
QUICK_FIT = ["--n-starts", "1", "--max-nfev", "2", "--no-profiles", "-j", "1"]


def one_error_line(code: int, output: str) -> str:
    """Exit status 2 and exactly one ``error:`` line, no traceback."""
    assert code == 2, output
    assert "Traceback" not in output
    lines = output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), output
    return lines[0]


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones aside) and the sha256 of its bytes."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.name.startswith(".")
    }


def simulate(out: Path) -> Path:
    code, output = run_cli("simulate", *SHORT, "--out", str(out))
    assert code == 0, output
    return out


def sweep(out: Path, *extra: str) -> tuple[int, str]:
    return run_cli("sweep", *SHORT, *TWO_POINTS, *extra, "--out", str(out))


def optimize_args(seed: int = 0) -> list[str]:
    return [
        "optimize",
        *SHORT,
        "--vary",
        "joints.0.stiffness_N_m_per_rad=1e-3:1:log",
        "--budget",
        "2",
        "--popsize",
        "2",
        "--seed",
        str(seed),
        "--allow-unconverged",
        "--no-snap",
        "-j",
        "1",
    ]


def calibrate_args(targets: Path, *fit: str) -> list[str]:
    fits = [a for f in fit for a in ("--fit", f)]
    return ["calibrate", "--targets", str(targets), *fits, *SHORT, *QUICK_FIT]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    """One simulate run folder, copied by the tests that aim a command at it."""
    return simulate(tmp_path_factory.mktemp("sim") / "run")


def copy_of(folder: Path, tmp_path: Path) -> Path:
    target = tmp_path / folder.name
    shutil.copytree(folder, target)
    return target


# --------------------------------------------------------------------------- the cases
@pytest.mark.slow
def test_report_out_a_folder_of_other_files_is_refused_before_it_prunes_figures(paper, tmp_path):
    site = tmp_path / "site"
    (site / "figures").mkdir(parents=True)
    (site / "figures" / "mine.png").write_bytes(b"\x89PNG my figure")
    (site / "notes.md").write_text("my notes")
    before = snapshot(site)
    line = one_error_line(
        *run_cli("report", "--studies", str(paper["studies"]), "--out", str(site))
    )
    assert "did not write" in line and "site" in line
    assert snapshot(site) == before


def test_animate_never_overwrites_a_file_of_the_run(run_folder, tmp_path):
    run = copy_of(run_folder, tmp_path)
    before = snapshot(run)
    for target in ("trajectory.parquet", "summary.json", "paths.png"):
        line = one_error_line(*run_cli("animate", str(run), "--out", str(run / target)))
        assert ".gif" in line
    assert snapshot(run) == before


def test_animate_into_a_run_folder_is_listed_in_its_manifest(run_folder, tmp_path):
    run = copy_of(run_folder, tmp_path)
    code, output = run_cli("animate", str(run), "--frames", "3", "--width", "64", "--height", "48")
    assert code == 0, output
    manifest = storage.read_manifest(run)
    assert manifest.kind == "simulate" and manifest.additions["animate"].files == ["animation.gif"]
    code, shown = run_cli("show", str(run))
    assert code == 0 and "added        by animate" in shown and "animation.gif" in shown


@pytest.mark.parametrize("command", ["sweep", "optimize", "reproduce"])
def test_a_study_aimed_at_a_simulate_folder_is_refused_and_writes_nothing(
    command, run_folder, tmp_path
):
    run = copy_of(run_folder, tmp_path)
    before = snapshot(run)
    if command == "sweep":
        result = sweep(run)
    elif command == "optimize":
        result = run_cli(*optimize_args(), "--out", str(run))
    else:
        manifest = write_reduced_studies(tmp_path / "configs")
        result = run_cli(
            "reproduce",
            "--studies",
            str(manifest),
            "--only",
            "fig08",
            "-j",
            "1",
            "--out",
            str(run),
        )
    line = one_error_line(*result)
    assert "is a simulate folder" in line
    assert snapshot(run) == before


def test_calibrate_out_a_sweep_folder_is_refused_and_writes_nothing(tmp_path):
    out = tmp_path / "sweep"
    assert sweep(out)[0] == 0
    targets = tmp_path / "targets.yaml"
    targets.write_text(TARGETS)
    before = snapshot(out)
    line = one_error_line(*run_cli(*calibrate_args(targets, MU), "--out", str(out)))
    assert "is a sweep folder" in line
    assert snapshot(out) == before


def test_a_calibrate_rerun_with_another_problem_leaves_no_file_of_the_old_fit(tmp_path):
    targets = tmp_path / "targets.yaml"
    targets.write_text(TARGETS)
    out = tmp_path / "fit"
    code, output = run_cli(*calibrate_args(targets, MU), "--out", str(out))
    assert code == 0, output
    assert (out / "configs" / "substrates" / "cardboard.yaml").is_file()
    code, output = run_cli(
        *calibrate_args(targets, "actuation.omega_rad_s=5:30"), "--out", str(out)
    )
    assert code == 0, output
    calibrated = sorted(p.relative_to(out).as_posix() for p in out.glob("configs/*/*.yaml"))
    assert calibrated == ["configs/actuation/default.yaml"]
    fit = json.loads((out / "fit.json").read_text())
    assert [p["name"] for p in fit["alternatives"][0]["parameters"]] == ["actuation.omega_rad_s"]


def test_two_substrate_files_of_one_name_are_refused_before_any_run(tmp_path):
    shipped = ROOT / "configs" / "substrates" / "cardboard.yaml"
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        shutil.copyfile(shipped, tmp_path / folder / "cardboard.yaml")
    targets = tmp_path / "targets.yaml"
    targets.write_text(
        "observations:\n"
        f"  - {{kind: speed, substrate: {tmp_path / 'a' / 'cardboard.yaml'}, joints: [3, 5, 4],"
        " value_mm_s: 20, sigma_mm_s: 1}\n"
        f"  - {{kind: speed, substrate: {tmp_path / 'b' / 'cardboard.yaml'}, joints: [3, 5, 4],"
        " value_mm_s: 10, sigma_mm_s: 1}\n"
    )
    out = tmp_path / "fit"
    line = one_error_line(*run_cli(*calibrate_args(targets, MU), "--out", str(out)))
    assert "cardboard.yaml" in line and "different names" in line
    assert not out.exists()


def test_optimize_with_a_new_seed_is_refused_before_it_rewrites_study_yaml(tmp_path):
    out = tmp_path / "opt"
    code, output = run_cli(*optimize_args(seed=0), "--out", str(out))
    assert code == 0, output
    before = snapshot(out)
    line = one_error_line(*run_cli(*optimize_args(seed=1), "--out", str(out)))
    assert "another optimisation" in line
    assert snapshot(out) == before


def test_a_one_axis_rerun_of_sweep_leaves_no_heat_map_of_the_two_axis_grid(tmp_path):
    out = tmp_path / "s"
    code, output = sweep(out, *SECOND_AXIS)
    assert code == 0, output
    assert (out / "heatmap_cardboard.png").is_file()
    code, output = sweep(out)
    assert code == 0, output
    assert not (out / "heatmap_cardboard.png").exists()
    assert (out / "speed_vs_field.png").is_file()
    assert "heatmap_cardboard.png" not in storage.read_manifest(out).files


def test_a_one_axis_rerun_of_a_sweep_written_before_manifests_leaves_no_heat_map(tmp_path):
    out = tmp_path / "s"
    assert sweep(out, *SECOND_AXIS)[0] == 0
    (out / "manifest.json").unlink()  # as written before manifests: its table lists its figures
    assert sweep(out)[0] == 0
    assert not (out / "heatmap_cardboard.png").exists()


# --------------------------------------------------------------------------- folder identity
def test_every_study_command_refuses_a_folder_of_foreign_files(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    targets = tmp_path / "targets.yaml"
    targets.write_text(TARGETS)
    commands = {
        "sweep": ["sweep", *SHORT, *TWO_POINTS],
        "optimize": optimize_args(),
        "calibrate": calibrate_args(targets, MU),
        "characterize": [
            "characterize",
            "stiffness",
            str(BENCH / "cantilever.csv"),
            "--length",
            "0.03",
        ],
    }
    for name, args in commands.items():
        line = one_error_line(*run_cli(*args, "--out", str(mine)))
        assert "did not write" in line and "thesis.tex" in line, name
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.tex"]


def test_a_damaged_or_hostile_manifest_is_refused_in_one_line(run_folder, tmp_path):
    good = json.loads((run_folder / "manifest.json").read_text())
    outside = json.dumps({**good, "files": ["../../etc/passwd"]}).encode()
    newer = json.dumps({**good, "format_version": 99}).encode()
    cases = {
        "not json": b"{bad",
        "a list": b"[1, 2]",
        "another kind": json.dumps({"format": "undulate-folder", "kind": "rm -rf"}).encode(),
        "outside": outside,
        "newer": newer,
        "huge": b" " * (storage.MANIFEST_MAX_BYTES + 1),
    }
    for name, content in cases.items():
        run = tmp_path / name.replace(" ", "_")
        shutil.copytree(run_folder, run)
        (run / "manifest.json").write_bytes(content)
        line = one_error_line(*run_cli("show", str(run)))
        assert "manifest.json" in line, (name, line)
        before = snapshot(run)
        one_error_line(*sweep(run))  # and no command writes into it
        assert snapshot(run) == before


def test_a_stale_file_listed_by_a_hostile_manifest_outside_the_folder_is_never_removed(tmp_path):
    out = tmp_path / "s"
    assert sweep(out)[0] == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    doc = json.loads((out / "manifest.json").read_text())
    doc["files"].append("../victim.txt")
    (out / "manifest.json").write_text(json.dumps(doc))
    one_error_line(*sweep(out))
    assert victim.read_text() == "precious"


def test_an_interrupted_or_failed_command_says_so_in_its_manifest(tmp_path):
    out = tmp_path / "opt"
    code, output = run_cli(
        *optimize_args(), "--max-torque", "1e-12", "--out", str(out)
    )  # no feasible design: the study fails after its runs
    assert code == 2, output
    manifest = storage.read_manifest(out)
    assert manifest.kind == "optimize" and manifest.status == "failed"
    assert "no feasible design" in manifest.message
    code, shown = run_cli("show", str(out))
    assert code == 0 and "optimize (failed: no feasible design" in shown, shown


def test_a_legacy_folder_is_recognised_by_its_files_and_resumed(tmp_path):
    out = tmp_path / "s"
    assert sweep(out)[0] == 0
    (out / "manifest.json").unlink()  # as written before manifests
    assert storage.folder_kind(out) == "sweep"
    code, shown = run_cli("show", str(out))
    assert code == 0 and "sweep        2 points" in shown, shown
    line = one_error_line(*run_cli(*optimize_args(), "--out", str(out)))
    assert "is a sweep folder" in line
    code, output = sweep(out)
    assert code == 0 and "computed 0, reused 2" in output, output
    assert storage.read_manifest(out).status == "finished"


# --------------------------------------------------------------------------- show, every kind
@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """The reduced paper studies, reproduced and reported once (``slow`` tests only)."""
    root = tmp_path_factory.mktemp("paper")
    manifest = write_reduced_studies(root / "configs")
    studies, report = root / "studies", root / "report"
    code, output = run_cli(
        "reproduce", "--studies", str(manifest), "-j", "1", "--out", str(studies)
    )
    assert code == 0, output
    code, output = run_cli("report", "--studies", str(studies), "--out", str(report))
    assert code == 0, output
    return {"studies": studies, "report": report}


@pytest.fixture(scope="module")
def folders(tmp_path_factory, run_folder) -> dict[str, Path]:
    """A small finished folder of every kind but reproduce and report (a trial of a shipped
    synthetic export, compared with the simulate run)."""
    root = tmp_path_factory.mktemp("kinds")
    targets = root / "targets.yaml"
    targets.write_text(TARGETS)
    made = {"simulate": run_folder}
    commands = {
        "sweep": ["sweep", *SHORT, *TWO_POINTS],
        "sweep-stiffness": [
            "sweep-stiffness",
            *settling(0.1),  # converged points: show names the best one
            "--set",
            "materials=[1, 5]",
            "-s",
            "cardboard",
            "-j",
            "1",
        ],
        "sweep-frequency": [
            "sweep-frequency",
            *SHORT,
            "--set",
            "joint_sets=[[1, 1, 1]]",
            "--set",
            "omega.stop_rad_s=2",
            "-s",
            "cardboard",
            "-j",
            "1",
        ],
        "characterize": [
            "characterize",
            "stiffness",
            str(BENCH / "cantilever.csv"),
            "--length",
            "0.03",
        ],
        "calibrate": calibrate_args(targets, MU),
        "optimize": optimize_args(),
        "sensitivity": [
            "sensitivity",
            *SHORT,
            "--vary",
            "actuation.waveform.beta=1.5:6:log",
            "--samples",
            "2",
            "--output",
            "speed_mm_s",
            "-j",
            "1",
        ],
        "trial": [
            "track",
            "import",
            str(TRACKS / "kinovea_trial1.csv"),
            "--spec",
            str(TRACKS / "kinovea.yaml"),
        ],
        "compare": ["compare", str(root / "trial"), str(run_folder)],
    }
    for kind, args in commands.items():
        code, output = run_cli(*args, "--out", str(root / kind))
        assert code == 0, (kind, output)
        made[kind] = root / kind
    return made


SAYS = {
    "simulate": ["speed", "substrate cardboard"],
    "sweep": ["sweep        2 points"],
    "sweep-stiffness": ["sweep        8 points", "best         cardboard"],
    "sweep-frequency": ["sweep        "],
    "characterize": ["result       k = ", "cantilever.yaml"],
    "calibrate": [
        "calibrated   (single model)",
        "parameter    substrate.tangential.mu_inf = ",
        "configs/substrates",
    ],
    "optimize": ["optimize     speed: 2 evaluations", "optimum      best: "],
    "sensitivity": ["sensitivity  morris: 4 runs", "ranking      speed_mm_s: actuation"],
    "trial": [
        "trial        kinovea_trial1.csv (kinovea export, sha256 ",
        "markers      5 tail to head: m1 (c1),",
        "frames       209 at 100 Hz",
        "speed        19.91 ± 0.064 mm/s over 5 periods",
        "stride       7.978 ± 0.026 mm, Froude",
        "amplitudes   c1 1.58 ± ",
    ],
    "compare": ["compares     trial ", "largest |z|  amplitude_c"],
}
RESULT_FILE = {
    "simulate": "summary.json",
    "sweep": "points.parquet",
    "sweep-stiffness": "points.parquet",
    "sweep-frequency": "points.parquet",
    "characterize": "fit.json",
    "calibrate": "fit.json",
    "optimize": "best.json",
    "sensitivity": "sensitivity.json",
    "trial": "summary.json",
    "compare": "compare.json",
}


@pytest.mark.parametrize("kind", list(SAYS))
def test_show_describes_a_finished_folder_of_every_kind(folders, kind, tmp_path):
    code, shown = run_cli("show", str(folders[kind]))
    assert code == 0, shown
    assert f"kind         {kind} (finished)" in shown
    for text in SAYS[kind]:
        assert text in shown, (text, shown)
    assert "unfinished" not in shown and "corrupt" not in shown and "INCOMPLETE" not in shown


@pytest.mark.parametrize("kind", list(RESULT_FILE))
def test_show_calls_a_finished_folder_that_lost_its_result_damaged(folders, kind, tmp_path):
    damaged = copy_of(folders[kind], tmp_path)
    (damaged / RESULT_FILE[kind]).unlink()
    line = one_error_line(*run_cli("show", str(damaged)))
    assert "damaged" in line and RESULT_FILE[kind] in line


@pytest.mark.parametrize(
    "kind", ["calibrate", "optimize", "sensitivity", "characterize", "trial", "compare"]
)
def test_show_calls_a_result_file_that_does_not_parse_corrupt(folders, kind, tmp_path):
    damaged = copy_of(folders[kind], tmp_path)
    (damaged / RESULT_FILE[kind]).write_text("{}")
    line = one_error_line(*run_cli("show", str(damaged)))
    assert RESULT_FILE[kind] in line


def test_reach_adds_to_a_sweep_folder_and_nothing_else(folders, tmp_path):
    targets = tmp_path / "order.yaml"
    targets.write_text(
        "observations:\n"
        "  - {kind: order, substrate: cardboard, faster: [3, 5, 4], than: [[1, 1, 1]],"
        " sigma_mm_s: 1}\n"
    )
    fit = copy_of(folders["calibrate"], tmp_path)
    before = snapshot(fit)
    line = one_error_line(*run_cli("reach", str(fit), "-t", str(targets)))
    assert "is a calibrate folder" in line
    assert snapshot(fit) == before


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["reproduce", "report"])
def test_show_describes_reproduce_and_report_folders(paper, kind):
    folder = paper["studies"] if kind == "reproduce" else paper["report"]
    code, shown = run_cli("show", str(folder))
    assert code == 0, shown
    assert f"kind         {kind} (finished)" in shown and "made None" not in shown
    if kind == "reproduce":
        assert "study        fig08 (stiffness-sweep)" in shown or "study        fig08" in shown
        code, study = run_cli("show", str(folder / "fig10"))
        assert code == 0 and "kind         sweep-stiffness (finished)" in study, study
    else:
        assert "claims" in shown and "hold" in shown


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kind", "result"), [("reproduce", "reproduce.json"), ("report", "claims.json")]
)
def test_show_calls_a_reproduce_or_report_folder_that_lost_its_record_damaged(
    paper, kind, result, tmp_path
):
    damaged = copy_of(paper["studies"] if kind == "reproduce" else paper["report"], tmp_path)
    (damaged / result).unlink()
    line = one_error_line(*run_cli("show", str(damaged)))
    assert "damaged" in line and result in line


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kind", "says"), [("reproduce", "study        fig08"), ("report", "claims")]
)
def test_show_describes_reproduce_and_report_folders_written_before_manifests(
    paper, kind, says, tmp_path
):
    legacy = copy_of(paper["studies"] if kind == "reproduce" else paper["report"], tmp_path)
    (legacy / "manifest.json").unlink()
    code, shown = run_cli("show", str(legacy))
    assert code == 0, shown
    assert f"kind         {kind} (written before manifests" in shown and says in shown
    assert "made None" not in shown and "not an undulate run folder" not in shown
