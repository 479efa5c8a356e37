"""`undulate reproduce` and `undulate report` end to end on a reduced copy of the paper's
studies: the report's files, the regression check, the page in a real browser, the animations."""

from __future__ import annotations

import io
import json
import re
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from tests.integration.browser import chromium, open_page
from tests.integration.helpers import run_cli as invoke
from tests.integration.paper_study import write_reduced_studies
from undulate.plots.animation import LINK_COLOUR
from undulate.report.build import build_report
from undulate.report.reproduce import ANIMATION, ANIMATION_OPTIONS, run_studies
from undulate.sweeps.execution import ExecutionSettings

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """The reduced studies, reproduced and reported once for this module."""
    root = tmp_path_factory.mktemp("paper")
    manifest = write_reduced_studies(root / "configs")
    reproduced = run_studies(
        manifest_path=manifest, out_dir=root / "studies", execution=ExecutionSettings(n_jobs=1)
    )
    report = build_report(studies_dir=root / "studies", out_dir=root / "report")
    return {"root": root, "manifest": manifest, "reproduced": reproduced, "report": report}


def test_the_report_writes_every_file_and_each_claim_names_its_rows(paper):
    out = paper["report"].out_dir
    for name in ("index.html", "report.md", "claims.json", "claims.parquet", "provenance.json"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "claims.json").read_text())
    assert doc["summary"]["n_claims"] == len(doc["claims"]) == 35
    frame = pd.read_parquet(out / "claims.parquet")
    assert list(frame["claim"]) == [c["id"] for c in doc["claims"]]
    studies = paper["root"] / "studies"
    evaluated = [c for c in doc["claims"] if c["holds"] is not None]
    assert evaluated, "the reduced study evaluates some claims"
    for c in evaluated:
        assert c["rows"], c["id"]
        points = pd.read_parquet(studies / c["study"] / "points.parquet").set_index("point")
        for ref, digest in zip(c["rows"], c["config_hashes"]):
            study, point = ref.split("/")
            assert study == c["study"] and points.loc[int(point), "config_hash"] == digest
    # claims on the substrates the reduced study leaves out have no data, never a verdict
    cloth = [c for c in doc["claims"] if c["id"].endswith(".cloth")]
    assert cloth and all(c["verdict"] == "no data" for c in cloth)
    md = (out / "report.md").read_text()
    assert "## Figure 10: the stiffness grid" in md and "| claim | source | paper |" in md
    # the header counts each basis apart; every failing claim says why
    assert doc["summary"]["by_basis"] and "independent predictions" in md
    failing = [c["id"] for c in doc["claims"] if c["verdict"] == "fails"]
    assert failing and sorted(doc["why"]) == sorted(failing)
    assert all(f"- `{cid}`: " in md.split("Why they fail:", 1)[-1] or cid in md for cid in failing)


def test_points_shared_between_studies_are_computed_once(paper):
    runs = {r.study.id: r for r in paper["reproduced"].runs}
    assert runs["table1"].n_computed == 0 and runs["false_law"].n_computed == 0
    assert runs["table1"].n_linked == runs["table1"].n_points
    start = time.perf_counter()
    again = run_studies(
        manifest_path=paper["manifest"],
        out_dir=paper["root"] / "studies",
        execution=ExecutionSettings(),
    )
    assert again.n_computed == 0 and time.perf_counter() - start < 30


def test_check_passes_against_itself_and_fails_when_an_expected_claim_flips(paper, tmp_path):
    out, studies = paper["report"].out_dir, paper["root"] / "studies"
    doc = json.loads((out / "claims.json").read_text())
    same = tmp_path / "same.json"
    same.write_text(json.dumps(doc))
    args = ["report", "--studies", str(studies), "--out", str(tmp_path / "r")]
    code, output = invoke(*args, "--check", str(same))
    assert code == 0, output
    assert "every claim as expected" in output

    failing = next(c for c in doc["claims"] if c["holds"] is False)
    failing["holds"] = True  # expected to hold: it does not now
    flipped = tmp_path / "flipped.json"
    flipped.write_text(json.dumps(doc))
    code, output = invoke(*args, "--check", str(flipped))
    assert code == 4, output
    assert f"changed: {failing['id']}: held" in output and "error: 1 claims changed" in output

    doc = json.loads(same.read_text())
    speed = next(c for c in doc["claims"] if c["test"] == "speed" and c["our_value"])
    speed["our_value"] *= 1.05  # beyond its 1 % check tolerance
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(doc))
    code, output = invoke(*args, "--check", str(moved))
    assert code == 4 and f"{speed['id']}: our value moved" in output, output


def test_report_without_reproduced_studies_is_one_line_exit_2(tmp_path):
    code, output = invoke("report", "--studies", str(tmp_path), "--out", str(tmp_path / "r"))
    assert code == 2 and output.startswith("error: ") and "undulate reproduce" in output
    assert len(output.strip().splitlines()) == 1


def test_update_readme_rewrites_only_the_generated_block(paper, tmp_path):
    from undulate.report.build import README_BEGIN, README_END, readme_block

    readme = tmp_path / "README.md"
    readme.write_text(f"intro 12.3 mm/s\n{README_BEGIN}\nstale\n{README_END}\ntail\n")
    code, output = invoke(
        "report",
        "--studies",
        str(paper["root"] / "studies"),
        "--out",
        str(tmp_path / "r"),
        "--update-readme",
        str(readme),
    )
    assert code == 0, output
    doc = json.loads((tmp_path / "r" / "claims.json").read_text())
    assert readme.read_text() == f"intro 12.3 mm/s\n{readme_block(doc['claims'])}\ntail\n"


def _probe(report: Path, tmp_path: Path):
    expression = """JSON.stringify({
        images: [...document.images].map(i => ({w: i.naturalWidth, done: i.complete})),
        claims_rows: document.querySelectorAll('table#claims tr').length,
        counts: [...document.querySelectorAll('#counts li')].map(li => li.textContent),
        verdicts: [...document.querySelectorAll('table#claims td:last-child')]
            .map(t => t.textContent),
        title: document.title,
        robustness: [...document.querySelectorAll('table#claims td.robustness')]
            .map(t => t.textContent),
        claims_wider: document.querySelector('table#claims').scrollWidth
            - document.querySelector('table#claims').clientWidth,
        page_wider: document.documentElement.scrollWidth - window.innerWidth,
        figures: [...document.images].map(img => {
            const shown = img.getBoundingClientRect().width;
            const label = img.closest('label');
            const box = label && label.htmlFor ? document.getElementById(label.htmlFor) : null;
            const zoom = !!(box && box.classList.contains('zoom'));
            let enlarged = shown, closed = shown;
            if (zoom) {
                label.click();  // what a reader does: click the figure ...
                enlarged = img.getBoundingClientRect().width;
                label.click();  // ... and click again to close it
                closed = img.getBoundingClientRect().width;
            }
            return {natural: img.naturalWidth, shown, zoom, enlarged, closed};
        }),
        parameters: [...document.querySelectorAll('#parameters-table tr td:nth-child(2)')]
            .map(td => td.textContent),
        parameter_values: [...document.querySelectorAll('#parameters-table tr td:nth-child(3)')]
            .map(td => td.textContent)})"""
    return open_page(report.as_uri(), expression, tmp_path / "chromium-profile")


@pytest.mark.parametrize("with_robustness", [False, True], ids=["plain", "robustness"])
def test_the_report_renders_in_headless_chromium_with_nothing_from_the_network(
    paper, tmp_path, request, with_robustness
):
    if chromium() is None:
        pytest.skip(
            "chromium is not installed (Debian: apt-get install chromium); .ci/run installs it"
        )
    report_dir = paper["report"].out_dir
    if with_robustness:  # the same page with its robustness column
        robust = request.getfixturevalue("robust")
        report_dir = build_report(
            studies_dir=paper["root"] / "studies", out_dir=tmp_path / "r", robustness=robust
        ).out_dir
    index = report_dir / "index.html"
    page = _probe(index, tmp_path)
    value = json.loads(page.value)
    if with_robustness:  # a cell per claim, each a share or "not judged", none cut off
        assert len(value["robustness"]) == 35 and "not judged" in value["robustness"]
        assert any(
            re.search(r"\(4 samples; fails in \d, open in \d\)$", t) for t in value["robustness"]
        ), value["robustness"]
    else:
        assert value["robustness"] == []
    assert value["claims_wider"] <= 0 and value["page_wider"] <= 0, value
    figures = report_dir / "figures"
    n_figures = len([p for p in figures.iterdir() if p.suffix in (".png", ".gif")])
    assert len(value["images"]) == n_figures >= 5
    assert all(i["done"] and i["w"] > 0 for i in value["images"]), value["images"]
    assert value["claims_rows"] == 1 + 35  # a header and one row per claim
    verdicts = {"holds", "fails", "inconclusive", "no data"}
    assert set(value["verdicts"]) <= verdicts and "holds" in value["verdicts"]
    assert value["counts"] and all(c.startswith("of ") for c in value["counts"])
    # legible: no figure is shown below half its natural width unless a click shows it whole
    for fig in value["figures"]:
        if fig["shown"] < fig["natural"] / 2:
            assert fig["zoom"], fig
        if fig["zoom"]:
            assert fig["enlarged"] >= 0.99 * fig["natural"] and fig["closed"] == fig["shown"], fig
    # every figure can be enlarged, and some are shown below their natural width
    assert all(f["zoom"] for f in value["figures"])
    assert any(f["enlarged"] > f["shown"] for f in value["figures"]), value["figures"]
    # the parameters by name, with the protocol and the solver, no list indices, no None
    names = value["parameters"]
    assert "cardboard normal mu_inf" in names and "label 3 (pdms) stiffness" in names
    assert {"stop", "min_periods", "rtol", "method"} <= set(names)
    assert not [n for n in names if "substrates." in n or "joint_sets" in n]
    assert "None" not in value["parameter_values"] and "none" not in value["parameter_values"]
    assert len(names) == len(set(names)) < 80
    others = [u for u in page.requests if not u.startswith(("data:", index.as_uri()))]
    assert others == [], f"the page asked for {others}"
    assert page.requests[0] == index.as_uri()
    (tmp_path / "report.png").write_bytes(page.screenshot)
    with Image.open(io.BytesIO(page.screenshot)) as shot:
        shot.load()
    assert shot.width == 1280 and shot.height > 2000  # the whole page, not one screen
    # every figure's bytes are in the page itself
    html = index.read_text()
    assert html.count('src="data:image/') == n_figures
    assert "http://" not in html and "https://" not in html
    assert len(shot.convert("L").getcolors(1 << 16)) > 50  # text and figures, not a blank page


def _link_pixels(frame: Image.Image) -> np.ndarray:
    rgb = np.asarray(frame.convert("RGB")).astype(int)
    target = np.array([int(LINK_COLOUR[i : i + 2], 16) for i in (1, 3, 5)])
    return np.argwhere(np.abs(rgb - target).sum(axis=2) < 60)


def test_the_report_animations_have_their_frames_and_start_straight(paper):
    runs = sorted((paper["root"] / "studies" / "fig11").iterdir())
    assert [r.name for r in runs] == ["cardboard", "panel"]
    for run in runs:
        with Image.open(run / ANIMATION) as gif:
            assert gif.n_frames == ANIMATION_OPTIONS["n_frames"]
            assert gif.size == (ANIMATION_OPTIONS["width_px"], ANIMATION_OPTIONS["height_px"])


def test_animate_writes_the_frames_asked_for_and_the_first_shows_the_straight_body(paper, tmp_path):
    run = paper["root"] / "studies" / "fig11" / "cardboard"
    out = tmp_path / "crawl.gif"
    code, output = invoke(
        "animate",
        str(run),
        "--out",
        str(out),
        "--frames",
        "12",
        "--width",
        "400",
        "--height",
        "200",
        "--periods",
        "3",
    )
    assert code == 0, output
    with Image.open(out) as gif:
        assert gif.n_frames == 12 and gif.size == (400, 200)
        gif.seek(0)
        first = _link_pixels(gif)
        gif.seek(11)
        later = _link_pixels(gif)
    rows, cols = first[:, 0], first[:, 1]
    assert cols.max() - cols.min() > 150  # a long body ...
    assert rows.max() - rows.min() <= 6  # ... on one horizontal line: straight
    assert later[:, 0].max() - later[:, 0].min() > 6  # bent once it crawls


def test_animate_refuses_a_folder_that_is_not_a_run(tmp_path):
    code, output = invoke("animate", str(tmp_path))
    assert code == 2 and "not a simulate run folder" in output


def test_simulate_animate_writes_a_gif_into_the_run_folder(tmp_path):
    out = tmp_path / "run"
    code, output = invoke(
        "simulate",
        "--set",
        "protocol.stop=fixed",
        "--set",
        "protocol.n_periods=3",
        "--set",
        "protocol.n_avg=2",
        "--set",
        "protocol.samples_per_period=20",
        "--animate",
        "--out",
        str(out),
    )
    assert code == 0, output
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames == 60 and gif.size == (640, 280)


def test_compare_shows_another_reproduced_folder_beside_each_claim(paper, tmp_path):
    studies = paper["root"] / "studies"
    out = tmp_path / "r"
    code, output = invoke(
        "report", "--studies", str(studies), "--out", str(out), "--compare", str(studies)
    )
    assert code == 0, output
    doc = json.loads((out / "claims.json").read_text())
    (other,) = doc["compared"]
    assert [c["verdict"] for c in other["claims"]] == [c["verdict"] for c in doc["claims"]]
    assert all("_compare" not in c for c in doc["claims"])
    assert 'id="compared-claims"' in (out / "index.html").read_text()
    md = (out / "report.md").read_text()
    assert "## Compared with other parameter sets" in md
    # each set's claims counted by basis, side by side
    assert md.count("independent predictions") >= 3  # the header, this report, the other
    assert "- this report (`" in md


def test_share_with_reuses_the_runs_of_another_folder_where_the_physics_agree(paper, tmp_path):
    from undulate.sweeps.tables import comparable

    studies = paper["root"] / "studies"
    one = ExecutionSettings(n_jobs=1)
    same = run_studies(
        manifest_path=paper["manifest"],
        out_dir=tmp_path / "same",
        only=["fig08"],
        execution=one,
        share_with=[studies],
    )
    (run,) = same.runs
    assert run.n_computed == 0 and run.n_linked == run.n_points > 0
    pd.testing.assert_frame_equal(
        comparable(pd.read_parquet(tmp_path / "same" / "fig08" / "points.parquet")),
        comparable(pd.read_parquet(studies / "fig08" / "points.parquet")),
    )
    # the other parameter set changes every material and substrate: nothing is shared
    other = run_studies(
        manifest_path=paper["manifest"],
        out_dir=tmp_path / "calibrated",
        overrides=["parameter_set=paper-calibrated"],
        only=["fig08"],
        execution=one,
        share_with=[studies],
    )
    (run,) = other.runs
    assert run.n_linked == 0 and run.n_computed == run.n_points
    # side by side, each column named by its parameter set
    build_report(studies_dir=studies, out_dir=tmp_path / "r", compare=[tmp_path / "calibrated"])
    md = (tmp_path / "r" / "report.md").read_text()
    head = "| claim | this report (paper-estimate) | calibrated (parameter_set=paper-calibrated) |"
    assert head in md, md
    doc = json.loads((tmp_path / "r" / "claims.json").read_text())
    assert doc["parameter_set"]["name"] == "paper-estimate"
    assert doc["compared"][0]["parameter_set"]["name"] == "paper-calibrated"


def test_share_with_refuses_a_folder_that_is_not_a_reproduction(paper, tmp_path):
    (tmp_path / "x").mkdir()
    args = ["reproduce", "--studies", str(paper["manifest"]), "--only", "fig08"]
    code, output = invoke(*args, "--out", str(tmp_path / "o"), "--share-with", str(tmp_path / "x"))
    assert code == 2, output
    assert output.startswith("error: --share-with ") and "undulate reproduce" in output, output
    assert not (tmp_path / "o" / "fig08").exists()


# ------------------------------------------------------------------- report --robustness
HOSTILE_TEXT = '<script>alert("x")</script><img src=x onerror=alert(1)>'


@pytest.fixture(scope="module")
def robust(tmp_path_factory):
    """A finished undulate robustness folder on figure 10's cardboard claims (8 points, 4
    samples of two priors: the claims of the report's claims file it judges)."""
    from tests.integration.test_robustness import WIDE, _priors, _small_manifest
    from undulate.report.robustness import robustness

    root = tmp_path_factory.mktemp("robust")
    result = robustness(
        priors_path=_priors(root / "wide.yaml", WIDE),
        manifest_path=_small_manifest(root / "configs"),
        out_dir=root / "rob",
        n_samples=4,
        execution=ExecutionSettings(n_jobs=1),
        figures=False,
    )
    return result.out_dir


def test_robustness_adds_the_share_of_each_judged_claim_beside_it(paper, robust, tmp_path):
    from undulate.report import robustness as study
    from undulate.report.build import readme_block, readme_block_of
    from undulate.report.markdown import README_BEGIN, README_END
    from undulate.report.shares import COLUMN, RESULT, share_text

    assert RESULT == study.RESULT  # the report reads the file the study writes
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{README_BEGIN}\nstale\n{README_END}\n")
    out = tmp_path / "r"
    code, output = invoke(
        "report",
        "--studies",
        str(paper["root"] / "studies"),
        "--out",
        str(out),
        "--robustness",
        str(robust),
        "--update-readme",
        str(readme),
    )
    assert code == 0, output
    shares = pd.read_parquet(robust / "shares.parquet").set_index("claim")
    assert f"{len(shares)} of 35 claims judged (4 samples)" in output
    assert len(shares) >= 2 and (shares["n_samples"] == 4).all()
    doc = json.loads((out / "claims.json").read_text())
    header = doc["robustness"]
    assert (header["n_samples"], header["seed"], header["design"]) == (4, 0, "sobol")
    assert header["priors"].endswith("wide.yaml")
    md = (out / "report.md").read_text()
    html = (out / "index.html").read_text()
    block = readme_block_of(readme.read_text())
    assert block == readme_block(doc["claims"], header)  # the README from claims.json alone
    judged = [c for c in doc["claims"] if c["id"] in shares.index]
    assert {c["id"] for c in judged} == set(shares.index)
    for c in doc["claims"]:
        if c["id"] not in shares.index:
            assert c["robustness"] is None, c["id"]
            continue
        row = shares.loc[c["id"]]
        mine = c["robustness"]
        assert mine["n_samples"] == row["n_samples"] and mine["n_holds"] == row["n_holds"]
        assert mine["share_holds"] == pytest.approx(row["share_holds"], abs=1e-12)
        assert (mine["share_low"], mine["share_high"]) == (row["share_low"], row["share_high"])
        assert mine["n_fails"] == row["n_fails"]
        n_open = row["n_samples"] - row["n_holds"] - row["n_fails"]
        assert n_open == row["n_inconclusive"] + row["n_no_data"]
        cell = share_text(mine)
        assert cell == (
            f"{100 * row['share_holds']:.0f} % [{100 * row['share_low']:.0f}, "
            f"{100 * row['share_high']:.0f}] (4 samples; fails in {row['n_fails']}, "
            f"open in {n_open})"
        )
        assert cell in md and cell in html and cell in block, c["id"]
    for text in (md, block):  # the column, the header naming priors, N and seed, the others
        assert f"| {COLUMN} | verdict |" in text
        assert "the share of 4 parameter vectors drawn from the priors" in text
        assert "(sobol design, seed 0)" in text and "wide.yaml" in text
        assert "| not judged | " in text
    assert f"<th>{COLUMN}</th><th>verdict</th>" in html and 'id="robustness"' in html
    frame = pd.read_parquet(out / "claims.parquet").set_index("claim")
    for cid in shares.index:
        assert frame.loc[cid, "robustness_share_holds"] == pytest.approx(
            shares.loc[cid, "share_holds"], abs=1e-12
        )
        assert frame.loc[cid, "robustness_n_samples"] == 4
    assert frame["robustness_n_samples"].isna().sum() == len(frame) - len(shares)


def test_a_report_without_robustness_has_no_robustness_column(paper):
    from undulate.report.shares import COLUMN, NOT_JUDGED

    out = paper["report"].out_dir
    doc = json.loads((out / "claims.json").read_text())
    assert "robustness" not in doc and all("robustness" not in c for c in doc["claims"])
    md = (out / "report.md").read_text()
    assert COLUMN not in md and NOT_JUDGED not in md
    assert "| claim | source | paper | undulate | tolerance | basis | verdict |" in md
    assert COLUMN not in (out / "index.html").read_text()
    frame = pd.read_parquet(out / "claims.parquet")
    assert not [c for c in frame.columns if c.startswith("robustness")]


def _damaged(robust: Path, tmp_path: Path, how: str) -> Path:
    import shutil

    folder = tmp_path / "rob"
    shutil.copytree(robust, folder)
    result, manifest = folder / "robustness.json", folder / "manifest.json"
    doc, meta = json.loads(result.read_text()), json.loads(manifest.read_text())
    if how == "running":
        meta["status"] = "running"
    elif how == "another kind":
        meta["kind"] = "sensitivity"
    elif how == "unknown claim":
        doc["claims"][0]["claim"] = "fig10.no-such-claim"
    elif how == "another test":
        doc["claims"][0]["test"] = "speed" if doc["claims"][0]["test"] != "speed" else "optimum"
    elif how == "more holds than samples":
        doc["claims"][0]["n_holds"] = doc["claims"][0]["n_samples"] + 1
    elif how == "more fails than the rest":
        first = doc["claims"][0]
        first["n_fails"] = first["n_samples"] - first["n_holds"] + 1
    elif how == "interval beside its share":
        doc["claims"][0].update(n_holds=4, share_low=0.0, share_high=0.5)
    elif how == "a long priors text":
        doc["priors"] = "x" * 5000
    elif how == "not json":
        result.write_text('{"claims": [')
        return folder
    elif how == "no result":
        result.unlink()
        return folder
    result.write_text(json.dumps(doc))
    manifest.write_text(json.dumps(meta))
    return folder


@pytest.mark.parametrize(
    ("how", "says"),
    [
        ("running", "is not finished (its manifest says running)"),
        ("another kind", "is a sensitivity folder, not a folder written by undulate robustness"),
        ("unknown claim", "claim fig10.no-such-claim is not a claim of this report"),
        ("another test", "in this report's claims file"),
        ("more holds than samples", "is above n_samples 4"),
        ("more fails than the rest", "exceed n_samples 4"),
        ("interval beside its share", "does not hold its share 4/4"),
        ("a long priors text", "priors must be text of at most 4096 characters"),
        ("not json", "robustness.json is not a robustness result"),
        ("no result", "robustness.json is missing"),
    ],
)
def test_report_refuses_a_damaged_robustness_folder_in_one_line(paper, robust, tmp_path, how, says):
    folder = _damaged(robust, tmp_path, how)
    out = tmp_path / "r"
    code, output = invoke(
        "report", "--studies", str(paper["root"] / "studies"), "--out", str(out),
        "--robustness", str(folder),
    )  # fmt: skip
    assert code == 2, output
    assert output.startswith("error: --robustness ") and len(output.strip().splitlines()) == 1
    assert says in output, output
    assert not out.exists()  # refused before the report folder is made


def test_report_refuses_a_reproduce_folder_as_robustness(paper, tmp_path):
    studies = str(paper["root"] / "studies")
    code, output = invoke(
        "report", "--studies", studies, "--out", str(tmp_path / "r"), "--robustness", studies
    )
    assert code == 2 and "is a reproduce folder, not a folder written by undulate robustness" in (
        output
    ), output
    assert len(output.strip().splitlines()) == 1


def test_robustness_text_from_the_folder_is_escaped_in_the_report(paper, robust, tmp_path):
    import shutil

    folder = tmp_path / "rob"
    shutil.copytree(robust, folder)
    doc = json.loads((folder / "robustness.json").read_text())
    doc["design"] = HOSTILE_TEXT
    (folder / "robustness.json").write_text(json.dumps(doc))
    out = tmp_path / "r"
    build_report(studies_dir=paper["root"] / "studies", out_dir=out, robustness=folder)
    for name in ("report.md", "index.html"):
        text = (out / name).read_text()
        assert "<script>" not in text and "<img src=x" not in text, name
    assert "&lt;script>" in (out / "report.md").read_text()


def test_a_claim_that_no_sample_ran_is_not_judged(paper, robust, tmp_path):
    """As with --frequency-samples 0: the study lists the claim with no samples."""
    import shutil

    folder = tmp_path / "rob"
    shutil.copytree(robust, folder)
    doc = json.loads((folder / "robustness.json").read_text())
    first = doc["claims"][0]
    first.update(n_samples=0, n_holds=0, share_holds=None, share_low=None, share_high=None)
    (folder / "robustness.json").write_text(json.dumps(doc))
    out = tmp_path / "r"
    build_report(studies_dir=paper["root"] / "studies", out_dir=out, robustness=folder)
    claims = {c["id"]: c for c in json.loads((out / "claims.json").read_text())["claims"]}
    assert claims[first["claim"]]["robustness"] is None
    others = [c["claim"] for c in doc["claims"][1:]]
    assert others and all(claims[cid]["robustness"]["n_samples"] == 4 for cid in others)
