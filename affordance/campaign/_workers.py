"""Worker-process side of the campaign runner: run one episode, never raise.

Start method: ``forkserver`` where available (Linux, macOS), else ``spawn``.  The fork
server is a fresh, single-threaded interpreter that imports the heavy thread-free modules
once (:data:`PRELOAD`: pydrake, scipy, filterpy; importing them starts no thread, measured),
then forks each worker from that clean state: safe with Drake (never a fork of the campaign
process itself, which may hold threads, e.g. pyarrow's jemalloc thread), and a new worker
is ready in about 0.7 s instead of about 2.5 s for ``spawn`` (2-core machine, measured by
``benchmarks/bench_campaign.py``).  An ``episode_fn`` defined in a ``__main__`` script is
run with ``spawn`` (which re-imports the script).  Each worker ends as soon as the campaign
process is gone (:func:`worker_init`).  The executors' errors and :func:`n_cores` live here
too, beside the worker side both executors share.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import select
import signal
import threading
import time
import traceback

__all__ = [
    "PRELOAD",
    "ExecutorError",
    "WorkerStartError",
    "mp_context",
    "n_cores",
    "ping",
    "run_isolated",
    "run_task",
    "worker_init",
]

PRELOAD = ("numpy", "scipy.stats", "filterpy.kalman", "pydrake.all")
"""Modules the fork server imports once (none of them starts a thread)."""


class WorkerStartError(RuntimeError):
    """Worker processes cannot start, or the cluster cannot be joined (nothing ran)."""


class ExecutorError(RuntimeError):
    """The executor lost episodes it could not rerun (the others are committed: resume)."""


def n_cores() -> int:
    """The cores this process may run on (its CPU affinity where known)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def mp_context(episode_fn):
    """The multiprocessing context to run ``episode_fn`` in (module docstring)."""
    if getattr(episode_fn, "__module__", None) == "__main__":
        return mp.get_context("spawn")
    if "forkserver" not in mp.get_all_start_methods():  # pragma: no cover - Windows
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(list(PRELOAD))  # used when the server starts (once)
    return ctx


def _exit_when_dead(pid: int) -> None:
    """Block until process ``pid`` ends, then end this process (a watchdog thread)."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        os._exit(1)
    except (AttributeError, OSError):  # no pidfd (old kernel, macOS): poll
        while _alive(pid):
            time.sleep(0.2)
        os._exit(1)
    select.select([fd], [], [])  # readable once the process has terminated
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - exists, not ours
        return True
    return True


def worker_init(campaign_pid: int | None = None) -> None:
    """Worker set-up: leave Ctrl-C to the campaign; die as soon as the campaign dies.

    A daemon thread waits on the campaign process (a Linux pidfd, else polling) and ends
    the worker when it is gone, so ``kill -9`` of the campaign leaves no orphan computing
    an episode nobody will commit (whatever the start method: a fork-server worker's
    parent is the fork server, not the campaign).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if campaign_pid is not None:
        threading.Thread(target=_exit_when_dead, args=(campaign_pid,), daemon=True).start()


def ping(episode_fn) -> str:
    """Check that a worker starts and can unpickle ``episode_fn``; return its name."""
    return f"{episode_fn.__module__}:{episode_fn.__qualname__}"


def run_task(episode_fn, spec, options) -> tuple:
    """Run ``episode_fn(spec, options=options)``; return a picklable result tuple.

    ``("ok", record, signals, wall_time_s, cpu_time_s)`` or ``("error", reason,
    traceback_text)``: an exception (or a malformed outcome) becomes a reason, it never
    escapes.  The times are this call's wall-clock and process CPU seconds.
    """
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        outcome = episode_fn(spec) if options is None else episode_fn(spec, options=options)
        record, signals = outcome.record, outcome.signals
    except Exception as exc:
        return ("error", f"{type(exc).__name__}: {exc}", traceback.format_exc())
    return ("ok", record, signals, time.perf_counter() - wall, time.process_time() - cpu)


def _isolated_main(conn, campaign_pid, episode_fn, spec, options) -> None:
    worker_init(campaign_pid)
    conn.send(run_task(episode_fn, spec, options))
    conn.close()


def run_isolated(episode_fn, spec, options) -> tuple:
    """Run one episode alone in a fresh process; a dead process becomes an error result.

    Used to find out which in-flight episode killed a worker: the suspects are rerun one
    at a time, and one whose process dies again is recorded as failed with its exit code.
    """
    ctx = mp_context(episode_fn)
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_isolated_main, args=(send, os.getpid(), episode_fn, spec, options))
    proc.start()
    send.close()
    try:
        result = recv.recv()
    except EOFError:
        result = None
    finally:
        recv.close()
        proc.join()
    if result is not None:
        return result
    code = proc.exitcode
    how = (
        f"killed by signal {signal.Signals(-code).name}"
        if code is not None and code < 0 and -code in signal.valid_signals()
        else f"exit code {code}"
    )
    return (
        "error",
        f"worker process died while running this episode ({how}; e.g. a crash in native "
        "code or out of memory)",
        "",
    )
