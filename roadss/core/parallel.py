"""Running independent tasks: in this process, in local worker processes, or on a Dask cluster.

Local workers are spawned processes with one BLAS thread each (the workers are the parallelism):
the thread variables are set before the workers start, so that NumPy and SciPy read them when
they load their BLAS libraries. Results come back as they finish, not in order.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed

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
        Local processes (one per worker; ``workers=1`` runs here, in order) or a Dask cluster.
    workers : int
        Local worker processes (``scheduler="processes"``), >= 1.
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
    try:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = [pool.submit(function, item) for item in items]
            for future in as_completed(futures):
                yield future.result()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _dask(function, items, address):
    from dask.distributed import Client, as_completed  # optional (the dask extra): distributed only

    client = Client(address) if isinstance(address, str) else address
    try:
        for future in as_completed(client.map(function, list(items), pure=False)):
            yield future.result()
    finally:
        if isinstance(address, str):
            client.close()
