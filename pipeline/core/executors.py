"""Where independent jobs run: inline, in local worker processes, or on a Dask cluster.

An :class:`Executor` runs ``fn(arg)`` jobs and hands back futures; a scheduler submits
jobs, waits for the first to finish and submits the jobs that depend on it. ``fn`` and
``arg`` must be picklable for the process and Dask executors (a module-level function and
plain data). Executors are context managers: leaving the ``with`` block shuts the workers
down.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from typing import Any, Callable


class Executor:
    """``submit(fn, arg) -> future``; ``wait_first(futures) -> (done, pending)``.

    A future has ``result()`` (the job's return value, or its exception raised again).
    """

    def submit(self, fn: Callable[[Any], Any], arg: Any):  # pragma: no cover - interface
        raise NotImplementedError

    def wait_first(self, futures) -> tuple[set, set]:  # pragma: no cover - interface
        """Block until at least one of ``futures`` is done; (done, not done)."""
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class InlineExecutor(Executor):
    """Runs each job at submission, in this process (one worker)."""

    def submit(self, fn, arg):
        f = cf.Future()
        try:
            f.set_result(fn(arg))
        except BaseException as e:  # noqa: BLE001 - re-raised by result()
            f.set_exception(e)
        return f

    def wait_first(self, futures):
        return set(futures), set()


class LocalExecutor(Executor):
    """A ``concurrent.futures.ProcessPoolExecutor`` with ``jobs`` worker processes."""

    def __init__(self, jobs: int):
        self.pool = cf.ProcessPoolExecutor(max_workers=jobs)

    def submit(self, fn, arg):
        return self.pool.submit(fn, arg)

    def wait_first(self, futures):
        done, pending = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return set(done), set(pending)

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """A ``distributed.Client`` on the scheduler at ``address``, or on a new
    ``LocalCluster`` of ``jobs`` single-threaded worker processes when no address is given.
    """

    def __init__(self, address: str | None = None, jobs: int | None = None):
        try:
            from distributed import Client, LocalCluster  # heavy: only when used
        except ImportError as e:  # pragma: no cover
            raise RuntimeError("the dask executor needs `dask[distributed]`") from e
        self.cluster = None
        if address:
            self.client = Client(address)
        else:
            self.cluster = LocalCluster(n_workers=jobs or os.cpu_count() or 1,
                                        threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            self.client = Client(self.cluster)

    def submit(self, fn, arg):
        return self.client.submit(fn, arg, pure=False)

    def wait_first(self, futures):
        from distributed import wait  # heavy: only when used

        r = wait(list(futures), return_when="FIRST_COMPLETED")
        return set(r.done), set(r.not_done)

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def make_executor(kind: str = "local", jobs: int | None = None,
                  scheduler: str | None = None) -> Executor:
    """An executor by name.

    Parameters
    ----------
    kind : {"local", "dask"}
        ``local``: :class:`InlineExecutor` for one job, else :class:`LocalExecutor`;
        ``dask``: :class:`DaskExecutor`.
    jobs : int, optional
        Worker processes (default: all cores).
    scheduler : str, optional
        Dask scheduler address (default: a new ``LocalCluster``).
    """
    jobs = jobs or os.cpu_count() or 1
    if kind == "dask":
        return DaskExecutor(scheduler, jobs)
    if kind != "local":
        raise ValueError(f"unknown executor {kind!r}; allowed: local, dask")
    return InlineExecutor() if jobs <= 1 else LocalExecutor(jobs)


__all__ = ["DaskExecutor", "Executor", "InlineExecutor", "LocalExecutor", "make_executor"]
