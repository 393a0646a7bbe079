"""Where the episodes of an evaluation run: this machine's process pool, or a Ray cluster.

A backend takes picklable jobs and a picklable function and yields ``(job, function(job))`` pairs as
they finish, in any order. The driver (:func:`crawler_gym.evaluation.protocol.evaluate`) reads and
writes the cache and draws the progress bar from those pairs, so every backend resumes from and
fills the same cache; and an episode is a pure function of its job, so both give the same records.

* ``local`` (:class:`LocalPoolBackend`): ``n_workers`` spawned processes on this machine; one
  worker, or a single job, runs in this process.
* ``ray`` (:class:`RayBackend`): one Ray task (1 CPU) per job on the cluster that
  ``ray.init(address)`` finds: ``address``, else the ``RAY_ADDRESS`` environment variable, else a
  cluster that ``ray start`` left on this machine, else a local Ray instance started for this
  evaluation (and stopped after it). See ``docs/cluster.md``.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import multiprocessing
import os
import socket
import sys
from collections.abc import Callable, Generator, Sequence
from typing import Any, Protocol, TypeVar

from crawler_gym.usage import import_extra

Job = TypeVar("Job")
BACKEND_NAMES: tuple[str, ...] = ("local", "ray")
# A Ray task whose worker process or node dies is run again this many times (Ray's default, made
# explicit): an episode is deterministic, so a rerun gives the record the lost one would have.
RAY_TASK_RETRIES = 3
# How long to wait for a cluster's address to accept a connection: ray.init itself retries an
# unreachable address for minutes, logging a warning every few seconds.
CONNECT_TIMEOUT_S = 5.0


class BackendError(RuntimeError):
    """Episodes a backend cannot run: an unreachable cluster, workers lost or running other code."""


class EpisodeBackend(Protocol):
    """Runs jobs somewhere and yields each with its result as it finishes."""

    parallel: bool  # jobs run beside one another: each keeps to one BLAS / torch thread
    remote: bool  # jobs may run on other machines, with their own copy of the code and files

    def run(
        self, function: Callable[[Job], Any], jobs: Sequence[Job], describe: Callable[[Job], str] = repr
    ) -> Generator[tuple[Job, Any], None, None]:
        """``(job, function(job))`` for every job, in the order they finish; ``describe`` names a job in errors.

        An exception raised by ``function`` reaches the caller as it was raised; closing the
        iterator early cancels the jobs not yet finished.
        """
        ...


class LocalPoolBackend:
    """``n_workers`` spawned processes on this machine (``spawn``: no state leaks from the driver)."""

    remote = False

    def __init__(self, n_workers: int) -> None:
        if n_workers < 1:
            raise ValueError(f"n_workers must be >= 1, got {n_workers!r}")
        self.n_workers = n_workers
        self.parallel = n_workers > 1

    def run(
        self, function: Callable[[Job], Any], jobs: Sequence[Job], describe: Callable[[Job], str] = repr
    ) -> Generator[tuple[Job, Any], None, None]:
        del describe  # a local worker's error carries the job in its own message
        if self.n_workers == 1 or len(jobs) <= 1:
            for job in jobs:  # in this process: no worker start-up, and a debugger sees the episode
                yield job, function(job)
            return
        context = multiprocessing.get_context("spawn")
        # The workers ignore Ctrl-C (a terminal sends it to them too): this process stops them instead.
        pool = cf.ProcessPoolExecutor(
            max_workers=min(self.n_workers, len(jobs)), mp_context=context, initializer=_ignore_interrupts
        )
        futures = {pool.submit(function, job): job for job in jobs}
        try:
            for future in cf.as_completed(futures):
                yield futures[future], future.result()
        except BaseException:  # an episode's error, Ctrl-C, or the caller closing us (GeneratorExit)
            # The episodes still running or queued would finish for nobody: no result is taken after this.
            # (Not Future.cancel first: Python 3.11's pool then fails to mark the cancelled ones broken, in a thread.)
            _stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _ignore_interrupts() -> None:
    """A local worker's initializer: SIGINT is the driver's to handle (see :func:`_stop_workers`)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(pool: cf.ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes and wait for them, so that none outlives the driver.

    ``ProcessPoolExecutor`` has no public way before Python 3.14 (``terminate_workers``); its
    ``_processes`` (pid -> Process) has been there since 3.2.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    if not processes and hasattr(pool, "terminate_workers"):
        pool.terminate_workers()
        return
    for process in processes:
        process.terminate()
    for process in processes:
        process.join()


class RayBackend:
    """One Ray task (1 CPU) per job on a Ray cluster; the driver keeps the results and the cache.

    ``address`` is ``ray.init``'s: ``"host:port"`` of a cluster's head, ``"ray://host:port"`` (Ray
    Client), ``"auto"`` or ``"local"``; ``None`` or ``"auto"`` defers to ``RAY_ADDRESS``. With no
    address anywhere, Ray joins a cluster that ``ray start`` left on this machine, else starts a
    local instance on this machine's cores. A driver that already called ``ray.init`` keeps its
    connection; otherwise the backend connects for the evaluation and disconnects (stopping a local
    instance it started) when the evaluation ends.

    ``max_in_flight`` caps the jobs submitted at once (default: all, and Ray queues them on the
    cluster's CPUs). ``announce`` receives one line naming the cluster once connected.
    """

    parallel = True
    remote = True

    def __init__(
        self,
        address: str | None = None,
        max_in_flight: int | None = None,
        announce: Callable[[str], None] | None = None,
    ) -> None:
        if max_in_flight is not None and max_in_flight < 1:
            raise ValueError(f"max_in_flight must be >= 1 (or None for no cap), got {max_in_flight!r}")
        self._ray = import_extra("ray", "the ray backend (--backend ray)")
        self.address = address
        self.max_in_flight = max_in_flight
        self.announce = announce

    def resolved_address(self) -> tuple[str | None, str]:
        """(the address ``ray.init`` will use, where it came from), with ``ray.init``'s precedence."""
        from_env = os.environ.get("RAY_ADDRESS")
        if self.address in (None, "auto") and from_env:
            return from_env, "RAY_ADDRESS"
        return self.address, "address"

    def run(
        self, function: Callable[[Job], Any], jobs: Sequence[Job], describe: Callable[[Job], str] = repr
    ) -> Generator[tuple[Job, Any], None, None]:
        if not jobs:
            return
        ray = self._ray
        connected_here = not ray.is_initialized()
        if connected_here:
            self._connect()
        pending: dict[Any, Job] = {}
        try:
            remote_call = ray.remote(num_cpus=1, max_retries=RAY_TASK_RETRIES)(_call)
            function_ref = ray.put(function)  # shipped once, not with every job
            queue = iter(jobs)
            room = len(jobs) if self.max_in_flight is None else self.max_in_flight
            for job in itertools.islice(queue, room):
                pending[remote_call.remote(function_ref, job)] = job
            while pending:
                (ref,), _ = ray.wait(list(pending), num_returns=1)
                job = pending.pop(ref)
                yield job, self._result(ref, job, describe)
                for next_job in itertools.islice(queue, 1):
                    pending[remote_call.remote(function_ref, next_job)] = next_job
        finally:
            if pending:  # an error, Ctrl-C or an early close: no orphaned episodes on the cluster
                self._cancel(list(pending))
            if connected_here:
                ray.shutdown()

    def _cancel(self, refs: list[Any]) -> None:
        ray = self._ray
        for ref in refs:
            ray.cancel(ref)
        # Collect the ones that already ended (the same failure, often): Ray logs an error never fetched.
        ended, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
        for ref in ended:
            try:
                ray.get(ref, timeout=0)
            except ray.exceptions.RayError:
                pass

    def _result(self, ref: Any, job: Job, describe: Callable[[Job], str]) -> Any:
        ray = self._ray
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as error:
            cause = error.cause
            if isinstance(cause, ray.exceptions.RayError):  # the worker could not even unpickle the job
                raise BackendError(
                    f"{describe(job)}: a Ray worker could not load it ({type(cause).__name__}: {_first_line(cause)}); "
                    "its node runs other code than the driver: install the same crawler_gym, Ray and Python on every node"
                ) from None
            # The job's own exception, as the local pool raises it: the same type and one-line message.
            raise (cause if isinstance(cause, Exception) else BackendError(_first_line(error))) from None
        except ray.exceptions.RayError as error:  # a dead worker or node, lost object, no resources
            raise BackendError(
                f"{describe(job)}: Ray could not run it ({type(error).__name__}: {_first_line(error)}), a lost worker "
                f"retried {RAY_TASK_RETRIES} times. The episodes finished before are cached: run again to resume"
            ) from error

    def _connect(self) -> None:
        ray = self._ray
        address, source = self.resolved_address()
        if address not in (None, "auto", "local"):
            check_reachable(address, source)
        try:
            ray.init(address=address, logging_level="WARNING")
        except Exception as error:  # noqa: BLE001 - a version mismatch, a refused token, a bad address: say which
            if ray.is_initialized():  # half connected: leave no Ray behind
                ray.shutdown()
            where = f"the Ray cluster at {address!r} (from {source})" if address else "a Ray instance"
            raise BackendError(f"cannot connect to {where}: {type(error).__name__}: {_first_line(error)}") from error
        if self.announce is not None:
            self.announce(self.describe_cluster(address, source))

    def describe_cluster(self, address: str | None, source: str) -> str:
        """One line: the cluster's size and where its address came from."""
        ray = self._ray
        cpus = int(ray.cluster_resources().get("CPU", 0))
        nodes = sum(1 for node in ray.nodes() if node.get("Alive"))
        where = f"at {address} (from {source})" if address else "on this machine (no RAY_ADDRESS set)"
        return f"ray: {cpus} CPUs on {nodes} node{'s' if nodes != 1 else ''} {where}"


def _first_line(error: BaseException) -> str:
    """Ray's messages run to a traceback or a page of advice; a one-line error keeps their first line."""
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def _call(function: Callable[[Any], Any], job: Any) -> Any:
    """What a Ray worker runs: a module-level function, so Ray pickles it by name, not by value."""
    return function(job)


def check_reachable(address: str, source: str) -> None:
    """Raise :class:`BackendError` unless ``address`` (``host:port`` or ``ray://host:port``) accepts a connection."""
    host_port = address.split("://", 1)[1] if "://" in address else address
    host, _, port = host_port.rpartition(":")
    if not host or not port.isdigit():
        raise BackendError(
            f"Ray address {address!r} (from {source}) is not host:port; give e.g. 10.0.0.5:6379 (the head's "
            "`ray start --head` port), ray://10.0.0.5:10001, auto or local"
        )
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as error:
        raise BackendError(
            f"cannot reach the Ray cluster at {address!r} (from {source}): {error.strerror or error}; "
            "start it with `ray start --head` on the head node, or unset RAY_ADDRESS for a local Ray instance"
        ) from None


def make_backend(backend: str | EpisodeBackend, n_workers: int | None = None, announce: bool = False) -> EpisodeBackend:
    """The backend named ``backend`` (one of :data:`BACKEND_NAMES`), or ``backend`` itself.

    ``n_workers``: the local pool's processes (default: the cores), or the Ray jobs in flight at
    once (default: no cap). ``announce``: print the Ray cluster's size to stderr once connected.
    """
    if not isinstance(backend, str):
        return backend
    if backend == "local":
        return LocalPoolBackend(default_workers() if n_workers is None else n_workers)
    if backend == "ray":
        return RayBackend(max_in_flight=n_workers, announce=_to_stderr if announce else None)
    raise ValueError(f"unknown backend {backend!r}; choose one of {list(BACKEND_NAMES)}")


def default_workers() -> int:
    """All cores but none to spare on small machines: ``os.cpu_count()`` (at least 1)."""
    return max(1, os.cpu_count() or 1)


def _to_stderr(line: str) -> None:
    try:  # above the progress bar, which is already drawn when the backend connects
        from tqdm.auto import tqdm
    except ImportError:
        print(line, file=sys.stderr, flush=True)
    else:
        tqdm.write(line, file=sys.stderr)
