"""``undulate robustness``: the share of the priors in which each claim holds, judged by the
report's own claim tests, on the reduced paper studies (a short protocol, a few samples)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
import yaml

from tests.integration.helpers import run_cli
from tests.integration.paper_study import PROTOCOL, write_reduced_studies
from undulate.errors import StorageError
from undulate.report.claims import evaluate_claims
from undulate.report.robustness import robustness
from undulate.report.spec import PAPER_DIR, load_claims
from undulate.sweeps.cache import RunCache
from undulate.sweeps.execution import ExecutionSettings

CLAIM_STUDIES = ["fig08", "fig10", "fig12", "fig13", "table1", "false_law"]


def _priors(path: Path, parameters: list[dict], choices: list[dict] | None = None) -> Path:
    doc = {"parameters": parameters, "choices": choices or []}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _parameter(name: str, path: str, low: float, high: float, **extra: object) -> dict:
    return {"name": name, "paths": [path], "low": low, "high": high, "reason": "a test", **extra}


def _small_manifest(folder: Path) -> Path:
    """Figure 10 alone on cardboard with two materials (8 points), and its claims there."""
    folder.mkdir(parents=True, exist_ok=True)
    doc = yaml.safe_load((PAPER_DIR / "fig10.yaml").read_text())
    doc.update({"substrates": ["cardboard"], "materials": [3, 5]})
    doc["protocol"] = {**doc["protocol"], **PROTOCOL}
    (folder / "fig10.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    claims = yaml.safe_load((PAPER_DIR / "claims.yaml").read_text())
    claims["claims"] = [
        c
        for c in claims["claims"]
        if c["study"] == "fig10"
        and c.get("substrate") in (None, "cardboard")
        and c["test"] != "law_top"  # needs five converged bodies of each substrate
    ]
    (folder / "claims.yaml").write_text(yaml.safe_dump(claims, sort_keys=False))
    manifest = yaml.safe_load((PAPER_DIR / "studies.yaml").read_text())
    manifest["studies"] = [s for s in manifest["studies"] if s["id"] == "fig10"]
    manifest["studies"][0]["figures"] = False
    manifest.pop("expected", None)
    (folder / "studies.yaml").write_text(yaml.safe_dump(manifest, sort_keys=False))
    return folder / "studies.yaml"


ONE = ExecutionSettings(n_jobs=1)  # in this process: tiny runs, no worker start-up
WIDE = [
    _parameter("beta", "actuation.waveform.beta", 1.5, 6.0, distribution="log-uniform"),
    _parameter("mu_n_inf", "substrate.normal.mu_inf", 0.6, 1.0, substrate="cardboard"),
]


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _small_manifest(tmp_path_factory.mktemp("small"))


def test_a_prior_of_zero_width_gives_the_reports_verdict_on_every_claim(tmp_path):
    from undulate.report.reproduce import run_studies

    manifest = write_reduced_studies(tmp_path / "studies")
    doc = yaml.safe_load(manifest.read_text())
    for study in doc["studies"]:
        study["figures"] = False  # the sweeps' own figures: most of this test's time
    manifest.write_text(yaml.safe_dump(doc, sort_keys=False))
    reproduced = run_studies(
        manifest_path=manifest,
        out_dir=tmp_path / "paper",
        only=CLAIM_STUDIES,
        execution=ONE,
    )
    tables = {r.study.id: pd.read_parquet(r.out_dir / "points.parquet") for r in reproduced.runs}
    report = {
        r["id"]: r for r in evaluate_claims(claims=load_claims(manifest).claims, tables=tables)
    }
    priors = _priors(
        tmp_path / "zero.yaml",
        [
            _parameter("beta", "actuation.waveform.beta", 3.0, 3.0),  # the shipped value
            _parameter("mu_n_inf", "substrate.normal.mu_inf", 0.85, 0.85, substrate="cardboard"),
        ],
        [
            {
                "name": "mode",
                "reason": "a test",
                "options": [
                    {"name": "absolute", "weight": 1, "set": {"actuation.mode": "absolute"}}
                ],
            }
        ],
    )
    # the reproduced runs, offered to the study's run cache: it computes none of its own only
    # if every experiment of a zero-width sample is the report's, config hash for hash
    sources = [RunCache(r.out_dir / "points") for r in reproduced.runs]
    keys = [k for c in sources for k in c.stored_keys()]
    RunCache(tmp_path / "rob" / "points").adopt(keys, sources)
    result = robustness(
        priors_path=priors,
        manifest_path=manifest,
        out_dir=tmp_path / "rob",
        n_samples=2,
        execution=ONE,
        figures=False,
    )
    assert result.n_computed == 0
    shares = result.shares.set_index("claim")
    assert set(shares.index) == set(report)
    for cid, rec in report.items():
        share = shares.loc[cid, "share_holds"]
        assert share in (0.0, 1.0), cid
        assert share == (1.0 if rec["verdict"] == "holds" else 0.0), cid
        ours = result.verdicts[result.verdicts["claim"] == cid]
        assert list(ours["verdict"]) == [rec["verdict"]] * 2, cid
        assert list(ours["ours"]) == [rec["ours"]] * 2, cid


def test_the_shares_at_n_and_2n_agree_within_their_intervals(small, tmp_path):
    priors = _priors(tmp_path / "wide.yaml", WIDE)
    out = tmp_path / "rob"
    options = {"priors_path": priors, "manifest_path": small, "out_dir": out, "figures": False}
    half = robustness(n_samples=4, execution=ONE, **options)
    full = robustness(n_samples=8, execution=ONE, **options)
    # the first four Sobol points are the same: their runs are reused, their verdicts equal
    assert full.n_computed <= 4 * 8
    first = full.verdicts[full.verdicts["sample"] < 4].reset_index(drop=True)
    pd.testing.assert_frame_equal(first, half.verdicts)
    a, b = half.shares.set_index("claim"), full.shares.set_index("claim")
    for cid in a.index:
        assert a.loc[cid, "share_low"] <= b.loc[cid, "share_high"], cid
        assert b.loc[cid, "share_low"] <= a.loc[cid, "share_high"], cid
    assert (full.shares["n_samples"] == 8).all()
    # the optimum's rank follows the samples: some claim's outcome varies over the prior
    assert full.verdicts.groupby("claim")["our_value"].nunique().max() > 1
    # more samples may join a folder; another design may not
    with pytest.raises(StorageError, match="other priors, studies, seed or design"):
        robustness(n_samples=4, seed=1, execution=ONE, **options)


def test_without_frequency_samples_those_claims_are_listed_as_not_judged(tmp_path):
    manifest = write_reduced_studies(tmp_path / "studies")
    doc = yaml.safe_load(manifest.read_text())
    doc["studies"] = [s for s in doc["studies"] if s["id"] in ("fig08", "fig12")]
    manifest.write_text(yaml.safe_dump(doc, sort_keys=False))
    claims = yaml.safe_load((manifest.parent / "claims.yaml").read_text())
    claims["claims"] = [c for c in claims["claims"] if c["study"] in ("fig08", "fig12")]
    (manifest.parent / "claims.yaml").write_text(yaml.safe_dump(claims, sort_keys=False))
    result = robustness(
        priors_path=_priors(tmp_path / "p.yaml", WIDE),
        manifest_path=manifest,
        out_dir=tmp_path / "rob",
        n_samples=2,
        n_frequency_samples=0,
        execution=ONE,
    )
    shares = result.shares.set_index("claim")
    assert set(result.verdicts["study"]) == {"fig08"}  # no frequency run at all
    assert (shares.loc[shares["study"] == "fig12", "n_samples"] == 0).all()
    assert (shares.loc[shares["study"] == "fig08", "n_samples"] == 2).all()
    assert "fig12.frequency-vs-substrate                 not judged" in result.report()
    assert (tmp_path / "rob" / "shares.png").is_file()
    code, out = run_cli("show", str(tmp_path / "rob"))
    assert code == 0 and "fig12.frequency-vs-stiffness: not judged" in out, out
    assert "are not judged (--frequency-samples 0)" in out


def test_resuming_after_an_interrupt_gives_the_same_tables(small, tmp_path):
    priors = _priors(tmp_path / "wide.yaml", WIDE)
    options = {"priors_path": priors, "manifest_path": small, "n_samples": 4}
    # two worker processes here, this process alone below: the tables must not differ
    fresh = robustness(out_dir=tmp_path / "a", figures=False, **options)

    def stop_after_two(line: str) -> None:
        if line.startswith("samples 2/"):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        robustness(out_dir=tmp_path / "b", execution=ONE, on_sample=stop_after_two, **options)
    assert not (tmp_path / "b" / "shares.parquet").exists()
    resumed = robustness(out_dir=tmp_path / "b", execution=ONE, **options)
    assert resumed.n_computed < fresh.n_computed  # the first two samples' runs were kept
    for name in ("verdicts.parquet", "shares.parquet", "samples.parquet"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(tmp_path / "a" / name), pd.read_parquet(tmp_path / "b" / name)
        )
    code, out = run_cli("show", str(tmp_path / "b"))
    assert code == 0, out
    assert "robustness   4 samples" in out and "fig10.optimum.cardboard: holds in" in out


@pytest.mark.parametrize(
    ("parameter", "named"),
    [
        (_parameter("beta", "actuation.waveform.beta", 4.0, 3.0), "low: 4 is above high 3"),
        (_parameter("beta", "actuation.waveform.betta", 2.0, 3.0), "actuation.waveform.betta"),
        (_parameter("beta", "actuation.waveform.beta", 2.0, 300.0), "actuation.waveform.beta"),
        (
            _parameter("mu", "substrate.normal.mu_inf", 0.5, 0.9, substrate="clth"),
            "substrate 'clth' is not a substrate of the studies",
        ),
        (_parameter("beta", "actuation..beta", 2.0, 3.0), "empty part"),
    ],
)
def test_bad_priors_are_one_error_before_any_run(small, tmp_path, parameter, named):
    priors = _priors(tmp_path / "bad.yaml", [parameter])
    out = tmp_path / "rob"
    code, text = run_cli(
        "robustness", "--priors", str(priors), "--studies", str(small), "-n", "2", "-o", str(out)
    )
    assert code == 2, text
    assert text.startswith("error: ") and text.count("error:") == 1, text
    assert named in text, text
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["-n", "3"], "--samples: 3; a Sobol design needs a power of 2"),
        (["-n", "4", "--frequency-samples", "8"], "allowed: 0 to --samples (4)"),
        (["-n", "0"], "--samples: 0; allowed: 1 to 65536"),
        (["-n", "2", "--design", "sobbol"], "--design: 'sobbol' is not one of sobol, lhs"),
    ],
)
def test_bad_sizes_are_one_error_before_any_run(small, tmp_path, args, named):
    priors = _priors(tmp_path / "p.yaml", WIDE)
    out = tmp_path / "rob"
    code, text = run_cli(
        "robustness", "--priors", str(priors), "--studies", str(small), "-o", str(out), *args
    )
    assert code == 2, text
    assert text.startswith("error: ") and named in text, text
    assert not out.exists()


def test_the_shipped_priors_load_and_every_value_at_its_ends_makes_an_experiment():
    """Every shipped prior, at both ends of its range and with every option, is an experiment
    the config accepts on every substrate of the paper's grid."""
    from undulate import config as cfg
    from undulate.config.schema.priors import Priors
    from undulate.report.robustness import DEFAULT_PRIORS, check_priors, claim_studies

    priors = cfg.load_config(Priors, DEFAULT_PRIORS)
    manifest = PAPER_DIR / "studies.yaml"
    claims = [c for c in load_claims(manifest).claims if c.study == "fig08"]
    check_priors(priors, claim_studies(manifest, claims, []))  # raises on a refused value
    assert all(p.reason for p in priors.parameters) and all(c.reason for c in priors.choices)


def test_every_shipped_range_contains_paper_estimates_value():
    """A prior is a range around what the shipped set estimates, never beside it."""
    from undulate import config as cfg
    from undulate.config.assign import number_at
    from undulate.config.loading import experiment_at
    from undulate.config.schema.priors import DAMPING_DEFAULTS, Priors
    from undulate.report.robustness import DEFAULT_PRIORS

    priors = cfg.load_config(Priors, DEFAULT_PRIORS)
    base = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
    shipped = {
        "damping_ratio": DAMPING_DEFAULTS["damping_ratio"],
        "damping_inertia": DAMPING_DEFAULTS["damping_inertia"],
        "head_mass_share": 1 / base.body.n_links,
    }
    for par in priors.parameters:
        if par.rule != "paths":
            value = shipped[par.rule]
        else:
            sets = {**priors.set, "substrate": par.substrate or base.substrate.name}
            doc = experiment_at(base, sets).model_dump(mode="json")
            value = number_at(doc, par.paths[0]) / (par.factors[0] if par.factors else 1.0)
        assert par.low <= value <= par.high, (par.name, value)
