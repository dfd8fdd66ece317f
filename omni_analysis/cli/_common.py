"""What the sub-commands share: exit codes, number arguments, signals, progress, the core.

Signals: SIGINT and SIGTERM raise (``KeyboardInterrupt`` / :class:`Terminated`) so that every
``finally`` and ``__exit__`` runs and no output is left half-written. One that lands where an
exception cannot propagate (a finalizer, or numba compiling the core) is delivered again a
moment later, and every progress line raises for it too.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
from collections.abc import Callable
from types import FrameType
from typing import Any

__all__ = [
    "EPILOG",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_IO",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "MAX_JOBS",
    "PENDING",
    "Terminated",
    "check_signals",
    "error",
    "in_unraisable_context",
    "jobs",
    "number",
    "on_signal",
    "progress",
    "warm_up",
]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_IO = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143

EPILOG = """exit codes:
  0    success
  1    a check failed (certificate not verified, rate below --min-decay-rate),
       an analysis could not finish, or a fit did not converge or is not
       identifiable from the log
  2    bad arguments or input file, or output that would overwrite a user's file
       (found before computing; nothing written)
  3    I/O failure writing the output (nothing left half-written)
  130  interrupted (Ctrl-C): partial output removed
  143  terminated (SIGTERM): partial output removed
"""


def number(text: str, *, least: float, most: float, strict: bool, unit: str) -> float:
    """An argument's finite number in ``(least, most]`` (``strict``) or ``[least, most]``."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    low_ok = value > least if strict else value >= least
    if not (math.isfinite(value) and low_ok and value <= most):
        low = f"above {least:g}" if strict else f"at least {least:g}"
        raise argparse.ArgumentTypeError(
            f"expected a finite number {low} and at most {most:g} {unit}; got {text!r}"
        )
    return value


#: the most processes ``--jobs`` (and ``sweep --workers``) take
MAX_JOBS = 512


def jobs(text: str) -> int:
    """``--jobs``: a whole number of processes, from 1 to :data:`MAX_JOBS`."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= MAX_JOBS or str(value) != text.strip():
        raise argparse.ArgumentTypeError(
            f"expected a whole number of processes from 1 to {MAX_JOBS}; got {text!r}"
        )
    return value


class Terminated(BaseException):
    """Raised by the SIGTERM handler so that every ``finally`` and ``__exit__`` runs."""


#: Signals received. One that lands in a finalizer or in a ctypes callback of llvmlite (numba
#: compiling or loading the simulator core) cannot raise there (the exception would be printed
#: and ignored): it is delivered again a moment later, and every progress point
#: (:func:`check_signals`) raises for it too.
PENDING: list[int] = []


def _raise_for(signum: int) -> None:
    if signum == signal.SIGTERM:
        raise Terminated
    raise KeyboardInterrupt


def in_unraisable_context(frame: FrameType | None) -> bool:
    """Whether an exception raised in ``frame`` would be swallowed: a finalizer (``__del__``)
    or one of llvmlite's ctypes callbacks (numba compiling or loading the core)."""
    depth = 0
    while frame is not None and depth < 40:
        code = frame.f_code
        if code.co_name == "__del__" or "llvmlite" in code.co_filename:
            return True
        frame, depth = frame.f_back, depth + 1
    return False


def on_signal(signum: int, frame: FrameType | None) -> None:
    """The SIGINT/SIGTERM handler ``main`` installs."""
    PENDING.append(signum)
    if in_unraisable_context(frame):
        # raising here would be printed and ignored: deliver the signal again in a moment
        import os
        import threading

        timer = threading.Timer(0.05, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()
        return
    _raise_for(signum)


def check_signals() -> None:
    """Raise for a signal whose first raise was swallowed (see :data:`PENDING`)."""
    if PENDING:
        _raise_for(PENDING[0])


def error(message: str) -> None:
    """Print one error line on stderr."""
    print(f"omni-analysis: error: {message}", file=sys.stderr)


def progress(quiet: bool) -> Callable[[str], None]:
    """Progress lines on stderr (none when quiet); each is also a point where a signal that
    was swallowed takes effect."""

    def say(msg: str) -> None:
        check_signals()
        if not quiet:
            print(f"omni-analysis: {msg} ...", file=sys.stderr, flush=True)

    return say


def warm_up(params: Any, say: Callable[[str], None]) -> None:
    """Load the compiled simulator core (compile it, the first time on a machine) before the
    work starts, so that Ctrl-C during the work interrupts it at once."""
    import warnings

    import numpy as np

    from ..simulation import CoreCompileWarning, compiled_core_is_cached, simulate

    if not compiled_core_is_cached():
        say("compiling the simulator core for this machine (once, about a minute)")
    with warnings.catch_warnings():  # said above, in the command's own words
        warnings.filterwarnings("ignore", category=CoreCompileWarning)
        simulate(params, np.zeros(params.n_wheels), 1e-3)
    check_signals()
