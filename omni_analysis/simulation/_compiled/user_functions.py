"""The user's numba-compiled controller functions, called inside the compiled core.

The core holds two function slots of one type, ``FunctionType(FUNCTION_SIGNATURE)``
(numba's first-class functions): any function of that signature runs in the same compiled
core, so a user's function costs only its own compile (a fraction of a second), never the
core's. Each user function is wrapped in a small ``cfunc`` of that signature (an adapter that
calls it and copies its result); the placeholders fill the slots of every other law.

- ``k(t, x) -> (N,)``: ``adapter(t, x, _, out)`` (continuous) or ``adapter(t, _, x, out)``
  (sampled: the plant state is the controller's input);
- a discrete-time ``nlsys`` whose ``outfcn`` and ``updfcn`` are numba functions
  ``f(t, x, u, params)``: ``adapter(t, xd, uc, out)``, called with ``params=None`` (numba
  cannot take python-control's parameter dictionary).

A result of the wrong size, or an exception raised in the function, fills ``out`` with NaN,
which the core reports as a failed controller output (the Python-side check before the run
names a wrong shape).
"""

from __future__ import annotations

import functools
import sys
import warnings
from collections.abc import Callable
from typing import Any

FUNCTION_SIGNATURE = "void(float64, float64[::1], float64[::1], float64[::1])"
#: adapters kept per process (each costs a fraction of a second to compile): a sweep that
#: runs one user function thousands of times compiles its adapter once
ADAPTERS_KEPT = 64


def is_numba_function(obj: object) -> bool:
    """Whether ``obj`` is a ``numba.njit`` function (told without importing numba: a program
    that made one has imported it).

    Parameters
    ----------
    obj : object
        A controller or one of its functions.

    Returns
    -------
    bool
        True for a numba CPU dispatcher.
    """
    registry = sys.modules.get("numba.core.registry")
    return registry is not None and isinstance(obj, registry.CPUDispatcher)


_PLACEHOLDER: list[Any] = []


def placeholder() -> Any:
    """The function that fills an unused slot (does nothing; compiled once, cached). The
    kernels call a slot only for a user law, whose slots hold real adapters.

    Returns
    -------
    numba cfunc
        Of :data:`FUNCTION_SIGNATURE`.
    """
    if not _PLACEHOLDER:
        import numba

        @numba.cfunc(FUNCTION_SIGNATURE, cache=True)
        def nothing(t, a, b, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
            return

        _PLACEHOLDER.append(nothing)
    return _PLACEHOLDER[0]


def _adapter(call: Any) -> Any:
    """A ``cfunc`` of :data:`FUNCTION_SIGNATURE` writing ``call(t, a, b)`` into ``out``: NaN
    everywhere when the result has the wrong size or ``call`` raised."""
    import numba
    import numpy as np

    @numba.cfunc(FUNCTION_SIGNATURE)
    def adapter(t, a, b, out):  # type: ignore[no-untyped-def]  # pragma: no cover - numba
        try:
            v = np.asarray(call(t, a, b), dtype=np.float64).ravel()
        except Exception:  # it raised: the core reports a failed (non-finite) output
            v = np.full(out.size, np.nan)
        if v.size != out.size:
            out[:] = np.nan
            return
        for i in range(out.size):
            out[i] = v[i]

    return adapter


@functools.lru_cache(maxsize=ADAPTERS_KEPT)
def state_feedback(k: Callable[..., Any]) -> Any:
    """The adapter of a numba ``k(t, x) -> (N,)`` evaluated continuously.

    Parameters
    ----------
    k : numba dispatcher
        The user's state feedback.

    Returns
    -------
    numba cfunc
        ``adapter(t, x, _, out)``.

    Raises
    ------
    numba.core.errors.NumbaError
        When ``k`` cannot be compiled for a float64 time and state.
    """
    import numba

    return _adapter(numba.njit(lambda t, x, _unused: k(t, x)))


@functools.lru_cache(maxsize=ADAPTERS_KEPT)
def sampled_feedback(k: Callable[..., Any]) -> Any:
    """The adapter of a numba ``k(t, x) -> (N,)`` sampled at its instants (the plant state
    arrives as the controller's input ``u``).

    Parameters
    ----------
    k : numba dispatcher
        The user's state feedback.

    Returns
    -------
    numba cfunc
        ``adapter(t, _, x, out)``.

    Raises
    ------
    numba.core.errors.NumbaError
        When ``k`` cannot be compiled for a float64 time and state.
    """
    import numba

    return _adapter(numba.njit(lambda t, _unused, x: k(t, x)))


@functools.lru_cache(maxsize=ADAPTERS_KEPT)
def system_function(f: Callable[..., Any]) -> Any:
    """The adapter of a numba ``f(t, x, u, params)`` (an ``nlsys``'s output or update).

    Parameters
    ----------
    f : numba dispatcher
        The user's function; it is called with ``params=None``.

    Returns
    -------
    numba cfunc
        ``adapter(t, x, u, out)``.

    Raises
    ------
    numba.core.errors.NumbaError
        When ``f`` cannot be compiled for float64 arrays and ``params=None``.
    """
    import numba

    return _adapter(numba.njit(lambda t, x, u: f(t, x, u, None)))


def quiet_run(run: Callable[..., int], *args: Any) -> int:
    """``run(*args)`` with numba's note that first-class functions are experimental silenced.

    Parameters
    ----------
    run : callable
        The core's loop.
    *args
        Its arguments.

    Returns
    -------
    int
        Its status.
    """
    from numba.core.errors import NumbaExperimentalFeatureWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        return run(*args)
