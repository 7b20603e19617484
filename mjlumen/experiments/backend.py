"""Where the jobs of a long experiment run: a local process pool that stops at the first Ctrl-C, in-process, or
as Ray tasks on a local Ray or a cluster.

The benchmark and the paper protocol take the same ``--backend`` (:func:`add_backend_arguments`) and get their
executor from one function, :func:`make_executor`; they submit independent jobs to it and handle each result
as it arrives (:func:`as_finished`), writing it to disk at once, in the driver only. Anything with
``submit(fn, job) -> Future`` that is a context manager works here.

- ``process`` (the default): a :class:`WorkerPool` of ``workers`` processes.
- ``serial``: every job in the calling process, one after the other (:class:`SerialExecutor`), for
  debugging (a breakpoint or a traceback lands in the job itself) and for tests.
- ``ray``: every job a Ray task of one CPU (:class:`RayExecutor`; extra resources per job, a GPU share for
  the deep agents, from :attr:`RayOptions.resources`). Without an address it starts a local Ray of
  ``workers`` CPUs and stops it at the end; with one (``auto``, ``host:6379``) it joins a running cluster,
  whose workers get the mjlumen package through Ray's runtime environment (:func:`default_runtime_env`).
  ``ray`` is imported only here, when this backend is chosen.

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

import argparse
import contextlib
import ctypes
import json
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

J = TypeVar("J")

BACKENDS = ("process", "serial", "ray")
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
        self.where = f"on {self._max_workers} worker processes"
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
        self.where = "in one process (the serial backend)"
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


@dataclass(frozen=True)
class RayOptions:
    """How the ``ray`` backend runs its tasks.

    Attributes:
        address: the cluster to join (``auto``: the one ``ray start`` runs on this machine; ``host:6379``);
            None starts a local Ray of ``workers`` CPUs (or joins ``$RAY_ADDRESS`` when that is set, as
            ``ray.init`` does).
        runtime_env: Ray's runtime environment of the tasks; None takes :func:`default_runtime_env`, ``{}``
            none at all (the package is installed on every node).
        resources: extra Ray resources of one job's task, from the job (e.g. ``{"num_gpus": 0.5}`` for a
            deep-agent cell); every task asks for one CPU besides.
    """

    address: str | None = None
    runtime_env: dict | None = None
    resources: Callable[[Any], dict[str, float]] | None = None


def default_runtime_env(address: str | None) -> dict | None:
    """None for a local Ray (its workers run this interpreter, its venv and the driver's ``sys.path``);
    when joining a cluster, the mjlumen package of this driver as a ``py_modules`` entry, so that every node
    runs the same code as the driver (its third-party packages must be installed on the nodes)."""
    if address is None and not os.environ.get("RAY_ADDRESS"):
        return None
    return {"py_modules": [str(Path(__file__).resolve().parents[1])], "excludes": ["__pycache__", "*.pyc"]}


def _descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (a local Ray: GCS, raylet, its agents and workers), from /proc on Linux;
    none elsewhere (Ray's own fate sharing then ends GCS, raylet and workers, a moment later)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir() if sys.platform.startswith("linux") else ():
        if entry.name.isdigit():
            with contextlib.suppress(OSError, ValueError, IndexError):
                parent = int((entry / "stat").read_text().rpartition(")")[2].split()[1])
                children.setdefault(parent, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        below = children.get(todo.pop(), [])
        found += below
        todo += below
    return found


class RemoteTraceback(Exception):
    """The traceback of a job that raised in a Ray worker, as the ``__cause__`` of its own exception."""

    def __str__(self) -> str:
        return f"\n{self.args[0]}"


def _call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """A job inside a Ray task (a module-level function: the workers import it, they need no pickled code)."""
    return fn(*args, **kwargs)


def _settle(target: Future, source: Future) -> None:
    """Pass a Ray future's outcome on, a job's own exception unwrapped from Ray's RayTaskError (which
    names the job's error after the whole remote traceback), so that the report reads as the pool's."""
    error = source.exception()
    if error is None:
        target.set_result(source.result())
        return
    cause = getattr(error, "cause", None)
    if isinstance(cause, Exception):
        cause.__cause__ = RemoteTraceback(getattr(error, "traceback_str", str(error)))
        error = cause
    target.set_exception(error)


class RayExecutor(Executor):
    """Every job a Ray task of one CPU; each result comes back to the driver as its task finishes.

    Entering starts a local Ray (``ray.init(num_cpus=workers)``, quiet, no dashboard) or joins
    ``options.address``; an already initialised Ray (a notebook's, a test's) is used as it is. Leaving
    stops the Ray it started; leaving on an exception (Ctrl-C included) cancels the unfinished tasks first.
    Ray retries a task whose worker died (a lost node) as it does by default, but not a job that raised:
    that one is reported, and retried by the next run of the command.
    """

    def __init__(self, workers: int, options: RayOptions | None = None) -> None:
        self.workers = workers
        self.options = options or RayOptions()
        self._refs: list = []
        self._started = False

    def __enter__(self) -> RayExecutor:
        import ray

        _catch_ctrl_c(self, lambda: _descendants(os.getpid()))  # a second one kills a local Ray's processes
        try:
            if not ray.is_initialized():
                self._started = True
                ray.init(**self._init_kwargs())
            cpus = int(ray.cluster_resources().get("CPU", 0))
            here = "a local Ray" if self._started and self.options.address is None else "the Ray cluster"
            self.where = f"as Ray tasks on {here} of {cpus} CPUs"
            self._remote = ray.remote(_call)
        except BaseException:
            self.__exit__(*sys.exc_info())
            raise
        return self

    def _init_kwargs(self) -> dict:
        address = self.options.address
        runtime_env = (
            default_runtime_env(address) if self.options.runtime_env is None else self.options.runtime_env or None
        )
        kwargs: dict = {"log_to_driver": False, "logging_level": logging.WARNING, "runtime_env": runtime_env}
        if address is None and not os.environ.get("RAY_ADDRESS"):
            # "local": never one found by ray.init's own search (a `ray start` on this machine)
            kwargs |= {"address": "local", "num_cpus": self.workers, "include_dashboard": False}
        else:
            kwargs["address"] = address
        return kwargs

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        resources = self.options.resources(args[0]) if self.options.resources and args else {}
        ref = self._remote.options(num_cpus=1, **resources).remote(fn, *args, **kwargs)
        self._refs.append(ref)
        future: Future = Future()
        ref.future().add_done_callback(lambda source: _settle(future, source))
        return future

    def __exit__(self, exc_type, exc, traceback) -> bool:
        import ray

        try:
            if exc_type is not None and ray.is_initialized() and not self._started:
                # a joined cluster would run them to the end (ray.shutdown below ends a local Ray's anyway)
                for ref in self._refs:
                    with contextlib.suppress(Exception):
                        ray.cancel(ref, force=True)
            if self._started:
                ray.shutdown()
        finally:
            _release_ctrl_c(self)
        return False


def make_executor(backend: str, workers: int, ray: RayOptions | None = None) -> Executor:
    """The executor of ``--backend`` (one of :data:`BACKENDS`); use it as a context manager.

    Args:
        backend: ``"process"`` (a :class:`WorkerPool` of ``workers`` processes), ``"serial"`` (in this
            process, one job at a time; ``workers`` is then not used) or ``"ray"`` (a :class:`RayExecutor`:
            a local Ray of ``workers`` CPUs, or the cluster of ``ray.address``).
        workers: worker processes (>= 1).
        ray: the ``ray`` backend's options (None: a local Ray, no extra resources).
    """
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers={workers!r}: must be an integer >= 1")
    if backend == "process":
        return WorkerPool(workers)
    if backend == "serial":
        return SerialExecutor()
    if backend == "ray":
        return RayExecutor(workers, ray)
    raise ValueError(f"backend={backend!r}: must be one of {', '.join(BACKENDS)}")


def _json_object(text: str) -> dict:
    """An argparse ``type``: a JSON object (Ray's runtime environment)."""
    try:
        value = json.loads(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"{text!r} is not JSON ({error})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"{text!r} is not a JSON object (allowed: e.g. '{{\"working_dir\": \".\"}}')")
    return value


_json_object.__name__ = "JSON object"


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    """``--backend``, ``--address`` and ``--ray-runtime-env``, the same for every long experiment."""
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="process",
        help="process: a pool of --workers; serial: in this process; ray: Ray tasks (a local Ray of --workers "
        "CPUs, or the cluster of --address)",
    )
    parser.add_argument(
        "--address",
        help="with --backend ray: the Ray cluster to join (auto: the one `ray start` runs here; host:6379)",
    )
    parser.add_argument(
        "--ray-runtime-env",
        type=_json_object,
        metavar="JSON",
        help="with --backend ray: Ray's runtime environment of the tasks, e.g. '{\"working_dir\": \".\"}' "
        "(default: none for a local Ray; the mjlumen package as py_modules when joining a cluster; '{}': none)",
    )


def check_backend_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """The Ray options only with ``--backend ray`` (a silently ignored ``--address`` would run locally)."""
    if args.backend != "ray":
        for option in ("address", "ray_runtime_env", "ray_gpus_per_deep_cell"):
            value = getattr(args, option, None)
            if value is not None:
                name = "--" + option.replace("_", "-")
                parser.error(f"{name}={value}: only with --backend ray (this run: --backend {args.backend})")


def ray_options(args: argparse.Namespace, resources: Callable[[Any], dict[str, float]] | None = None) -> RayOptions:
    """The :class:`RayOptions` of parsed :func:`add_backend_arguments` options."""
    return RayOptions(address=args.address, runtime_env=args.ray_runtime_env, resources=resources)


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
