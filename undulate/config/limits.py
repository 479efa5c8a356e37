"""Limits that keep every accepted config cheap to check and bounded to run (README, Configuration).

One place for every bound that is not a single field's range: the models, the YAML loader and
the pre-run cost estimate read them from here.
"""

from __future__ import annotations

OMEGA_MIN_RAD_S = 0.01  # one period is 628 s: slower drives are a typo, not an experiment
OMEGA_MAX_RAD_S = 1000.0
OMEGA_STEP_MIN_RAD_S = 1e-3  # a frequency grid step; the grid has at most 10000 values anyway
MIN_WAVE_SPAN_RAD = 1e-6  # a table waveform must move at least this much (it is normalised)
MAX_SAMPLES = 1_000_000  # output samples per run: the trajectory (~100 B each) stays in memory
MAX_DOCUMENT_BYTES = 262_144  # one YAML file, --set value or waveform CSV (256 KiB, ~5 s to parse)
MAX_NESTING = 100  # levels of lists/mappings in a YAML document (after alias expansion)
MAX_NODES = 100_000  # values in a YAML document after alias expansion (billion laughs)

# The pre-run cost estimate (check_run_cost). Lower bounds, so a refused run is hopeless: every
# integrator in undulate needs more than RHS_EVALS_PER_PERIOD_MIN right-hand-side evaluations per
# drive period (measured minimum 31, BDF at rtol = atol = 1e-2; 108 for the explicit methods), and
# each output sample costs at least one unit of work. WORK_PER_S_MAX is 10-30x the rate measured
# on a 2-core laptop (3e5-7e5 evaluations per second), so a fast machine is not refused either.
RHS_EVALS_PER_PERIOD_MIN = 20
WORK_PER_S_MAX = 1e7
COST_REFUSAL_FACTOR = 100.0
