"""Configuration: pydantic models of every YAML file, name resolution and dotted overrides.

Every number carries its unit in its field name (SI throughout). Models forbid unknown keys,
reject NaN/inf and do not coerce strings to numbers. A reference to a substrate, material,
actuation or body is either a shipped name (``configs/<kind>/<name>.yaml``) or a path to a
``.yaml`` file, so files written by ``undulate characterize`` plug in directly.

This package knows nothing about numpy kernels; :mod:`undulate.assemble` turns a validated
experiment into kernel arrays. Its modules, each imported here so that ``undulate.config.X``
names every public object:

- ``schema``: the models, one module per concept (friction, material, actuation, body, run,
  sweeps; ``base`` holds the strict base model and the provenance tags);
- ``resolution``: shipped names (``CONFIG_ROOT``), paths, stiffness labels and a body's label;
- ``loader``: the YAML loader and text reader with their safety limits;
- ``overrides``: the ``--set key.path=value`` engine;
- ``errors``: pydantic errors flattened to ``field.path: message`` lines;
- ``loading``: read, override, resolve and validate in one call;
- ``hashing``: the content hash of a resolved config;
- ``limits``: the bounds that keep every accepted config cheap to check and bounded to run;
- ``space``: numeric variables over config paths (bounds, scale), for fits and searches.
"""

from undulate.config.errors import _field_bounds, format_validation_error
from undulate.config.hashing import config_hash
from undulate.config.limits import (
    COST_REFUSAL_FACTOR,
    MAX_DOCUMENT_BYTES,
    MAX_NESTING,
    MAX_NODES,
    MAX_SAMPLES,
    MIN_WAVE_SPAN_RAD,
    OMEGA_MAX_RAD_S,
    OMEGA_MIN_RAD_S,
    OMEGA_STEP_MIN_RAD_S,
    RHS_EVALS_PER_PERIOD_MIN,
    WORK_PER_S_MAX,
)
from undulate.config.loader import YamlRefused, parse_yaml, read_text, read_yaml
from undulate.config.loading import load_config, validate
from undulate.config.overrides import REFERENCE_KINDS, apply_overrides, parse_override
from undulate.config.resolution import (
    CONFIG_ROOT,
    SHIPPED_KINDS,
    resolve_material,
    resolve_reference,
    shipped_names,
)
from undulate.config.schema.actuation import (
    WAVE_MODELS,
    Actuation,
    Angles,
    IdealServo,
    MotorServo,
    Phases,
    RateLimitedServo,
    Servo,
    SineWave,
    SquareWave,
    TableWave,
    TrapezoidWave,
    Waveform,
)
from undulate.config.schema.base import Model, Provenance, Tag, value_sources
from undulate.config.schema.body import Body, Contact, Inertia, Length, Mass
from undulate.config.schema.friction import (
    LAW_MODELS,
    ConstantLaw,
    ExpPlateauLaw,
    FrictionLaw,
    LinearLaw,
    Mu,
    Substrate,
    TableLaw,
)
from undulate.config.schema.material import Material
from undulate.config.schema.run import (
    ActuationRef,
    BodyRef,
    Experiment,
    MaterialRef,
    Protocol,
    RunSettings,
    Solver,
    SubstrateRef,
    check_run_cost,
    estimate_run_cost,
)
from undulate.config.schema.sweeps import (
    FieldAxis,
    FieldSweep,
    FrequencySweep,
    OmegaGrid,
    StiffnessSweep,
)
from undulate.errors import ConfigError
from undulate.labels import body_label  # the one spelling of a body, re-exported

__all__ = [
    "CONFIG_ROOT",
    "COST_REFUSAL_FACTOR",
    "LAW_MODELS",
    "MAX_DOCUMENT_BYTES",
    "MAX_NESTING",
    "MAX_NODES",
    "MAX_SAMPLES",
    "MIN_WAVE_SPAN_RAD",
    "OMEGA_MAX_RAD_S",
    "OMEGA_MIN_RAD_S",
    "OMEGA_STEP_MIN_RAD_S",
    "REFERENCE_KINDS",
    "RHS_EVALS_PER_PERIOD_MIN",
    "SHIPPED_KINDS",
    "WAVE_MODELS",
    "WORK_PER_S_MAX",
    "Actuation",
    "ActuationRef",
    "Angles",
    "Body",
    "BodyRef",
    "ConfigError",
    "ConstantLaw",
    "Contact",
    "ExpPlateauLaw",
    "Experiment",
    "FieldAxis",
    "FieldSweep",
    "FrequencySweep",
    "FrictionLaw",
    "IdealServo",
    "Inertia",
    "Length",
    "LinearLaw",
    "Mass",
    "Material",
    "MaterialRef",
    "Model",
    "MotorServo",
    "Mu",
    "OmegaGrid",
    "Phases",
    "Protocol",
    "Provenance",
    "RateLimitedServo",
    "RunSettings",
    "Servo",
    "SineWave",
    "Solver",
    "SquareWave",
    "StiffnessSweep",
    "Substrate",
    "SubstrateRef",
    "TableLaw",
    "TableWave",
    "Tag",
    "TrapezoidWave",
    "Waveform",
    "YamlRefused",
    "_field_bounds",
    "apply_overrides",
    "body_label",
    "check_run_cost",
    "config_hash",
    "estimate_run_cost",
    "format_validation_error",
    "load_config",
    "parse_override",
    "parse_yaml",
    "read_text",
    "read_yaml",
    "resolve_material",
    "resolve_reference",
    "shipped_names",
    "validate",
    "value_sources",
]
