"""Calibration: estimate free config parameters from observations (``undulate calibrate``).

- ``targets``: the targets file (observations, free parameters, discrete alternatives);
- ``problem``: the parameter vector, the runs, the residuals and the pluggable model;
- ``fit``: multi-start least squares, global stage, uncertainty, profiles, labels, over
  ``identifiability`` (standard errors, profile grids and intervals, the labels);
- ``workflow``: the run folder (tables, fit.json, calibrated configs, figures, summary);
- ``outputs``: the calibrated config files and the one-screen summary.
"""

from undulate.calibration.fit import FitResult, FitSettings, fit
from undulate.calibration.problem import (
    FAILED_RESIDUAL,
    Evaluator,
    Problem,
    Request,
    SimulationEvaluator,
    build_problem,
)
from undulate.calibration.targets import Targets, load_targets
from undulate.calibration.workflow import CalibrationResult, run_calibration

__all__ = [
    "FAILED_RESIDUAL",
    "CalibrationResult",
    "Evaluator",
    "FitResult",
    "FitSettings",
    "Problem",
    "Request",
    "SimulationEvaluator",
    "Targets",
    "build_problem",
    "fit",
    "load_targets",
    "run_calibration",
]
