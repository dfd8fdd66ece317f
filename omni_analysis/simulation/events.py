"""Events of the hybrid simulator: what happened when (switch, slide start, slide end), the
sliding intervals they delimit, and the compiled core's array form of them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

__all__ = [
    "KIND_CODES",
    "Event",
    "EventKind",
    "EventTable",
    "SlidingInterval",
    "event_columns",
    "join_events",
    "sliding_intervals",
    "switch_counts",
]


class EventKind(StrEnum):
    """What happened at an event."""

    SWITCH = "switch"
    """A wheel crossed a switching angle into the next contact sector."""
    SLIDE_START = "slide_start"
    """A wheel reached an attractive switching angle and began to slide on it."""
    SLIDE_END = "slide_end"
    """A sliding wheel's equivalent radius reached ``D_in`` or ``D_out`` and it left."""


@dataclass(frozen=True)
class Event:
    """One discrete event of the detailed model.

    Attributes
    ----------
    time : float
        Event time [s].
    wheel : int
        Wheel number, 1-based.
    kind : str
        ``"switch"``, ``"slide_start"`` or ``"slide_end"`` (:class:`EventKind` values).
    angle : float
        The switching angle ``phi_i`` is on [rad].
    radius_before, radius_after : float
        Contact radius of the wheel just before and after [m] (the equivalent radius ``L*``
        on the sliding side).
    mode_before, mode_after : int
        Table I mode before and after (0 while any wheel slides).
    """

    time: float
    wheel: int
    kind: str
    angle: float
    radius_before: float
    radius_after: float
    mode_before: int
    mode_after: int


@dataclass(frozen=True)
class SlidingInterval:
    """A wheel held on a switching angle with its equivalent radius (docs/model.md §6).

    Attributes
    ----------
    wheel : int
        Wheel number, 1-based.
    start, end : float
        Start and end time [s] (``end`` is ``t_final`` if it was still sliding).
    angle : float
        The switching angle [rad].
    """

    wheel: int
    start: float
    end: float
    angle: float

    @property
    def duration(self) -> float:
        """Length of the interval [s]."""
        return self.end - self.start


#: the kinds in the order of the compiled core's kind codes (0, 1, 2)
KIND_CODES = (EventKind.SWITCH.value, EventKind.SLIDE_START.value, EventKind.SLIDE_END.value)


class EventTable(Sequence[Event]):
    """The events of a compiled run as one array, :class:`Event` objects built on first use.

    A tuple of events to every reader (length, indexing, iteration, equality); the counts
    and intervals a sweep needs are read from the array without building an object per event.

    Parameters
    ----------
    rows : ndarray, shape (K, 8)
        ``time, wheel, kind code (KIND_CODES), angle, radius_before, radius_after,
        mode_before, mode_after`` per event.
    """

    __slots__ = ("_events", "rows")

    def __init__(self, rows: np.ndarray) -> None:
        self.rows = np.array(rows, dtype=float).reshape(-1, 8)
        self.rows.setflags(write=False)
        self._events: tuple[Event, ...] | None = None

    def _all(self) -> tuple[Event, ...]:
        if self._events is None:
            new, set_dict, out = object.__new__, object.__setattr__, []
            for t, w, k, angle, r0, r1, m0, m1 in self.rows.tolist():
                e = new(Event)
                values = (t, int(w), KIND_CODES[int(k)], angle, r0, r1, int(m0), int(m1))
                set_dict(e, "__dict__", dict(zip(_EVENT_FIELDS, values, strict=True)))
                out.append(e)
            self._events = tuple(out)
        return self._events

    def __len__(self) -> int:
        return self.rows.shape[0]

    def __getitem__(self, index: Any) -> Any:
        return self._all()[index]

    def __iter__(self) -> Any:
        return iter(self._all())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, EventTable):
            return bool(np.array_equal(self.rows, other.rows))
        return isinstance(other, tuple | list) and tuple(self._all()) == tuple(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"EventTable({len(self)} events)"


_EVENT_FIELDS = tuple(Event.__dataclass_fields__)


def event_columns(events: Sequence[Event]) -> np.ndarray:
    """``(time, wheel, kind code, angle)`` per event, from either representation.

    Parameters
    ----------
    events : sequence of Event or EventTable
        The events (an :class:`EventTable`'s array is used as it is; a tuple's objects are
        read once).

    Returns
    -------
    ndarray, shape (K, 4)
        One row per event; the kind as its index in :data:`KIND_CODES`.

    Examples
    --------
    >>> from omni_analysis.simulation.events import Event, event_columns
    >>> event_columns([Event(0.1, 2, "slide_end", 0.5, 0.25, 0.3, 0, 6)]).tolist()
    [[0.1, 2.0, 2.0, 0.5]]
    """
    if isinstance(events, EventTable):
        return events.rows[:, :4]
    cols = [(e.time, e.wheel, KIND_CODES.index(e.kind), e.angle) for e in events]
    return np.array(cols, dtype=float).reshape(-1, 4)


def switch_counts(events: Sequence[Event], n_wheels: int) -> tuple[int, ...]:
    """Number of ``"switch"`` events of each wheel, from either representation of events.

    Parameters
    ----------
    events : sequence of Event or EventTable
        The events.
    n_wheels : int
        Number of wheels N.

    Returns
    -------
    tuple of int
        One count per wheel.

    Examples
    --------
    >>> from omni_analysis.simulation.events import Event, EventTable, switch_counts
    >>> e = Event(0.1, 2, "switch", 0.52, 0.2, 0.3, 1, 3)
    >>> switch_counts([e, e], n_wheels=3)
    (0, 2, 0)
    >>> switch_counts(EventTable([[0.1, 2, 0, 0.52, 0.2, 0.3, 1, 3]]), n_wheels=3)
    (0, 1, 0)
    """
    cols = event_columns(events)
    wheels = cols[cols[:, 2] == 0, 1].astype(int) - 1
    return tuple(int(c) for c in np.bincount(wheels, minlength=n_wheels))


def sliding_intervals(events: Sequence[Event], t_final: float) -> tuple[SlidingInterval, ...]:
    """The sliding intervals the events delimit, in order of their start.

    Parameters
    ----------
    events : sequence of Event or EventTable
        The events, in time order.
    t_final : float
        The end of a slide still going at the last event [s].

    Returns
    -------
    tuple of SlidingInterval
        The intervals.

    Examples
    --------
    >>> from omni_analysis.simulation.events import Event, sliding_intervals
    >>> start = Event(1.0, 1, "slide_start", 0.5, 0.2, 0.25, 2, 0)
    >>> end = Event(1.5, 1, "slide_end", 0.5, 0.25, 0.3, 0, 6)
    >>> [(s.wheel, s.start, s.duration) for s in sliding_intervals([start, end], t_final=3.0)]
    [(1, 1.0, 0.5)]
    >>> sliding_intervals([start], t_final=3.0)[0].end  # still sliding at the end
    3.0
    """
    cols = event_columns(events)
    picked = cols[cols[:, 2] != 0].tolist()  # the slide rows alone
    open_: dict[int, tuple[float, float]] = {}
    out: list[SlidingInterval] = []
    for t, w, k, angle in picked:
        wheel, kind = int(w), KIND_CODES[int(k)]
        if kind == EventKind.SLIDE_START.value:
            open_[wheel] = (t, angle)
        elif kind == EventKind.SLIDE_END.value and wheel in open_:
            start, at = open_.pop(wheel)
            out.append(SlidingInterval(wheel, start, t, at))
    out += [SlidingInterval(w, t, t_final, a) for w, (t, a) in open_.items()]
    return tuple(sorted(out, key=lambda s: (s.start, s.wheel)))


def join_events(pieces: Sequence[tuple[float, Sequence[Event]]]) -> tuple[Event, ...]:
    """The events of runs that continue one another, as the events of one run.

    A wheel that slides across a seam keeps one sliding interval: the restart's
    ``slide_start`` at the seam, on the angle the wheel was already sliding on, is dropped.

    Parameters
    ----------
    pieces : sequence of (float, sequence of Event)
        Each run's start time [s] and its events, in time order.

    Returns
    -------
    tuple of Event
        The merged events.

    Examples
    --------
    A wheel sliding when the first run stops at 2 s is found sliding again by the restart:

    >>> from omni_analysis.simulation.events import Event, join_events
    >>> first = [Event(1.0, 1, "slide_start", 0.5, 0.2, 0.25, 2, 0)]
    >>> second = [Event(2.0, 1, "slide_start", 0.5, 0.25, 0.25, 0, 0),
    ...           Event(2.4, 1, "slide_end", 0.5, 0.25, 0.3, 0, 6)]
    >>> [(e.time, e.kind) for e in join_events([(0.0, first), (2.0, second)])]
    [(1.0, 'slide_start'), (2.4, 'slide_end')]
    """
    events: list[Event] = []
    sliding_now: dict[int, float] = {}  # wheel -> angle of a slide not ended yet
    for k, (t0, part) in enumerate(pieces):
        for e in part:
            if (
                k > 0
                and e.kind == EventKind.SLIDE_START.value
                and e.time == t0
                and sliding_now.get(e.wheel) == e.angle
            ):
                continue  # the restart re-detects a slide that goes on across the seam
            events.append(e)
            if e.kind == EventKind.SLIDE_START.value:
                sliding_now[e.wheel] = e.angle
            elif e.kind == EventKind.SLIDE_END.value:
                sliding_now.pop(e.wheel, None)
    return tuple(events)
