"""Where a batch's runs execute: local worker processes or a Ray cluster.

Both backends take a picklable function and a list of jobs and yield each job's outcome
the moment it finishes (not in submission order), so the caller can log every finished
run at once. A worker that dies (killed, out of memory, a crash in native code) becomes a
`WorkerDied` outcome for its own job only; the other jobs go on.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Protocol

BACKENDS = ("local", "ray")


@dataclass(frozen=True)
class WorkerDied:
    """The job's worker ended without returning a result."""

    reason: str


class Backend(Protocol):
    def map_unordered(self, fn: Callable[[Any], Any],
                      jobs: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield (index into jobs, fn(job) or WorkerDied) as each job finishes."""
        ...


class BackendUnavailable(RuntimeError):
    """The chosen backend cannot be used here (Ray not installed)."""


class LocalBackend:
    """One fresh spawned process per job (MuJoCo and Rerun state never leak between
    runs), at most `workers` at a time; `workers=1` runs jobs in this process."""

    def __init__(self, workers: int = 1) -> None:
        self.workers = workers

    def map_unordered(self, fn: Callable[[Any], Any],
                      jobs: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if self.workers == 1:
            for i, job in enumerate(jobs):
                yield i, fn(job)
            return
        ctx = mp.get_context("spawn")
        pending = deque(enumerate(jobs))
        running: dict[Connection, tuple[int, mp.process.BaseProcess]] = {}
        try:
            while pending or running:
                while pending and len(running) < self.workers:
                    i, job = pending.popleft()
                    reader, writer = ctx.Pipe(duplex=False)
                    proc = ctx.Process(target=_child, args=(fn, job, writer), daemon=True)
                    proc.start()
                    writer.close()  # the child holds the only write end: EOF means it ended
                    running[reader] = (i, proc)
                sentinels = {proc.sentinel: reader for reader, (_, proc) in running.items()}
                ready = wait([*running, *sentinels])
                done = {r for r in ready if r in running} | {
                    sentinels[s] for s in ready if s in sentinels}
                for reader in done:
                    i, proc = running.pop(reader)
                    outcome = _receive(reader, proc)
                    reader.close()
                    yield i, outcome
        finally:
            for reader, (_, proc) in running.items():
                proc.terminate()
                proc.join()
                reader.close()


def _child(fn: Callable[[Any], Any], job: Any, writer: Connection) -> None:
    # Ctrl-C reaches the whole process group; the parent alone decides what to stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    writer.send(fn(job))
    writer.close()


def _receive(reader: Connection, proc: mp.process.BaseProcess) -> Any:
    try:
        outcome = reader.recv()
    except (EOFError, OSError):
        outcome = None
    proc.join()
    if outcome is None:
        return WorkerDied(_exit_reason(proc.exitcode))
    return outcome


def _exit_reason(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"worker killed by {signal.Signals(-code).name}"
        except ValueError:
            pass
    return f"worker exited with code {code} without a result"


class RayBackend:
    """Each job a Ray task in a fresh worker process (max_calls=1, no retries).

    Connects to `address`, else to RAY_ADDRESS, else starts a local instance with
    `workers` CPUs; a Ray already initialised by the caller is used as it is.
    """

    def __init__(self, workers: int = 1, address: str | None = None) -> None:
        self.workers = workers
        self.address = address

    def map_unordered(self, fn: Callable[[Any], Any],
                      jobs: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        ray = import_ray()
        started_here = not ray.is_initialized()
        if started_here:
            address = self.address or os.environ.get("RAY_ADDRESS")
            quiet = dict(log_to_driver=False, logging_level=logging.ERROR)
            if address:
                ray.init(address=address, **quiet)
            else:
                ray.init(num_cpus=self.workers, include_dashboard=False, **quiet)
        task = ray.remote(num_cpus=1, max_retries=0, max_calls=1)(_apply)
        refs: dict[Any, int] = {}
        try:
            refs = {task.remote(fn, job): i for i, job in enumerate(jobs)}
            while refs:
                ready, _ = ray.wait(list(refs), num_returns=1)
                for ref in ready:
                    i = refs.pop(ref)
                    try:
                        outcome = ray.get(ref)
                    except ray.exceptions.RayError as err:
                        outcome = WorkerDied(f"ray: {type(err).__name__}: "
                                             f"{str(err).strip().splitlines()[0]}")
                    yield i, outcome
        finally:
            for ref in refs:
                ray.cancel(ref, force=True)
            if started_here:
                ray.shutdown()


def _apply(fn: Callable[[Any], Any], job: Any) -> Any:
    """The one Ray task: `fn` travels as an argument, so any picklable callable (a
    functools.partial too, which ray.remote itself refuses) runs as a job."""
    return fn(job)


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise BackendUnavailable("--backend ray needs Ray: install the 'ray' extra "
                                 "(pip install 'locoman[ray]')") from None
    return ray


def make_backend(name: str, workers: int = 1, address: str | None = None) -> Backend:
    if name == "local":
        if address is not None:
            raise ValueError("an address is only for the ray backend")
        return LocalBackend(workers)
    if name == "ray":
        import_ray()
        return RayBackend(workers, address)
    raise ValueError(f"unknown backend {name!r}: one of {', '.join(BACKENDS)}")
