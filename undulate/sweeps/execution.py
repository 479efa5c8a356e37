"""ExecutionSettings and running points: one point in a worker, kernel warm-up, interrupts,
and the executors (this process, local loky worker processes with a parent watchdog, or a dask
cluster).

An executor calls ``store(key, run, raw, measured)`` for each point as it finishes; on an
interrupt, every point that has finished is stored before the KeyboardInterrupt propagates.
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, ParamSpec, TypeVar

from joblib import Parallel, delayed, parallel_config
from joblib.externals.loky.process_executor import ProcessPoolExecutor

from undulate import config as cfg
from undulate.errors import BackendError, ConfigError, IntegrationError, UndulateError, one_line
from undulate.metrics import compute_metrics, metrics_version, window_of
from undulate.physics import kernel_cached
from undulate.simulation import simulate
from undulate.sweeps.cache import metric_columns

if TYPE_CHECKING:
    from concurrent.futures import Future

    from undulate.metrics import RawWindow
    from undulate.sweeps.grid import Point


def run_point(
    key: str, experiment_doc: dict[str, Any]
) -> tuple[str, dict[str, Any], RawWindow | None]:
    """Simulate one point: its run facts (:func:`~undulate.sweeps.cache.run_schema`) and raw
    window, or, when it fails, a failed run with its message and no window (never an
    exception). Metrics are not computed here: the run cache computes them when it is read."""
    exp = cfg.Experiment.model_validate(experiment_doc)
    _ensure_warm(exp)
    start = time.perf_counter()
    run: dict[str, Any]
    raw = None
    try:
        traj = simulate(exp)
        raw = window_of(traj, exp)
        run = {
            "status": "ok",
            "message": "",
            "n_rhs_evals": traj.n_rhs_evals,
            "integrator": traj.integrator,
            "integration_wall_s": traj.integration_wall_s,
        }
    except IntegrationError as exc:
        run = {"status": "failed", "message": str(exc)}
    except Exception as exc:
        run = {"status": "failed", "message": f"internal error: {type(exc).__name__}: {exc}"}
    if run["status"] == "failed":
        raw = None
        run.update(n_rhs_evals=None, integrator=exp.solver.integrator)
    run["wall_time_s"] = time.perf_counter() - start
    return key, run, raw


Measured = tuple[str, dict[str, Any]]  # (metrics version, metric columns) of a run


def run_and_measure(
    key: str, experiment_doc: dict[str, Any]
) -> tuple[str, dict[str, Any], RawWindow | None, Measured | None]:
    """:func:`run_point`, and the run's metric columns computed here, in the worker that has
    its raw window, with this process's metrics version (the run cache keeps them, so the
    parent does not compute them one by one after the workers are done). None when the run
    failed or a metric raised: the run cache computes and reports that when it is read."""

    key, run, raw = run_point(key, experiment_doc)
    measured = None
    if raw is not None:
        columns, _ = metric_columns(raw, cfg.Experiment.model_validate(experiment_doc))
        if columns is not None:
            measured = (metrics_version(), columns)
    return key, run, raw, measured


_WARMED: set[tuple[str, str]] = set()  # (integrator, method) whose kernels this process has run


def _ensure_warm(exp: cfg.Experiment) -> None:
    """Run the kernels of this experiment's solver once in this process, on a two-period copy.

    A process's first call of a kernel loads it from numba's cache (or compiles it), which
    takes far longer than a short integration; done here, before a point's clock starts, it
    never counts against ``solver.max_wall_s``, so no point fails for being a worker's first.
    """
    signature = (exp.solver.integrator, exp.solver.method)
    if signature in _WARMED:
        return
    _WARMED.add(signature)

    doc = exp.model_dump(mode="json")
    doc["protocol"].update(stop="fixed", n_periods=2, n_avg=2, samples_per_period=8)
    # generous, so loading the kernels completes; bounded, so a pathological point cannot hang
    doc["solver"]["max_wall_s"] = max(exp.solver.max_wall_s, 30.0)
    warm = cfg.Experiment.model_validate(doc)
    with contextlib.suppress(Exception):  # the point itself reports whatever goes wrong
        compute_metrics(simulate(warm), warm)


def warm_up_kernels(point: Point) -> None:
    """Compile every kernel a point uses, once, in this process, when numba's cache does not
    hold them yet, so that worker processes start from a warm cache instead of compiling side
    by side. With a warm cache it does nothing: the workers load the kernels themselves, and
    loading them here as well would only delay the workers' start (about a second)."""

    if not kernel_cached():
        _ensure_warm(cfg.Experiment.model_validate(point.experiment))


# --------------------------------------------------------------------------- interrupts
class Interrupts:
    """SIGINT and SIGTERM become KeyboardInterrupt, except inside :meth:`protected`, where
    the signal is held until the block ends or :meth:`poll` is called (a point being stored is
    always stored whole; a process pool is never interrupted half-way through a call)."""

    def __init__(self) -> None:
        self.depth = 0
        self.pending = False
        self.signalled = False  # a signal arrived (kept after it is taken up)

    def _handler(self, signum: int, frame: Any) -> None:
        self.signalled = True
        if self.depth:
            self.pending = True
        else:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def installed(self) -> Iterator[None]:
        try:
            previous = {s: signal.signal(s, self._handler) for s in (signal.SIGINT, signal.SIGTERM)}
        except ValueError:  # not the main thread: leave signals alone
            yield
            return
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    @contextlib.contextmanager
    def protected(self) -> Iterator[None]:
        self.depth += 1
        try:
            yield
        finally:
            self.depth -= 1
        if not self.depth:
            self.poll()

    def poll(self) -> None:
        """Raise the KeyboardInterrupt held since the last poll, if any: the one safe place
        for it inside a protected block."""
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt


PARENT_POLL_S = 0.5


def _worker_init(parent_pid: int) -> None:
    """Set up a worker process: signals are the parent's to handle (Ctrl-C reaches the whole
    process group; the parent stores what finished and kills the workers), and the worker
    exits within a second of losing its parent, even one killed with SIGKILL."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="undulate-parent-watchdog", daemon=True).start()


# --------------------------------------------------------------------------- executors
DASK_CONNECT_TIMEOUT_S = 5  # a scheduler that does not answer within this is unreachable
DASK_PROBE_TIMEOUT_S = 2.5  # part of it spent checking that the address is a dask scheduler

DASK_MAX_HANDSHAKE_BYTES = 1 << 20  # a dask scheduler's first message is well under this
_HOST = re.compile(r"[A-Za-z0-9]([A-Za-z0-9.-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\]")


def scheduler_host_port(address: str) -> tuple[str, int]:
    """The host and port of a ``tcp://host:port`` (or bare ``host:port``) scheduler address;
    any other scheme (``ucx://``, ``tls://``, ``inproc://``, ``ws://``, ...) or form is a
    :class:`~undulate.errors.BackendError` naming the address and what is accepted."""
    rest = address[len("tcp://") :] if address.startswith("tcp://") else address
    host, sep, port = rest.rpartition(":")
    if sep and _HOST.fullmatch(host) and port.isdigit() and 0 < int(port) < 65536:
        return host.strip("[]"), int(port)
    raise BackendError(
        f"cannot reach the dask scheduler {address!r}: --scheduler must be "
        "tcp://HOST:PORT (or HOST:PORT)"
    )


def _probe_scheduler(address: str, timeout_s: float) -> None:
    """Refuse, within ``timeout_s``, an address that is not a dask scheduler: a scheduler sends
    its handshake as soon as a connection opens, a message whose 8-byte little-endian length
    prefix is small. A port that is closed, a server that never speaks first (HTTP, a silent
    socket) or one whose first bytes are no plausible length is refused before dask reads it
    (dask would wait for ever, or take ``HTTP/1.1`` as a length and try to allocate it)."""
    host, port = scheduler_host_port(address)
    deadline = time.monotonic() + timeout_s
    head = b""
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as sock:
            while len(head) < 8:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError("timed out")
                sock.settimeout(left)
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
    except TimeoutError:
        raise BackendError(
            f"cannot reach the dask scheduler {address}: no dask handshake within {timeout_s:g} s"
        ) from None
    except OSError as exc:
        raise BackendError(
            f"cannot reach the dask scheduler {address}: {exc.strerror or one_line(exc)}"
        ) from None
    length = int.from_bytes(head, "little") if len(head) == 8 else 0
    if not 0 < length <= DASK_MAX_HANDSHAKE_BYTES:
        raise BackendError(
            f"cannot reach the dask scheduler {address}: it answers, but not as a dask scheduler"
        )


# store(key, run, raw, measured): keeps a finished point (see run_and_measure)
Store = Callable[[str, dict[str, Any], "RawWindow | None", "Measured | None"], None]


BACKENDS = ("local", "dask")


@dataclass(frozen=True)
class ExecutionSettings:
    """How a study runs its points, checked once when made: the same options and the same
    errors in every command.

    ``n_jobs`` worker processes (local) or workers of a local dask cluster; ``backend``
    ``local`` (loky processes) or ``dask``; ``scheduler`` the address of a running dask
    scheduler (dask only); ``progress`` on stderr; ``retry_failed`` recomputes runs stored as
    failed; ``reuse_stale`` uses runs stored by other physics (marked ``stale``) instead of
    recomputing them.
    """

    n_jobs: int = 2
    backend: str = "local"
    scheduler: str | None = None
    progress: bool = False
    retry_failed: bool = False
    reuse_stale: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.n_jobs, bool) or not isinstance(self.n_jobs, int) or self.n_jobs < 1:
            raise ConfigError(f"--n-jobs: must be at least 1 (got {self.n_jobs})")
        if self.backend not in BACKENDS:
            raise BackendError(f"--backend: {self.backend!r} is not one of: {', '.join(BACKENDS)}")
        if self.scheduler is not None and self.backend != "dask":
            raise ConfigError(f"--scheduler {self.scheduler}: only used with --backend dask")
        if self.scheduler is not None:
            scheduler_host_port(self.scheduler)

    def but(self, **changes: Any) -> ExecutionSettings:
        """These settings with some changed (checked again)."""
        return replace(self, **changes)


def execute(
    todo: list[Point],
    store: Store,
    interrupts: Interrupts,
    settings: ExecutionSettings,
) -> None:
    """Run the points and ``store(key, run, raw, measured)`` each as it finishes, on this
    process, local worker processes or a dask cluster. On an interrupt, every point that has
    finished is stored before the KeyboardInterrupt propagates."""
    n_jobs = settings.n_jobs
    if settings.backend == "dask":
        _execute_dask(todo, store, interrupts, n_jobs=n_jobs, scheduler=settings.scheduler)
    elif n_jobs == 1:
        for pt in todo:
            result = run_and_measure(pt.run_key, pt.experiment)
            with interrupts.protected():
                store(*result)
    else:
        _execute_local(todo, store, interrupts, n_jobs=n_jobs)


INTERRUPT_POLL_S = 0.1  # how often the local executor looks for a held Ctrl-C or SIGTERM
SETTLE_TIMEOUT_S = 5.0  # longest wait for the pool to take up points already submitted


def _execute_local(todo: list[Point], store: Store, interrupts: Interrupts, *, n_jobs: int) -> None:
    """A fresh loky process pool (or the one of an open :func:`shared_workers` block), at most
    two points in flight per worker (so an interrupt has little to cancel), killed (SIGKILL)
    when the sweep ends or is interrupted.

    The whole loop is protected: a signal is held and taken up between calls into loky, never
    raised inside one (it used to leave loky's queues half-updated). And the pool is killed
    only once every submitted point has left loky's queue of work ids: killing it before made
    loky's manager thread fail with a KeyError and leave its queues unclosed, and the resource
    tracker then warned at exit of a leaked semaphore.
    """
    shared = _SHARED_POOL.get("n_jobs") == n_jobs
    executor = _SHARED_POOL.get("executor") if shared else None
    if executor is None:
        executor = ProcessPoolExecutor(
            max_workers=n_jobs, initializer=_worker_init, initargs=(os.getpid(),)
        )
        if shared:
            _SHARED_POOL["executor"] = executor
    finished = False
    pending = iter(todo)
    running: set[Future] = set()

    def top_up() -> None:
        while len(running) < 2 * n_jobs and (pt := next(pending, None)) is not None:
            running.add(executor.submit(run_and_measure, pt.run_key, pt.experiment))

    def store_done(done: Iterable[Future], *, interrupted: bool = False) -> None:
        for fut in done:
            running.discard(fut)
            if fut.cancelled():
                continue
            exc = fut.exception()
            if exc is not None and (interrupted or _signalled_soon(interrupts)):
                # a signal to the whole process group (``timeout``, Slurm) also reaches a
                # worker still starting up, before it ignores signals: an interrupt, not a fault
                if interrupted:
                    continue
                interrupts.pending = False
                raise KeyboardInterrupt
            if exc is not None:  # run_and_measure never raises: a worker died (killed, memory)
                raise UndulateError(
                    f"a worker process died ({one_line(exc)}); finished points are "
                    "stored, run the same command again to resume"
                )
            store(*fut.result())

    with interrupts.protected():  # a second Ctrl-C waits until the workers are gone
        try:
            top_up()
            while running:
                done, _ = wait(running, timeout=INTERRUPT_POLL_S, return_when=FIRST_COMPLETED)
                store_done(done)
                interrupts.poll()
                top_up()
            finished = True
        except KeyboardInterrupt:
            # store what finished while told to stop
            store_done([f for f in list(running) if f.done()], interrupted=True)
            raise
        finally:
            _settle(running)
            if not (shared and finished):  # a shared pool outlives a batch that finished
                executor.shutdown(wait=True, kill_workers=True)
                if shared:
                    _SHARED_POOL.pop("executor", None)


WORKER_DEATH_GRACE_S = 0.5  # how long a dead worker waits for the signal that may have killed it


def _signalled_soon(interrupts: Interrupts) -> bool:
    """Whether a signal arrives within :data:`WORKER_DEATH_GRACE_S` (the parent's share of a
    signal sent to the whole group can be handled just after a worker has died of it)."""
    deadline = time.monotonic() + WORKER_DEATH_GRACE_S
    while not interrupts.signalled and time.monotonic() < deadline:
        time.sleep(0.01)
    return interrupts.signalled


_P = ParamSpec("_P")
_R = TypeVar("_R")

# While a shared_workers block is open: {"n_jobs": n} and, once started, {"executor": pool}.
_SHARED_POOL: dict[str, Any] = {}


@contextlib.contextmanager
def shared_workers(n_jobs: int) -> Iterator[None]:
    """Inside the block, local batches of ``n_jobs`` workers share one process pool, started
    on first use and killed when the block ends (or when a batch is interrupted or a worker
    dies: the next batch starts a new one). A study that runs many small batches one after
    the other (an optimisation's generations) then pays for starting workers and loading their
    kernels once instead of once per batch. Results do not depend on it. A nested block uses
    the outer block's pool."""
    if _SHARED_POOL:
        yield
        return
    _SHARED_POOL["n_jobs"] = n_jobs
    try:
        yield
    finally:
        executor = _SHARED_POOL.pop("executor", None)
        _SHARED_POOL.clear()
        if executor is not None:
            executor.shutdown(wait=True, kill_workers=True)


def sharing_workers(study: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run a study function (keyword ``execution``: its :class:`ExecutionSettings`, default
    two workers) inside a :func:`shared_workers` block, so that all its batches (a
    calibration's evaluations, a reproduction's studies) start workers and load their kernels
    once: each pool costs seconds (measured 2.7 s: interpreter, imports, kernel loading)."""

    @functools.wraps(study)
    def run(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        execution = kwargs.get("execution") or ExecutionSettings()
        with shared_workers(execution.n_jobs):  # type: ignore[attr-defined]
            return study(*args, **kwargs)

    return run


def _settle(futures: Iterable[Future]) -> None:
    """Wait until loky has taken up every submitted point (it is running or done): a work id
    still queued when the pool is killed is looked up after loky has dropped its work item."""
    deadline = time.monotonic() + SETTLE_TIMEOUT_S
    while time.monotonic() < deadline and not all(f.running() or f.done() for f in futures):
        time.sleep(0.005)


def _execute_dask(
    todo: list[Point],
    store: Store,
    interrupts: Interrupts,
    *,
    n_jobs: int,
    scheduler: str | None,
) -> None:

    try:
        from dask.distributed import Client  # lazy: optional dependency (the dask extra)
    except ImportError:
        raise BackendError(
            "--backend dask needs dask.distributed: pip install 'undulate[dask]'"
        ) from None
    connect_s = float(DASK_CONNECT_TIMEOUT_S)
    if scheduler:
        started = time.monotonic()
        _probe_scheduler(scheduler, DASK_PROBE_TIMEOUT_S)
        scheduler = "tcp://" + scheduler.removeprefix("tcp://")
        connect_s = max(1.0, DASK_CONNECT_TIMEOUT_S - (time.monotonic() - started))
    try:
        client = (
            Client(scheduler, timeout=connect_s)
            if scheduler
            else Client(processes=True, n_workers=n_jobs)
        )
    except (OSError, ValueError) as exc:  # unreachable (OSError) or malformed (ValueError)
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BackendError(f"cannot reach the dask scheduler {scheduler}: {reason}") from None
    tasks = (delayed(run_and_measure)(pt.run_key, pt.experiment) for pt in todo)
    with client, parallel_config(backend="dask"):
        gen = Parallel(n_jobs=-1, return_as="generator_unordered")(tasks)
        try:
            for result in gen:
                with interrupts.protected():
                    store(*result)
        finally:
            gen.close()
