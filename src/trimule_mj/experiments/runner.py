"""One runner for batches of runs: local worker processes by default, a Dask scheduler if given.

``trimule reproduce`` and ``trimule study`` hand it a module-level function and its tasks and
read the outcomes as they complete. Locally the tasks run in spawned worker processes (spawned,
not forked: MuJoCo and numba are not fork-safe once threads exist) that die with their parent:
each worker asks the kernel for SIGKILL when its parent dies (Linux ``PR_SET_PDEATHSIG``) and
also watches its parent's PID, so a killed ``reproduce`` or ``study`` leaves no worker behind
(a worker still starting up, importing the package, exits as soon as its initializer runs).
multiprocessing's resource tracker, a third process, exits by itself once the parent and every
worker are gone (the last end of its pipe closes) and unlinks the pool's semaphores in
``/dev/shm`` as it goes.
With ``scheduler`` the tasks go to that Dask ``distributed`` scheduler instead.

Each process loads the bundled robot, the S path and the bundled gains once
(:func:`process_robot`, :func:`process_s_path`, :func:`process_gains`), for every kind of task.
"""

from __future__ import annotations

import ctypes
import functools
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from trimule_mj.errors import TriMuleError

if TYPE_CHECKING:
    from trimule_mj.control.gains import GainSet
    from trimule_mj.path.motion import Trajectory
    from trimule_mj.plant.robot import Robot

T = TypeVar("T")
R = TypeVar("R")

CONNECT_TIMEOUT_S = 30
"""How long to wait for a Dask scheduler to answer (s)."""

PARENT_POLL_S = 0.5
"""How often a local worker checks that its parent is alive (s)."""

RUN_LOCK = threading.Lock()
"""MuJoCo's control callback is process-global: one closed-loop run at a time per process."""


@dataclass(frozen=True)
class Outcome(Generic[R]):
    """One finished task: its index in the batch and its value, or the exception it raised."""

    index: int
    value: R | None
    error: BaseException | None


# ----------------------------------------------------------------------------- per process


@functools.cache
def process_robot() -> Robot:
    """The bundled robot, loaded once per process."""
    from trimule_mj.plant.robot import load_robot

    return load_robot()


@functools.cache
def process_s_path() -> Trajectory:
    """The paper's S path, built once per process."""
    from trimule_mj.path.motion import s_path

    return s_path()


@functools.cache
def process_program(name: str) -> Any:
    """The bundled part program ``paths/<name>``, loaded and planned once per process."""
    from trimule_mj.path.programs import bundled_program_path, load_program

    return load_program(bundled_program_path(name))


@functools.cache
def process_gains(controller: str, gain_set: str = "ideal") -> GainSet:
    """The bundled gains of ``controller`` in ``gain_set``, read once per process."""
    from trimule_mj.control import bundled_gains

    return bundled_gains(controller, gain_set)


# ----------------------------------------------------------------------------- local workers


def _worker_start(parent: int, notice_checked: bool) -> None:
    """Worker initialiser: end this process when ``parent`` goes (kill -9 included), and keep
    quiet about a cold compile if the parent has already checked the cache (and said so)."""
    if notice_checked:
        from trimule_mj.sim.native import quiet_compile_notice

        quiet_compile_notice()
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - prctl is always there on Linux
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="trimule-parent-watch", daemon=True).start()


def _notice_checked() -> bool:
    """Whether this process has checked the kernel cache for the cold-compile notice (then its
    workers need not say it again); False where the native callback was never loaded."""
    native = sys.modules.get("trimule_mj.sim.native")
    return bool(native is not None and native.compile_notice_checked())


def _local(fn: Callable[[T], R], tasks: Sequence[T], workers: int) -> Iterator[Outcome[R]]:
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=max(1, min(workers, len(tasks))),
        mp_context=context,
        initializer=_worker_start,
        initargs=(os.getpid(), _notice_checked()),
    )
    pending: set[Future[R]] = set()
    try:
        index: dict[Future[R], int] = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
        pending = set(index)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in sorted(done, key=index.__getitem__):
                try:
                    value = future.result()
                except Exception as exc:
                    yield Outcome(index[future], None, exc)
                else:
                    yield Outcome(index[future], value, None)
    finally:
        if pending:  # closed early (a failure, SIGINT, SIGTERM): nobody reads the rest
            _stop_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """SIGTERM the pool's worker processes, so that shutting it down waits for no task."""
    # The executor exposes no public handle on its processes; _processes is {pid: Process}.
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()


# ----------------------------------------------------------------------------- Dask


def _dask(
    fn: Callable[[T], R], tasks: Sequence[T], scheduler: str, keys: Sequence[str] | None
) -> Iterator[Outcome[R]]:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise TriMuleError(f"a Dask scheduler needs Dask distributed ({exc})") from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise TriMuleError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    try:
        futures = client.map(fn, list(tasks), key=list(keys) if keys else None, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            try:
                value = future.result()
            except Exception as exc:
                yield Outcome(index[future.key], None, exc)
            else:
                yield Outcome(index[future.key], value, None)
            future.release()
    finally:
        client.close()


def run_tasks(
    fn: Callable[[T], R],
    tasks: Sequence[T],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    keys: Sequence[str] | None = None,
) -> Iterator[Outcome[R]]:
    """Run ``fn`` on every task; yield each :class:`Outcome` as it completes.

    Args:
        fn: a module-level function (workers import it by reference).
        tasks: picklable arguments, one call each.
        workers: local worker processes (default: one per CPU); not with ``scheduler``.
        scheduler: address of a running Dask scheduler (``tcp://host:8786``); its workers
            must be able to import this package.
        keys: unique task names for the scheduler's dashboard (Dask only).

    Closing the iterator early (a ``break``, an exception in the caller or a signal) cancels
    the tasks not yet started and, locally, terminates the running ones (their results would
    not be read).

    Raises:
        TriMuleError: the scheduler cannot be reached.
    """
    if not tasks:
        return iter(())
    if scheduler:
        return _dask(fn, tasks, scheduler, keys)
    return _local(fn, tasks, workers or os.cpu_count() or 1)


def describe_failure(exc: BaseException) -> str:
    """A one-line reason for a task's exception: a dead worker is named as such."""
    from concurrent.futures.process import BrokenProcessPool

    if isinstance(exc, BrokenProcessPool):
        return f"a worker process died ({exc})"
    if isinstance(exc, TriMuleError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


__all__ = [
    "Outcome",
    "RUN_LOCK",
    "describe_failure",
    "process_gains",
    "process_robot",
    "process_s_path",
    "run_tasks",
]
