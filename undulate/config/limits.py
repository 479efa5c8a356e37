"""Limits that keep every accepted config cheap to check and bounded to run (README, Configuration).

One place for every bound that is not a single field's range: the models, the YAML loader and
the pre-run cost estimate read them from here.
"""

from __future__ import annotations

from undulate.errors import ConfigError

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

# Sizes of a study, refused before any work starts (docs/security.md). Each bounds what one
# command holds in memory or runs; the largest is still hours of work on a cluster.
MAX_STUDY_RUNS = 1_000_000  # runs one study may ask for: the grid bound of every sweep
MAX_GRID_AXIS_VALUES = 10_000  # values of one --grid axis (counted before they are built)
MIN_MAGNITUDE = 1e-300  # a nonzero grid value smaller than this is subnormal: ratios overflow
MAX_POPSIZE = 10_000  # optimize: designs per generation (CMA-ES costs popsize x d^2 per step)
MAX_ROBUSTNESS_SAMPLES = 65_536  # robustness --samples: each sample runs every claim's studies
MAX_SEED = 2**32 - 2  # seeds: numpy's legacy generator (cma) takes 0 .. 2^32 - 1; cma adds 1
MAX_FIT_STARTS = 1_000  # calibrate --n-starts: each start is a whole local fit
MAX_PROFILE_POINTS = 1_000  # calibrate --profile-points per parameter: each point is a fit
MAX_PROFILE_SE_MULTIPLE = 100.0  # --profile-se: past 100 standard errors is past any bound
MAX_ALTERNATIVES = 10_000  # calibrate: combinations of discrete alternatives, a fit each
MAX_ANIMATION_FRAMES = 10_000  # animate --frames: every frame is drawn and held by the GIF writer
MAX_ANIMATION_PX = 4_096  # animate --width / height [px]: a frame is width x height x 3 bytes
MAX_SPECIMENS = 1_000  # characterize: specimens per CSV (the per-specimen fits are quadratic)
# trials of one observation (kind: trial, or undulate track targets): each trial folder is read
# and measured when the targets file loads (up to 2,000,000 frames each), before any run
MAX_TRIALS_PER_OBSERVATION = 50


def check_seed(seed: int, option: str = "--seed") -> int:
    """A seed every generator of a study takes: 0 to ``MAX_SEED`` (one ConfigError otherwise)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"{option}: a whole number from 0 to {MAX_SEED} (got {seed!r})")
    return seed


# Periods a steady-state estimate needs (undulate.steady): Aitken at the last three periods
# uses the last five per-period displacements.
MIN_ESTIMATE_PERIODS = 5
