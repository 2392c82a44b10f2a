"""Episodes as Ray tasks on a cluster: the ``ray`` :class:`~affordance.campaign.executor.Executor`.

Each episode is one Ray task (``num_cpus=1``) that runs
:func:`~affordance.campaign._workers.run_task` in a Ray worker process: it builds its own
Drake diagram from the plain :class:`~affordance.campaign.design.EpisodeSpec` (diagrams do
not pickle) and returns the record and the 650 Hz signals as the task's return value.  A
Ray worker process runs one task at a time, so there is never more than one simulation in
a process (drake#17363, #20889: pydrake's simulations are not safe to run in threads of
one process); like the local pool's workers, a process is reused for the next episode.

**How signals travel**: through Ray's object store (the task's return value, about
0.4 MB per simulated episode, ``benchmarks/bench_campaign.py --ray`` measures it), to
the campaign process, which alone writes the dataset with the same atomic, verified
writer as the local executor.  No shared file system is needed and a worker never writes
a file: a task that dies or is retried cannot leave a partial or duplicated episode.

**Failures** (Ray's task fault tolerance):

* an exception in the episode is caught in the task (``("error", reason, traceback)``)
  and recorded as a failed episode, exactly as locally;
* a worker process or a whole node that dies mid-episode makes Ray rerun the task
  (``max_retries``, default 3) on a live node: only that episode's time is lost;
* an episode whose process dies on every try (a crash in native code, out of memory) is
  recorded as failed, ``"worker process died while running this episode (Ray: ...)"``;
* an episode Ray cannot run at all (its node and all retries lost, the cluster gone) is
  not recorded: the batch ends with :class:`~affordance.campaign.executor.ExecutorError`
  once every other episode is back, and rerunning the campaign resumes it.

Every task also reports its node's software versions (affordance, drake, numpy); one that
differs from the campaign process's stops the run (identical datasets need identical
code), as does a cluster whose workers cannot import the episode function.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import os
import socket
import time
from collections import deque
from collections.abc import Iterable, Iterator

from affordance.campaign._workers import ExecutorError, WorkerStartError, n_cores, run_task
from affordance.campaign.config import CampaignConfigError
from affordance.campaign.design import EpisodeSpec
from affordance.dataset import software_versions

__all__ = ["INSTALL_HINT", "RayExecutor", "import_ray"]

INSTALL_HINT = "pip install 'affordance[ray]'"
START_TIMEOUT_S = 300.0
"""How long the first task may wait for a worker (a cluster that is still scaling up)."""


def import_ray():
    """``import ray``, or a one-line :class:`CampaignConfigError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise CampaignConfigError(
            f"executor ray: Ray is not installed; install it with {INSTALL_HINT}"
        ) from None
    return ray


_IDENTITY: dict | None = None


def _identity() -> dict:
    """This process's software versions (cached: computed once per worker process)."""
    global _IDENTITY
    if _IDENTITY is None:
        _IDENTITY = software_versions()
    return _IDENTITY


def _where() -> tuple[str, str]:
    """``(node id, "host (pid N)")`` of this worker process."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    return node, f"{socket.gethostname()} (node {node[:8]}, pid {os.getpid()})"


def _ping_task(episode_fn) -> tuple[dict, str]:
    """Worker side of the start-up check: versions, and the episode function's name."""
    return _identity(), f"{episode_fn.__module__}:{episode_fn.__qualname__}"


def _episode_task(episode_fn, spec, options) -> tuple[dict, tuple, tuple]:
    """Worker side of one episode: ``(versions, where, run_task result)``; never raises."""
    return _identity(), _where(), run_task(episode_fn, spec, options)


def _unreachable(ray, address: str, timeout_s: float = 10.0) -> str | None:
    """Why nothing answers at a ``HOST:PORT`` (or ``auto``) cluster address; ``None`` if it does.

    ``"local"`` and ``ray://`` (Ray Client) addresses are left to Ray.
    """
    if address == "local" or "://" in address:
        return None
    target = address
    if address == "auto":  # the cluster ray start recorded on this machine
        try:
            target = ray._private.services.canonicalize_bootstrap_address_or_die("auto")
        except ConnectionError as exc:
            return str(exc).strip().splitlines()[0]
        except Exception:  # pragma: no cover - Ray internals changed: let ray.init say
            return None
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit():
        return None  # not HOST:PORT: ray.init says what is wrong
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s):
            return None
    except OSError as exc:
        return f"nothing answers at {target} ({exc.strerror or exc})"


class RayExecutor:
    """Episodes as Ray tasks (the module docstring); reusable across batches.

    Parameters
    ----------
    episode_fn : callable
        A module-level ``episode_fn(spec, options=...)``, importable on every node.
    options : dataclass, optional
        Passed to ``episode_fn``.
    address : str, optional
        The cluster to join: ``"auto"`` (the one started on this machine with
        ``ray start``), ``"HOST:PORT"`` of the head, ``"ray://HOST:10001"`` (Ray Client).
        Default: ``RAY_ADDRESS`` if set, else a private Ray started on this machine with
        ``workers`` CPUs (0: one per core), stopped again by :meth:`close`.
    workers : int
        Episodes in flight at most (0, default: twice the cluster's CPUs, so that a
        node never waits for the campaign process between two episodes).
    max_retries : int
        Reruns of an episode whose worker process or node died (default 3).
    init_kwargs : dict, optional
        More arguments for ``ray.init`` (e.g. ``_temp_dir``) when this executor starts or
        joins Ray; if the process is already connected (``ray.is_initialized()``) that
        connection is used and left open.
    """

    kind = "ray"

    def __init__(
        self,
        episode_fn,
        options=None,
        *,
        address: str | None = None,
        workers: int = 0,
        max_retries: int = 3,
        init_kwargs: dict | None = None,
    ) -> None:
        for name, value in (("workers", workers), ("max_retries", max_retries)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise CampaignConfigError(f"{name}: expected a non-negative integer, got {value!r}")
        if address is not None and (not isinstance(address, str) or not address):
            raise CampaignConfigError(f"address: expected a Ray address, got {address!r}")
        self.episode_fn, self.options = episode_fn, options
        self.address, self.workers, self.max_retries = address, workers, max_retries
        self.init_kwargs = dict(init_kwargs or {})
        self._ray = None
        self._owns = False
        self._task = self._cpus_at = None
        self._cpus = 0.0
        self._nodes = 0
        self.node_counts: collections.Counter = collections.Counter()
        """Episodes run per Ray node id (all batches)."""

    # -- connection ---------------------------------------------------------------------------
    def __enter__(self) -> RayExecutor:
        self.start()
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close()

    def start(self) -> None:
        """Join (or start) Ray and check that a worker can run the episode function."""
        if self._ray is not None:
            return
        ray = import_ray()
        if not ray.is_initialized():
            self._init(ray)
        self._ray = ray
        try:
            self._task = ray.remote(num_cpus=1, max_retries=self.max_retries,
                                    retry_exceptions=False)(_episode_task)  # fmt: skip
            self._check_workers(ray)
        except BaseException:
            self.close()
            raise
        self._refresh(force=True)

    def _init(self, ray) -> None:
        address = self.address or os.environ.get("RAY_ADDRESS") or "local"
        why = _unreachable(ray, address)
        if why:  # ray.init would wait for it for minutes
            raise WorkerStartError(
                f"executor ray: cannot join {address}: {why} (is the cluster's head started? "
                "docs/CLUSTER.md)"
            )
        kw = {"include_dashboard": False, "log_to_driver": False,
              "logging_level": logging.ERROR, **self.init_kwargs}  # fmt: skip
        if address == "local":
            kw.setdefault("num_cpus", self.workers or n_cores())
        try:
            ray.init(address=address, **kw)
        except (ConnectionError, RuntimeError, ValueError, TimeoutError) as exc:
            where = "start Ray on this machine" if address == "local" else f"join {address}"
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise WorkerStartError(f"executor ray: cannot {where}: {first}") from None
        self._owns = True

    def _check_workers(self, ray) -> None:
        ping = ray.remote(num_cpus=1, max_retries=self.max_retries)(_ping_task)
        try:
            versions, _ = ray.get(ping.remote(self.episode_fn), timeout=START_TIMEOUT_S)
        except ray.exceptions.GetTimeoutError:
            raise WorkerStartError(
                f"executor ray: no Ray worker ran a task within {START_TIMEOUT_S:.0f} s "
                f"(the cluster has {ray.cluster_resources().get('CPU', 0):g} CPUs)"
            ) from None
        except ray.exceptions.RayError as exc:
            cause = getattr(exc, "cause", None) or exc
            raise WorkerStartError(
                "executor ray: Ray workers cannot load the episode function "
                f"({type(cause).__name__}: {str(cause).strip().splitlines()[-1]}); every node "
                f"needs affordance and the module {self.episode_fn.__module__!r} installed "
                "(docs/CLUSTER.md)"
            ) from None
        self._check_versions(versions, "a Ray worker", WorkerStartError)

    @staticmethod
    def _check_versions(versions: dict, where: str, error=ExecutorError) -> None:
        mine = _identity()
        if versions != mine:
            diff = ", ".join(f"{k} {versions.get(k)!r} there, {mine.get(k)!r} here"
                             for k in sorted(set(mine) | set(versions))
                             if versions.get(k) != mine.get(k))  # fmt: skip
            raise error(
                f"executor ray: {where} runs other software than this campaign process "
                f"({diff}); install the same versions on every node (docs/CLUSTER.md)"
            )

    def close(self) -> None:
        """Disconnect from Ray (and stop the private Ray this executor started)."""
        self._ray = None
        if self._owns:
            import_ray().shutdown()
        self._owns = False

    # -- cluster size ---------------------------------------------------------------------------
    def _refresh(self, force: bool = False) -> None:
        """Re-read the cluster's CPUs and nodes (every 5 s: nodes may join or leave)."""
        now = time.monotonic()
        if force or self._cpus_at is None or now - self._cpus_at > 5.0:
            self._cpus = float(self._ray.cluster_resources().get("CPU", 0.0))
            self._nodes = sum(1 for n in self._ray.nodes() if n.get("Alive"))
            self._cpus_at = now

    @property
    def slots(self) -> int:
        """Episodes that run at once: ``workers`` if given, else the cluster's CPUs."""
        return self.workers or max(1, int(self._cpus))

    def describe(self) -> str:
        cap = f", at most {self.workers} at once" if self.workers else ""
        return f"ray: {self._cpus:g} CPUs on {self._nodes} node(s){cap}"

    # -- batches --------------------------------------------------------------------------------
    def map_unordered(self, specs: Iterable[EpisodeSpec]) -> Iterator[tuple[EpisodeSpec, tuple]]:
        """Run every spec once as a Ray task; yield ``(spec, result)`` as they finish.

        Raises :class:`~affordance.campaign.executor.ExecutorError` at the end if some
        episodes could not be run at all (after yielding all the others).
        """
        if self._ray is None:
            self.start()
        ray = self._ray
        pending, inflight, lost = deque(specs), {}, []
        try:
            while pending or inflight:
                self._refresh()
                window = self.workers or max(1, 2 * int(self._cpus))
                while pending and len(inflight) < window:
                    spec = pending.popleft()
                    inflight[self._task.remote(self.episode_fn, spec, self.options)] = spec
                ready, _ = ray.wait(list(inflight), num_returns=1, timeout=1.0)
                if ready:  # everything else that is done as well
                    ready, _ = ray.wait(list(inflight), num_returns=len(inflight), timeout=0)
                for ref in sorted(ready, key=lambda r: inflight[r].episode_id):
                    spec = inflight.pop(ref)
                    result = self._result(ray, ref)
                    if result[0] == "lost":
                        lost.append((spec, result[1]))
                        continue
                    yield spec, result
        except BaseException:
            for ref in inflight:  # stop the episodes nobody will commit
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise
        if lost:
            eids = ", ".join(s.episode_id for s, _ in lost[:5]) + (" ..." if len(lost) > 5 else "")
            raise ExecutorError(
                f"executor ray: {len(lost)} episode(s) could not run on the cluster ({eids}: "
                f"{lost[0][1]}); the others are committed: rerun the campaign to resume"
            )

    def _result(self, ray, ref) -> tuple:
        """The task's result, a failure result, or ``("lost", reason)`` (see above)."""
        exc_mod = ray.exceptions
        try:
            versions, where, result = ray.get(ref)
        except exc_mod.RayTaskError as exc:  # the task itself raised (not an Exception)
            cause = getattr(exc, "cause", None) or exc
            return ("error", f"{type(cause).__name__}: {cause}", str(exc))
        except (exc_mod.WorkerCrashedError, exc_mod.OutOfMemoryError) as exc:
            return (
                "error",
                f"worker process died while running this episode (Ray: {type(exc).__name__} "
                f"on each of {self.max_retries + 1} tries; e.g. a crash in native code or "
                "out of memory)",
                str(exc),
            )
        except exc_mod.RayError as exc:  # node and retries lost, cluster gone, ...
            text = str(exc).strip()
            return ("lost", f"{type(exc).__name__}: {text.splitlines()[0] if text else ''}")
        node, name = where
        self._check_versions(versions, f"the worker {name}")
        self.node_counts[node] += 1
        return result
