"""The compiled simulator core (numba): the event loop of ``_integrator.py`` in machine code.

What it offers: :func:`unsupported_reason` (whether a simulation can run here, and why not)
and :func:`simulate_compiled` (run it and return the same :class:`SimulationResult` as the
interpreted core). It covers the detailed model (both resets, both sliding models), the average
model and fixed modes, with the built-in inputs: the inverse dynamics of circle and line
references, constant and sampled voltages. A user's callable input or controller, and
python-control controllers, stay in the interpreted core, which is also the reference the
compiled one is tested against (same events, states within round-off; docs/model.md §10).

The modules: ``kernels`` (model matrices, vector fields, inputs), ``discrete`` (sectors,
sliding wheels, event rows), ``stepper`` (DOP853 step, continuous extension, Brent's method),
``events`` (event location and handling), ``loop`` (the integration loop) and ``bridge``
(packing a simulation into arrays and the result back). Functions are compiled on first use
and cached on disk (``cache=True``), so a machine compiles them once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

    from .._integrator import _Settings
    from ..feedback import FeedbackLaw
    from ..inputs import InputSignal

__all__ = ["simulate_compiled", "unsupported_reason"]


def _numba_missing() -> str | None:
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a declared dependency
        return "numba is not installed"
    return None


def unsupported_reason(
    law: FeedbackLaw,
    signal: InputSignal,
    settings: _Settings,
    timepts: np.ndarray | None,
    n_wheels: int,
) -> str | None:
    """Why the compiled core cannot run this simulation, or None when it can.

    Parameters
    ----------
    law : FeedbackLaw
        The controller in the loop (the compiled core runs open loop only).
    signal : InputSignal
        The input (a built-in closed form is needed).
    settings : _Settings
        Budgets (they size the output buffer).
    timepts : ndarray or None
        Requested output times.
    n_wheels : int
        Number of wheels.

    Returns
    -------
    str or None
        A sentence for an error message, or None.
    """
    missing = _numba_missing()
    if missing is not None:
        return missing
    if not law.is_open_loop:
        return "a controller or saturation is in the loop (the interpreted core runs it)"
    if signal.builtin is None:
        return (
            "the input is a user's callable (the compiled core evaluates references' inverse "
            "dynamics, constant and sampled voltages)"
        )
    from .bridge import fits

    if not fits(settings, timepts, n_wheels):
        return "the budgets max_steps/max_events would need an output buffer above 1 GiB"
    return None


def simulate_compiled(*args: Any, **kwargs: Any) -> Any:
    """Run one simulation in the compiled core (see :func:`.bridge.simulate_compiled`).

    Parameters
    ----------
    *args, **kwargs
        As :func:`.bridge.simulate_compiled`.

    Returns
    -------
    SimulationResult
        The result, as the interpreted core's.
    """
    from .bridge import simulate_compiled as run

    return run(*args, **kwargs)
