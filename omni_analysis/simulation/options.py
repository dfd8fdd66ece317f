"""The simulator's option groups: integrator tolerances and the budgets that stop a run."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ..model.parameters import U_MAX

__all__ = ["Budgets", "Tolerances"]


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number; got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be finite and positive; got {value!r}")
    return v


def _count(name: str, value: int, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Tolerances:
    """Tolerances of the event-locating integrator.

    The defaults give event times and final states within 1e-8 of a tightly converged
    solution on the paper's cases (tested).

    Parameters
    ----------
    rtol : float
        Relative tolerance, at least 1e-14 (double precision).
    atol : float
        Absolute tolerance.
    max_step : float
        Largest step [s] (default unlimited).

    Examples
    --------
    >>> from omni_analysis.simulation import Tolerances
    >>> Tolerances(rtol=1e-11)
    Tolerances(rtol=1e-11, atol=1e-11, max_step=inf)
    """

    rtol: float = 1e-9
    atol: float = 1e-11
    max_step: float = math.inf

    def __post_init__(self) -> None:
        _positive("rtol", self.rtol)
        _positive("atol", self.atol)
        if self.rtol < 1e-14:
            raise ValueError(f"rtol must be at least 1e-14 (double precision); got {self.rtol!r}")
        if isinstance(self.max_step, bool) or not float(self.max_step) > 0.0:
            raise ValueError(f"max_step must be positive [s]; got {self.max_step!r}")


@dataclass(frozen=True)
class Budgets:
    """Caps that stop a simulation with an error instead of letting it run for ever.

    They count work, not wall-clock time, so a result never depends on the machine's speed.

    Parameters
    ----------
    max_steps : int
        Integrator steps (accepted and rejected, 12 right-hand-side evaluations each);
        exceeding it raises :class:`~omni_analysis.simulation.SimulationError` with the time
        reached. The default is 250 times what the paper's 30 s cases need.
    max_events : int
        Events (switches, slide starts and ends); the paper's cases have about 300.
    zeno_events : int
        With ``zeno_window``: raise :class:`~omni_analysis.simulation.ZenoError` when this
        many events fall within ``zeno_window`` seconds.
    zeno_window : float
        The window [s] of the Zeno guard.
    max_back_emf : float
        The runaway guard [V]: raise :class:`~omni_analysis.simulation.SimulationError` as
        soon as the body moves so fast that a motor's back-EMF could exceed this, i.e. when
        ``kb n (|v| + D_out |omega|) / R`` (a bound of every wheel's ``kb n |phi_dot_i|``)
        passes it. The default, 100 times the 24 V motor limit, is far beyond anything the
        motors can drive: a state that gets there is diverging (an unstable controller in the
        loop, say). ``math.inf`` turns the guard off.

    Examples
    --------
    >>> from omni_analysis.simulation import Budgets
    >>> Budgets(max_events=1000).max_steps
    500000
    """

    max_steps: int = 500_000
    max_events: int = 100_000
    zeno_events: int = 200
    zeno_window: float = 1e-9
    max_back_emf: float = 100.0 * U_MAX

    def __post_init__(self) -> None:
        _count("max_steps", self.max_steps, 1)
        _count("max_events", self.max_events, 1)
        _count("zeno_events", self.zeno_events, 2)
        _positive("zeno_window", self.zeno_window)
        if isinstance(self.max_back_emf, bool) or not isinstance(self.max_back_emf, numbers.Real):
            raise ValueError(f"max_back_emf must be a number [V]; got {self.max_back_emf!r}")
        if not float(self.max_back_emf) > 0.0:  # NaN too; inf allowed (no guard)
            raise ValueError(f"max_back_emf must be positive [V]; got {self.max_back_emf!r}")
