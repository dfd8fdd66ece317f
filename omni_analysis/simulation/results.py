"""The result of a simulation of the hybrid model, and joining results that continue one another
(its events are in :mod:`.events`)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import control
    import pandas
    from matplotlib.figure import Figure

from ..model.dynamics import filippov_velocity_derivative, velocity_derivatives
from ..model.parameters import RobotParameters
from ..model.systems import input_names, output_names, state_names
from .events import (
    Event,
    EventKind,
    SlidingInterval,
    event_columns,
    join_events,
    sliding_intervals,
    switch_counts,
)
from .options import Tolerances

__all__ = ["ACCURACY_FACTOR", "SimulationResult", "concatenate", "sample"]

#: The simulator states its global error as at most this multiple of its tolerances,
#: ``ACCURACY_FACTOR * (rtol * max|x_k| + atol)`` per state over a run (docs/model.md §11).
#: Measured against runs at ``rtol=1e-13`` (tests/test_stated_accuracy.py): at most 38 times
#: the tolerances over 30 s (a random 4-wheel design; the paper's cases at most 5).
ACCURACY_FACTOR = 1000.0


@dataclass(frozen=True, eq=False, repr=False)
class SimulationResult:
    """The response of one simulation (see :func:`omni_analysis.simulate`).

    Compared by identity (arrays have no single truth value); its ``repr`` is one line.

    Attributes
    ----------
    time : ndarray, shape (M,)
        Output times [s], non-decreasing. Every event time appears twice: the state and
        signals just before the event, then just after, so discontinuous signals (contact
        radius, mode, and the velocity under ``reset="impact"``) plot as steps. ``t_final``
        is the last entry exactly.
    states : ndarray, shape (6 + N, M)
        ``x, y, theta, vx, vy, omega, phi1..phiN`` (SI).
    inputs : ndarray, shape (N, M)
        Motor voltages [V].
    contact_radius : ndarray, shape (N, M)
        Contact radius of each wheel [m]; the equivalent radius while it slides.
    mode : ndarray, shape (M,)
        Table I mode number; 0 while any wheel slides.
    events : tuple of Event (or EventTable)
        Events in time order (the compiled core returns an :class:`EventTable`, which reads
        as a tuple).
    params : RobotParameters
        The robot simulated.
    model : str
        ``"detailed"``, ``"average"`` or ``"mode:K"``.
    reset : str
        Velocity map at a switch: ``"continuous"`` or ``"impact"``.
    t_final : float
        End time [s].
    t0 : float
        Start time [s] (0 unless the simulation started elsewhere).
    stats : dict
        Integrator statistics: ``n_steps``, ``n_rejected``, ``n_rhs``, ``n_events``.
    sliding_model : str
        Continuation on attractive switching surfaces that produced the result:
        ``"equivalent"`` (eq. (9) at ``L*``) or ``"filippov"`` (convex combination of the two
        sectors' fields); :meth:`velocity_derivative` evaluates the matching vector field.
    feedforward : ndarray, shape (N, M), or None
        With a controller in the loop: the feedforward part ``u(t)`` of the voltage
        (``inputs`` holds the applied, saturated voltage). None in open loop.
    time_saturated : float
        Time [s] with some motor on its ``saturation`` limit, on the output grid.
    controller_states : ndarray, shape (nc, M), or None
        A continuous-time python-control controller's states on the output grid.
    controller_samples : ControllerSamples or None
        A discrete-time controller's states and held outputs at its sample instants.
    tolerances : Tolerances
        The integrator's tolerances (:meth:`stated_accuracy` follows from them).
    every_step : bool
        The output holds every accepted integrator step and event (``timepts`` not given);
        False on a chosen output grid. Run-based estimates need the steps.
    """

    time: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    contact_radius: np.ndarray
    mode: np.ndarray
    events: Sequence[Event]
    params: RobotParameters
    model: str
    reset: str
    t_final: float
    stats: dict[str, int] = field(default_factory=dict)
    t0: float = 0.0
    sliding_model: str = "equivalent"
    feedforward: np.ndarray | None = None
    time_saturated: float = 0.0
    controller_states: np.ndarray | None = None
    controller_samples: Any = None
    tolerances: Tolerances = Tolerances()  # noqa: RUF009 - a frozen value, safe to share
    every_step: bool = True

    def __post_init__(self) -> None:
        for name in (
            "time",
            "states",
            "inputs",
            "contact_radius",
            "mode",
            "feedforward",
            "controller_states",
        ):
            arr = getattr(self, name)
            if arr is not None:
                arr.setflags(write=False)

    def __repr__(self) -> str:
        modes = sorted({int(m) for m in self.mode if m > 0})
        return (
            f"<SimulationResult model={self.model!r} t_final={self.t_final:g} s, "
            f"{len(self.events)} events, {len(self.sliding)} sliding episodes, "
            f"{len(modes)} modes visited, {self.time.size} output times>"
        )

    # ---------------------------------------------------------------- derived views
    def stated_accuracy(self) -> np.ndarray:
        """The simulator's stated global error of each state over this run.

        ``ACCURACY_FACTOR * (rtol * max_t |x_k(t)| + atol)`` with the run's tolerances
        (docs/model.md §11). It is a stated allowance backed by measurement (tests compare
        runs with a run at ``rtol=1e-13``), not a proof: checks that compare two runs with a
        bound add it and say so.

        Returns
        -------
        ndarray, shape (6 + N,)
            Allowance per state: m, m, rad, m/s, m/s, rad/s, rad.

        Examples
        --------
        >>> res = simulate(RobotParameters.paper(), paper_case(1), 1.0)
        >>> bool(res.stated_accuracy()[3] < 1e-6)
        True
        """
        tol = self.tolerances
        size = np.abs(self.states).max(axis=1) if self.time.size else np.zeros(len(self.states))
        return ACCURACY_FACTOR * (tol.rtol * size + tol.atol)

    @property
    def state_labels(self) -> list[str]:
        """State names, as in the systems of :mod:`omni_analysis.model.systems`."""
        return state_names(self.params.n_wheels)

    def state(self, name: str) -> np.ndarray:
        """One state trajectory by name (``"x"``, ``"omega"``, ``"phi2"``, ...).

        Parameters
        ----------
        name : str
            A state name of :func:`~omni_analysis.model.systems.state_names`.

        Returns
        -------
        ndarray
            The state on the result's time grid.
        """
        labels = self.state_labels
        if name not in labels:
            raise ValueError(f"unknown state {name!r}; expected one of {labels}")
        return self.states[labels.index(name)]

    def events_of(self, kind: str | None = None, wheel: int | None = None) -> tuple[Event, ...]:
        """Events filtered by kind and/or wheel.

        Parameters
        ----------
        kind : str, optional
            ``"switch"``, ``"slide_start"`` or ``"slide_end"``; default every kind.
        wheel : int, optional
            Wheel number, 1-based; default every wheel.

        Returns
        -------
        tuple of Event
            The matching events, in time order.

        Examples
        --------
        >>> res = simulate(RobotParameters.paper(), paper_case(1), 1.0)
        >>> all(e.wheel == 3 for e in res.events_of("switch", wheel=3))
        True
        """
        kinds = {k.value for k in EventKind}
        if kind is not None and kind not in kinds:
            raise ValueError(f"unknown event kind {kind!r}; expected one of {sorted(kinds)}")
        return tuple(
            e
            for e in self.events
            if (kind is None or e.kind == kind) and (wheel is None or e.wheel == wheel)
        )

    @property
    def switch_counts(self) -> tuple[int, ...]:
        """Number of ``"switch"`` events of each wheel."""
        return switch_counts(self.events, self.params.n_wheels)

    @property
    def sliding(self) -> tuple[SlidingInterval, ...]:
        """Sliding intervals, in order of their start."""
        return sliding_intervals(self.events, self.t_final)

    @property
    def mode_change_times(self) -> np.ndarray:
        """Times at which the active subsystem changed [s] (any event)."""
        return np.unique(event_columns(self.events)[:, 0])

    @property
    def mode_segments(self) -> tuple[tuple[float, float, int], ...]:
        """``(start, end, mode)`` of each interval between subsystem changes (0: sliding)."""
        edges = np.concatenate([[self.t0], self.mode_change_times, [self.t_final]])
        a, b = edges[:-1], edges[1:]
        keep = b > a
        a, b = a[keep], b[keep]
        k = np.searchsorted(self.time, 0.5 * (a + b), side="right") - 1  # one call, not one each
        modes = self.mode[k].tolist()
        return tuple(zip(a.tolist(), b.tolist(), (int(m) for m in modes), strict=True))

    @property
    def mode_occupancy(self) -> dict[int, float]:
        """Fraction of the time spent in each Table I mode (key 0: a wheel sliding)."""
        occ: dict[int, float] = {}
        for a, b, m in self.mode_segments:
            occ[m] = occ.get(m, 0.0) + (b - a) / (self.t_final - self.t0)
        return dict(sorted(occ.items()))

    @property
    def dwell_times(self) -> np.ndarray:
        """Time spent in each subsystem between consecutive changes [s].

        Includes the first interval (from ``t0``) and the last (to ``t_final``).
        """
        edges = np.concatenate([[self.t0], self.mode_change_times, [self.t_final]])
        return np.diff(edges)

    def velocity_derivative(self) -> np.ndarray:
        """``Vdot`` of the model that produced the result, at every output time.

        Eq. (9) at the recorded contact radii (``L*`` for sliding wheels) for
        ``sliding_model="equivalent"``; Filippov's combination for ``"filippov"``.

        Returns
        -------
        ndarray, shape (3, M)
            ``(vx_dot, vy_dot, omega_dot)`` in the moving frame [m/s^2, m/s^2, rad/s^2].
        """
        if self.sliding_model != "filippov":
            return velocity_derivatives(
                self.params, self.contact_radius.T, self.states[3:6].T, self.inputs.T
            ).T
        out = np.empty((3, self.time.size))
        for k in range(self.time.size):
            out[:, k] = filippov_velocity_derivative(
                self.params, self.contact_radius[:, k], self.states[3:6, k], self.inputs[:, k]
            )
        return out

    def concatenate(self, *others: SimulationResult) -> SimulationResult:
        """This result followed by ``others`` (see :func:`concatenate`).

        Parameters
        ----------
        *others : SimulationResult
            Results that continue this one, in order.

        Returns
        -------
        SimulationResult
            One result over the whole time span.
        """
        return concatenate([self, *others])

    def to_time_response(self, signals: Sequence[str] | None = None) -> control.TimeResponseData:
        """The response as a :class:`control.TimeResponseData` with named signals.

        Outputs are the states followed by the contact radii ``L1..LN``, as for the systems,
        or the chosen ``signals`` alone (so ``.plot()`` of python-control draws just those).

        Parameters
        ----------
        signals : sequence of str, optional
            Output names to keep, among :func:`~omni_analysis.model.systems.output_names`
            (``"x"``, ``"omega"``, ``"phi1"``, ``"L2"``, ...); default all of them.

        Returns
        -------
        control.TimeResponseData
            Time, states, inputs and outputs, with python-control's signal names.

        Examples
        --------
        >>> resp = simulate(RobotParameters.paper(), paper_case(1), 1.0).to_time_response()
        >>> resp.output_labels[-1]
        'L3'
        >>> res = simulate(RobotParameters.paper(), paper_case(1), 1.0)
        >>> res.to_time_response(["x", "L1"]).outputs.shape[0]
        2
        """
        N = self.params.n_wheels
        import control

        names = output_names(N)
        outputs = np.vstack([self.states, self.contact_radius])
        if signals is not None:
            if isinstance(signals, str):
                signals = [signals]
            unknown = [s for s in signals if s not in names]
            if unknown or not signals:
                raise ValueError(f"signals: expected names among {names}; got {list(signals)!r}")
            outputs = outputs[[names.index(s) for s in signals]]
            names = list(signals)
        return control.TimeResponseData(
            self.time,
            outputs,
            self.states,
            self.inputs,
            output_labels=names,
            state_labels=state_names(N),
            input_labels=input_names(N),
            sysname=self.model,
            title=f"omni_analysis.simulate ({self.model})",
        )

    def to_pandas(self, table: str = "signals") -> pandas.DataFrame:
        """The result as a :class:`pandas.DataFrame`: the signals, the events or the slides.

        Parameters
        ----------
        table : {"signals", "events", "sliding"}
            ``"signals"``: one row per output time, columns ``time`` [s], the states (SI),
            the voltages ``u1..uN`` [V], the contact radii ``L1..LN`` [m], ``mode`` and a
            flag ``sliding1..slidingN`` per wheel (the right limit at a slide's start).
            ``"events"``: one row per event with the fields of :class:`Event`.
            ``"sliding"``: one row per :class:`SlidingInterval` (``wheel, start, end,
            angle, duration``).

        Returns
        -------
        pandas.DataFrame
            The table.

        Examples
        --------
        >>> res = simulate(RobotParameters.paper(), paper_case(1), 1.0)
        >>> frame = res.to_pandas()
        >>> list(frame.columns[:4]), len(frame) == res.time.size
        (['time', 'x', 'y', 'theta'], True)
        >>> res.to_pandas("events").kind.iloc[0]
        'switch'
        """
        import pandas

        if table == "events":
            columns = list(Event.__dataclass_fields__)
            rows = [[getattr(e, c) for c in columns] for e in self.events]
            return pandas.DataFrame(rows, columns=columns)
        if table == "sliding":
            rows = [(s.wheel, s.start, s.end, s.angle, s.duration) for s in self.sliding]
            return pandas.DataFrame(rows, columns=["wheel", "start", "end", "angle", "duration"])
        if table != "signals":
            raise ValueError(f"table must be 'signals', 'events' or 'sliding'; got {table!r}")
        N = self.params.n_wheels
        data: dict[str, Any] = {"time": self.time}
        data |= dict(zip(self.state_labels, self.states, strict=True))
        data |= {f"u{i + 1}": self.inputs[i] for i in range(N)}
        data |= {f"L{i + 1}": self.contact_radius[i] for i in range(N)}
        data["mode"] = self.mode.astype(int)
        flags = self.sliding_flags()
        data |= {f"sliding{i + 1}": flags[i] for i in range(N)}
        return pandas.DataFrame(data)

    def sliding_flags(self) -> np.ndarray:
        """Whether each wheel slides, at each output time (the right limit at a slide's start
        and the left limit at its end, as the contact radius shows it).

        Returns
        -------
        ndarray of bool, shape (N, M)
            True while wheel ``i + 1`` slides.
        """
        mask = np.zeros(self.contact_radius.shape, dtype=bool)
        for s in self.sliding:
            first = int(np.searchsorted(self.time, s.start, side="right")) - 1
            last = int(np.searchsorted(self.time, s.end, side="left"))
            mask[s.wheel - 1, max(first, 0) : last + 1] = True
        return mask

    def plot(
        self,
        signals: Sequence[str] | str | None = None,
        *,
        ax: Any = None,
        events: bool = True,
        sliding: bool = True,
        reference: Any = None,
        average: SimulationResult | None = None,
        t_max: float | None = None,
    ) -> Figure:
        """Draw the chosen signals against time, one panel each (python-control style).

        Parameters
        ----------
        signals : sequence of str, optional
            Signal names (``"x"``, ``"omega"``, ``"phi2"``, ``"u1"``, ``"L3"``, ``"mode"``)
            or groups: ``"pose"``, ``"velocity"``, ``"angles"``, ``"inputs"`` (all voltages
            on one panel) and ``"radii"`` (each wheel's contact radius in its own lane).
            Default ``["pose", "velocity", "inputs", "radii"]``. ``"path"`` alone draws the
            path in the plane instead.
        ax : Axes or sequence of Axes, optional
            Where to draw (one per panel); default a new figure.
        events : bool
            Mark the contact switches (a tick per switch along each panel's top).
        sliding : bool
            Shade the intervals where a wheel slides.
        reference : Reference, optional
            Overlay the reference's pose and moving-frame velocity.
        average : SimulationResult, optional
            Overlay another run (the average model's, say), dashed.
        t_max : float, optional
            Last time to show [s].

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on (never shown).

        Examples
        --------
        >>> p, ref = RobotParameters.paper(), paper_case(1)
        >>> res = simulate(p, ref, 2.0)
        >>> fig = res.plot(["pose", "radii"], reference=ref)
        >>> len(fig.axes)
        4
        """
        from .._plotting import plot

        if signals == "path" or signals == ["path"]:
            return plot(self, "path", ax=ax, reference=reference, average=average)
        return plot(
            self,
            "signals",
            signals=signals,
            ax=ax,
            events=events,
            sliding=sliding,
            reference=reference,
            average=average,
            t_max=t_max,
        )

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary: counts of events and sliding, final state.

        Returns
        -------
        dict
            Counts and the final state.
        """
        return {
            "model": self.model,
            "reset": self.reset,
            "sliding_model": self.sliding_model,
            "time_saturated": self.time_saturated,
            "t_final": self.t_final,
            "switch_counts": list(self.switch_counts),
            "sliding_episodes": len(self.sliding),
            "sliding_time": float(sum(s.duration for s in self.sliding)),
            "final_state": self.states[:, -1].tolist(),
            "stats": dict(self.stats),
        }


def _check_seam(a: SimulationResult, b: SimulationResult) -> None:
    for name in ("params", "model", "reset", "sliding_model"):
        if getattr(a, name) != getattr(b, name):
            raise ValueError(f"cannot concatenate results with different {name}")
    if b.t0 != a.t_final:
        raise ValueError(
            f"cannot concatenate: a result ends at t = {a.t_final!r} s and the next starts at "
            f"t0 = {b.t0!r} s; start the next with simulate(..., t0=<end of the previous>)"
        )
    xa, xb = a.states[:, -1], b.states[:, 0]
    if not np.allclose(xa, xb, rtol=1e-12, atol=1e-12):
        raise ValueError(
            f"cannot concatenate: the next result does not start in the state where the previous "
            f"ends (max difference {float(np.abs(xa - xb).max()):.3g}); pass "
            "initial_state=previous.states[:, -1]"
        )
    if (a.controller_states is None) != (b.controller_states is None):
        raise ValueError("cannot concatenate results with and without controller states")


def concatenate(results: Sequence[SimulationResult]) -> SimulationResult:
    """Join results that continue one another into one (``simulate(..., t0=...)`` pieces).

    Each result must start at the previous one's ``t_final`` in its final state, with the same
    robot, model, reset and sliding model. The seam appears twice in the time grid (as an event
    time does); events are merged, and a wheel that slides across the seam keeps one sliding
    interval (the restart's ``slide_start`` at the seam is dropped). Integrator statistics and
    the saturated time add up.

    Parameters
    ----------
    results : sequence of SimulationResult
        The pieces, in time order.

    Returns
    -------
    SimulationResult
        One result from the first ``t0`` to the last ``t_final``.
    """
    parts = list(results)
    if not parts or not all(isinstance(r, SimulationResult) for r in parts):
        raise ValueError("concatenate needs a non-empty sequence of SimulationResult")
    for a, b in itertools.pairwise(parts):
        _check_seam(a, b)
    events = join_events([(part.t0, part.events) for part in parts])

    def cat(name: str) -> np.ndarray:
        return np.concatenate([getattr(r, name) for r in parts], axis=-1)

    def cat_optional(name: str) -> np.ndarray | None:
        arrays = [getattr(r, name) for r in parts]
        return None if any(a is None for a in arrays) else np.concatenate(arrays, axis=-1)

    samples = [r.controller_samples for r in parts]
    joined_samples = None if any(s is None for s in samples) else samples[0]
    if joined_samples is not None and len(samples) > 1:
        joined_samples = type(samples[0])(
            np.concatenate([s.time for s in samples]),
            np.concatenate([s.states for s in samples], axis=1),
            np.concatenate([s.outputs for s in samples], axis=1),
        )
    stats: dict[str, int] = {}
    for r in parts:
        for key, value in r.stats.items():
            stats[key] = stats.get(key, 0) + value
    stats["n_events"] = len(events)
    first = parts[0]
    return SimulationResult(
        time=cat("time"),
        states=cat("states"),
        inputs=cat("inputs"),
        contact_radius=cat("contact_radius"),
        mode=cat("mode"),
        events=events,
        params=first.params,
        model=first.model,
        reset=first.reset,
        t_final=parts[-1].t_final,
        stats=stats,
        t0=first.t0,
        sliding_model=first.sliding_model,
        feedforward=cat_optional("feedforward"),
        time_saturated=float(sum(r.time_saturated for r in parts)),
        controller_states=cat_optional("controller_states"),
        controller_samples=joined_samples,
        tolerances=max((r.tolerances for r in parts), key=lambda tol: (tol.rtol, tol.atol)),
        every_step=all(r.every_step for r in parts),
    )


def sample(res: SimulationResult, timepts: np.ndarray) -> np.ndarray:
    """States of ``res`` at the requested output times ``timepts`` (right limits at events).

    Parameters
    ----------
    res : SimulationResult
        A result simulated with ``timepts`` among its output times.
    timepts : array_like
        Times [s] to pick.

    Returns
    -------
    ndarray
        The signal on the grid.
    """
    t = np.asarray(timepts, dtype=float).reshape(-1)
    # the last occurrence of each time (the right limit at an event); times are sorted
    ks = np.searchsorted(res.time, t, side="right") - 1
    found = (ks >= 0) & (res.time[np.maximum(ks, 0)] == t) if res.time.size else ks >= 0
    if not np.all(found):
        missing = float(t[np.nonzero(~found)[0][0]])
        raise ValueError(f"time {missing!r} s is not an output time of the result")
    return res.states[:, ks]
