"""``Stepper``: the exact switched robot advanced one communication step at a time.

What a co-simulation master, a hardware-in-the-loop rig or an FMU needs: the detailed model
kept running between calls (the integrator's step size, each wheel's sector and sliding
state), the voltages held over each step, every switch and slide located inside the step.
It runs the compiled core's loop, paused at each communication point, so a step costs one
call into machine code; chaining ``simulate(..., t0=t_k)`` per sample rebuilt the run every
time (``benchmarks/bench_stepper.py`` measures both).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..model.parameters import RobotParameters
from ._plant import _Plant
from .driver import _initial_state, _resolve_model, _settings
from .events import (
    KIND_CODES,
    Event,
    EventKind,
    EventTable,
    SlidingInterval,
    sliding_intervals,
    switch_counts,
)
from .inputs import as_input_signal
from .loop import FeedbackLaw
from .options import Budgets, Tolerances

__all__ = ["STEP_BUDGETS", "StepOutput", "Stepper"]

#: The default budgets of one :meth:`Stepper.advance`: a communication step takes tens of
#: integrator steps and a few events, and the stepper's buffers are sized by its budgets
#: (these take 6 MB; ``simulate``'s budgets for a whole run would take 216 MB).
STEP_BUDGETS = Budgets(max_steps=20_000, max_events=10_000)


_SLIDE_START = KIND_CODES.index(EventKind.SLIDE_START.value)


def _held_by_the_caller(t: float, x: np.ndarray) -> np.ndarray:  # pragma: no cover - never run
    raise AssertionError("the stepper sets the held voltage itself")


@dataclass(frozen=True)
class StepOutput:
    """The robot at a communication point.

    Attributes
    ----------
    time : float
        The time [s].
    state : ndarray, shape (6 + N,)
        ``x, y, theta, vx, vy, omega, phi1..phiN`` (SI).
    radii : ndarray, shape (N,)
        Contact radius of each wheel [m] (the equivalent radius ``L*`` while it slides).
    mode : int
        Table I mode number (0 while a wheel slides).
    sliding : ndarray of bool, shape (N,)
        Which wheels slide.
    voltage : ndarray, shape (N,)
        The voltage applied over the step that ended here (after saturation) [V].
    events : tuple of Event
        The step's events, in time order.
    """

    time: float
    state: np.ndarray
    radii: np.ndarray
    mode: int
    sliding: np.ndarray
    voltage: np.ndarray
    events: tuple[Event, ...] = field(default=())


class Stepper:
    """The detailed switched robot, advanced step by step with voltages held over each step.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    initial_state : array_like, shape (6 + N,), optional
        ``x, y, theta, vx, vy, omega, phi1..phiN`` at ``t0``; default rest at the origin with
        the wheels at ``wheel_angles``.
    wheel_angles : array_like, shape (N,), optional
        Initial shaft angles [rad] (default zeros), when ``initial_state`` is not given.
    t0 : float
        Start time [s].
    reset : {"continuous", "impact"}
        Velocity at a switch (as :func:`omni_analysis.simulate`).
    sliding : {"equivalent", "filippov"}
        Continuation on an attractive switching surface.
    saturation : float or sequence of float, optional
        Limit of the applied voltage per motor [V].
    tolerances : Tolerances
        The integrator's tolerances.
    budgets : Budgets
        Caps on the steps and events of one :meth:`advance` (default :data:`STEP_BUDGETS`;
        the buffers grow with them), and the Zeno guard.

    Examples
    --------
    >>> p, ref = RobotParameters.paper(), paper_case(1)
    >>> u = inverse_dynamics_input(p, ref)
    >>> robot = Stepper(p, initial_state=ref.initial_state((0, 0, 0)))
    >>> for k in range(100):  # 1 s in 10 ms steps, each voltage held over its step
    ...     out = robot.advance(0.01 * (k + 1), u(0.01 * k))
    >>> round(out.time, 6), out.state.shape, sum(robot.switch_counts) > 0
    (1.0, (9,), True)
    """

    def __init__(
        self,
        robot: RobotParameters,
        *,
        initial_state: Sequence[float] | np.ndarray | None = None,
        wheel_angles: Sequence[float] | np.ndarray | None = None,
        t0: float = 0.0,
        reset: str = "continuous",
        sliding: str = "equivalent",
        saturation: float | Sequence[float] | np.ndarray | None = None,
        tolerances: Tolerances = Tolerances(),  # noqa: B008 - a frozen value, safe to share
        budgets: Budgets = STEP_BUDGETS,
    ) -> None:
        from ._compiled import plan
        from ._compiled.resumable import ResumableRun

        if not isinstance(robot, RobotParameters):
            raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")
        if isinstance(t0, bool) or not isinstance(t0, (int, float)) or not math.isfinite(t0):
            raise ValueError(f"t0 must be a finite time [s]; got {t0!r}")
        plant = _Plant(robot)
        law = FeedbackLaw(_held_by_the_caller, plant.N, plant.n, saturation, sample_time=1.0)
        far = float(t0) + 1.0
        settings = _settings(far, float(t0), reset, sliding, tolerances, budgets)
        signal = as_input_signal(robot, np.zeros(plant.N), far, None, float(t0))
        x0 = _initial_state(plant, signal, wheel_angles, initial_state, float(t0))
        spec = _resolve_model("detailed", plant, x0, sliding)
        reason, ctl = plan(law, signal, settings, None, plant)
        if reason is not None or ctl is None:  # pragma: no cover - numba is a dependency
            raise ValueError(f"the compiled core cannot run the stepper: {reason}")
        self.robot, self.reset, self.sliding_model = robot, reset, sliding
        self._run = ResumableRun(plant, spec, signal, x0, settings, law, ctl)
        self._events: list[np.ndarray] = []
        self._switches = np.zeros(robot.n_wheels, dtype=np.int64)
        self._slides = 0
        self._state = x0.copy()
        self._t0 = float(t0)

    @property
    def time(self) -> float:
        """The current time [s]."""
        return self._run.t

    @property
    def state(self) -> np.ndarray:
        """The current state ``x, y, theta, vx, vy, omega, phi1..phiN`` (a copy)."""
        return self._state.copy()  # advance() replaces, never changes, the array

    def advance(self, t_next: float, u: Sequence[float] | np.ndarray) -> StepOutput:
        """Integrate to ``t_next`` with the voltages ``u`` held over the step.

        Parameters
        ----------
        t_next : float
            The next communication point [s], after :attr:`time`.
        u : array_like, shape (N,)
            Motor voltages [V] over ``[time, t_next]`` (saturated if the stepper has a
            ``saturation``).

        Returns
        -------
        StepOutput
            The robot at ``t_next`` and the step's events.
        """
        N = self.robot.n_wheels
        if isinstance(t_next, bool) or not isinstance(t_next, (int, float, np.floating)):
            raise ValueError(f"t_next must be a time [s]; got {t_next!r}")
        t_next = float(t_next)
        if not t_next > self._run.t or not math.isfinite(t_next):
            raise ValueError(
                f"t_next must be a finite time after the current time {self.time!r} s; "
                f"got {t_next!r}"
            )
        volts = np.asarray(u, dtype=float)
        if volts.shape != (N,) or not math.isfinite(float(volts.sum())):
            raise ValueError(f"u must be {N} finite voltages [V]; got {u!r}")
        row, events = self._run.advance(t_next, volts)
        n = 6 + N
        self._state = row[1 : 1 + n].copy()
        if len(events):  # the counts kept as they come: an FMU reads them every step
            rows = events.rows
            self._events.append(rows)
            self._switches += switch_counts(events, N)
            self._slides += int(np.count_nonzero(rows[:, 2] == _SLIDE_START))
        return StepOutput(
            time=t_next,
            state=self._state,
            radii=row[1 + n : 1 + n + N].copy(),
            mode=int(row[1 + n + N]),
            sliding=self._run.sliding,
            voltage=row[2 + n + N :].copy(),
            events=tuple(events) if len(events) else (),
        )

    @property
    def events(self) -> EventTable:
        """Every event so far, in time order."""
        rows = np.vstack(self._events) if self._events else np.zeros((0, 8))
        return EventTable(rows)

    @property
    def switch_counts(self) -> tuple[int, ...]:
        """Contact switches of each wheel so far."""
        return tuple(int(c) for c in self._switches)

    @property
    def slides(self) -> int:
        """Slides begun so far."""
        return self._slides

    @property
    def sliding(self) -> tuple[SlidingInterval, ...]:
        """Sliding intervals so far (one still going ends at :attr:`time`)."""
        return sliding_intervals(self.events, self.time)
