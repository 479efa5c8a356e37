"""Design variables of a study over an experiment: every ``*`` expanded, integer fields made
integer variables, the experiment at a set of values, and the batch that computes them.

The parameterisation itself (grid axes, variables and choices, their command-line forms and
:func:`check_design`) is :mod:`undulate.config.space`, re-exported here for the studies.
Values reach an experiment as :class:`~undulate.config.assign.Assignment` s, as ``--set`` values
do (:func:`experiment_at`), and are validated by the same models as a YAML file; a new
``body.n_links`` resizes the joint list first (:func:`~undulate.config.assign.resize_joints`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate import config as cfg
from undulate.config.assign import N_LINKS, WILDCARD, expand_path, repeated
from undulate.config.assign import resize_joints as resize_joints
from undulate.config.loading import experiment_at as experiment_at
from undulate.config.space import GRID_FORMS as GRID_FORMS
from undulate.config.space import MAX_AXIS_VALUES as MAX_AXIS_VALUES
from undulate.config.space import Axis as Axis
from undulate.config.space import Choice, DesignVariable, Variable, expand, node_at
from undulate.config.space import Value as Value
from undulate.config.space import bound_values as bound_values
from undulate.config.space import check_design as check_design
from undulate.config.space import largest_body as largest_body
from undulate.config.space import parse_axis as parse_axis
from undulate.config.space import parse_design_variable as parse_design_variable
from undulate.config.space import scalar as scalar
from undulate.errors import ConfigError
from undulate.sweeps.batch import evaluate

if TYPE_CHECKING:
    from undulate.sweeps.execution import ExecutionSettings


def expand_all(variables: Sequence[DesignVariable], doc: Mapping[str, Any]) -> list[DesignVariable]:
    """Every ``*`` expanded over the list it stands in (a choice too): one variable per index of
    the base's list. With ``body.n_links`` varied too the lists change length with the design,
    so the two are refused together. No path twice."""
    out: list[DesignVariable] = []
    n_links_varied = any(var.path == N_LINKS for var in variables)
    for var in variables:
        if n_links_varied and WILDCARD in var.path.split("."):
            raise ConfigError(
                f"--vary {var.path}: {WILDCARD} is one variable per index of the base "
                f"experiment's list, but {N_LINKS} is varied too and the lists of other bodies "
                f"have other lengths; keep {N_LINKS} fixed (--set {N_LINKS}=N) or vary the "
                "joints by index"
            )
        paths = expand_path(var.path, doc)
        if isinstance(var, Choice):
            out += [Choice(path, var.options) for path in paths]
        else:
            out += expand(var, doc)
    twice = repeated(v.path for v in out)
    if twice:
        raise ConfigError(f"{twice[0]}: varied twice; give each config path once")
    return out


def integer_fields(
    base: cfg.Experiment, variables: Sequence[DesignVariable]
) -> list[DesignVariable]:
    """A linear variable over a field that holds an integer (``body.n_links=3:12``) with
    whole-number bounds becomes an integer variable; the others are returned unchanged."""
    doc = base.model_dump(mode="json")
    out: list[DesignVariable] = []
    for var in variables:
        if isinstance(var, Variable) and var.scale == "linear":
            node = node_at(doc, var.path)
            whole = var.low == int(var.low) and var.high == int(var.high)
            if isinstance(node, int) and not isinstance(node, bool) and whole:
                out.append(Variable(var.path, var.low, var.high, "int"))
                continue
        out.append(var)
    return out


def point_store_batch(
    *, store_dir: Path, execution: ExecutionSettings
) -> Callable[[Sequence[cfg.Experiment], str], list[dict[str, Any]]]:
    """:func:`undulate.sweeps.batch.evaluate` through the run cache at ``store_dir`` with
    these settings: the call it returns takes the experiments and the progress label."""

    def run(experiments: Sequence[cfg.Experiment], label: str) -> list[dict[str, Any]]:
        return evaluate(experiments, execution, store_dir=store_dir, label=label)

    return run
