"""Where the runs of a run set execute: local processes (default) or a Ray cluster.

Both backends give every run a fresh process (libsumo allows one simulation per process): local
processes are retired after one task, Ray workers after one call. A backend only submits, waits
and hands back results; which runs to submit, skip or report is the executor's business.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
from pathlib import Path
from typing import Any, Callable

from sb3_tsc.errors import ConfigError

EXECUTORS = ("local", "ray")


class LocalProcesses:
    """A pool of ``workers`` spawned processes, each retired after one run.

    Parameters
    ----------
    workers:
        Runs at a time (default: one per core).
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context("spawn"), max_tasks_per_child=1)

    def submit(self, fn: Callable[..., Any], *args: Any) -> cf.Future:
        return self._pool.submit(fn, *args)

    def wait(self, handles: list[Any]) -> list[Any]:
        done, _ = cf.wait(handles, return_when=cf.FIRST_COMPLETED)
        return list(done)

    def result(self, handle: cf.Future) -> Any:
        return handle.result()

    def close(self) -> None:
        self._pool.shutdown(wait=True)


class RayCluster:
    """Runs as Ray tasks of one CPU each, on a running cluster or a local Ray instance.

    Parameters
    ----------
    workers:
        Runs at a time (default: the cluster's CPUs).
    address:
        Ray address (``auto``, ``ray://host:10001``, ``host:6379``); None starts a local instance
        unless Ray is already initialised in this process. Every node must have sb3-tsc installed
        and see the results root at the same path (a shared filesystem).
    """

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("--executor ray needs Ray; install it with: pip install 'sb3-tsc[ray]'") from None
        self._ray = ray
        self._started_here = False
        if not ray.is_initialized():
            try:
                ray.init(address=address, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
            except (ConnectionError, ValueError, RuntimeError) as exc:  # unreachable, or an address Ray cannot parse
                message = " ".join(str(exc).split())
                raise ConfigError(f"cannot reach the Ray cluster at '{address}' ({message}); start it with 'ray start --head' or fix --address (host:port)") from None
            self._started_here = True
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.workers = workers or max(cpus, 1)
        self._remote: dict[Callable[..., Any], Any] = {}

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        if fn not in self._remote:
            # max_calls=1: a fresh worker process per run, as libsumo needs
            self._remote[fn] = self._ray.remote(num_cpus=1, max_calls=1)(fn)
        return self._remote[fn].remote(*args)

    def wait(self, handles: list[Any]) -> list[Any]:
        done, _ = self._ray.wait(list(handles), num_returns=1)
        return done

    def result(self, handle: Any) -> Any:
        from ray.exceptions import RayTaskError

        try:
            return self._ray.get(handle)
        except RayTaskError as exc:
            # the run's own exception, without Ray's remote traceback around it
            cause = getattr(exc, "cause", None)
            raise (cause if isinstance(cause, BaseException) else RuntimeError(str(exc).splitlines()[-1])) from None

    def close(self) -> None:
        if self._started_here:
            self._ray.shutdown()


def check_executor(executor: str, address: str | None = None) -> None:
    """Refuse an unknown executor, or an address without Ray, before anything starts."""
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor '{executor}'; choose one of {', '.join(EXECUTORS)}")
    if address is not None and executor != "ray":
        raise ConfigError("--address is for --executor ray; drop it or add --executor ray")


def make_backend(executor: str = "local", workers: int | None = None, address: str | None = None):
    """The backend called ``executor`` (``local`` or ``ray``)."""
    check_executor(executor, address)
    return RayCluster(workers, address) if executor == "ray" else LocalProcesses(workers)


def absolute_root(root: str | Path) -> str:
    """The results root as an absolute path, so workers started elsewhere write to the same place."""
    return str(Path(root).resolve())
