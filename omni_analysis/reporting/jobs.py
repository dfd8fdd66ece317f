"""The report's independent pieces of work, on a pool of worker processes or in this one.

:class:`Jobs` runs module-level functions: with ``jobs=1`` at once in the calling process
(the report as it always ran), else on a pool of ``jobs`` processes
(``concurrent.futures.ProcessPoolExecutor``, forked where the platform allows, so the workers
start with the compiled simulator core and the libraries already loaded). The results are the
same objects either way (every piece is deterministic), so the files a report writes are
byte-identical for any ``jobs``.

Workers ignore SIGINT and SIGTERM: the calling process decides. Each process, the caller
included, uses one BLAS thread while the pool runs (``threadpoolctl``). Waiting for a result wakes
up every few tenths of a second, so that a signal to the caller takes effect at once; a worker
that dies fails its piece (``BrokenProcessPool``) instead of leaving it waiting; on any error
(or such a signal) the workers are stopped at once, never left running.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Sequence
from types import TracebackType
from typing import Any

from ..plotting import figure_bytes

__all__ = ["Jobs", "Pending", "available_cores", "check_jobs", "render_figure"]

#: Seconds between two looks at a pending result (a signal to the caller acts in between).
POLL_S = 0.2
#: The longest a single piece may take [s] before the report gives up on it.
PIECE_TIMEOUT_S = 3600.0


def available_cores() -> int:
    """The number of cores this process may run on.

    Returns
    -------
    int
        At least 1.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_jobs(jobs: object) -> int:
    """``jobs`` as a number of processes, or a ValueError naming what was expected.

    Parameters
    ----------
    jobs : object
        A positive integer, or None for every available core.

    Returns
    -------
    int
        The number of processes.
    """
    if jobs is None:
        return available_cores()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive number of processes; got {jobs!r}")
    return jobs


def _start_worker() -> None:  # pragma: no cover - runs in the workers
    """A worker: signals left to the caller, one BLAS thread (the cores are the workers')."""
    from threadpoolctl import threadpool_limits

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threadpool_limits(1)


class Pending:
    """A piece of work's result, to collect with :meth:`result`.

    Parameters
    ----------
    value : object, optional
        The result of a piece that ran at once (``jobs == 1``).
    future : concurrent.futures.Future, optional
        The result to come of a piece on a worker.
    call : callable, optional
        A piece run here when its result is first asked for (:meth:`Jobs.deferred`).
    """

    def __init__(self, value: Any = None, future: Any = None, call: Any = None) -> None:
        self._value, self._future, self._call = value, future, call

    def result(self) -> Any:
        """The piece's result (its exception, raised here, if it failed).

        Returns
        -------
        object
            What the function returned.
        """
        if self._call is not None:
            call, self._call = self._call, None
            self._value = call()
        if self._future is None:
            return self._value
        waited = 0.0
        while True:
            try:
                return self._future.result(timeout=POLL_S)
            except TimeoutError:
                waited += POLL_S
                if waited > PIECE_TIMEOUT_S:
                    raise TimeoutError(
                        f"a report piece ran longer than {PIECE_TIMEOUT_S:g} s; the report stops"
                    ) from None


class Jobs:
    """Run pieces of the report in ``jobs`` processes (a context manager).

    Parameters
    ----------
    jobs : int
        Number of processes; 1 runs every piece at once in the calling process.

    Examples
    --------
    >>> from omni_analysis.reporting.jobs import Jobs
    >>> with Jobs(1) as jobs:
    ...     jobs.submit(pow, 2, 10).result()
    1024
    """

    def __init__(self, jobs: int) -> None:
        self.jobs = check_jobs(jobs)
        self._pool: Any = None
        self._limits: Any = None

    @property
    def executor(self) -> Any:
        """The pool of worker processes (a ``concurrent.futures.Executor``), or None when
        ``jobs == 1``: for a piece that spreads its own work over it (:meth:`deferred`)."""
        return self._pool

    def __enter__(self) -> Jobs:
        if self.jobs > 1:
            from concurrent.futures import ProcessPoolExecutor

            from threadpoolctl import threadpool_limits

            # one BLAS thread here too while the workers run: the threads of every process
            # spinning on the same cores made a parallel report slower than a serial one
            self._limits = threadpool_limits(1)
            method = "fork" if sys.platform.startswith("linux") else "spawn"
            self._pool = ProcessPoolExecutor(
                self.jobs, mp_context=multiprocessing.get_context(method), initializer=_start_worker
            )
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._pool is None:
            return
        pool, self._pool = self._pool, None
        try:
            if kind is not None:  # an error or a signal: stop every worker now
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.terminate()
            pool.shutdown(wait=True, cancel_futures=kind is not None)
        finally:
            self._limits.restore_original_limits()

    def submit(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Pending:
        """Start ``fn(*args, **kwargs)`` (at once, in this process, when ``jobs == 1``).

        Parameters
        ----------
        fn : callable
            A module-level function (sent to a worker by name).
        *args, **kwargs
            Its arguments (pickled to the worker).

        Returns
        -------
        Pending
            Its result, when asked.
        """
        if self._pool is None:
            return Pending(value=fn(*args, **kwargs))
        return Pending(future=self._pool.submit(fn, *args, **kwargs))

    def deferred(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Pending:
        """``fn(*args, executor=self.executor, **kwargs)``, run in this process when its
        result is first asked for (at once, with ``executor=None``, when ``jobs == 1``).

        For a piece made of many small runs that takes an executor (the design maps, the
        sensitivity study): asked for after the other pieces are queued, it hands its runs to
        the workers behind them, so that no worker waits while another has work.

        Parameters
        ----------
        fn : callable
            Takes ``executor=`` (a ``concurrent.futures.Executor`` or None).
        *args, **kwargs
            Its other arguments.

        Returns
        -------
        Pending
            Its result, when asked.
        """
        if self._pool is None:
            return Pending(value=fn(*args, executor=None, **kwargs))
        pool = self._pool
        return Pending(call=lambda: fn(*args, executor=pool, **kwargs))


def render_figure(
    formats: Sequence[str], draw: Callable[..., Any], *args: Any, **kwargs: Any
) -> dict[str, bytes]:
    """The files of the figure ``draw(*args, **kwargs)`` in each format (no timestamp).

    Parameters
    ----------
    formats : sequence of str
        Among ``"png"`` (150 dpi) and ``"svg"``.
    draw : callable
        Returns a ``matplotlib.figure.Figure`` (``omni_analysis.plotting.plot``, say).
    *args, **kwargs
        Its arguments.

    Returns
    -------
    dict of str to bytes
        Each format's file.
    """
    fig = draw(*args, **kwargs)
    return {fmt: figure_bytes(fig, fmt) for fmt in formats}
