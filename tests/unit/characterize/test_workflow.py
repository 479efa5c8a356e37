"""The characterize_* entry points write YAML that validates, a figure and fit.json."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
from pathlib import Path

import pytest
import yaml

from tests.unit.characterize.synthetic import (
    EXP_NORMAL,
    INERTIA,
    K_TRUE,
    LENGTH_M,
    LINEAR_T,
    MASS_KG,
    SPEEDS,
    cantilever,
    free_decay,
    pulls,
    write_csv,
)
from undulate import characterize as ch
from undulate.config import CONFIG_ROOT, Experiment, Material, Substrate, load_config, validate
from undulate.errors import ConfigError, DataError

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples" / "bench-data"


def test_characterize_stiffness_writes_a_valid_material(tmp_path):
    f, v, labels = cantilever(9, noise_N=0.003)
    p = write_csv(tmp_path / "joint.csv", "force_N,deflection_m,specimen", zip(f, v, labels))
    res = ch.characterize_stiffness(data_path=p, length_m=LENGTH_M, out_dir=tmp_path / "out")
    assert res.yaml_path == tmp_path / "out" / "joint.yaml"
    text = res.yaml_path.read_text()
    assert "NOT measured" in text.split("name:")[0]  # the YAML comment about --damping
    mat = validate(Material, yaml.safe_load(text))
    assert mat.name == "joint" and mat.label is None and mat.stiffness_source == "fitted"
    assert mat.damping_N_m_s_per_rad == 0.0 and mat.damping_source == "estimated"
    assert mat.stiffness_N_m_per_rad == pytest.approx(res.fit.stiffness_N_m_per_rad, rel=1e-5)
    assert mat.uncertainty["stiffness_N_m_per_rad"] == pytest.approx(
        res.fit.stiffness_se_N_m_per_rad, rel=1e-2
    )
    assert mat.provenance.source == "fitted"
    assert mat.provenance.data_sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    assert mat.provenance.data_file == p.as_posix()
    assert mat.provenance.created_by.startswith("undulate characterize stiffness")
    assert mat.provenance.fit_statistics["r2"] > 0.99
    info = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert info["stiffness_N_m_per_rad"] == pytest.approx(res.fit.stiffness_N_m_per_rad)
    assert len(info["specimens"]) == 3
    assert (tmp_path / "out" / "stiffness.png").stat().st_size > 10_000
    assert "k = " in res.report() and "joint.yaml" in res.report()
    # a material file plugs into an experiment as a joint
    exp = load_config(
        Experiment,
        CONFIG_ROOT / "experiments" / "simulate.yaml",
        overrides=[f"joints.0={res.yaml_path}"],
    )
    assert exp.joints[0].name == "joint"
    # --damping B is written and tagged
    res2 = ch.characterize_stiffness(
        data_path=p,
        length_m=LENGTH_M,
        damping_N_m_s_per_rad=2e-5,
        name="joint2",
        out_dir=tmp_path / "out2",
    )
    assert (
        res2.document["damping_N_m_s_per_rad"] == 2e-5
        and res2.document["damping_source"] == "measured"
    )


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_characterize_damping_into_a_material(tmp_path):
    t, x, _ = free_decay(10, noise=2e-5, zeta=0.08)
    p = write_csv(tmp_path / "decay.csv", "time_s,angle_rad", zip(t, x))
    res = ch.characterize_damping(
        data_path=p, mass_kg=MASS_KG, length_m=LENGTH_M, into="pdms", out_dir=tmp_path / "out"
    )
    mat = validate(Material, yaml.safe_load(res.yaml_path.read_text()))
    pdms = validate(Material, yaml.safe_load((CONFIG_ROOT / "materials" / "pdms.yaml").read_text()))
    assert res.yaml_path.name == "pdms.yaml"
    assert mat.stiffness_N_m_per_rad == pdms.stiffness_N_m_per_rad == K_TRUE
    assert mat.label == pdms.label and mat.stiffness_source == pdms.stiffness_source
    assert mat.damping_source == "fitted"
    b_true = 2 * 0.08 * math.sqrt(K_TRUE * INERTIA)
    assert abs(mat.damping_N_m_s_per_rad - b_true) < 3 * mat.uncertainty["damping_N_m_s_per_rad"]
    assert mat.provenance.fit_statistics["damping_ratio"] == pytest.approx(0.08, rel=0.05)
    assert (tmp_path / "out" / "damping.png").is_file()
    assert json.loads((tmp_path / "out" / "fit.json").read_text())["signal_column"] == "angle_rad"
    # the shipped file is untouched
    assert (
        yaml.safe_load((CONFIG_ROOT / "materials" / "pdms.yaml").read_text())[
            "damping_N_m_s_per_rad"
        ]
        == 2.19e-05
    )
    with pytest.raises(DataError, match="differs from the stiffness"):
        ch.characterize_damping(
            data_path=p,
            mass_kg=MASS_KG,
            length_m=LENGTH_M,
            into="pdms",
            stiffness_N_m_per_rad=0.05,
            out_dir=tmp_path / "o2",
        )
    with pytest.raises(DataError, match="--stiffness K, or a material with --into"):
        ch.characterize_damping(
            data_path=p, mass_kg=MASS_KG, length_m=LENGTH_M, out_dir=tmp_path / "o3"
        )
    with pytest.raises(ConfigError, match="unknown material"):
        ch.characterize_damping(
            data_path=p,
            mass_kg=MASS_KG,
            length_m=LENGTH_M,
            into="unobtainium",
            out_dir=tmp_path / "o4",
        )
    res4 = ch.characterize_damping(
        data_path=p,
        mass_kg=MASS_KG,
        length_m=LENGTH_M,
        stiffness_N_m_per_rad=K_TRUE,
        out_dir=tmp_path / "o5",
    )
    assert res4.document["name"] == "decay" and res4.document["stiffness_source"] == "measured"


def test_characterize_friction_writes_a_substrate_the_simulator_accepts(tmp_path):
    v, mu = pulls(11, "exp_plateau", EXP_NORMAL, noise=0.01)
    weight = 0.259
    p = write_csv(
        tmp_path / "mat_n.csv", "speed_m_s,force_N,weight_N", zip(v, mu * weight, [weight] * v.size)
    )
    res = ch.characterize_friction(
        data_path=p, direction="normal", name="mat", out_dir=tmp_path / "n"
    )
    sub = validate(Substrate, yaml.safe_load(res.yaml_path.read_text()))
    cardboard = validate(
        Substrate, yaml.safe_load((CONFIG_ROOT / "substrates" / "cardboard.yaml").read_text())
    )
    assert sub.name == "mat"
    assert sub.tangential == cardboard.tangential and sub.eps_m2_s2 == cardboard.eps_m2_s2
    assert sub.normal.law == "exp_plateau" and sub.normal.source == "fitted"
    assert set(sub.normal.uncertainty) == {"mu0", "mu_inf", "v_c_m_s"}
    for k, value in EXP_NORMAL.items():
        assert abs(getattr(sub.normal, k) - value) < 3 * sub.normal.uncertainty[k]
    prov = sub.provenance
    assert (
        prov.source == "fitted" and prov.data_sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    )
    assert set(prov.fit_statistics) == {"r2", "aic"}
    assert (
        prov.created_by.startswith("undulate characterize friction")
        and "--direction normal" in prov.created_by
    )
    info = json.loads((tmp_path / "n" / "fit.json").read_text())
    assert info["best"] == "exp_plateau" and len(info["per_speed"]) == SPEEDS.size
    # tangential data (mu column) on top of the new substrate: both directions fitted
    vt, mut = pulls(12, "linear", LINEAR_T, noise=0.001)
    pt = write_csv(tmp_path / "mat_t.csv", "speed_m_s,mu", zip(vt, mut))
    res_t = ch.characterize_friction(
        data_path=pt, direction="tangential", base=res.yaml_path, name="mat", out_dir=tmp_path / "t"
    )
    both = validate(Substrate, yaml.safe_load(res_t.yaml_path.read_text()))
    assert both.normal == sub.normal
    assert both.tangential.law == "linear" and both.tangential.source == "fitted"
    assert "mat_n.csv" in both.provenance.note  # the normal law's data file is still named
    # `undulate simulate --set substrate=PATH` resolves it
    exp = load_config(
        Experiment,
        CONFIG_ROOT / "experiments" / "simulate.yaml",
        overrides=[f"substrate={res_t.yaml_path}"],
    )
    assert exp.substrate == both
    with pytest.raises(ConfigError, match="unknown substrate"):
        ch.characterize_friction(
            data_path=pt, direction="tangential", base="moon_dust", out_dir=tmp_path / "x"
        )
    with pytest.raises(DataError, match="--direction"):
        ch.characterize_friction(data_path=pt, direction="sideways", out_dir=tmp_path / "x")
    with pytest.raises(DataError, match="--name"):
        ch.characterize_friction(
            data_path=pt, direction="normal", name="../evil", out_dir=tmp_path / "x"
        )


def _load_example_truth():
    spec = importlib.util.spec_from_file_location("make_examples", EXAMPLES / "make_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # over 5 s: make test runs it, make test-fast does not
def test_shipped_examples_recover_their_true_values(tmp_path):
    truth = _load_example_truth()
    s = ch.characterize_stiffness(
        data_path=EXAMPLES / "cantilever.csv",
        length_m=truth.LENGTH_M,
        name="demo_joint",
        out_dir=tmp_path / "s",
    )
    assert s.fit.stiffness_N_m_per_rad == pytest.approx(truth.STIFFNESS_N_M_PER_RAD, rel=0.02)
    d = ch.characterize_damping(
        data_path=EXAMPLES / "free_decay.csv",
        mass_kg=truth.MASS_KG,
        length_m=truth.LENGTH_M,
        into=s.yaml_path,
        out_dir=tmp_path / "d",
    )
    assert abs(d.fit.damping_ratio - truth.DAMPING_RATIO) < 3 * d.fit.damping_ratio_se
    n = ch.characterize_friction(
        data_path=EXAMPLES / "friction_normal.csv",
        direction="normal",
        name="foam_mat",
        out_dir=tmp_path / "n",
    )
    assert n.fit.best == "exp_plateau"
    for k, value in truth.NORMAL.items():
        assert abs(n.fit.best_fit.params[k] - value) < 3 * n.fit.best_fit.se[k]
    t = ch.characterize_friction(
        data_path=EXAMPLES / "friction_tangential.csv",
        direction="tangential",
        base=n.yaml_path,
        name="foam_mat",
        out_dir=tmp_path / "t",
    )
    assert t.fit.best == "linear"
    for k, value in truth.TANGENTIAL.items():
        assert abs(t.fit.best_fit.params[k] - value) < 3 * t.fit.best_fit.se[k]
    exp = load_config(
        Experiment,
        CONFIG_ROOT / "experiments" / "simulate.yaml",
        overrides=[f"substrate={t.yaml_path}", f"joints.1={d.yaml_path}"],
    )
    assert exp.substrate.name == "foam_mat" and exp.joints[1].damping_source == "fitted"
    for csv_file in EXAMPLES.glob("*.csv"):
        assert csv_file.stat().st_size < 10_000


def test_default_name_is_the_data_stem_made_safe(tmp_path):
    f, v, _ = cantilever(16, noise_N=0.003)
    p = write_csv(tmp_path / "my joint (2).csv", "force_N,deflection_m", zip(f, v))
    res = ch.characterize_stiffness(data_path=p, length_m=LENGTH_M, out_dir=tmp_path / "o")
    assert res.name == "my_joint__2_" and res.yaml_path.name == "my_joint__2_.yaml"


def test_default_output_folder_and_units_in_fit_json(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    t, x, _ = free_decay(17, noise=2e-5)
    p = write_csv(tmp_path / "decay.csv", "time_s,displacement_m", zip(t, x))
    res = ch.characterize_damping(
        data_path=p, mass_kg=MASS_KG, length_m=LENGTH_M, stiffness_N_m_per_rad=K_TRUE
    )
    out = Path("results") / "characterize" / "damping-decay"
    assert res.yaml_path == out / "decay.yaml" and (out / "damping.png").is_file()
    info = json.loads((out / "fit.json").read_text())
    assert {"rest_offset_m", "peak_to_peak_amplitudes_m", "damping_N_m_s_per_rad"} <= set(info)
    assert info["data_sha256"] == hashlib.sha256(p.read_bytes()).hexdigest()
