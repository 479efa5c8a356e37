"""The report's parameter table: each value once, by name, with its unit and tag."""

from __future__ import annotations

import pytest

from undulate import config as cfg
from undulate.report.params import SETTING, parameter_rows, split_unit
from undulate.report.spec import PAPER_DIR, load_manifest, resolve
from undulate.sweeps.kinds import get_kind


def test_units_come_from_the_field_names():
    assert split_unit("stiffness_N_m_per_rad") == ("stiffness", "N m/rad")
    assert split_unit("damping_N_m_s_per_rad") == ("damping", "N m s/rad")
    assert split_unit("eps_m2_s2") == ("eps", "m^2/s^2")
    assert split_unit("link_inertias_kg_m2") == ("link_inertias", "kg m^2")
    assert split_unit("v_c_m_s") == ("v_c", "m/s")
    assert split_unit("mu_inf") == ("mu_inf", "")


@pytest.mark.parametrize("study_id", ["fig10", "fig08"])  # a stiffness and a frequency sweep
def test_the_rows_of_a_shipped_study_name_each_material_and_substrate_once(study_id):
    study = load_manifest().study(study_id)
    sweep = cfg.load_config(
        get_kind(study.kind).config_model(), resolve(PAPER_DIR / "studies.yaml", study.config)
    )
    rows = parameter_rows(sweep, cfg.value_sources(sweep))
    names = [r["name"] for r in rows]
    assert len(names) == len(set(names))
    by_name = {r["name"]: r for r in rows}
    pdms = by_name["label 3 (pdms) stiffness"]
    assert (pdms["value"], pdms["unit"], pdms["tag"]) == ("0.02", "N m/rad", "published")
    mu = by_name["cardboard normal mu_inf"]
    assert (mu["value"], mu["unit"], mu["tag"]) == ("0.85", "", "estimated")
    # the defaults the config leaves out are shown as the values the model uses
    assert by_name["link_lengths"]["value"] == "0.0574 x 5 (the equal split)"
    assert by_name["amplitude"]["value"].endswith("(27.5 deg)")
    # the run protocol and the solver are there; a choice without provenance is a setting
    # (the shipped studies stop when converged: their protocol has no n_periods)
    assert {"stop", "min_periods", "max_periods", "n_avg", "rtol", "atol", "method"} <= set(names)
    assert by_name["method"]["tag"] == SETTING
    assert not any("None" in r["value"] or "substrates." in r["name"] for r in rows)
