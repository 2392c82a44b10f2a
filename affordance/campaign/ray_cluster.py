"""A Ray cluster of several nodes on this machine, from ``ray start`` processes.

:class:`LocalRayCluster` starts a head node and worker nodes with the real ``ray start``
command (each ``--block``, in its own short temporary folder under ``/tmp``), exactly as
on a real cluster (``docs/CLUSTER.md``) but all on this machine: the tests use it to run a
campaign across two nodes and to kill one (:meth:`LocalRayCluster.kill_node`), the
benchmark to compare one node with two.  It stops every process it started, by process id
(never ``ray stop``, which would stop every Ray on the machine)::

    with LocalRayCluster(node_cpus=(1, 1)) as cluster:
        run_campaign(config, out, executor="ray", address=cluster.address)
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["LocalRayCluster", "RayClusterError"]

QUIET_ENV = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_DISABLE_DOCKER_CPU_WARNING": "1"}
"""Environment of every node: no usage statistics."""


class RayClusterError(RuntimeError):
    """A node of a :class:`LocalRayCluster` did not start (the message has its log's tail)."""


def _pids_of(temp_dir: Path) -> list[int]:
    """Processes whose command line names ``temp_dir``: every Ray process of that node.

    Each one (raylet, GCS, agents, workers) is given the node's temporary folder (or its
    session's log folder inside it) on its command line; the folder is new and unique, so
    nothing else on the machine matches (Linux ``/proc``).
    """
    key = str(temp_dir).encode()
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit() and int(d.name) != os.getpid():
            with contextlib.suppress(OSError):
                if key in (d / "cmdline").read_bytes():
                    out.append(int(d.name))
    return sorted(out)


def _exe(pid: int) -> str:
    try:
        return Path(os.readlink(f"/proc/{pid}/exe")).name
    except OSError:
        return ""


class _Node:
    def __init__(self, proc: subprocess.Popen, temp_dir: Path, log: Path, cpus: int) -> None:
        self.proc, self.temp_dir, self.log, self.cpus = proc, temp_dir, log, cpus

    def tail(self, n: int = 15) -> str:
        with contextlib.suppress(OSError):
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])
        return ""


class LocalRayCluster:
    """A head and worker nodes on this machine (module docstring).

    Parameters
    ----------
    node_cpus : sequence of int
        CPUs of each node, the head first (default ``(1, 1)``: two 1-CPU nodes).
    object_store_memory_bytes : int
        Object store of each node (default 100 MB: the signals of a few hundred episodes).
    env : dict, optional
        Extra environment for the nodes (e.g. ``RAY_health_check_period_ms``).
    start_timeout_s : float
        How long a node may take to start (default 120 s).
    """

    def __init__(
        self,
        node_cpus=(1, 1),
        *,
        object_store_memory_bytes: int = 100_000_000,
        env: dict | None = None,
        start_timeout_s: float = 120.0,
    ) -> None:
        cpus = tuple(node_cpus)
        if not cpus or any(isinstance(c, bool) or not isinstance(c, int) or c < 0 for c in cpus):
            raise ValueError(f"node_cpus: expected non-negative integers, got {node_cpus!r}")
        self.node_cpus = cpus
        self.object_store_memory_bytes = int(object_store_memory_bytes)
        self.env = {**os.environ, **QUIET_ENV, **(env or {})}
        self.start_timeout_s = float(start_timeout_s)
        self.nodes: list[_Node] = []
        self._dirs: list[Path] = []  # every node's folder, for alive_pids after stop
        self.address: str | None = None

    def __enter__(self) -> LocalRayCluster:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- starting -------------------------------------------------------------------------------
    def start(self) -> None:
        """Start the head, then each worker node, and wait until all are in the cluster."""
        head = self._start_node(self.node_cpus[0], head=True)
        marker = head.temp_dir / "ray_current_cluster"
        deadline = time.monotonic() + self.start_timeout_s
        while not (marker.is_file() and marker.read_text().strip()):
            self._check_alive(head, deadline)
            time.sleep(0.1)
        self.address = marker.read_text().strip()
        self._wait_started(head, deadline)
        for cpus in self.node_cpus[1:]:
            self.add_node(cpus)
        self.wait_for_nodes(len(self.node_cpus))

    def add_node(self, cpus: int = 1) -> int:
        """Start one more worker node with ``cpus`` CPUs; returns its index."""
        node = self._start_node(cpus, head=False)
        self._wait_started(node, time.monotonic() + self.start_timeout_s)
        return len(self.nodes) - 1

    def _start_node(self, cpus: int, *, head: bool) -> _Node:
        temp_dir = Path(tempfile.mkdtemp(prefix="ray_", dir="/tmp"))  # short: socket paths
        log = temp_dir / "ray_start.log"
        cmd = [sys.executable, "-m", "ray.scripts.scripts", "start", "--block",
               "--num-cpus", str(cpus), "--temp-dir", str(temp_dir),
               "--object-store-memory", str(self.object_store_memory_bytes),
               "--include-log-monitor", "false", "--disable-usage-stats"]  # fmt: skip
        if head:
            cmd += ["--head", "--port", "0", "--include-dashboard", "false"]
        else:
            cmd += ["--address", str(self.address)]
        with open(log, "wb") as fh:
            proc = subprocess.Popen(
                cmd, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                env=self.env, start_new_session=True,
            )  # fmt: skip
        node = _Node(proc, temp_dir, log, cpus)
        self.nodes.append(node)
        self._dirs.append(temp_dir)
        return node

    def _check_alive(self, node: _Node, deadline: float) -> None:
        if node.proc.poll() is not None:
            raise RayClusterError(f"a Ray node exited while starting:\n{node.tail()}")
        if time.monotonic() > deadline:
            raise RayClusterError(f"a Ray node did not start in time:\n{node.tail()}")

    def _wait_started(self, node: _Node, deadline: float) -> None:
        while "Ray runtime started" not in node.log.read_text(errors="replace"):
            self._check_alive(node, deadline)
            time.sleep(0.1)

    def wait_for_nodes(self, n: int, timeout_s: float | None = None) -> None:
        """Wait until ``n`` nodes are alive in the cluster (asked in a separate process)."""
        script = (
            "import sys, time, ray\n"
            f"ray.init(address={self.address!r}, logging_level='ERROR', log_to_driver=False)\n"
            f"while sum(x['Alive'] for x in ray.nodes()) < {int(n)}:\n"
            "    time.sleep(0.1)\n"
        )
        try:
            subprocess.run(
                [sys.executable, "-c", script], env=self.env, check=True, capture_output=True,
                timeout=timeout_s or self.start_timeout_s,
            )  # fmt: skip
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
            err = getattr(exc, "stderr", b"") or b""
            raise RayClusterError(
                f"the cluster at {self.address} did not reach {n} nodes: "
                f"{err.decode(errors='replace')[-500:]}"
            ) from None

    # -- failures -------------------------------------------------------------------------------
    def raylet_pid(self, index: int) -> int:
        """The process id of node ``index``'s raylet."""
        pids = [p for p in _pids_of(self.nodes[index].temp_dir) if _exe(p) == "raylet"]
        if not pids:
            raise RayClusterError(f"node {index} has no raylet process")
        return pids[0]

    def kill_node(self, index: int) -> int:
        """Kill node ``index``'s raylet (SIGKILL), as a machine failure would; returns its pid.

        Its ``ray start --block`` process then stops the node's other processes; the
        cluster's head notices the node is gone after its health checks time out.
        """
        pid = self.raylet_pid(index)
        os.kill(pid, signal.SIGKILL)
        return pid

    # -- stopping -------------------------------------------------------------------------------
    def stop(self) -> None:
        """Stop every node (SIGTERM, then SIGKILL to whatever remains) and remove its files."""
        for node in reversed(self.nodes):
            if node.proc.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    node.proc.send_signal(signal.SIGTERM)  # ray start stops its node
        deadline = time.monotonic() + 15.0
        for node in reversed(self.nodes):
            with contextlib.suppress(subprocess.TimeoutExpired):
                node.proc.wait(max(0.1, deadline - time.monotonic()))
        for node in reversed(self.nodes):
            if node.proc.poll() is None:
                node.proc.kill()
                node.proc.wait()
            for _ in range(50):  # up to 5 s for stragglers (e.g. a worker ending its task)
                left = _pids_of(node.temp_dir)
                if not left:
                    break
                for pid in left:
                    with contextlib.suppress(ProcessLookupError, PermissionError):
                        os.kill(pid, signal.SIGKILL)
                time.sleep(0.1)
            shutil.rmtree(node.temp_dir, ignore_errors=True)
        self.nodes = []

    def alive_pids(self) -> list[int]:
        """Processes of this cluster still running (empty after :meth:`stop`)."""
        out = [n.proc.pid for n in self.nodes if n.proc.poll() is None]
        for temp_dir in self._dirs:
            out += _pids_of(temp_dir)
        return sorted(set(out))
