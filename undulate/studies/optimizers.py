"""The optimiser adapters of ``undulate optimize``: CMA-ES (one objective, the ``cma``
package) and NSGA-II (speed and cost of transport, ``pymoo``), both searching the unit cube,
and the checkpoint that holds an optimiser's state between generations (``checkpoint.pkl``: a
pickle, used for resumption only; written atomically).

The random numbers come from one seeded generator held in the optimiser, so a resumed
optimisation with the same seed ends with the same result.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np

from undulate import storage
from undulate.errors import StorageError

CHECKPOINT = "checkpoint.pkl"
CHECKPOINT_FORMAT = "undulate-optimize/1"
SIGMA0 = 0.3  # CMA-ES initial step, in units of each variable's range


class _Normal:
    """Standard normal samples from one seeded generator (CMA-ES's ``randn``; picklable)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _pymoo_problem(n_var: int) -> Any:
    from pymoo.core.problem import Problem

    return Problem(n_var=n_var, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)


def new_optimizer(objective: str, d: int, popsize: int, seed: int) -> Any:
    if objective == "pareto":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        alg = NSGA2(pop_size=popsize)
        alg.setup(_pymoo_problem(d), seed=seed, termination=("n_gen", 10**9))
        return alg
    import cma

    # CMA-ES needs two dimensions at least: a one-variable search carries an unused coordinate
    n = max(d, 2)
    options = {
        "bounds": [0.0, 1.0],
        "popsize": popsize,
        "seed": seed + 1,  # cma reads 0 as "from the clock"
        "randn": _Normal(seed),
        "verbose": -9,
        "verb_log": 0,
        "verb_disp": 0,
    }
    return cma.CMAEvolutionStrategy([0.5] * n, SIGMA0, options)


def load_checkpoint(path: Path, key: str) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    try:
        with path.open("rb") as fh:
            state = pickle.load(fh)  # our own file, written atomically by save_checkpoint
    except Exception as exc:
        raise StorageError(
            f"{path} cannot be read ({type(exc).__name__}); remove it to start the study afresh"
        ) from None
    if state.get("format") != CHECKPOINT_FORMAT or state.get("study_hash") != key:
        raise StorageError(
            f"{path.parent} holds another optimisation (other variables, objective, seed, "
            "population or experiment); choose another --out"
        )
    return state


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    with storage.atomic_path(path) as tmp, Path(tmp).open("wb") as fh:
        pickle.dump(state, fh, protocol=pickle.HIGHEST_PROTOCOL)
