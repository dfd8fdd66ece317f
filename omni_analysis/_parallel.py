"""Many independent pieces of work on any executor: serial, a local process pool, or Dask.

The sweep's tasks and the design studies' cells run through :func:`run_chunked`: the work is
a module-level function of plain data (picklable), sent to a
:class:`concurrent.futures.Executor` in chunks (``distributed.Client(...).get_executor()``
runs them on a Dask cluster). On a local pool a worker that dies (SIGKILL, the out-of-memory
killer) breaks the pool and every piece still in it: those run again in a new pool, and if
that breaks too, one at a time, so that only the piece that kills its worker is reported lost.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

__all__ = ["POOL_ROUNDS", "chunk_size", "map_chunked", "run_chunked"]

#: pooled attempts at the pieces a dying worker took down, before they run one at a time
POOL_ROUNDS = 2


def chunk_size(n_items: int) -> int:
    """Pieces per submission: about 64 submissions, at most 20 pieces each.

    One submission costs an executor a few milliseconds (a Dask cluster more), a sweep task of
    the paper's size about 25 ms: chunks keep that overhead small while leaving enough
    submissions to balance the workers.

    Parameters
    ----------
    n_items : int
        Pieces to run.

    Returns
    -------
    int
        The chunk size (>= 1).
    """
    return max(1, min(20, n_items // 64))


def run_chunked(
    work: Callable[..., list[Any]],
    items: Sequence[Any],
    args: tuple[Any, ...],
    *,
    executor: Executor | None,
    workers: int | None,
    finished: Callable[[Any, Any], None],
    lost: Callable[[Any], None],
    size: int | None = None,
) -> None:
    """Run ``work(chunk, *args)`` over ``items`` in chunks, reporting each piece's result.

    Parameters
    ----------
    work : callable
        A module-level function: ``work(list_of_items, *args) -> list_of_results``, one result
        per item, in order.
    items : sequence
        The pieces (plain, picklable data).
    args : tuple
        Further arguments of every call (plain data).
    executor : concurrent.futures.Executor or None
        The caller's executor (its lost pieces are reported at once; it is not restarted).
    workers : int or None
        Without ``executor``: 1 or None runs here, one after the other; more, a local process
        pool of that many.
    finished : callable
        ``finished(item, result)``, called in this process as results arrive.
    lost : callable
        ``lost(item)`` for a piece whose worker process died.
    size : int, optional
        Pieces per submission (default :func:`chunk_size`).
    """
    items = list(items)
    if executor is None and (workers is None or int(workers) == 1):
        for item in items:
            finished(item, work([item], *args)[0])
        return
    if executor is not None:
        for item in _submit_all(executor, work, items, args, finished, size):
            lost(item)
        return
    left = items
    for _ in range(POOL_ROUNDS):
        left = _in_new_pool(int(workers or 1), work, left, args, finished, size)
        if not left:
            return
    for item in left:
        if _in_new_pool(1, work, [item], args, finished, 1):
            lost(item)


def map_chunked(
    work: Callable[..., list[Any]],
    items: Sequence[Any],
    args: tuple[Any, ...],
    *,
    executor: Executor | None,
    workers: int | None,
    lost: Any,
    size: int | None = None,
) -> list[Any]:
    """:func:`run_chunked`, its results collected in the order of ``items``.

    Parameters
    ----------
    work, items, args, executor, workers, size
        As :func:`run_chunked`.
    lost : object
        The result of a piece whose worker process died.

    Returns
    -------
    list
        One result per item, in order.
    """
    out: list[Any] = [lost] * len(items)

    def finished(pair: tuple[int, Any], result: Any) -> None:
        out[pair[0]] = result

    run_chunked(
        _numbered,
        list(enumerate(items)),
        (work, *args),
        executor=executor,
        workers=workers,
        finished=finished,
        lost=lambda pair: None,
        size=size,
    )
    return out


def _numbered(
    pairs: list[tuple[int, Any]], work: Callable[..., list[Any]], *args: Any
) -> list[Any]:
    """``work`` on the items of ``(position, item)`` pairs (a chunk of :func:`map_chunked`)."""
    return work([item for _, item in pairs], *args)


def _submit_all(
    pool: Executor,
    work: Callable[..., list[Any]],
    items: list[Any],
    args: tuple[Any, ...],
    finished: Callable[[Any, Any], None],
    size: int | None,
) -> list[Any]:
    """Run ``items`` on ``pool`` in chunks; returns the pieces a broken process pool lost."""
    size = size or chunk_size(len(items))
    chunks = [items[k : k + size] for k in range(0, len(items), size)]
    futures = {pool.submit(work, chunk, *args): chunk for chunk in chunks}
    left: list[Any] = []
    for fut in as_completed(futures):
        try:
            results = fut.result()
        except BrokenProcessPool:
            left += futures[fut]
            continue
        for item, result in zip(futures[fut], results, strict=True):
            finished(item, result)
    return left


def _in_new_pool(
    workers: int,
    work: Callable[..., list[Any]],
    items: list[Any],
    args: tuple[Any, ...],
    finished: Callable[[Any, Any], None],
    size: int | None,
) -> list[Any]:
    """:func:`_submit_all` on a new local pool, shut down after (queued work cancelled)."""
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        return _submit_all(pool, work, items, args, finished, size)
    finally:
        pool.shutdown(cancel_futures=True)
