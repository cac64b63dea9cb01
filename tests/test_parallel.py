"""run_tasks: every result once, the coordinating process at work, spawned workers pinned."""

import os

import pytest

from roadss.core.parallel import run_tasks


def _square(x):
    return x * x


def _where(item):
    """The process and the cores that ran ``item``."""
    return item, os.getpid(), sorted(os.sched_getaffinity(0))


def _fail(item):
    if item == 3:
        raise RuntimeError("task 3 fails")
    return item


def test_run_tasks_gives_every_result_in_any_order():
    items = list(range(7))
    assert sorted(run_tasks(_square, items)) == [x * x for x in items]
    assert sorted(run_tasks(_square, items, workers=2)) == [x * x for x in items]
    assert sorted(run_tasks(_square, items[:1], workers=3)) == [0]  # fewer tasks than workers
    assert list(run_tasks(_square, [], workers=2)) == []
    with pytest.raises(ValueError, match="scheduler"):
        list(run_tasks(_square, items, scheduler="slurm"))
    with pytest.raises(ValueError, match="address"):
        list(run_tasks(_square, items, scheduler="dask"))
    with pytest.raises(ValueError, match="workers"):
        list(run_tasks(_square, items, workers=0))


def test_a_failing_task_raises_its_error():
    with pytest.raises(RuntimeError, match="task 3 fails"):
        list(run_tasks(_fail, range(6), workers=2))


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity"), reason="no CPU affinity here")
def test_the_coordinator_runs_tasks_and_each_spawned_worker_has_a_core():
    cores = sorted(os.sched_getaffinity(0))
    results = list(run_tasks(_where, range(8), workers=2))
    assert sorted(r[0] for r in results) == list(range(8))
    here = [r for r in results if r[1] == os.getpid()]
    spawned = [r for r in results if r[1] != os.getpid()]
    # the first free task goes to this process while the spawned worker starts
    assert here and here[0][2] == cores  # this process is not pinned
    assert sorted(os.sched_getaffinity(0)) == cores
    for _, _, where in spawned:
        assert where == (cores[-1:] if len(cores) > 1 else cores)
