"""The local process pool and the Dask executor (on a LocalCluster) give the same labels
as the inline executor; ``make_executor`` picks them by name."""

import pytest

from pipeline.core.executors import DaskExecutor, InlineExecutor, LocalExecutor, make_executor
from pipeline.stability.maps import MapOptions, MapRequest, ParameterAxis, compute_maps
from simplest_spec import SimplestSpec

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
