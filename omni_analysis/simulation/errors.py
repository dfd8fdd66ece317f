"""Errors of the simulator."""

from __future__ import annotations

__all__ = ["CoreCompileWarning", "SimulationError", "ZenoError"]


class SimulationError(RuntimeError):
    """The integration could not continue (step size underflow, step budget exhausted)."""


class ZenoError(SimulationError):
    """Too many events in too short a time (a Zeno-like pile-up)."""


class CoreCompileWarning(UserWarning):
    """The compiled simulator core is being compiled for this machine (once, about a minute).

    Silence it with ``warnings.filterwarnings("ignore", category=CoreCompileWarning)``.
    """


_UP, _LO, _EXIT_LO, _EXIT_UP = range(4)
