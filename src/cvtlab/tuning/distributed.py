"""Chunks of work on one core, a local Dask cluster, or a Dask scheduler elsewhere.

:func:`map_chunks` runs ``function(shared, chunk)`` for every chunk and yields ``(index,
result)`` as each one finishes. Serial by default; with ``workers`` (a local cluster of that
many single-threaded worker processes: ``os.cpu_count()`` for ``--parallel``) or a
``scheduler`` address it uses ``dask.distributed`` (the ``distributed`` extra), scattering
``shared`` (the setup) to every worker once. Dask is imported only here, only then.

The results do not depend on where a chunk ran: each chunk is a pure function of the setup
and its rows (tests/test_tuning_sweep.py holds a two-worker cluster to the serial run).

>>> sorted(map_chunks(lambda shared, chunk: shared * sum(chunk), [[1, 2], [3]], shared=10))
[(0, 30), (1, 30)]
"""

from __future__ import annotations

import os

from cvtlab.errors import SetupError


def worker_count(workers=None, parallel: bool = False) -> int | None:
    """``--workers N`` / ``--parallel`` (all cores) -> a worker count, or None (serial)."""
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise SetupError("expected a whole number >= 1", key="--workers", value=workers)
        return workers
    return (os.cpu_count() or 1) if parallel else None


def _client(workers, scheduler, processes):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SetupError("parallel runs need Dask: pip install 'cvtlab[distributed]'",
                         key="--workers" if scheduler is None else "--scheduler") from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise SetupError(f"cannot reach the Dask scheduler ({exc})", file="command line",
                             key="--scheduler", value=scheduler) from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes,
                           dashboard_address=None)
    return Client(cluster), cluster


def map_chunks(function, chunks, *, shared=None, workers: int | None = None,
               scheduler: str | None = None, processes: bool = True):
    """Yield ``(index, function(shared, chunk))`` for every chunk, as they finish.

    Parameters
    ----------
    function : callable
        A module-level function (pickled to the workers).
    chunks : sequence
    shared : object
        Sent to every worker once (``client.scatter(..., broadcast=True)``).
    workers : int, optional
        Local cluster size; None and no scheduler: run here, in order.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``).
    processes : bool
        Local cluster of processes (default) or of threads in this process (tests).
    """
    chunks = list(chunks)
    if workers is None and scheduler is None:
        for index, chunk in enumerate(chunks):
            yield index, function(shared, chunk)
        return
    from dask.distributed import as_completed

    client, cluster = _client(workers, scheduler, processes)
    try:
        remote = client.scatter(shared, broadcast=True) if shared is not None else None
        futures = {client.submit(function, remote, chunk, pure=False): index
                   for index, chunk in enumerate(chunks)}
        for future, result in as_completed(futures, with_results=True):
            yield futures[future], result
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
