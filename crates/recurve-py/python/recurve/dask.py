"""Batches of slices reconstructed on a Dask cluster (``dask`` + ``distributed``).

A scan cut into many slices is many independent reconstructions. This module groups the
slices into batches (a few hundred per task, so the scheduler's per-task overhead stays small
next to the work), sends each batch to a worker as one task and gathers the curves with their
slice ids, in input order::

    from dask.distributed import Client, LocalCluster
    import recurve.dask

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        results = recurve.dask.reconstruct_slices(client, {"z=0.10": "slices/0010.xy", ...})
    for r in results:
        print(r.slice_id, len(r.curves))

The same code runs on a real cluster: only the client changes (``Client("tcp://scheduler:8786")``).
A slice is a path of a point file (read on the worker, so the path must be visible there, e.g.
on a shared file system or object store mount) or an ``(N, 2)`` array (sent to the workers with
:meth:`distributed.Client.scatter`, one batch at a time). Workers need the ``recurve`` wheel
installed, as every Dask worker needs the libraries its tasks call.

:func:`reconstruct_batch` is the task itself: calling it on all slices in one process gives
the serial result, which :func:`reconstruct_slices` reproduces exactly.
"""

from __future__ import annotations

import math
import os
from typing import Any, Hashable, Iterable, List, Mapping, NamedTuple, Optional, Tuple, Union

import numpy as np

import recurve

__all__ = ["SliceResult", "reconstruct_batch", "reconstruct_slices", "batch_size_for"]

#: A slice: the path of a point file or an ``(N, 2)`` array.
Slice = Union[str, "os.PathLike[str]", np.ndarray]


class SliceResult(NamedTuple):
    """The outcome of one slice: its id, its curves (``None`` when it failed) and the error
    message (``None`` when it succeeded)."""

    slice_id: Hashable
    curves: Optional[recurve.Curves]
    error: Optional[str]


def _items(slices: Union[Mapping[Hashable, Slice], Iterable[Tuple[Hashable, Slice]]]) -> list:
    if isinstance(slices, Mapping):
        return list(slices.items())
    items = list(slices)
    for k, it in enumerate(items):
        if not (isinstance(it, tuple) and len(it) == 2):
            raise TypeError(
                f"slices[{k}] is not a (slice_id, path or array) pair; "
                "pass a mapping or an iterable of pairs"
            )
    return items


def _match_worker_threads() -> None:
    """On a Dask worker, sizes the library's own thread pool (rayon, set up on the first
    call in the process) to the worker's threads, so that workers sharing a machine do not
    each start one thread per core. An explicit ``RAYON_NUM_THREADS`` wins."""
    if "RAYON_NUM_THREADS" in os.environ:
        return
    try:
        from distributed import get_worker

        nthreads = get_worker().state.nthreads
    except (ImportError, ValueError, AttributeError):
        return
    os.environ["RAYON_NUM_THREADS"] = str(max(1, int(nthreads)))


def reconstruct_batch(
    batch: Iterable[Tuple[Hashable, Slice]], **params: Any
) -> List[SliceResult]:
    """Reconstructs every slice of ``batch`` (``(slice_id, path or array)`` pairs) with
    :func:`recurve.reconstruct` and ``params``; one slice's failure (unreadable file, too few
    points, ...) becomes its :class:`SliceResult` error and does not stop the others."""
    _match_worker_threads()
    out = []
    for slice_id, source in batch:
        try:
            if isinstance(source, (str, os.PathLike)):
                points = recurve.read_points(source)
            else:
                points = source
            out.append(SliceResult(slice_id, recurve.reconstruct(points, **params), None))
        except (recurve.RecurveError, OSError, TypeError, ValueError) as e:
            out.append(SliceResult(slice_id, None, f"{type(e).__name__}: {e}"))
    return out


def batch_size_for(n_slices: int, n_threads: int) -> int:
    """The default slices per task: about four tasks per worker thread (so uneven slices
    balance), but at least 100 slices per task where there are enough, at most 1000, and a
    number of tasks that is a multiple of the threads (so no thread idles at the end)."""
    if n_slices <= 0:
        return 1
    n_threads = max(1, n_threads)
    size = min(1000, max(100, math.ceil(n_slices / (4 * n_threads))))
    tasks = math.ceil(n_slices / size)
    tasks = math.ceil(tasks / n_threads) * n_threads
    return max(1, math.ceil(n_slices / tasks))


def reconstruct_slices(
    client: Any,
    slices: Union[Mapping[Hashable, Slice], Iterable[Tuple[Hashable, Slice]]],
    *,
    batch_size: Optional[int] = None,
    errors: str = "raise",
    timeout: Optional[float] = None,
    **params: Any,
) -> List[SliceResult]:
    """Reconstructs many slices on the cluster of ``client`` (a ``distributed.Client``).

    * ``slices``: a mapping ``slice_id -> path or array``, or an iterable of such pairs;
    * ``batch_size``: slices per task (default :func:`batch_size_for` the cluster's threads);
    * ``errors``: ``"raise"`` raises :class:`recurve.RecurveError` naming the failed slices
      (how many, and the first few with their messages) after all tasks ran; ``"collect"``
      returns them as :class:`SliceResult` entries with ``curves=None`` and the message;
    * ``timeout``: seconds to wait for all tasks (``distributed.wait``), ``None`` for ever;
    * ``params``: the parameters of :func:`recurve.reconstruct` (``depth``, ``xi``, ...).

    Returns one :class:`SliceResult` per slice, in input order.
    """
    from distributed import wait

    if errors not in ("raise", "collect"):
        raise ValueError(f"errors must be 'raise' or 'collect', got {errors!r}")
    items = _items(slices)
    if not items:
        return []
    if batch_size is None:
        batch_size = batch_size_for(len(items), sum(client.nthreads().values()))
    if batch_size < 1:
        raise ValueError(f"batch_size must be at least 1, got {batch_size}")
    batches = [items[i : i + batch_size] for i in range(0, len(items), batch_size)]
    # Arrays travel as scattered data, not inside the task graph (which the scheduler keeps).
    data = client.scatter(batches)
    futures = client.map(reconstruct_batch, data, pure=False, **params)
    wait(futures, timeout=timeout)
    results = [r for batch in client.gather(futures) for r in batch]
    failed = [r for r in results if r.error is not None]
    if failed and errors == "raise":
        shown = "; ".join(f"{r.slice_id!r}: {r.error}" for r in failed[:5])
        more = f" (and {len(failed) - 5} more)" if len(failed) > 5 else ""
        raise recurve.RecurveError(
            f"{len(failed)} of {len(results)} slices failed: {shown}{more}"
        )
    return results
