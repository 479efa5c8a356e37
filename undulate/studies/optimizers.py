"""The optimiser adapters of ``undulate optimize``: CMA-ES (one objective, the ``cma``
package) and NSGA-II (speed and cost of transport, ``pymoo``), both searching the unit cube,
and the checkpoint that lets a study resume between generations (``checkpoint.json``: data
only, the designs asked for and the trials; the optimiser is re-created from the seed by
replaying them, so nothing in a study folder from elsewhere can run code; written atomically).

The random numbers come from one seeded generator held in the optimiser, so a resumed
optimisation with the same seed ends with the same result.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from undulate import storage
from undulate.config.loader import read_text
from undulate.errors import StorageError, UndulateError

CHECKPOINT = "checkpoint.json"
LEGACY_CHECKPOINT = "checkpoint.pkl"  # what undulate 0.1 wrote: a pickle, never read
CHECKPOINT_FORMAT = "undulate-optimize/2"
# a checkpoint holds every trial (~1 KB each); the largest budget (MAX_BUDGET) fits well within
MAX_CHECKPOINT_BYTES = 512 * 1024 * 1024
SIGMA0 = 0.3  # CMA-ES initial step, in units of each variable's range


class _Normal:
    """Standard normal samples from one seeded generator (CMA-ES's ``randn``)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _pymoo_problem(n_var: int) -> Any:
    from pymoo.core.problem import Problem  # lazy: pymoo, only for optimize

    return Problem(n_var=n_var, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)


def new_optimizer(objective: str, d: int, popsize: int, seed: int) -> Any:
    if objective == "pareto":
        from pymoo.algorithms.moo.nsga2 import NSGA2  # lazy: pymoo, only for optimize

        alg = NSGA2(pop_size=popsize)
        alg.setup(_pymoo_problem(d), seed=seed, termination=("n_gen", 10**9))
        return alg
    import cma  # lazy: cma, only for optimize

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


def ask(optimizer: Any, objective: str) -> tuple[Any, np.ndarray]:
    """The next generation: what the optimiser hands back to :func:`tell`, and its designs on
    the unit cube (one row each)."""
    if objective == "pareto":
        pop = optimizer.ask()
        return pop, np.asarray(pop.get("X"), dtype=float)
    asked = optimizer.ask()
    return asked, np.asarray(asked, dtype=float)


def tell(optimizer: Any, objective: str, asked: Any, records: list[dict[str, Any]]) -> None:
    """Give the optimiser the objective values of the generation it asked for."""
    if objective == "pareto":
        f = np.array([[r["f1"], r["f2"]] for r in records])
        g = np.array([[r["violation"] if r["violation"] > 0 else -1.0] for r in records])
        asked.set("F", f)
        asked.set("G", g)
        optimizer.tell(infills=asked)
    else:
        optimizer.tell(list(asked), [r["f1"] for r in records])


def load_checkpoint(
    path: Path, key: str, *, objective: str, d: int, popsize: int, seed: int
) -> dict[str, Any] | None:
    """The state saved by :func:`save_checkpoint`, its optimiser re-created by replaying.

    The file is data only (JSON): the designs each generation asked for and the trials. The
    optimiser is built afresh from the seed and told every stored generation again; each
    generation it asks for must be the stored one, bit for bit, so the resumed optimiser is the
    one that was interrupted (the random numbers come from the seeded generator). A file that
    is not such a checkpoint of this study is a StorageError; nothing in it is executed.
    """
    legacy = path.with_name(LEGACY_CHECKPOINT)
    if not path.is_file() and legacy.exists():
        raise StorageError(
            f"{legacy} is a pickle checkpoint of an older undulate; it is never read (a pickle "
            "can run code): remove it to start the study afresh, or choose another --out"
        )
    if not path.exists():
        return None
    try:
        text = read_text(path, "optimize checkpoint", max_bytes=MAX_CHECKPOINT_BYTES)
        state = json.loads(text)
    except (UndulateError, ValueError) as exc:
        raise StorageError(
            f"{path} cannot be read ({str(exc).splitlines()[0]}); "
            "remove it to start the study afresh"
        ) from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise StorageError(
            f"{path} is not an undulate optimize checkpoint ({CHECKPOINT_FORMAT}); "
            "remove it to start the study afresh"
        )
    if state.get("study_hash") != key:
        raise StorageError(
            f"{path.parent} holds another optimisation (other variables, objective, seed, "
            "population or experiment); choose another --out"
        )
    optimizer = new_optimizer(objective, d, popsize, seed)
    try:
        generation, asked_all, records = _checked_fields(state, popsize)
        for gen in range(generation):
            asked, unit = ask(optimizer, objective)
            if not np.array_equal(unit, np.asarray(asked_all[gen], dtype=float)):
                raise ValueError(f"generation {gen} does not replay to the stored designs")
            tell(optimizer, objective, asked, records[gen * popsize : (gen + 1) * popsize])
    except (ValueError, TypeError, KeyError) as exc:
        raise StorageError(
            f"{path}: not a consistent checkpoint of this study ({exc}); "
            "remove it to start the study afresh"
        ) from None
    return {**state, "optimizer": optimizer}


def _checked_fields(
    state: dict[str, Any], popsize: int
) -> tuple[int, list[Any], list[dict[str, Any]]]:
    """The generation count, the asked designs and the trial records of a checkpoint, their
    types and counts checked (a ValueError names the first problem)."""
    generation, asked, records = state.get("generation"), state.get("asked"), state.get("records")
    if isinstance(generation, bool) or not isinstance(generation, int) or generation < 0:
        raise ValueError(f"generation {generation!r} is not a count")
    if not isinstance(asked, list) or len(asked) != generation:
        raise ValueError(f"{generation} generations but not as many stored designs")
    if not isinstance(records, list) or len(records) != generation * popsize:
        raise ValueError(f"{generation} generations of {popsize} but not as many trials")
    for i, r in enumerate(records):
        if not isinstance(r, dict) or r.get("generation") != i // popsize:
            raise ValueError(f"trial {i} is not a trial of generation {i // popsize}")
        for k in ("f1", "f2", "violation"):
            if isinstance(r.get(k), bool) or not isinstance(r.get(k), (int, float)):
                raise ValueError(f"trial {i}: {k} is not a number")
    if not isinstance(state.get("wall_time_s"), (int, float)):
        raise ValueError("wall_time_s is not a number")
    return generation, asked, records


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    """Write the data of ``state`` (everything but the optimiser itself) as JSON, atomically;
    NaN and infinities are kept (Python's JSON tokens), so a resumed study's trials are the
    interrupted one's, bit for bit (keys keep their order: the trials table's columns)."""
    data = {k: v for k, v in state.items() if k != "optimizer"}
    storage.write_text(path, json.dumps(data, default=_plain) + "\n")


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not checkpoint data")
