"""The compiled loop kept open between calls: one communication step at a time.

:class:`ResumableRun` packs a detailed-model simulation once (the robot, the discrete state,
the integrator's loop state) with a controller of kind ``EXTERNAL`` whose held output is the
caller's voltage, and advances it with :func:`.loop.run` to each next time the caller names:
every next time is the loop's sample instant, where it pauses keeping its state (the step
size, the sectors, the sliding wheels), so that the next call goes on as one run would. The
voltages held over each step are exactly what :func:`omni_analysis.held_input` feeds
``simulate`` (the loop steps onto each instant and restarts there with the new voltage).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .._hybrid import ModelSpec
from .._integrator import _Settings
from .._plant import _Plant
from ..events import EventTable
from ..inputs import InputSignal
from ..loop import FeedbackLaw
from . import events as ev
from .bridge import (
    _discrete_state,
    _error,
    _recompiling_once,
    _settings_arrays,
    _writeable,
    input_arrays,
    robot_arrays,
)
from .loop import S_PAUSE, SAMPLE_INSTANT, new_loop_state, run_pausing
from .user_functions import quiet_run

__all__ = ["ResumableRun"]

_NO_EVENTS = EventTable(np.zeros((0, 8)))


class ResumableRun:
    """One detailed-model run of the compiled core, advanced step by step.

    Parameters
    ----------
    plant, spec, signal : _Plant, ModelSpec, InputSignal
        The robot, the model (its initial sectors) and the zero feedforward.
    x0 : ndarray
        Initial state.
    settings : _Settings
        Tolerances and the budgets of one step (``max_steps``, ``max_events`` per call).
    law : FeedbackLaw
        The loop: an ``EXTERNAL`` sampled controller (the caller's voltage), saturated.
    ctl : tuple
        :func:`.controllers.controller_arrays` of ``law``.
    """

    def __init__(
        self,
        plant: _Plant,
        spec: ModelSpec,
        signal: InputSignal,
        x0: np.ndarray,
        settings: _Settings,
        law: FeedbackLaw,
        ctl: tuple[np.ndarray, ...],
    ) -> None:
        prm, dirs = robot_arrays(plant)
        N, n = plant.N, plant.n
        self.plant, self.settings, self.N, self.n = plant, settings, N, n
        self.disc = _discrete_state(prm, dirs, spec, N, n)
        inp = input_arrays(signal, N)
        self.ctx = _writeable((prm, dirs, self.disc, inp, ctl[:8]))  # one type: see _writeable
        self.fns = ctl[8]
        self.held = self.ctx[4][3]  # the array the core reads the caller's voltage from
        # rows: one per accepted step, two per event, the restart's, the first
        self.rec = np.empty((settings.max_steps + 2 * (settings.max_events + 1) + 4, 2 + n + 2 * N))
        self.keep = settings.zeno_events  # the Zeno guard looks back this many events
        self.evs = np.empty((self.keep + settings.max_events + N, 8))
        self.smp = np.empty((1, 1 + N))
        self.cnt = np.zeros(7, dtype=np.int64)
        self.info = np.zeros(8)
        self.iset, self.fset = _settings_arrays(settings, plant.p)
        self.tp = np.zeros(0)
        self.stops = np.zeros(2)
        self.stop_break = np.array([SAMPLE_INSTANT, 0], dtype=np.int64)
        self.st = new_loop_state(x0, N)
        self.t = settings.t0
        self.failed: str | None = None
        # the loop as a generator: resuming it passes no arguments (the arrays above are
        # its own, changed in place between steps)
        self.steps = quiet_run(
            run_pausing,
            self.ctx,
            self.fns,
            self.rec,
            self.evs,
            self.smp,
            self.cnt,
            self.info,
            self.iset,
            self.fset,
            self.tp,
            self.stops,
            self.stop_break,
            self.st,
        )
        self.started = False

    def advance(self, t_next: float, u: np.ndarray) -> tuple[np.ndarray, EventTable]:
        """Integrate to ``t_next`` with ``u`` held; the loop pauses there.

        Parameters
        ----------
        t_next : float
            The next communication point [s], after the current time.
        u : ndarray, shape (N,)
            Voltages held over the step [V] (saturated by the law).

        Returns
        -------
        tuple
            The output row at ``t_next`` (``t, state, radii, mode, applied voltages``; a view
            the next call overwrites) and the step's events.
        """
        cnt, evs = self.cnt, self.evs
        kept = min(int(cnt[ev.C_EVENTS]), self.keep)  # the Zeno guard's memory, moved up
        if kept:
            evs[:kept] = evs[cnt[ev.C_EVENTS] - kept : cnt[ev.C_EVENTS]]
        cnt[ev.C_EVENTS] = kept
        self.iset[1] = kept + self.settings.max_events  # the budget of this step
        cnt[ev.C_STEPS] = cnt[ev.C_REJECTED] = cnt[ev.C_RECORDS] = 0
        self.held[:] = u
        self.stops[0], self.stops[1] = t_next, t_next + max(1.0, t_next - self.t)
        self.fset[1] = self.stops[1]  # past the stop: the loop pauses at t_next
        self.st[1][0] = 0  # the stop index, in this call's stops
        if self.failed is not None:
            raise RuntimeError(f"the run stopped at an earlier step ({self.failed}); start anew")
        if self.started:
            status = next(self.steps)
        else:
            self.started = True
            status = _recompiling_once(lambda: quiet_run(next, self.steps))
        new = int(cnt[ev.C_EVENTS]) - kept
        events = EventTable(evs[kept : cnt[ev.C_EVENTS]].copy()) if new else _NO_EVENTS
        if status != S_PAUSE:
            settings = replace(self.settings, t_final=t_next)  # "... of t_next s": this step's
            error = _error(status, self.info, settings, cnt, events, self.plant.p)
            self.failed = str(error)
            raise error
        row = self.rec[cnt[ev.C_RECORDS] - 1]
        if row[0] != t_next:  # pragma: no cover - the loop steps onto each stop exactly
            raise AssertionError(f"the loop paused at {row[0]!r} s, not at {t_next!r} s")
        self.t = t_next
        return row, events

    @property
    def sliding(self) -> np.ndarray:
        """Which wheels slide now (the discrete state's flags)."""
        return np.array(self.disc[2], dtype=bool)
