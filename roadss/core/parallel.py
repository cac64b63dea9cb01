"""Running independent tasks: in this process, in local worker processes, or on a Dask cluster.

With ``workers`` local workers, the coordinating process is one of them: its modules are loaded
and its compiled loops warm, while a spawned worker spends seconds starting (the interpreter,
the imports, the first calls; ``benchmarks/bench_map.py`` prints how long), so it runs tasks
from the first moment, on a thread of its own, while ``workers - 1`` spawned processes start and
take the others. Each worker holds one task at a time, taken from one queue when it is free:
none waits while another has work queued. Every worker has one BLAS thread (the workers are the
parallelism): the thread variables are set before the spawned ones start, so that NumPy and
SciPy read them when they load their BLAS libraries. Results come back as they finish, not in
order.
"""

from __future__ import annotations

import multiprocessing
import os
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait

from roadss.core.registry import SCHEDULERS
from roadss.core.threads import one_blas_thread

__all__ = ["run_tasks"]

_ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_tasks(function, items, scheduler: str = "processes", workers: int = 1, address=None):
    """Yield ``function(item)`` for every item, as each finishes.

    Parameters
    ----------
    function : callable
        A module-level function (workers import it by name).
    items : sequence
        Its arguments, one task each (picklable).
    scheduler : {"processes", "dask"}
        Local workers (``workers=1`` runs here, in order) or a Dask cluster.
    workers : int
        Local workers (``scheduler="processes"``), >= 1: this process and ``workers - 1``
        spawned ones.
    address : str or dask.distributed.Client, optional
        Dask scheduler address (``tcp://host:8786``) or a Client (``scheduler="dask"``).

    Yields
    ------
    object
        Each task's result.
    """
    if scheduler not in SCHEDULERS:
        raise ValueError(f"scheduler must be one of {', '.join(SCHEDULERS)}; got {scheduler!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an int >= 1; got {workers!r}")
    if scheduler == "dask":
        if address is None:
            raise ValueError(
                "scheduler='dask' needs address (tcp://host:port or a dask.distributed.Client)"
            )
        yield from _dask(function, items, address)
    elif workers == 1:
        with one_blas_thread():
            for item in items:
                yield function(item)
    else:
        yield from _processes(function, items, workers)


def _processes(function, items, workers):
    saved = {k: os.environ.get(k) for k in _ONE_THREAD}
    os.environ.update(_ONE_THREAD)
    queue = deque(items)
    context = multiprocessing.get_context("spawn")
    started = context.Value("i", 0)  # spawned workers so far: the next one's core
    pool = ProcessPoolExecutor(
        workers - 1,
        mp_context=context,
        initializer=_pin,
        initargs=(_spare_cores(workers - 1), started),
    )
    finished = False
    try:
        with ThreadPoolExecutor(1, thread_name_prefix="roadss-task") as here, one_blas_thread():
            spawned, local = set(), set()
            while queue or spawned or local:
                while queue and len(spawned) < workers - 1:  # first: they take seconds to start
                    spawned.add(pool.submit(function, queue.popleft()))
                if queue and not local:
                    local.add(here.submit(function, queue.popleft()))
                done, _ = wait(spawned | local, return_when=FIRST_COMPLETED)
                for future in done:
                    (spawned if future in spawned else local).discard(future)
                    yield future.result()
        finished = True
    finally:
        # once every result is in, the spawned processes' exit (their interpreters' teardown,
        # ~0.5 s) need not hold the caller; after an error, one may still be starting and
        # reading what it was given: they are waited for
        pool.shutdown(wait=not finished, cancel_futures=True)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _spare_cores(n):
    """The last ``n`` of the cores this process may use, one per spawned worker; none if there
    are fewer or the system cannot pin (the coordinating process is not pinned: its stages'
    threads move to where there is room)."""
    if not hasattr(os, "sched_setaffinity"):
        return []
    cores = sorted(os.sched_getaffinity(0))
    return cores[-n:] if len(cores) > n else []


def _pin(cores, started):
    """A spawned worker's start: on a core of its own, if one is left. A worker that stays on
    one core keeps its caches: measured on two cores, 5 % off a survey's wall time
    (``benchmarks/bench_map.py``)."""
    with started.get_lock():
        index, started.value = started.value, started.value + 1
    if index < len(cores):
        os.sched_setaffinity(0, {cores[index]})


def _dask(function, items, address):
    from dask.distributed import Client, as_completed  # optional (the dask extra): distributed only

    client = Client(address) if isinstance(address, str) else address
    try:
        for future in as_completed(client.map(function, list(items), pure=False)):
            yield future.result()
    finally:
        if isinstance(address, str):
            client.close()
