"""Where a campaign's episodes run: the :class:`Executor` interface and the local pool.

An executor takes a batch of :class:`~affordance.campaign.design.EpisodeSpec` and yields
each one back with its result as it finishes (:meth:`Executor.map_unordered`); it never
writes anything.  The campaign process commits every result with the dataset's atomic,
verified writer (:class:`~affordance.campaign.runner.run_campaign`), so the dataset is
the same whichever executor ran the episodes, and a ``kill -9`` of the campaign loses
only the episodes in flight.  An executor is a context manager that starts its workers
(or joins its cluster) once and runs any number of batches, e.g. the rounds of an
adaptive campaign::

    with open_executor(ExecutorConfig("ray", address="auto"), run_episode) as ex:
        for batch in rounds:
            for spec, result in ex.map_unordered(batch):
                commit(spec, result)

Two implementations:

* :class:`LocalExecutor` (``kind: local``, the default): worker processes on this machine
  (:mod:`affordance.campaign._workers`), at most one episode per process at a time; a
  worker that dies is replaced and the episodes it may have been running are rerun one by
  one in fresh processes, so the one that kills its process is recorded as failed.
* :class:`~affordance.campaign.ray_executor.RayExecutor` (``kind: ray``): Ray tasks on a
  cluster (``docs/CLUSTER.md``), with Ray's retries for dead workers and nodes.

A *result* is the tuple of :func:`~affordance.campaign._workers.run_task`:
``("ok", record, signals, wall_time_s, cpu_time_s)`` or ``("error", reason, traceback)``.
"""

from __future__ import annotations

import contextlib
import os
from collections import deque
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Protocol, runtime_checkable

from affordance.campaign._workers import (
    ExecutorError,
    WorkerStartError,
    mp_context,
    n_cores,
    ping,
    run_isolated,
    run_task,
    worker_init,
)
from affordance.campaign.config import CampaignConfigError, ExecutorConfig
from affordance.campaign.design import EpisodeSpec
from affordance.campaign.ray_executor import RayExecutor

__all__ = [
    "Executor",
    "ExecutorError",
    "LocalExecutor",
    "WorkerStartError",
    "open_executor",
]


@runtime_checkable
class Executor(Protocol):
    """Runs batches of episodes of one episode function; see the module docstring.

    ``kind`` is ``"local"`` or ``"ray"``; ``slots`` how many episodes run at once;
    ``episode_fn`` / ``options`` the episode function and its options.
    """

    kind: str
    episode_fn: object
    options: object

    @property
    def slots(self) -> int: ...

    def describe(self) -> str:
        """A few words for the progress bar, e.g. ``"2 workers"``."""
        ...

    def map_unordered(self, specs: Iterable[EpisodeSpec]) -> Iterator[tuple[EpisodeSpec, tuple]]:
        """Run every spec once; yield ``(spec, result)`` in completion order."""
        ...

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc) -> None: ...


def _pool(n: int, episode_fn) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(
        n, mp_context=mp_context(episode_fn), initializer=worker_init, initargs=(os.getpid(),)
    )


def _terminate(pool: ProcessPoolExecutor) -> None:
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(Exception):
            proc.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


class LocalExecutor:
    """``workers`` processes on this machine (the module docstring); reusable across batches.

    Parameters
    ----------
    episode_fn : callable
        A module-level ``episode_fn(spec, options=...)`` (it is pickled to the workers).
    options : dataclass, optional
        Passed to ``episode_fn``.
    workers : int
        Worker processes (default 1), started on demand and kept for the next batch.
    """

    kind = "local"

    def __init__(self, episode_fn, options=None, *, workers: int = 1) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise CampaignConfigError(f"workers: expected a positive integer, got {workers!r}")
        self.episode_fn, self.options, self.workers = episode_fn, options, workers
        self._pool: ProcessPoolExecutor | None = None
        self._checked = False

    @property
    def slots(self) -> int:
        return self.workers

    def describe(self) -> str:
        return f"{self.workers} worker" + ("s" if self.workers != 1 else "")

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(terminate=exc_type is not None)

    def close(self, terminate: bool = False) -> None:
        """Stop the workers (``terminate``: kill them, e.g. on Ctrl-C; else let them end)."""
        pool, self._pool = self._pool, None
        if pool is not None:
            _terminate(pool) if terminate else pool.shutdown(wait=True, cancel_futures=True)

    def _started(self) -> ProcessPoolExecutor:
        if self._pool is not None:
            return self._pool
        self._pool = _pool(self.workers, self.episode_fn)
        if not self._checked:  # a start-up failure is no episode's fault: stop, record nothing
            try:
                self._pool.submit(ping, self.episode_fn).result()
            except BrokenProcessPool:
                self.close(terminate=True)
                raise WorkerStartError(
                    "worker processes cannot start (each one imports the main module: "
                    "run from a script file with an `if __name__ == '__main__':` "
                    "guard, not from stdin)"
                ) from None
            except Exception as exc:  # e.g. episode_fn cannot be unpickled there
                self.close(terminate=True)
                raise WorkerStartError(
                    f"worker processes cannot load the episode function: {exc}"
                ) from None
            self._checked = True
        return self._pool

    def map_unordered(self, specs: Iterable[EpisodeSpec]) -> Iterator[tuple[EpisodeSpec, tuple]]:
        """Run every spec once (at most ``workers`` at a time); yield ``(spec, result)``."""
        pending = deque(specs)
        while pending:
            yield from self._run_pending(pending)

    def _run_pending(self, pending: deque) -> Iterator[tuple[EpisodeSpec, tuple]]:
        """Run ``pending`` until it is empty or a worker dies (then rerun the suspects)."""
        pool = self._started()
        inflight: dict = {}
        suspects: list[EpisodeSpec] = []
        try:
            while pending or inflight:
                while pending and len(inflight) < self.workers:
                    spec = pending.popleft()
                    inflight[pool.submit(run_task, self.episode_fn, spec, self.options)] = spec
                finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                broken = False
                for fut in sorted(finished, key=lambda f: inflight[f].episode_id):
                    spec = inflight.pop(fut)
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        suspects.append(spec)
                        broken = True
                        continue
                    yield spec, result
                if broken:
                    suspects.extend(inflight.values())
                    inflight.clear()
                    self.close()  # a broken pool: the next batch starts a fresh one
                    break
        except BaseException:
            self.close(terminate=True)
            raise
        for spec in sorted(suspects, key=lambda s: s.episode_id):
            yield spec, run_isolated(self.episode_fn, spec, self.options)


def open_executor(config, episode_fn, options=None, *, workers: int = 0) -> Executor:
    """The executor a :class:`~affordance.campaign.config.ExecutorConfig` names.

    ``workers``: local processes (0: one per core); for Ray, the episodes in flight at
    most (0: as many as the cluster has CPUs) and, without an address, the CPUs of the
    private Ray it starts.  Use it as a context manager.  Raises
    :class:`~affordance.campaign.config.CampaignConfigError` for a bad config, or if
    ``ray`` is asked for but not installed.
    """
    if isinstance(config, str):
        config = ExecutorConfig(kind=config)
    if not isinstance(config, ExecutorConfig):
        raise CampaignConfigError(
            f"executor: expected 'local', 'ray' or an ExecutorConfig, got {config!r}"
        )
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise CampaignConfigError(f"workers: expected a non-negative integer, got {workers!r}")
    if config.kind == "ray":
        return RayExecutor(
            episode_fn, options, address=config.address, workers=workers,
            max_retries=config.max_retries,
        )  # fmt: skip
    return LocalExecutor(episode_fn, options, workers=workers or n_cores())
