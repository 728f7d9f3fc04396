"""The local process pool and the Dask executor (on a LocalCluster) give the same labels
as the inline executor; ``make_executor`` picks them by name. The side process keeps one
copy of a resident argument for all its jobs; workers end with a killed parent."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pipeline.core.executors import (PARENT_POLL_S, DaskExecutor, InlineExecutor,
                                     LocalExecutor, SideProcess, make_executor)
from pipeline.stability.maps import MapOptions, MapRequest, ParameterAxis, compute_maps
from simplest_spec import SimplestSpec

REPO = Path(__file__).resolve().parents[1]

OPTS = MapOptions(confirm_steps=4)
AXIS = ParameterAxis("slope_offset", "rad", (-0.002, 0.0, 0.002), 0.0, 0.0, 0.004,
                     (-0.002, 0.002), 0.002)
SLOPES = (0.0, 0.006, 0.012, 0.018)


def _labels(executor):
    r = compute_maps(SimplestSpec(), [MapRequest(AXIS, SLOPES, (0.009,))], OPTS,
                     executor=executor)["slope_offset"]
    return [[c.label.value for c in col] for col in r.cells]


@pytest.fixture(scope="module")
def inline_labels():
    labels = _labels(InlineExecutor())
    # sanity: effective slope 0.006 walks, 0.020 does not (0 < γ < 0.0151)
    assert labels[1][1] == "walks" and labels[2][3] != "walks"
    return labels


@pytest.mark.slow
def test_local_process_pool_same_labels(inline_labels):
    with LocalExecutor(2) as ex:
        assert _labels(ex) == inline_labels


@pytest.mark.slow
def test_dask_local_cluster_same_labels(inline_labels):
    with DaskExecutor(None, jobs=2) as ex:
        assert _labels(ex) == inline_labels


def _fails(x):
    raise ArithmeticError(f"job {x} failed")


def test_inline_executor_runs_at_submission_and_reraises():
    ex = InlineExecutor()
    ok, bad = ex.submit(abs, -3), ex.submit(_fails, 7)
    done, pending = ex.wait_first({ok, bad})
    assert done == {ok, bad} and not pending
    assert ok.result() == 3
    with pytest.raises(ArithmeticError, match="job 7 failed"):
        bad.result()


def test_make_executor_by_name():
    assert isinstance(make_executor("local", 1), InlineExecutor)
    with make_executor("local", 2) as ex:
        assert isinstance(ex, LocalExecutor)
        assert ex.submit(abs, -2).result() == 2
    with pytest.raises(ValueError, match="unknown executor 'threads'"):
        make_executor("threads", 2)


# ------------------------------------------------------------------ the side process
class Held:
    """A stand-in for a Design: an object whose identity the side process keeps."""

    def __init__(self, name):
        self.name = name


def _touch(obj, by=1):
    """Count a job's visit on the object it was given: (name, visits so far, worker pid)."""
    obj.visits = getattr(obj, "visits", 0) + by
    return obj.name, obj.visits, os.getpid()


def test_side_process_keeps_one_copy_of_a_resident_argument_for_all_its_jobs():
    a, b = Held("a"), Held("b")
    with SideProcess(resident=(Held,)) as side:
        runs = [side.submit(_touch, a).result(), side.submit(_touch, a, by=2).result(),
                side.submit(_touch, b).result(), side.submit(_touch, a).result()]
    assert [r[:2] for r in runs] == [("a", 1), ("a", 3), ("b", 1), ("a", 4)]
    assert len({r[2] for r in runs}) == 1 and runs[0][2] != os.getpid()
    assert not hasattr(a, "visits")       # this process's object is not touched
    with SideProcess() as side:           # not resident: a fresh copy for each job
        runs = [side.submit(_touch, a).result() for _ in range(3)]
    assert [r[1] for r in runs] == [1, 1, 1]


KILLED_PARENT = """
import sys, time
from pipeline.core.executors import SideProcess, process_pool
with SideProcess() as side, process_pool(1) as pool:
    print(side.submit(__import__("os").getpid).result(),
          pool.submit(__import__("os").getpid).result(), flush=True)
    time.sleep(600)
"""


def test_workers_end_when_the_process_that_started_them_is_killed():
    """A killed command does not leave its idle workers behind (waiting for work forever
    and holding its output pipes open)."""
    p = subprocess.Popen([sys.executable, "-c", KILLED_PARENT], cwd=REPO,
                         stdout=subprocess.PIPE, text=True)
    try:
        workers = [int(w) for w in p.stdout.readline().split()]
        assert len(workers) == 2 and all(_alive(w) for w in workers)
        p.kill()
        p.wait(timeout=10)
        deadline = time.monotonic() + 10 * PARENT_POLL_S + 5
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers)
    finally:
        p.kill()
        p.stdout.close()


def _alive(pid: int) -> bool:
    """The process ``pid`` exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"
