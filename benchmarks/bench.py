"""Benchmark of one run and of compilation: ``python benchmarks/bench.py`` (``make bench``).

At the end (issue 23): evaluations and wall per run with the old defaults (the fixed
protocol, DOP853 at rtol 1e-8, atol 1e-10) against the new on the bodies of the integrator
study (:func:`section_defaults`), the validation set's worst speed error read from the last
``make validate`` (``results/validate/summary.json``, not recomputed here) and ``undulate
reproduce`` from empty folders with the old and with the new defaults, as ratios
(``--no-reproduce`` skips the last, which takes minutes).

A developer tool of the source tree, not part of the installed package: it loads the readable
reference right-hand side from ``tests/reference_rhs.py``.

The same default run (``configs/experiments/simulate.yaml``, its solver method and tolerances)
is timed three ways, each in a fresh worker subprocess of this one invocation, so that every
section gets its own peak-memory figure and none inherits another's warm-up:

(a) solve_ivp + the readable numpy reference right-hand side (``tests/reference_rhs.py``,
    loaded by path),
(b) solve_ivp + the jitted kernel (the ``solve_ivp`` integrator),
(c) the compiled integrator (``undulate.physics.integrator``, the ``compiled`` integrator).

Then the servo models: the default run with each (``ideal``, and the shipped
``servo_rate_limited`` and ``servo_motor`` configs), timed in one worker, interleaved, with the
cost per run as a ratio against ``ideal`` (:func:`section_servos`); and the motor servo's cost
against its gain ``kp`` with the explicit and an implicit method (:func:`section_motor_kp`).

For each: integration wall time (best of a few repeats), right-hand-side evaluations,
microseconds per evaluation, simulated seconds per CPU second, the speed error against a
tight-tolerance solve_ivp reference (rtol 1e-12) and the worker's peak RSS. Then the profile
that splits the CPU time of (c) into kernel and integrator (:func:`profile_compiled`), the
compiled methods at equal
accuracy, the sweep hook, and numba compile time cold (empty ``NUMBA_CACHE_DIR``), cached (the
same directory again) and a worker start with the default cache. Writes
``results/bench/bench.json`` and prints a table with the ratios (a)/(c) and (b)/(c).

Timings are wall-clock on a shared machine: the load average at start and end is recorded.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
REFERENCE_RHS = ROOT / "tests" / "reference_rhs.py"
DEFAULT_OUT = Path("results") / "bench" / "bench.json"
TIGHT = {"rtol": 1e-12, "atol": 1e-14}
REPEATS = {"a": 1, "b": 3, "c": 7}
PROFILE_ROUNDS = 15  # interleaved rounds of (full run, kernel loop) in the profile of (c)
LABELS = {
    "a": "(a) solve_ivp + numpy reference rhs",
    "b": "(b) solve_ivp + jitted rhs",
    "c": "(c) compiled integrator",
}
TARGETS = {
    "a_over_c_min": 100.0,
    "b_over_c_min": 8.0,
    "us_per_eval_max": 2.0,
    "worker_start_s_max": 2.0,
    "speed_agreement_mm_s": 1e-3,
    "sweep_wall_s_max": 60.0,
    "overhead_fraction_max": 0.10,
}

# Run in a fresh interpreter: times every stage from the first line, before numba is imported.
STARTUP_SCRIPT = r"""
import time
t0 = time.perf_counter()
import json, sys
import numpy as np
from undulate.physics.rhs import rhs
t_import = time.perf_counter()
from undulate import config as cfg
from undulate.assemble import pack_parameters
exp = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
p = pack_parameters(body=exp.body, joints=list(exp.joints), actuation=exp.actuation,
                    substrate=exp.substrate, gravity_m_s2=exp.gravity_m_s2)
t_config = time.perf_counter()
y0 = np.zeros(2 * (exp.body.n_links + 1))
rhs(0.0, y0, p)
t_rhs = time.perf_counter()
from undulate.physics.integrator import integrate_compiled
period = 2 * np.pi / exp.actuation.omega_rad_s
integrate_compiled(p, y0, np.linspace(0.0, period, 101), method=exp.solver.method,
                   rtol=exp.solver.rtol, atol=exp.solver.atol, max_wall_s=600.0)
t_run = time.perf_counter()
print(json.dumps({"import_rhs_s": t_import - t0, "config_s": t_config - t_import,
                  "first_rhs_s": t_rhs - t0, "first_rhs_call_s": t_rhs - t_config,
                  "first_run_s": t_run - t0, "first_run_call_s": t_run - t_rhs}))
"""


# --------------------------------------------------------------------------- helpers
def _experiment(n_periods: int | None = None, overrides: tuple[str, ...] = ()) -> Any:
    """The default run with the fixed protocol (its 20 periods, or ``n_periods``): the
    integrator paths, methods and servos are timed on the same fixed amount of simulated time.
    The shipped converged stop integrates a varying number of periods (up to its
    ``max_time_s``); what it costs against the fixed protocol is :func:`section_defaults`'s."""
    from undulate import config as cfg

    extra = ["protocol.stop=fixed", *overrides]
    if n_periods is not None:
        exp = cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml")
        n_avg = min(exp.protocol.n_avg, max(2, n_periods // 2))  # n_avg >= 2
        extra += [
            f"protocol.n_periods={n_periods}",
            f"protocol.n_avg={n_avg}",
        ]
    return cfg.load_config(cfg.Experiment, cfg.CONFIG_ROOT / "experiments" / "simulate.yaml", extra)


def _setup(exp: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from undulate.simulation import prepare

    return prepare(exp)


def _speed(
    exp: Any, p: np.ndarray, t_eval: np.ndarray, ys: np.ndarray, nfev: int, name: str
) -> float:
    """Speed [mm/s] of a sampled run, computed as ``simulate`` + ``compute_metrics`` do."""
    from undulate.metrics import compute_metrics
    from undulate.simulation import trajectory

    traj = trajectory(
        exp, p, t_eval, ys, n_rhs_evals=nfev, integrator=name, integration_wall_s=float("nan")
    )
    return float(compute_metrics(traj, exp).speed_mm_s)


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux reports KiB


def load_reference_rhs() -> Any | None:
    """The readable reference module from the source tree (not part of the package), or None."""
    if not REFERENCE_RHS.is_file():
        return None
    spec = importlib.util.spec_from_file_location("undulate_bench_reference_rhs", REFERENCE_RHS)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while decorating
    spec.loader.exec_module(module)
    return module


def reference_model(ref: Any, exp: Any) -> Any:
    """The reference implementation's model, built from the config objects by the reference."""
    return ref.model_from_experiment(exp)


def _kernel_loop_fn() -> Any:
    """A jitted loop making ``n_calls`` kernel calls, cycling over the sampled states of a run."""
    from numba import njit

    from undulate.physics.rhs import rhs_into, work_size_for_parameters

    @njit(cache=False)
    def kernel_loop(p: np.ndarray, ts: np.ndarray, ys: np.ndarray, n_calls: int) -> float:
        n = ys.shape[1]
        out = np.empty(n)
        work = np.empty(work_size_for_parameters(p))
        acc = 0.0  # returned, so the calls cannot be optimised away
        s = 0
        for _ in range(n_calls):
            rhs_into(ts[s], ys[s], p, out, work)
            acc += out[n - 1]
            s += 1
            if s == ts.shape[0]:
                s = 0
        return acc

    return kernel_loop


def profile_compiled(
    run: Any, p: np.ndarray, t_eval: np.ndarray, ys: np.ndarray, nfev: int, steps: int
) -> dict[str, Any]:
    """Split the CPU time of the compiled run into kernel and integrator.

    Two quantities are measured in this process, in ``PROFILE_ROUNDS`` interleaved rounds (a
    change of machine load hits both alike), each the minimum CPU time over its rounds: the full
    run (``nfev`` kernel calls in ``steps`` steps) and a jitted loop making exactly ``nfev``
    kernel calls on the run's sampled states. The integrator's own time is their difference.
    The kernel calls are part of the run, so the loop must take less time than the run; if it
    does not, the loop did not represent the kernel inside the integrator, and the profile says
    so (``consistent: false``, no share) rather than report a share above 1.
    """
    kernel_loop = _kernel_loop_fn()
    kernel_loop(p, t_eval, ys, 1)  # compile before timing
    run_cpu = kernel_cpu = math.inf
    for _ in range(PROFILE_ROUNDS):
        c0 = time.process_time()
        run()
        run_cpu = min(run_cpu, time.process_time() - c0)
        c0 = time.process_time()
        kernel_loop(p, t_eval, ys, nfev)
        kernel_cpu = min(kernel_cpu, time.process_time() - c0)
    out: dict[str, Any] = {
        "clock": "process_time (CPU seconds of this process)",
        "rounds": PROFILE_ROUNDS,
        "run_cpu_s": run_cpu,
        "kernel_cpu_s": kernel_cpu,
        "kernel_calls": nfev,
        "steps": steps,
        "kernel_us_per_eval": 1e6 * kernel_cpu / nfev,
        "note": (
            "kernel alone: rhs_into called nfev times in a jitted loop over the run's sampled "
            "states; integrator = run - kernel; minima over interleaved rounds"
        ),
    }
    out["consistent"] = kernel_cpu < run_cpu
    if out["consistent"]:
        out["kernel_share"] = kernel_cpu / run_cpu
        out["integrator_us_per_step"] = 1e6 * (run_cpu - kernel_cpu) / steps
    else:
        out["kernel_share"] = out["integrator_us_per_step"] = None
    return out


# --------------------------------------------------------------------------- worker sections
def _time_runs(run: Any, repeats: int) -> tuple[Any, float, float]:
    best_wall, best_cpu, result = math.inf, math.inf, None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        result = run()
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        if wall < best_wall:
            best_wall, best_cpu = wall, cpu
    return result, best_wall, best_cpu


def section_run(name: str, n_periods: int | None) -> dict[str, Any]:
    """Time one of (a), (b), (c) on the default run (or its first ``n_periods`` periods)."""
    exp = _experiment(n_periods)
    solver = exp.solver
    p, y0, t_eval = _setup(exp)
    out: dict[str, Any] = {
        "label": LABELS[name],
        "t_end_s": float(t_eval[-1]),
        "n_periods": exp.protocol.n_periods,
        "n_samples": int(t_eval.size),
        "method": solver.method,
        "rtol": solver.rtol,
        "atol": solver.atol,
        "repeats": REPEATS[name],
    }
    if name == "a":
        ref = load_reference_rhs()
        if ref is None:
            return {
                **out,
                "skipped": f"reference rhs not found at {REFERENCE_RHS} (not a source tree)",
            }
        from scipy.integrate import solve_ivp

        model = reference_model(ref, exp)
        counter = [0]

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            counter[0] += 1
            return ref.reference_rhs(model, t, y)

        def run() -> tuple[np.ndarray, int]:
            sol = solve_ivp(
                fun,
                (float(t_eval[0]), float(t_eval[-1])),
                y0,
                method=solver.method,
                t_eval=t_eval,
                rtol=solver.rtol,
                atol=solver.atol,
            )
            if not sol.success:
                raise RuntimeError(sol.message)
            return sol.y.T, int(sol.nfev)

        integrator = f"solve_ivp:{solver.method}+reference_rhs"
    elif name == "b":
        from undulate.physics.rhs import rhs
        from undulate.simulation import integrate_solve_ivp

        rhs(0.0, y0, p)  # load the kernel from the cache before timing

        def run() -> tuple[np.ndarray, int]:
            return integrate_solve_ivp(
                p,
                y0,
                t_eval,
                method=solver.method,
                rtol=solver.rtol,
                atol=solver.atol,
                max_wall_s=1e6,
            )

        integrator = f"solve_ivp:{solver.method}"
    else:
        from undulate.physics.integrator import integrate_compiled

        integrate_compiled(
            p,
            y0,
            t_eval[:3],
            method=solver.method,
            rtol=solver.rtol,
            atol=solver.atol,
            max_wall_s=600.0,
        )  # load from the cache before timing
        info: dict[str, int] = {}

        def run() -> tuple[np.ndarray, int]:
            return integrate_compiled(
                p,
                y0,
                t_eval,
                method=solver.method,
                rtol=solver.rtol,
                atol=solver.atol,
                max_wall_s=1e6,
                info=info,
            )

        integrator = f"compiled:{solver.method}"
    rss_before = _peak_rss_mb()
    (ys, nfev), wall, cpu = _time_runs(run, REPEATS[name])
    out.update(
        integrator=integrator,
        wall_s=wall,
        cpu_s=cpu,
        nfev=nfev,
        us_per_eval=1e6 * wall / nfev,
        sim_s_per_cpu_s=float(t_eval[-1]) / cpu,
        wall_s_per_sim_s=wall / float(t_eval[-1]),
        speed_mm_s=_speed(exp, p, t_eval, ys, nfev, integrator),
        peak_rss_mb=_peak_rss_mb(),
        peak_rss_before_run_mb=rss_before,
    )
    if name == "c":
        out.update(accepted_steps=info["accepted_steps"], rejected_steps=info["rejected_steps"])
        steps = info["accepted_steps"] + info["rejected_steps"]
        out["profile"] = profile_compiled(run, p, t_eval, ys, nfev, steps)
    return out


def section_reference(n_periods: int | None) -> dict[str, Any]:
    """Tight-tolerance solve_ivp reference speed of the default run (or its first periods)."""
    from undulate.simulation import integrate_solve_ivp

    exp = _experiment(n_periods)
    p, y0, t_eval = _setup(exp)
    t0 = time.perf_counter()
    ys, nfev = integrate_solve_ivp(p, y0, t_eval, method="DOP853", max_wall_s=1e6, **TIGHT)
    return {
        "integrator": "solve_ivp:DOP853",
        **TIGHT,
        "nfev": nfev,
        "wall_s": time.perf_counter() - t0,
        "speed_mm_s": _speed(exp, p, t_eval, ys, nfev, "solve_ivp:DOP853"),
        "n_periods": exp.protocol.n_periods,
    }


def section_methods(reference_speed: float) -> list[dict[str, Any]]:
    """The compiled methods over a range of tolerances: wall time and speed error."""
    from undulate.physics.integrator import integrate_compiled

    exp = _experiment()
    p, y0, t_eval = _setup(exp)
    rows = []
    for method in ("RK45", "DOP853"):
        integrate_compiled(p, y0, t_eval[:3], method=method, rtol=1e-6, atol=1e-9, max_wall_s=600.0)
        for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
            atol = min(1e-10, rtol * 1e-2)

            def run(
                method: str = method, rtol: float = rtol, atol: float = atol
            ) -> tuple[np.ndarray, int]:
                return integrate_compiled(
                    p, y0, t_eval, method=method, rtol=rtol, atol=atol, max_wall_s=1e6
                )

            (ys, nfev), wall, _ = _time_runs(run, 3)
            err = _speed(exp, p, t_eval, ys, nfev, method) - reference_speed
            rows.append(
                {
                    "method": method,
                    "rtol": rtol,
                    "atol": atol,
                    "wall_s": wall,
                    "nfev": nfev,
                    "speed_error_mm_s": err,
                }
            )
    return rows


SERVOS = {
    "ideal": (),
    "rate_limited": ("actuation=servo_rate_limited",),
    "motor": ("actuation=servo_motor",),
}
"""The servo models of section ``servos``: the default run with each shipped servo config."""
MOTOR_KP = (0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
"""Proportional gains [N m/rad] of the motor-stiffness measurement (``motor_kp``)."""
RADAU_KP = (1.0, 100.0)
"""The gains also run with solve_ivp's implicit Radau (tens of seconds each)."""


def section_servos(repeats: int = 3) -> list[dict[str, Any]]:
    """The default run (compiled integrator) with each servo model, timed in turn in one worker
    (best of ``repeats``, the models interleaved), with its cost relative to ``ideal``."""
    from undulate.physics.integrator import integrate_compiled

    setups = {}
    for name, overrides in SERVOS.items():
        exp = _experiment(overrides=overrides)
        p, y0, t_eval = _setup(exp)
        integrate_compiled(
            p, y0, t_eval[:3], method=exp.solver.method, rtol=1e-6, atol=1e-9, max_wall_s=600.0
        )  # compile outside the timing
        setups[name] = (exp, p, y0, t_eval)
    best: dict[str, tuple[float, Any]] = {}
    for _ in range(repeats):
        for name, (exp, p, y0, t_eval) in setups.items():
            s = exp.solver
            w0 = time.perf_counter()
            ys, nfev = integrate_compiled(
                p, y0, t_eval, method=s.method, rtol=s.rtol, atol=s.atol, max_wall_s=1e6
            )
            wall = time.perf_counter() - w0
            if name not in best or wall < best[name][0]:
                best[name] = (wall, (ys, nfev))
    rows = []
    for name, (wall, (ys, nfev)) in best.items():
        exp, p, _, t_eval = setups[name]
        rows.append(
            {
                "servo": name,
                "config": ", ".join(SERVOS[name]) or "configs/experiments/simulate.yaml",
                "wall_s": wall,
                "nfev": int(nfev),
                "us_per_eval": 1e6 * wall / nfev,
                "speed_mm_s": _speed(exp, p, t_eval, ys, nfev, name),
                "cost_over_ideal": wall / best["ideal"][0],
                "nfev_over_ideal": nfev / best["ideal"][1][1],
            }
        )
    return rows


def section_motor_kp(n_periods: int = 4) -> list[dict[str, Any]]:
    """How the motor servo's cost grows with ``kp`` (kd fixed): explicit DOP853 (compiled) and
    the implicit Radau (solve_ivp), the first ``n_periods`` periods of the default run."""
    from undulate.physics.integrator import integrate_compiled
    from undulate.simulation import integrate_solve_ivp

    rows = []
    for kp in MOTOR_KP:
        servo = ("actuation=servo_motor", f"actuation.servo.kp_N_m_per_rad={kp}")
        exp = _experiment(n_periods, servo)
        p, y0, t_eval = _setup(exp)
        s = exp.solver
        row: dict[str, Any] = {"kp_N_m_per_rad": kp}
        methods = [("compiled_DOP853", integrate_compiled, "DOP853")]
        if kp in RADAU_KP:
            methods.append(("solve_ivp_Radau", integrate_solve_ivp, "Radau"))
        for label, fn, method in methods:
            fn(p, y0, t_eval[:3], method=method, rtol=s.rtol, atol=s.atol, max_wall_s=600.0)
            w0 = time.perf_counter()
            ys, nfev = fn(p, y0, t_eval, method=method, rtol=s.rtol, atol=s.atol, max_wall_s=600.0)
            row[f"{label}_wall_s"] = time.perf_counter() - w0
            row[f"{label}_nfev"] = int(nfev)
            row[f"{label}_speed_mm_s"] = _speed(exp, p, t_eval, ys, nfev, label)
        rows.append(row)
    return rows


def bench_sweep(results: dict[str, Any], n_jobs: int = 2) -> None:
    """The full default stiffness sweep (4 substrates x 125 points) on ``n_jobs`` workers, from
    scratch in a temporary folder with the warm compile cache, then the instant re-run."""
    import tempfile

    from undulate.sweeps import ExecutionSettings, SweepResult, sweep_from_config

    config = ROOT / "configs" / "experiments" / "sweep_stiffness.yaml"

    def timed_sweep(out_dir: Path) -> tuple[SweepResult, float]:
        t0 = time.perf_counter()
        result = sweep_from_config(
            kind="sweep-stiffness",
            config_path=config,
            overrides=[],
            out_dir=out_dir,
            execution=ExecutionSettings(n_jobs=n_jobs),
        )
        return result, time.perf_counter() - t0

    with tempfile.TemporaryDirectory(prefix="undulate-bench-sweep-") as tmp:
        res, wall = timed_sweep(Path(tmp))
        again, rerun = timed_sweep(Path(tmp))  # every point stored: the re-run cost
    t = res.table
    point_wall = float(t["wall_time_s"].sum())
    integration = float(t["integration_wall_s"].sum())
    results["sweep"] = {
        "points": len(t),
        "n_jobs": n_jobs,
        "wall_s": wall,
        "rerun_wall_s": rerun,
        "rerun_reused": again.n_reused,
        "n_failed": res.n_failed,
        "integrator": str(t["integrator"].iloc[0]),
        "mean_point_wall_s": point_wall / len(t),
        "mean_integration_s": integration / len(t),
        # inside a worker: validation, packing, output sampling, metrics around the integration
        "per_point_overhead_fraction": 1.0 - integration / point_wall,
        # everything else: worker start, scheduling, storage, tables, figures
        "sweep_overhead_fraction": 1.0 - integration / (wall * n_jobs),
    }


# --------------------------------------------------------------------------- old against new
OLD_SOLVER = ("solver.method=DOP853", "solver.rtol=1e-8", "solver.atol=1e-10")
"""The solver settings shipped before the accuracy budget (issue 23)."""
VALIDATION_SUMMARY = Path("results") / "validate" / "summary.json"
"""Where ``make validate`` leaves the validation set's worst errors."""


def old_overrides() -> tuple[str, ...]:
    """``--set`` texts that select the old defaults: the fixed 20-period protocol (where the
    protocol has a stop rule) and the old solver settings."""
    from undulate import config as cfg

    stop = ("protocol.stop=fixed",) if "stop" in cfg.Protocol.model_fields else ()
    return (*stop, *OLD_SOLVER)


def section_defaults(repeats: int = 3) -> dict[str, Any]:
    """Evaluations and wall per run, old against new defaults, on the bodies of the
    integrator study (:func:`undulate.validation.study_cases`), each run with its whole
    protocol as ``simulate`` runs it (best of ``repeats``, old and new interleaved)."""
    from undulate import config as cfg
    from undulate.simulation import simulate, warm_up
    from undulate.validation import study_cases

    old = list(old_overrides())
    rows = []
    for case in study_cases():
        doc = case.experiment.model_dump(mode="json")
        exps = {
            "old": cfg.validate(cfg.Experiment, cfg.apply_overrides(doc, old, ROOT)),
            "new": case.experiment,
        }
        row: dict[str, Any] = {"case": case.name}
        for exp in exps.values():
            warm_up(exp)
        for _ in range(repeats):
            for label, exp in exps.items():
                w0 = time.perf_counter()
                traj = simulate(exp)
                wall = time.perf_counter() - w0
                if wall < row.get(f"{label}_wall_s", math.inf):
                    row[f"{label}_wall_s"] = wall
                    row[f"{label}_nfev"] = int(traj.n_rhs_evals)
                    row[f"{label}_t_end_s"] = float(traj.t_s[-1])
        rows.append(row)
    total = {
        k: sum(r[k] for r in rows) for k in ("old_wall_s", "new_wall_s", "old_nfev", "new_nfev")
    }
    return {
        "old_overrides": old,
        "rows": rows,
        **total,
        "wall_new_over_old": total["new_wall_s"] / total["old_wall_s"],
        "nfev_new_over_old": total["new_nfev"] / total["old_nfev"],
    }


def validation_worst(path: Path = VALIDATION_SUMMARY) -> dict[str, Any]:
    """The validation set's worst speed error, read from the last ``make validate``
    (``results/validate/summary.json``): not recomputed here (it takes tens of minutes)."""
    if not path.is_file():
        return {"skipped": f"{path} not found: run make validate first"}
    s = json.loads(path.read_text(encoding="utf-8"))
    worst = s["speed_worst"][0] if s.get("speed_worst") else {}
    outside = {k: m["n_outside"] for k, m in s.get("metrics", {}).items() if m["n_outside"]}
    return {
        "source": str(path),
        "settings": s.get("settings"),
        "n_cases": s.get("n_cases"),
        "speed_worst": worst,
        "columns_with_cases_outside": outside,
        "rank_orders": s.get("rank_orders", []),
    }


def bench_reproduce(results: dict[str, Any], n_jobs: int = 2) -> None:
    """``undulate reproduce`` from empty folders with the old and with the new defaults
    (warm numba cache), wall time of each and their ratio."""
    cli = Path(sys.executable).parent / "undulate"
    walls = {}
    with tempfile.TemporaryDirectory(prefix="undulate-bench-reproduce-") as tmp:
        for label, overrides in (("old", old_overrides()), ("new", ())):
            sets = [a for o in overrides for a in ("--set", o)]
            cmd = [str(cli), "reproduce", "--out", str(Path(tmp) / label), "--quiet"]
            cmd += ["--n-jobs", str(n_jobs), *sets]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=os.getcwd())
            walls[label] = time.perf_counter() - t0
            if proc.returncode != 0:
                results["reproduce"] = {"failed": label, "stderr": proc.stderr[-2000:]}
                return
    results["reproduce"] = {
        "n_jobs": n_jobs,
        "old_wall_s": walls["old"],
        "new_wall_s": walls["new"],
        "new_over_old": walls["new"] / walls["old"],
    }


def format_defaults(r: dict[str, Any]) -> list[str]:
    """The old-against-new lines of the table."""
    d = r.get("defaults")
    lines: list[str] = []
    if d:
        lines += [
            "",
            f"old defaults ({' '.join(d['old_overrides'])}) against new (as shipped), per run:",
            f"  {'case':28s} {'old evals':>10s} {'new evals':>10s} {'old ms':>8s} {'new ms':>8s}",
        ]
        for x in d["rows"]:
            lines.append(
                f"  {x['case']:28s} {x['old_nfev']:10d} {x['new_nfev']:10d} "
                f"{1e3 * x['old_wall_s']:8.1f} {1e3 * x['new_wall_s']:8.1f}"
            )
        lines.append(
            f"  new / old: evaluations {d['nfev_new_over_old']:.3f}, "
            f"wall {d['wall_new_over_old']:.3f}"
        )
    v = r.get("validation", {})
    if "skipped" in v:
        lines += ["", f"validation set: {v['skipped']}"]
    elif v:
        w = v["speed_worst"]
        lines += [
            "",
            f"validation set (read from {v['source']}, {v['n_cases']} cases; {v['settings']}):",
            f"  worst speed error {w.get('error_rel', math.nan):.2e} relative "
            f"({w.get('over_tolerance', math.nan):.2f} x the budget) in {w.get('case')}",
        ]
    rep = r.get("reproduce", {})
    if "new_over_old" in rep:
        lines += [
            "",
            f"make reproduce from empty folders on {rep['n_jobs']} workers: old "
            f"{rep['old_wall_s']:.1f} s, new {rep['new_wall_s']:.1f} s, new / old "
            f"{rep['new_over_old']:.3f}",
        ]
    elif rep:
        lines += ["", f"reproduce: {rep.get('skipped') or 'failed (' + rep['failed'] + ')'}"]
    return lines


# --------------------------------------------------------------------------- orchestration
def _worker(args: list[str], env: dict[str, str] | None = None, timeout: float = 1800.0) -> Any:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", *args]
    proc = subprocess.run(
        cmd, capture_output=True, text=True, env=env, timeout=timeout, cwd=os.getcwd(), check=False
    )
    if proc.returncode != 0:
        raise RuntimeError(f"bench worker {' '.join(args)} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _startup(env: dict[str, str]) -> dict[str, Any]:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", STARTUP_SCRIPT],
        capture_output=True,
        text=True,
        env=env,
        timeout=1800,
        cwd=os.getcwd(),
        check=False,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"startup measurement failed:\n{proc.stderr[-3000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_wall_s"] = wall  # interpreter start to exit, as seen by the parent
    return out


def _compile_times() -> dict[str, Any]:
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="undulate-numba-cache-") as cache:
        env_cold = {**env, "NUMBA_CACHE_DIR": cache}
        cold = _startup(env_cold)
        cached = _startup(env_cold)
    warm = _startup(env)
    return {
        "cold": cold,
        "cached": cached,
        "worker_start": warm,
        "note": (
            "seconds since interpreter start: import_rhs_s (import undulate.physics.rhs), "
            "first_rhs_s (+ config load + first rhs result), first_run_s (+ first compiled run of "
            "one period); cold = empty NUMBA_CACHE_DIR, cached = the same dir again, "
            "worker_start = the default cache as a sweep worker sees it"
        ),
    }


def _machine() -> dict[str, Any]:
    import numba
    import scipy

    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "processor": platform.processor() or platform.machine(),
    }


def run_bench(
    *, out: Path = DEFAULT_OUT, a_periods: int | None = None, reproduce: bool = True
) -> dict[str, Any]:
    """Run every section and write ``out``; return the results."""
    from undulate.storage import write_json

    results: dict[str, Any] = {"machine": _machine(), "load_average_start": list(os.getloadavg())}
    started = time.perf_counter()
    exp = _experiment()
    results["run"] = {
        "config": "configs/experiments/simulate.yaml",
        "n_periods": exp.protocol.n_periods,
        "omega_rad_s": exp.actuation.omega_rad_s,
        "method": exp.solver.method,
        "rtol": exp.solver.rtol,
        "atol": exp.solver.atol,
        "default_integrator": exp.solver.integrator,
    }
    ref_full = _worker(["reference"])
    sections = {"b": _worker(["b"]), "c": _worker(["c"])}
    sections["a"] = _worker(["a"] + ([f"--periods={a_periods}"] if a_periods else []))
    ref_a = _worker(["reference", f"--periods={a_periods}"]) if a_periods else ref_full
    for key, sec in sections.items():
        if "skipped" not in sec:
            ref = ref_a if key == "a" else ref_full
            sec["speed_error_mm_s"] = sec["speed_mm_s"] - ref["speed_mm_s"]
    results["reference"] = {"full": ref_full, **({"a": ref_a} if a_periods else {})}
    results["sections"] = sections
    c = sections["c"]
    ratios: dict[str, Any] = {
        "basis": (
            "wall time per simulated second"
            if a_periods
            else "wall time per run (same run, per simulated second identical)"
        )
    }
    if "skipped" not in sections["a"]:
        ratios["a_over_c"] = sections["a"]["wall_s_per_sim_s"] / c["wall_s_per_sim_s"]
    ratios["b_over_c"] = sections["b"]["wall_s_per_sim_s"] / c["wall_s_per_sim_s"]
    results["ratios"] = ratios
    results["methods"] = _worker(["methods", f"--reference-speed={ref_full['speed_mm_s']!r}"])
    results["servos"] = _worker(["servos"])
    results["motor_kp"] = _worker(["motor_kp"])
    bench_sweep(results)
    results["defaults"] = _worker(["defaults"])
    results["validation"] = validation_worst()
    if reproduce:
        bench_reproduce(results)
    else:
        results["reproduce"] = {"skipped": "--no-reproduce"}
    results["compile"] = _compile_times()
    results["targets"] = _targets(results)
    results["load_average_end"] = list(os.getloadavg())
    results["bench_wall_s"] = time.perf_counter() - started
    write_json(out, results)
    return results


def _targets(r: dict[str, Any]) -> dict[str, Any]:
    c, b = r["sections"]["c"], r["sections"]["b"]
    ratios = r["ratios"]
    worker = r["compile"]["worker_start"]["first_run_s"]
    t: dict[str, Any] = {}
    if "a_over_c" in ratios:
        t["a_over_c >= 100"] = {
            "value": ratios["a_over_c"],
            "met": ratios["a_over_c"] >= TARGETS["a_over_c_min"],
        }
    t["b_over_c >= 8"] = {
        "value": ratios["b_over_c"],
        "met": ratios["b_over_c"] >= TARGETS["b_over_c_min"],
    }
    t["us_per_eval (c) <= 2"] = {
        "value": c["us_per_eval"],
        "met": c["us_per_eval"] <= TARGETS["us_per_eval_max"],
    }
    agree = abs(c["speed_mm_s"] - b["speed_mm_s"])
    t["same accuracy: |speed (c) - (b)| < 1e-3 mm/s"] = {
        "value": agree,
        "met": agree < TARGETS["speed_agreement_mm_s"]
        and abs(c["speed_error_mm_s"]) < TARGETS["speed_agreement_mm_s"],
    }
    sw = r.get("sweep", {})
    if "wall_s" in sw:
        t["full 4 x 125 sweep on 2 workers <= 60 s"] = {
            "value": sw["wall_s"],
            "met": sw["wall_s"] <= TARGETS["sweep_wall_s_max"],
        }
        t["per-point overhead outside integration < 10 %"] = {
            "value": sw["per_point_overhead_fraction"],
            "met": sw["per_point_overhead_fraction"] < TARGETS["overhead_fraction_max"],
        }
    t["worker start (first run done) <= 2 s"] = {
        "value": worker,
        "met": worker <= TARGETS["worker_start_s_max"],
    }
    return t


def format_table(r: dict[str, Any]) -> str:
    run = r["run"]
    title = (
        f"undulate bench: default run ({run['n_periods']} periods, {run['method']} "
        f"rtol {run['rtol']:g} atol {run['atol']:g}), {r['machine']['cpus']} cpus, "
        f"load {r['load_average_start'][0]:.2f} -> {r['load_average_end'][0]:.2f}"
    )
    lines = [title, ""]
    head = (
        f"{'section':40s} {'sim s':>6s} {'wall s':>8s} {'rhs evals':>10s} {'us/eval':>8s} "
        f"{'sim s/cpu s':>11s} {'speed err mm/s':>14s} {'peak MB':>8s} {'ratio/(c)':>9s}"
    )
    lines += [head, "-" * len(head)]
    c = r["sections"]["c"]
    for key in ("a", "b", "c"):
        s = r["sections"][key]
        if "skipped" in s:
            lines.append(f"{s['label']:40s} skipped: {s['skipped']}")
            continue
        ratio = s["wall_s_per_sim_s"] / c["wall_s_per_sim_s"]
        lines.append(
            f"{s['label']:40s} {s['t_end_s']:6.2f} {s['wall_s']:8.3f} {s['nfev']:10d} "
            f"{s['us_per_eval']:8.2f} {s['sim_s_per_cpu_s']:11.2f} {s['speed_error_mm_s']:+14.2e} "
            f"{s['peak_rss_mb']:8.0f} {ratio:9.1f}"
        )
    lines.append(
        f"(best of {r['sections']['b']['repeats']} for (b), {c['repeats']} for (c); "
        f"ratios on {r['ratios']['basis']})"
    )
    prof = c["profile"]
    if prof["consistent"]:
        split = (
            f"({100 * prof['kernel_share']:.0f}% of the run's CPU time), integrator "
            f"{prof['integrator_us_per_step']:.2f} us/step"
        )
    else:
        split = "(longer than the whole run: no split reported)"
    profile = (
        f"profile of (c): kernel alone {prof['kernel_us_per_eval']:.2f} us/eval {split} over "
        f"{c['accepted_steps']} accepted + {c['rejected_steps']} rejected steps, "
        f"minima of {prof['rounds']} interleaved rounds"
    )
    lines += ["", profile]
    lines += [
        "",
        "compiled methods (default run): method  rtol  wall s  rhs evals  speed error mm/s",
    ]
    for m in r["methods"]:
        lines.append(
            f"  {m['method']:7s} {m['rtol']:7.0e} {m['wall_s']:7.3f} {m['nfev']:9d} "
            f"{m['speed_error_mm_s']:+12.2e}"
        )
    lines += format_servos(r)
    lines += format_defaults(r)
    sw = r.get("sweep", {})
    if "wall_s" in sw:
        lines += [
            "",
            f"full stiffness sweep: {sw['points']} points on {sw['n_jobs']} workers "
            f"({sw['integrator']}): {sw['wall_s']:.1f} s wall, re-run {sw['rerun_wall_s']:.2f} s; "
            f"mean point {1e3 * sw['mean_point_wall_s']:.1f} ms of which integration "
            f"{1e3 * sw['mean_integration_s']:.1f} ms;",
            "  overhead outside integration: "
            f"{100 * sw['per_point_overhead_fraction']:.1f} % per point, "
            f"{100 * sw['sweep_overhead_fraction']:.1f} % of the whole sweep (2 cores x wall)",
        ]
    else:
        lines += ["", f"sweep: {sw.get('skipped', 'not run')}"]
    comp = r["compile"]
    lines += [
        "",
        "start-up (s since interpreter start)  import rhs  first rhs  first run   process",
    ]
    for key in ("cold", "cached", "worker_start"):
        x = comp[key]
        lines.append(
            f"  {key:36s} {x['import_rhs_s']:10.2f} {x['first_rhs_s']:10.2f} "
            f"{x['first_run_s']:10.2f} {x['process_wall_s']:9.2f}"
        )
    lines += ["", "targets:"]
    for name, t in r["targets"].items():
        lines.append(f"  [{'met' if t['met'] else 'MISSED':6s}] {name}: {t['value']:.4g}")
    return "\n".join(lines)


def format_servos(r: dict[str, Any]) -> list[str]:
    """The servo sections of the table: cost per run against ideal, and motor cost against kp."""
    lines = [
        "",
        "servo models (default run, compiled): servo  wall s  rhs evals  us/eval  speed mm/s  "
        "cost/ideal  evals/ideal",
    ]
    for m in r.get("servos", []):
        lines.append(
            f"  {m['servo']:13s} {m['wall_s']:7.3f} {m['nfev']:9d} {m['us_per_eval']:8.2f} "
            f"{m['speed_mm_s']:10.3f} {m['cost_over_ideal']:10.2f} {m['nfev_over_ideal']:11.2f}"
        )
    rows = r.get("motor_kp", [])
    if rows:
        lines += [
            "",
            "motor servo against kp (4 periods): kp N m/rad  DOP853 wall s  evals  Radau wall s  "
            "evals  speed mm/s (DOP853, Radau)",
        ]
        for k in rows:
            radau = (
                f"{k['solve_ivp_Radau_wall_s']:13.3f} {k['solve_ivp_Radau_nfev']:6d}"
                if "solve_ivp_Radau_nfev" in k
                else f"{'-':>13s} {'-':>6s}"
            )
            speeds = ", ".join(
                f"{k[f'{m}_speed_mm_s']:.3f}"
                for m in ("compiled_DOP853", "solve_ivp_Radau")
                if f"{m}_speed_mm_s" in k
            )
            lines.append(
                f"  {k['kp_N_m_per_rad']:8.3g} {k['compiled_DOP853_wall_s']:14.3f} "
                f"{k['compiled_DOP853_nfev']:7d} {radau}   {speeds}"
            )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python benchmarks/bench.py", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="JSON output file")
    parser.add_argument(
        "--a-periods",
        type=int,
        default=None,
        help="run (a) for only this many periods (ratios then per simulated second)",
    )
    parser.add_argument(
        "--no-reproduce",
        action="store_true",
        help="skip make reproduce with the old and the new defaults (minutes)",
    )
    parser.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--periods", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--reference-speed", type=float, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker is not None:
        what = args.worker
        if what in ("a", "b", "c"):
            result: Any = section_run(what, args.periods)
        elif what == "reference":
            result = section_reference(args.periods)
        elif what == "methods":
            result = section_methods(args.reference_speed)
        elif what == "servos":
            result = section_servos()
        elif what == "motor_kp":
            result = section_motor_kp()
        elif what == "defaults":
            result = section_defaults()
        else:
            parser.error(f"unknown worker section {what!r}")
        print(json.dumps(result))
        return 0
    results = run_bench(out=args.out, a_periods=args.a_periods, reproduce=not args.no_reproduce)
    print(format_table(results))
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
