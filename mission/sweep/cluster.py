"""Where the sweep runs: an in-process Dask LocalCluster on this machine's cores, or a real
cluster's scheduler. Dask is imported here only, so the rest of the stack never needs it."""

import contextlib
import logging
import os

from mission.sweep.grid import SweepError

CONNECT_TIMEOUT_S = 10


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, n_workers: int | None = None):
    """Yield a ``distributed.Client``: to ``scheduler`` (``tcp://host:8786``) if given, else to a
    LocalCluster of ``n_workers`` single-threaded worker processes (default: one per core).

    Worker processes, not threads: the kernel holds the GIL. One numba thread each. No dashboard (its fixed port would
    clash between users of one machine); the scheduler binds a free loopback port."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there ({exc})") from None
        with client:
            yield client
        return
    workers = n_workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address=None,
            silence_logs=logging.ERROR,
            # Dask spreads the chunks over the cores; a kernel that also spread each chunk over
            # every core would run cores x cores threads.
            env={"NUMBA_NUM_THREADS": "1"},
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client
