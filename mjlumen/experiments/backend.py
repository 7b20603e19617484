"""Where the jobs of a long experiment run: a local process pool that stops at the first Ctrl-C, or in-process.

The benchmark and the paper protocol take the same ``--backend`` and get their executor from one function,
:func:`make_executor`; they submit independent jobs to it and handle each result as it arrives
(:func:`as_finished`), writing it to disk at once. This is the seam where another backend (a cluster) is
plugged in: anything with ``submit(fn, job) -> Future`` that is a context manager works.

- ``process`` (the default): a :class:`WorkerPool` of ``workers`` processes.
- ``serial``: every job in the calling process, one after the other (:class:`SerialExecutor`), for
  debugging (a breakpoint or a traceback lands in the job itself) and for tests.

What :class:`WorkerPool` adds to :class:`~concurrent.futures.ProcessPoolExecutor`:

- Ctrl-C: the terminal sends SIGINT to the whole process group; the workers ignore it, the driver gets a
  KeyboardInterrupt, and leaving the ``with`` block on it terminates the workers (ProcessPoolExecutor's own
  exit would run every queued job to the end first). From then on a second Ctrl-C exits at once.
- Workers die with their driver, even a SIGKILLed one: ``PR_SET_PDEATHSIG`` on Linux, plus a watchdog
  thread that notices the parent is gone (the only guard on other systems).

ProcessPoolExecutor rather than multiprocessing.Pool, whose ``terminate()`` is public: a worker killed from
outside (the OOM killer) makes the executor fail the pending jobs with BrokenProcessPool, whereas Pool waits
forever for the lost job. The executor has no public way to kill its workers before Python 3.14
(``terminate_workers``), hence its ``_processes`` on older versions.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

J = TypeVar("J")

BACKENDS = ("process", "serial")
"""The values of ``--backend``; see :func:`make_executor`."""

INTERRUPTED = 130
"""Exit status of a run stopped by Ctrl-C (128 + SIGINT, as shells report it)."""

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_WATCHDOG_PERIOD_S = 1.0


def _init_worker(driver: int) -> None:
    """Runs first in every worker: leave Ctrl-C to the driver, and die with it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)  # on failure the watchdog below still guards
    if os.getppid() != driver:  # the driver died before prctl took effect: nobody will signal us
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(driver,), name="mjlumen-parent-watchdog", daemon=True).start()


def _watch_parent(parent: int) -> None:
    """Exit once the parent is gone (an orphan is re-parented at once, so its parent pid changes)."""
    while os.getppid() == parent:
        time.sleep(_WATCHDOG_PERIOD_S)
    os._exit(1)


def _kill_and_exit(pids: list[int]) -> None:
    """The second Ctrl-C: kill what is left and exit without any clean-up (the results are on disk)."""
    for pid in pids:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
    os.write(2, b"\ninterrupted again: exiting at once\n")
    os._exit(INTERRUPTED)


class WorkerPool(ProcessPoolExecutor):
    """A process pool whose workers ignore SIGINT, die with the driver, and are terminated on any error.

    Leaving the ``with`` block normally waits for the jobs, as ProcessPoolExecutor does; leaving it on an
    exception (KeyboardInterrupt included) terminates the workers at once and cancels the queued jobs.
    """

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ValueError(f"workers={workers}: must be >= 1")
        # fork on Linux: the workers are the driver's own children (what PR_SET_PDEATHSIG and the watchdog
        # watch), and start without re-importing MuJoCo; elsewhere the platform's default (spawn on macOS).
        context = multiprocessing.get_context("fork") if sys.platform.startswith("linux") else None
        super().__init__(max_workers=workers, mp_context=context, initializer=_init_worker, initargs=(os.getpid(),))

    def __enter__(self) -> WorkerPool:
        _catch_ctrl_c(self, self._worker_pids)
        return self

    def _worker_pids(self) -> list[int]:
        return [p.pid for p in (getattr(self, "_processes", None) or {}).values() if p.pid is not None]

    def __exit__(self, exc_type, exc, traceback) -> bool:
        if exc_type is None:
            self.shutdown(wait=True)
        else:
            self.terminate()
        _release_ctrl_c(self)
        return False

    def terminate(self, grace_s: float = 3.0) -> None:
        """Cancel the queued jobs, SIGTERM the workers (SIGKILL after ``grace_s``) and reap them."""
        processes = list((getattr(self, "_processes", None) or {}).values())
        if hasattr(ProcessPoolExecutor, "terminate_workers"):  # Python >= 3.14
            self.terminate_workers()
        else:
            self.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                if process.is_alive():
                    process.terminate()
        deadline = time.monotonic() + grace_s
        for process in processes:
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join(1.0)


def _catch_ctrl_c(executor: Executor, pids: Callable[[], list[int]]) -> None:
    """Our own SIGINT handler while ``executor`` runs: the first Ctrl-C raises KeyboardInterrupt and is
    remembered in ``executor.interrupted`` (so that one Python swallows, raised inside a ``__del__`` or a
    callback, still stops the run at the next job: :func:`as_finished` checks it); the second kills the
    processes ``pids()`` and exits at once, wherever the first one's clean-up happens to be."""
    executor.interrupted = 0
    executor._previous_handler = None

    def on_interrupt(signum, frame) -> None:
        executor.interrupted += 1
        if executor.interrupted > 1:
            _kill_and_exit(pids())
        raise KeyboardInterrupt

    if threading.current_thread() is threading.main_thread():  # handlers can only be set from there
        executor._previous_handler = signal.signal(signal.SIGINT, on_interrupt)


def _release_ctrl_c(executor: Executor) -> None:
    """Put the previous SIGINT handler back, unless a Ctrl-C came: then a second one, during whatever
    clean-up follows, still exits at once."""
    if executor._previous_handler is not None and not executor.interrupted:
        signal.signal(signal.SIGINT, executor._previous_handler)


class SerialExecutor(Executor):
    """Runs each job as it is submitted, in the calling process; its future is done when ``submit`` returns.

    A job's exception goes into its future, as in a pool; Ctrl-C (KeyboardInterrupt) is not caught, so it
    stops the run at once, like the pool's.
    """

    def __enter__(self) -> SerialExecutor:
        _catch_ctrl_c(self, list)
        return self

    def __exit__(self, exc_type, exc, traceback) -> bool:
        _release_ctrl_c(self)
        return False

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as error:  # handed to the caller through the future, as a pool does
            future.set_exception(error)
        return future


def make_executor(backend: str, workers: int) -> Executor:
    """The executor of ``--backend`` (one of :data:`BACKENDS`); use it as a context manager.

    Args:
        backend: ``"process"`` (a :class:`WorkerPool` of ``workers`` processes) or ``"serial"`` (in this
            process, one job at a time; ``workers`` is then not used).
        workers: worker processes (>= 1).
    """
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers={workers!r}: must be an integer >= 1")
    if backend == "process":
        return WorkerPool(workers)
    if backend == "serial":
        return SerialExecutor()
    raise ValueError(f"backend={backend!r}: must be one of {', '.join(BACKENDS)}")


def as_finished(executor: Executor, fn: Callable[[J], object], jobs: Iterable[J]) -> Iterator[tuple[J, Future]]:
    """Submit ``fn(job)`` for every job; yield ``(job, future)`` as each one finishes, in that order.

    A future already done when ``submit`` returns (the serial backend's) is yielded at once, before the
    next job is submitted, so that its result is written before the next job runs.
    """
    futures = {}
    for job in jobs:
        _stop_if_interrupted(executor)
        future = executor.submit(fn, job)
        if future.done():
            yield job, future
        else:
            futures[future] = job
    for future in as_completed(futures):
        _stop_if_interrupted(executor)
        yield futures[future], future


def _stop_if_interrupted(executor: Executor) -> None:
    """A Ctrl-C whose KeyboardInterrupt was swallowed (see :func:`_catch_ctrl_c`) stops the run here."""
    if getattr(executor, "interrupted", 0):
        raise KeyboardInterrupt
