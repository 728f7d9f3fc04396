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
import threading
import time
from dataclasses import dataclass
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


# how often [s] a worker process looks whether the process that started it is still there
PARENT_POLL_S = 0.5


def _exit_with_parent() -> None:
    """A worker's initializer: end the worker when the process that started it has gone
    (killed, say). A pool's idle worker otherwise waits for work forever, holding the
    output pipes of the command that started it open."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A ``concurrent.futures.ProcessPoolExecutor`` of ``workers`` processes that end with
    this one (:func:`_exit_with_parent`)."""
    return cf.ProcessPoolExecutor(max_workers=workers, initializer=_exit_with_parent)


class LocalExecutor(Executor):
    """A ``concurrent.futures.ProcessPoolExecutor`` with ``jobs`` worker processes (ended
    with this process, :func:`process_pool`)."""

    def __init__(self, jobs: int):
        self.pool = process_pool(jobs)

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


@dataclass(frozen=True)
class _Resident:
    """An object sent to a :class:`SideProcess` with the token it is known by there."""

    token: int
    obj: Any


# the objects a SideProcess worker has been sent, by token (in that worker; it lives as
# long as its pool, which is one run's)
_RESIDENT: dict[int, Any] = {}


def _call_resident(fn: Callable, args: tuple, kwargs: dict):
    """``fn(*args, **kwargs)`` in the worker, each :class:`_Resident` argument replaced by
    the object first received under its token."""
    args = tuple(_RESIDENT.setdefault(a.token, a.obj) if isinstance(a, _Resident) else a
                 for a in args)
    return fn(*args, **kwargs)


class SideProcess:
    """One worker process of its own for the jobs of a run that need none of the
    executor's workers (``submit(fn, *args, **kwargs) -> future``, in submission order).

    An argument that is an instance of one of ``resident`` (e.g. the run's Design) is the
    same object in the worker for every job that passes it: it is pickled with each job,
    and the worker keeps the first copy it receives, so what its jobs keep per object
    (:func:`pipeline.core.memo.per_object`, a ``functools.lru_cache`` of the object) is
    shared by them, as in one process. Leaving the ``with`` block shuts the worker down,
    its queued jobs cancelled; the worker also ends when this process is killed.
    """

    def __init__(self, resident: tuple[type, ...] = ()):
        self.pool = process_pool(1)
        self.resident = tuple(resident)
        self._tokens: dict[int, tuple[int, Any]] = {}   # id → (token, the object: kept alive)

    def _send(self, a: Any) -> Any:
        if not isinstance(a, self.resident):
            return a
        token, _ = self._tokens.setdefault(id(a), (len(self._tokens), a))
        return _Resident(token, a)

    def submit(self, fn: Callable, *args: Any, **kwargs: Any) -> cf.Future:
        return self.pool.submit(_call_resident, fn, tuple(self._send(a) for a in args),
                                kwargs)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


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


__all__ = ["DaskExecutor", "Executor", "InlineExecutor", "LocalExecutor", "SideProcess",
           "make_executor", "process_pool"]
