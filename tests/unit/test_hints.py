"""Help that helps: an unknown config field is named with the fields it most likely meant, a
CLI choice with the value it most likely meant, a substrate a sweep does not list with how to
add it."""

from __future__ import annotations

import pytest

from undulate import config as cfg
from undulate.config.errors import did_you_mean, not_one_of
from undulate.errors import ConfigError

SIMULATE = cfg.CONFIG_ROOT / "experiments" / "simulate.yaml"
SWEEP = cfg.CONFIG_ROOT / "experiments" / "sweep_frequency.yaml"


def test_did_you_mean_prefers_the_field_with_its_unit_then_close_spellings():
    assert did_you_mean("omega", ["amplitude_rad", "mode", "omega_rad_s"]) == ["omega_rad_s"]
    assert did_you_mean("muinf", ["mu0", "mu_inf", "v_c_m_s"]) == ["mu_inf"]
    assert did_you_mean("zzz", ["mu0", "mu_inf"]) == []


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        (
            "actuation.omega=10",
            "actuation.omega: Extra inputs are not permitted; did you mean omega_rad_s?",
        ),
        ("substrate.normal.muinf=1", "did you mean mu_inf?"),
        ("protocol.periods=3", "did you mean n_periods or min_periods or max_periods?"),
        ("bodyy.n_links=3", "did you mean body?"),
    ],
)
def test_an_unknown_field_names_the_one_meant(override, expected):
    with pytest.raises(ConfigError) as err:
        cfg.load_config(cfg.Experiment, SIMULATE, [override])
    assert expected in str(err.value)


def test_an_unknown_field_with_nothing_close_gets_no_guess():
    with pytest.raises(ConfigError) as err:
        cfg.load_config(cfg.Experiment, SIMULATE, ["actuation.qqqq=1"])
    assert "Extra inputs are not permitted" in str(err.value)
    assert "did you mean" not in str(err.value)


def test_a_cli_choice_names_the_value_meant():
    assert not_one_of("--method", "morri", ["morris", "sobol"]) == (
        "--method: 'morri' is not one of morris, sobol; did you mean morris?"
    )
    assert "did you mean" not in not_one_of("--method", "xyz", ["morris", "sobol"])


def _sweep():
    from undulate.sweeps.kinds import get_kind

    return cfg.load_config(get_kind("sweep-frequency").config_model(), SWEEP)


def test_a_shipped_substrate_the_sweep_does_not_list_says_how_to_add_it():
    sweep = _sweep()
    assert [s.name for s in sweep.substrates] == ["cardboard", "panel"]
    with pytest.raises(ConfigError) as err:
        sweep.select_substrates(["cloth"])
    text = str(err.value)
    assert "'cloth' is a shipped substrate" in text
    assert "--set 'substrates=[cardboard,panel,cloth]'" in text
    with pytest.raises(ConfigError, match="did you mean cloth"):
        sweep.select_substrates(["clth"])
    with pytest.raises(ConfigError, match=r"path/to/felt\.yaml"):
        sweep.select_substrates(["felt"])
