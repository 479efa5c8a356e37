"""`undulate characterize`: fits recover known parameters; bad data gives one clean DataError.

Every data set is synthetic, made here from known parameters plus seeded noise. Recovery is
measured in units of the reported standard error (and, at low noise, as a relative error).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest
import typer
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from undulate import characterize as ch
from undulate.cli.characterize import app
from undulate.config import CONFIG_ROOT, Experiment, Material, Substrate, load_config, validate
from undulate.errors import ConfigError, DataError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "bench-data"

# a 30 mm, 2 g PDMS-like joint specimen (docs/parameters.md)
LENGTH_M, MASS_KG, K_TRUE = 0.03, 0.002, 0.02
INERTIA = MASS_KG * LENGTH_M**2 / 3
SPEEDS = np.array([0.005, 0.01, 0.02, 0.03, 0.045, 0.06, 0.08, 0.1])
EXP_NORMAL = {"mu0": 0.45, "mu_inf": 0.85, "v_c_m_s": 0.02}
LINEAR_T = {"mu0": 0.03, "slope_s_per_m": 0.3}


@pytest.fixture(autouse=True)
def _strict_floats():
    with np.errstate(all="raise"):
        yield


# --------------------------------------------------------------------------- synthetic data
def cantilever(seed: int, noise_N: float, k=K_TRUE, specimens=("A", "B", "C"), scales=None):
    rng = np.random.default_rng(seed)
    scales = scales or [1.0] * len(specimens)
    v = np.tile(np.linspace(0.001, 0.006, 6), len(specimens))
    labels = np.repeat(np.array(specimens), 6)
    slope = 3 * k / LENGTH_M**2
    f = np.repeat(scales, 6) * slope * v + rng.normal(0.0, noise_N, v.size)
    return f, v, labels


def free_decay(seed: int, noise: float, zeta=0.06, fs=1000.0, duration=0.5, offset=3e-4, hold=0.0):
    rng = np.random.default_rng(seed)
    wn = math.sqrt(K_TRUE / INERTIA)
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0.0, duration, 1 / fs)
    tr = np.clip(t - hold, 0.0, None)
    with np.errstate(under="ignore"):
        x = 0.004 * np.exp(-zeta * wn * tr) * np.cos(wd * tr)
    return t, x + offset + rng.normal(0.0, noise, t.size), wd


def pulls(seed: int, law: str, params: dict, noise: float, reps: int = 4, speeds=SPEEDS):
    rng = np.random.default_rng(seed)
    v = np.repeat(speeds, reps)
    return v, np.abs(ch.law_mu(law, params, v) + rng.normal(0.0, noise, v.size))


def write_csv(path: Path, header: str, rows) -> Path:
    path.write_text(header + "\n" + "\n".join(",".join(str(c) for c in r) for r in rows) + "\n")
    return path


# --------------------------------------------------------------------------- reading
def test_read_bench_csv_skips_comments_blank_lines_and_extra_columns(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text(
        "# a comment\n\nforce_N, deflection_m ,specimen,notes\n0.1,0.001,A,x\n\n0.2,0.002,B,y\n"
    )
    data = ch.read_bench_csv(p, "stiffness")
    assert data.columns["force_N"].tolist() == [0.1, 0.2]
    assert data.columns["specimen"].tolist() == ["A", "B"]
    assert "notes" not in data.columns
    assert data.line_numbers.tolist() == [4, 6]
    assert data.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize(
    "kind, content, message",
    [
        ("stiffness", b"", "the file is empty"),
        ("stiffness", b"\n\n# only a comment\n", "the file is empty"),
        ("stiffness", b"force_N,deflection_m\n", "no data rows"),
        ("stiffness", b"force_N,defl\n1,2\n", "missing column(s) deflection_m"),
        ("stiffness", b"Force_N,deflection_m\n1,2\n", "case-sensitive"),
        ("stiffness", b"force_N;deflection_m\n1;2\n", "separated by commas"),
        (
            "stiffness",
            b"force_N,deflection_m\n0.1,abc\n",
            "line 2, column deflection_m: 'abc' is not a number",
        ),
        (
            "stiffness",
            b"force_N,deflection_m\n0.1,0.001\nnan,0.002\n",
            "line 3, column force_N: non-finite",
        ),
        ("stiffness", b"force_N,deflection_m\n0.1,inf\n", "non-finite value 'inf'"),
        ("stiffness", b"force_N,deflection_m\n0.1,1e400\n", "non-finite"),
        ("stiffness", b"force_N,deflection_m\n0.1,1e13\n", "out of range"),
        ("stiffness", b"force_N,deflection_m\n0.1,\n", "empty cell"),
        (
            "stiffness",
            b"force_N,deflection_m\n0.1,0.001,7\n",
            "3 cells, but the header has 2 columns",
        ),
        (
            "stiffness",
            b"force_N,deflection_m,specimen\n0.1,0.001, \n",
            "column specimen: empty cell",
        ),
        ("stiffness", b"force_N,force_N,deflection_m\n1,2,3\n", "duplicate column(s) force_N"),
        ("stiffness", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary content"),
        ("stiffness", b"force_N,deflection_m\n\xff\xfe\xfa,1\n", "not UTF-8 text"),
        ("damping", b"time_s,displacement_m,angle_rad\n0,1,2\n", "ambiguous columns"),
        ("damping", b"time_s,tip_mm\n0,1\n", "missing column(s) displacement_m"),
        ("friction", b"speed_m_s,force_N\n0.01,1\n", "missing column(s) weight_N"),
        ("friction", b"speed_m_s,mu,force_N,weight_N\n0.01,1,1,1\n", "ambiguous columns"),
    ],
)
def test_unusable_files_raise_one_readable_data_error(tmp_path, kind, content, message):
    p = tmp_path / "bad.csv"
    p.write_bytes(content)
    with pytest.raises(DataError) as err:
        ch.read_bench_csv(p, kind)
    assert message in str(err.value)
    assert str(p) in str(err.value)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(DataError, match="not found"):
        ch.read_bench_csv(tmp_path / "nope.csv", "friction")
    with pytest.raises(DataError, match="is a directory"):
        ch.read_bench_csv(tmp_path, "friction")


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(content=st.binary(max_size=400))
def test_random_bytes_never_crash_the_reader(tmp_path, content):
    p = tmp_path / "fuzz.csv"
    p.write_bytes(content)
    for kind in ("stiffness", "damping", "friction"):
        with contextlib.suppress(DataError):
            ch.read_bench_csv(p, kind)


CELLS = st.sampled_from(
    ["0", "1", "-1", "0.001", "0.02", "1e-300", "1e11", "-0.5", "2", "0.1", "0.1", "0.3"]
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(rows=st.lists(st.tuples(CELLS, CELLS, CELLS), min_size=0, max_size=40))
def test_random_numeric_tables_end_in_a_result_or_a_data_error(tmp_path, rows):
    """The whole fit path (no figures): any table either fits or raises DataError."""
    for kind, header in (
        ("stiffness", "force_N,deflection_m,x"),
        ("friction", "speed_m_s,force_N,weight_N"),
        ("damping", "time_s,angle_rad,x"),
    ):
        p = write_csv(tmp_path / f"{kind}.csv", header, rows)
        try:
            d = ch.read_bench_csv(p, kind)
            c = d.columns
            if kind == "stiffness":
                ch.fit_stiffness(c["force_N"], c["deflection_m"], length_m=0.03)
            elif kind == "friction":
                ch.fit_friction(c["speed_m_s"], ch.friction_samples(d))
            else:
                ch.fit_damping(
                    c["time_s"],
                    c["angle_rad"],
                    stiffness_N_m_per_rad=0.02,
                    mass_kg=0.002,
                    length_m=0.03,
                )
        except DataError:
            pass


# --------------------------------------------------------------------------- stiffness
def test_stiffness_recovered_within_reported_se_and_se_is_honest():
    z = []
    for seed in range(200):
        f, v, _ = cantilever(seed, noise_N=0.01)
        fit = ch.fit_stiffness(f, v, length_m=LENGTH_M)
        z.append((fit.stiffness_N_m_per_rad - K_TRUE) / fit.stiffness_se_N_m_per_rad)
    z = np.abs(np.array(z))
    assert np.all(z[:20] < 3)
    assert 0.90 <= np.mean(z < 2) <= 0.99  # nominal 95 % (t with 17 dof)
    assert np.mean(z < 3) >= 0.98


def test_stiffness_low_noise_within_half_a_percent_and_r2():
    f, v, _ = cantilever(1, noise_N=1e-4)
    fit = ch.fit_stiffness(f, v, length_m=LENGTH_M)
    assert fit.stiffness_N_m_per_rad == pytest.approx(K_TRUE, rel=5e-3)
    assert fit.r2 > 0.9999
    assert fit.slope_N_per_m == pytest.approx(3 * K_TRUE / LENGTH_M**2, rel=5e-3)


def test_stiffness_per_specimen_values_and_spread():
    scales = [0.95, 1.0, 1.05]
    f, v, labels = cantilever(2, noise_N=1e-4, scales=scales)
    fit = ch.fit_stiffness(f, v, length_m=LENGTH_M, specimen=labels)
    assert [s.specimen for s in fit.specimens] == ["A", "B", "C"]
    for s, scale in zip(fit.specimens, scales):
        assert s.stiffness_N_m_per_rad == pytest.approx(scale * K_TRUE, rel=5e-3)
        assert s.n_points == 6
    assert fit.n_points == 18  # the main fit uses every point
    assert fit.stiffness_N_m_per_rad == pytest.approx(K_TRUE, rel=0.01)
    assert fit.specimen_spread_N_m_per_rad == pytest.approx(0.05 * K_TRUE, rel=0.05)
    assert any("spread" in n for n in fit.notes)


@pytest.mark.parametrize(
    "force, deflection, message",
    [
        ([0.1, 0.2], [0.001, 0.002], "too few points"),
        ([0.1, 0.2, 0.3], [0.001, 0.0, 0.003], "non-positive deflection_m"),
        ([0.1, 0.2, 0.3], [0.001, -0.002, 0.003], "non-positive deflection_m"),
        ([0.1, 0.2, 0.3], [0.002, 0.002, 0.002], "too few distinct deflections"),
        ([-0.1, -0.2, -0.3], [0.001, 0.002, 0.003], "does not increase"),
    ],
)
def test_stiffness_errors(force, deflection, message):
    with pytest.raises(DataError, match=message):
        ch.fit_stiffness(np.array(force), np.array(deflection), length_m=LENGTH_M)


def test_stiffness_error_names_the_lines_and_bad_length(tmp_path):
    p = write_csv(
        tmp_path / "s.csv", "force_N,deflection_m", [(0.1, 0.001), (0.2, 0.002), (0.3, -0.003)]
    )
    with pytest.raises(DataError, match=r"line\(s\) 4"):
        ch.characterize_stiffness(data_path=p, length_m=LENGTH_M, out_dir=tmp_path / "o")
    p2 = write_csv(
        tmp_path / "s2.csv", "force_N,deflection_m", [(0.1, 0.001), (0.2, 0.002), (0.3, 0.003)]
    )
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(DataError, match="--length must be a positive"):
            ch.characterize_stiffness(data_path=p2, length_m=bad, out_dir=tmp_path / "o")


# --------------------------------------------------------------------------- damping
def _delta(zeta):
    return 2 * math.pi * zeta / math.sqrt(1 - zeta**2)


def test_damping_recovered_within_reported_se():
    zeta = 0.06
    z, rel = [], []
    for seed in range(30):
        t, x, _ = free_decay(seed, noise=2e-5, zeta=zeta)  # 0.5 % of the initial amplitude
        fit = ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
        z.append((fit.damping_ratio - zeta) / fit.damping_ratio_se)
        rel.append(fit.damping_ratio / zeta - 1)
    z = np.abs(np.array(z))
    assert np.mean(z < 2) >= 0.9
    assert np.all(z < 3)
    assert np.max(np.abs(rel)) < 0.06


@pytest.mark.parametrize("zeta", [0.02, 0.06, 0.1])
def test_damping_low_noise_within_one_percent(zeta):
    t, x, wd = free_decay(3, noise=1e-6, zeta=zeta, fs=2000.0)
    fit = ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
    b_true = 2 * zeta * math.sqrt(K_TRUE * INERTIA)
    assert fit.log_decrement == pytest.approx(_delta(zeta), rel=0.01)
    assert fit.log_decrement_fit == pytest.approx(_delta(zeta), rel=0.01)
    assert fit.damping_ratio == pytest.approx(zeta, rel=0.01)
    assert fit.damping_N_m_s_per_rad == pytest.approx(b_true, rel=0.01)
    assert fit.damped_omega_rad_s == pytest.approx(wd, rel=1e-3)
    assert fit.natural_omega_rad_s == pytest.approx(fit.model_omega_rad_s, rel=2e-3)
    assert fit.inertia_kg_m2 == pytest.approx(INERTIA)
    assert fit.offset == pytest.approx(3e-4, abs=2e-5)
    assert fit.cycles == fit.amplitudes.size - 1 >= 3
    assert not fit.notes


def test_damping_hold_before_release_and_cycles_option():
    t, x, _ = free_decay(4, noise=1e-5, hold=0.05)
    fit_all = ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
    fit_3 = ch.fit_damping(
        t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M, cycles=3
    )
    assert fit_3.cycles == 3 and fit_3.amplitudes.size == 4
    assert fit_3.peak_times_s[0] > 0.05
    for fit in (fit_all, fit_3):
        assert fit.damping_ratio == pytest.approx(0.06, rel=0.03)
    with pytest.raises(DataError, match="has only"):
        ch.fit_damping(
            t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M, cycles=99
        )
    with pytest.raises(DataError, match="at least 2"):
        ch.fit_damping(
            t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M, cycles=1
        )


def _decay_error(t, x):
    with pytest.raises(DataError) as err:
        ch.fit_damping(t, x, stiffness_N_m_per_rad=K_TRUE, mass_kg=MASS_KG, length_m=LENGTH_M)
    return str(err.value)


def test_damping_errors():
    t = np.arange(0.0, 0.5, 1e-3)
    rng = np.random.default_rng(5)
    sine = 0.004 * np.cos(180.0 * t)
    assert "does not decay" in _decay_error(t, sine)
    assert "does not decay" in _decay_error(t, sine + rng.normal(0, 2e-5, t.size))
    growing = 0.004 * np.exp(3.0 * t) * np.cos(180.0 * t)
    assert "does not decay" in _decay_error(t, growing)
    assert "too few oscillation peaks" in _decay_error(t, 0.004 * np.exp(-20 * t))  # overdamped
    t_short, x_short, _ = free_decay(6, noise=1e-5, duration=0.07)
    assert "too few oscillation peaks" in _decay_error(t_short, x_short)
    assert "constant" in _decay_error(t, np.full(t.size, 0.001))
    assert "strictly increasing" in _decay_error(t[::-1], sine)
    assert "too few samples" in _decay_error(t[:10], sine[:10])
    coarse = np.arange(0.0, 1.0, 1 / 120.0)  # 4 samples per oscillation of 30 Hz
    assert "samples per oscillation" in _decay_error(
        coarse, np.exp(-3 * coarse) * np.cos(2 * np.pi * 30 * coarse + 0.3)
    )
    with pytest.raises(DataError, match="--mass must be a positive"):
        ch.fit_damping(t, sine, stiffness_N_m_per_rad=K_TRUE, mass_kg=0.0, length_m=LENGTH_M)


# --------------------------------------------------------------------------- friction
def test_exp_plateau_data_picks_exp_plateau_and_recovers_parameters():
    z, picks = [], []
    for seed in range(40):
        v, mu = pulls(seed, "exp_plateau", EXP_NORMAL, noise=0.02)
        fit = ch.fit_friction(v, mu)
        picks.append(fit.best)
        law = fit.laws["exp_plateau"]
        assert law.dof == SPEEDS.size - 3
        z.append([(law.params[k] - EXP_NORMAL[k]) / law.se[k] for k in EXP_NORMAL])
    assert picks == ["exp_plateau"] * 40
    # SEs from 8 means with 5 dof: t_5 gives 90 % within 2 SE and 97 % within 3 SE
    z = np.abs(np.array(z))
    assert np.all(np.mean(z < 2, axis=0) >= 0.75)
    assert np.all(np.mean(z < 3, axis=0) >= 0.85)
    v, mu = pulls(0, "exp_plateau", EXP_NORMAL, noise=0.002)
    fit = ch.fit_friction(v, mu)
    for k, value in EXP_NORMAL.items():
        assert fit.best_fit.params[k] == pytest.approx(value, rel=0.03)
    assert fit.best_fit.r2 > 0.999
    assert fit.laws["exp_plateau"].aic < fit.laws["linear"].aic < fit.laws["constant"].aic


def test_linear_data_picks_linear_and_recovers_parameters():
    picks, z = [], []
    for seed in range(40):
        v, mu = pulls(seed, "linear", LINEAR_T, noise=0.002)
        fit = ch.fit_friction(v, mu)
        picks.append(fit.best)
        law = fit.laws["linear"]
        z.append([(law.params[k] - LINEAR_T[k]) / law.se[k] for k in LINEAR_T])
    # AIC on 8 means lets exp_plateau's extra curvature win by chance now and then (4 of
    # these 40 seeds, 6 of 50 in a longer check); never constant
    assert picks.count("linear") >= 32
    assert "constant" not in picks
    assert picks[0] == "linear"
    assert np.all(np.mean(np.abs(np.array(z)) < 3, axis=0) >= 0.9)
    v, mu = pulls(0, "linear", LINEAR_T, noise=2e-4)
    fit = ch.fit_friction(v, mu)
    assert fit.best == "linear"
    for k, value in LINEAR_T.items():
        assert fit.best_fit.params[k] == pytest.approx(value, rel=0.03)


def test_per_speed_statistics_forced_law_and_mu_column():
    v, mu = pulls(7, "exp_plateau", EXP_NORMAL, noise=0.01, reps=3)
    fit = ch.fit_friction(v, mu, law="linear")
    assert fit.best == "linear" and fit.forced
    assert fit.speeds_m_s.tolist() == SPEEDS.tolist()
    assert fit.counts.tolist() == [3] * SPEEDS.size
    np.testing.assert_allclose(fit.mu_mean, mu.reshape(-1, 3).mean(axis=1))
    np.testing.assert_allclose(fit.mu_std, mu.reshape(-1, 3).std(axis=1, ddof=1))
    assert fit.laws["linear"].aic == pytest.approx(8 * math.log(fit.laws["linear"].rss / 8) + 4)


def test_exp_plateau_needs_four_speeds_and_forcing_it_fails_cleanly():
    v, mu = pulls(8, "linear", LINEAR_T, noise=0.001, speeds=np.array([0.01, 0.05, 0.1]))
    fit = ch.fit_friction(v, mu)
    assert not fit.laws["exp_plateau"].fitted
    assert "needs at least 4 speeds" in fit.laws["exp_plateau"].message
    assert fit.best in ("constant", "linear")
    with pytest.raises(DataError, match="cannot fit the exp_plateau law"):
        ch.fit_friction(v, mu, law="exp_plateau")


@pytest.mark.parametrize(
    "rows, message",
    [
        ([(0.01, 0.1, 0.2), (0.02, 0.1, 0.2)], "too few speeds"),
        (
            [(0.01, 0.1, 0.2), (0.02, 0.1, 0.0), (0.03, 0.1, 0.2)],
            r"non-positive weight_N at line\(s\) 3",
        ),
        ([(0.01, -0.1, 0.2), (0.02, 0.1, 0.2), (0.03, 0.1, 0.2)], "negative force_N"),
        ([(-0.01, 0.1, 0.2), (0.02, 0.1, 0.2), (0.03, 0.1, 0.2)], "negative speed_m_s"),
    ],
)
def test_friction_errors(tmp_path, rows, message):
    p = write_csv(tmp_path / "f.csv", "speed_m_s,force_N,weight_N", rows)
    with pytest.raises(DataError, match=message):
        ch.characterize_friction(data_path=p, direction="normal", out_dir=tmp_path / "o")


# --------------------------------------------------------------------------- files written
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


# --------------------------------------------------------------------------- CLI
runner = CliRunner()


def _cli(args):
    root = typer.Typer()
    root.add_typer(app, name="characterize")
    return runner.invoke(root, ["characterize", *map(str, args)])


def test_cli_commands_succeed(tmp_path):
    f, v, labels = cantilever(13, noise_N=0.003)
    ps = write_csv(tmp_path / "s.csv", "force_N,deflection_m,specimen", zip(f, v, labels))
    r = _cli(["stiffness", ps, "--length", LENGTH_M, "--out", tmp_path / "s"])
    assert r.exit_code == 0, r.output
    assert "k = " in r.stdout and (tmp_path / "s" / "s.yaml").is_file()
    t, x, _ = free_decay(14, noise=2e-5)
    pd_ = write_csv(tmp_path / "d.csv", "time_s,displacement_m", zip(t, x))
    r = _cli(
        [
            "damping",
            pd_,
            "--stiffness",
            K_TRUE,
            "--mass",
            MASS_KG,
            "--length",
            LENGTH_M,
            "--out",
            tmp_path / "d",
        ]
    )
    assert r.exit_code == 0, r.output
    assert "zeta = " in r.stdout
    vv, mu = pulls(15, "exp_plateau", EXP_NORMAL, noise=0.01)
    pf = write_csv(tmp_path / "f.csv", "speed_m_s,mu", zip(vv, mu))
    r = _cli(
        ["friction", pf, "--direction", "normal", "--law", "exp_plateau", "--out", tmp_path / "f"]
    )
    assert r.exit_code == 0, r.output
    assert "chosen: exp_plateau (forced with --law)" in r.stdout


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"\x00\x01\x02garbage\xff",
        b"\xff\xfe\xfd\xfc",
        b"a,b,c\n1,2,3\n",
        b"time_s\nnot,a,number\n",
    ],
)
@pytest.mark.parametrize(
    "command",
    [
        ["stiffness", "--length", "0.03"],
        ["damping", "--stiffness", "0.02", "--mass", "0.002", "--length", "0.03"],
        ["friction", "--direction", "tangential"],
    ],
)
def test_cli_bad_files_exit_2_without_traceback(tmp_path, content, command):
    p = tmp_path / "bad.csv"
    p.write_bytes(content)
    r = _cli([command[0], p, *command[1:], "--out", tmp_path / "o"])
    assert r.exit_code == 2
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert "Traceback" not in r.output
    assert not (tmp_path / "o").exists()


def test_cli_reports_named_missing_columns_and_bad_options(tmp_path):
    p = write_csv(tmp_path / "f.csv", "speed_m_s,force_N", [(0.01, 0.1)])
    r = _cli(["friction", p, "--direction", "normal"])
    assert r.exit_code == 2 and "missing column(s) weight_N" in r.stderr
    r = _cli(["friction", p, "--direction", "sideways"])
    assert r.exit_code == 2 and "Traceback" not in r.output  # click's usage error
    r = _cli(["stiffness", p, "--length", "nan"])
    assert r.exit_code == 2 and "--length must be a positive" in r.stderr
    r = _cli(["stiffness", tmp_path / "missing.csv", "--length", "0.03"])
    assert r.exit_code == 2 and "not found" in r.stderr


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
