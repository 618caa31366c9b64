"""Run sweep chunks on a ``dask.distributed`` cluster (optional extra: ``freqscoot[dask]``).

Each chunk is one task: the worker receives the base configuration's data and the chunk's
parameter values (computed here, so a remote worker needs neither files nor the sample
generator) and returns the chunk's arrays, which the client stores as they arrive. The
evaluation function is the in-process one, on the same chunk boundaries, so the results
are identical. At most a few tasks per worker are in flight: memory stays bounded on a
million-configuration sweep and finished chunks reach disk (and count for a resume) early.

Dask is imported only inside these functions: the in-process path never needs it.
"""

from __future__ import annotations

import uuid
from contextlib import contextmanager
from typing import Callable, Iterable

from ..errors import MISSING, FreqscootError, missing_extra
from .run import evaluate_points
from .space import SweepSpec

#: Tasks in flight per worker thread (keeps workers busy while the client stores results).
IN_FLIGHT_PER_THREAD = 2


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise missing_extra("--scheduler/--dask-local", "dask[distributed]", "dask") from None
    return distributed


def check_workers(local) -> int:
    """The number of local workers, or a one-line error if it is not an integer >= 1."""
    if isinstance(local, bool) or int(local) != local or local < 1:
        raise FreqscootError("--dask-local", local, "must be an integer >= 1 (number of workers)")
    return int(local)


@contextmanager
def dask_client(scheduler: str | None = None, local: int | None = None, *, processes: bool = True,
                timeout: str = "10s"):
    """A ``distributed.Client`` on ``scheduler`` (address), or on a new local cluster of ``local`` workers.

    Local workers get one thread each (numpy's BLAS stays single-threaded per worker, the
    chunks give the parallelism). The cluster started here is closed on exit. ``timeout``
    bounds the wait for a remote scheduler.
    """
    distributed = _import_distributed()
    if (scheduler is None) == (local is None):
        raise FreqscootError("--scheduler/--dask-local", MISSING, "give exactly one of --scheduler ADDR and --dask-local N")
    if local is not None:
        with distributed.LocalCluster(n_workers=check_workers(local), threads_per_worker=1, processes=processes,
                                      dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
            yield client
        return
    try:
        client = distributed.Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise FreqscootError("--scheduler", scheduler, f"cannot connect to the Dask scheduler ({exc})") from None
    except ValueError as exc:
        # An address distributed cannot parse ("bogus": "missing port number") was a traceback.
        raise FreqscootError("--scheduler", scheduler, f"is not a scheduler address, e.g. tcp://host:8786 "
                             f"({' '.join(str(exc).split())})") from None
    with client:
        yield client


def _threads(client) -> int:
    return max(1, sum(client.nthreads().values()))


def run_chunks(client, spec: SweepSpec, chunks: Iterable[int], finished: Callable[[int, dict], None]) -> None:
    """Evaluate ``chunks`` of ``spec`` on ``client``; call ``finished(i, arrays)`` as each completes."""
    distributed = _import_distributed()
    todo = list(chunks)
    if not todo:
        return
    # One future for the whole dict (scattering a dict would scatter its values); unique key, so a
    # previous, interrupted run releasing its copy cannot race with this one.
    [base] = client.scatter([spec.base_config], broadcast=True, hash=False)
    limit = IN_FLIGHT_PER_THREAD * _threads(client)
    # Task keys unique to this run: a cancelled task of an interrupted run may still be known
    # to the scheduler, and a re-used key would return its cancellation.
    run = uuid.uuid4().hex[:8]
    pending = iter(todo[limit:])
    seq = distributed.as_completed()
    live: dict = {}       # future key -> chunk index

    def submit(i: int) -> None:
        fut = client.submit(evaluate_points, base, spec.points(*spec.chunk_bounds(i)), psd=spec.psd,
                            riding_time_h=spec.riding_time_h, base=spec.base, key=f"freqscoot-{spec.hash}-{run}-{i}",
                            pure=False)
        live[fut.key] = (i, fut)
        seq.add(fut)

    for i in todo[:limit]:
        submit(i)
    try:
        for fut in seq:
            i, _ = live.pop(fut.key)
            finished(i, fut.result())
            fut.release()
            nxt = next(pending, None)
            if nxt is not None:
                submit(nxt)
    except BaseException:
        for _, fut in live.values():
            fut.cancel()
        raise
