"""A reduced copy of the paper's studies (two substrates, three materials, three or so
frequencies, a short protocol), so that `undulate reproduce` and `undulate report` run end to
end in a few seconds. The shipped manifest and claims are used unchanged; the claims on the
substrates left out have no data."""

from __future__ import annotations

import shutil
from pathlib import Path

import yaml

from undulate.report.spec import PAPER_DIR

SUBSTRATES = ["cardboard", "panel"]
MATERIALS = [3, 4, 5]
UNIFORM = [[m] * 3 for m in MATERIALS]
# the steady-state stop, short and inside a loose budget, so that most runs are converged (the
# estimate counts the present drift over 75 periods, so in 12 periods only a loose budget is
# met: helpers.settling)
PROTOCOL = {
    "stop": "converged",
    "min_periods": 5,
    "max_periods": 12,
    "n_avg": 2,
    "samples_per_period": 40,
    "steady_rtol": 0.1,
}
FALSE_LAW = [[a, b, c] for a in MATERIALS for b in MATERIALS for c in MATERIALS if a > b <= c]
CHANGES = {
    "fig08.yaml": {"substrates": SUBSTRATES, "joint_sets": UNIFORM},
    "fig10.yaml": {"substrates": SUBSTRATES, "materials": MATERIALS},
    "fig11.yaml": {},
    "fig12.yaml": {
        "substrates": SUBSTRATES,
        "joint_sets": UNIFORM,
        "omega": {"start_rad_s": 10.0, "stop_rad_s": 20.0, "step_rad_s": 5.0},
    },
    "fig13.yaml": {
        "substrates": SUBSTRATES,
        "omega": {"start_rad_s": 10.0, "stop_rad_s": 30.0, "step_rad_s": 10.0},
    },
    "table1.yaml": {
        "substrates": SUBSTRATES,
        "joint_sets": [[3, 5, 4], [4, 5, 3], *UNIFORM],
    },
    "false_law.yaml": {"joint_sets": [[3, 5, 4], *FALSE_LAW]},
}


def write_reduced_studies(folder: Path) -> Path:
    """Write the reduced manifest and study configs into ``folder``; return the manifest."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, change in CHANGES.items():
        doc = yaml.safe_load((PAPER_DIR / name).read_text())
        doc.update(change)
        doc["protocol"] = {**doc["protocol"], **PROTOCOL}
        (folder / name).write_text(yaml.safe_dump(doc, sort_keys=False))
    shutil.copyfile(PAPER_DIR / "claims.yaml", folder / "claims.yaml")
    manifest = yaml.safe_load((PAPER_DIR / "studies.yaml").read_text())
    for study in manifest["studies"]:
        if study["id"] == "fig10":
            study["figures"] = False  # nine figures: the slowest part of the reduced study
    (folder / "studies.yaml").write_text(yaml.safe_dump(manifest, sort_keys=False))
    return folder / "studies.yaml"
