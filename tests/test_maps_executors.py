"""The local process pool and the Dask executor (on a LocalCluster) give the same labels
as the inline executor."""

import pytest

from pipeline.stability.maps import (InlineExecutor, LocalExecutor, MapOptions, MapRequest, ParameterAxis,
                           SimplestSpec, compute_maps)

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


def test_local_process_pool_same_labels(inline_labels):
    with LocalExecutor(2) as ex:
        assert _labels(ex) == inline_labels


@pytest.mark.slow
def test_dask_local_cluster_same_labels(inline_labels):
    from pipeline.stability.maps import DaskExecutor

    with DaskExecutor(None, jobs=2) as ex:
        assert _labels(ex) == inline_labels
