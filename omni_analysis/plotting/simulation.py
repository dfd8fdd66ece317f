"""Figures of one simulation: chosen signals against time, and the path in the plane.

``res.plot(signals)`` draws here. Signals are named as the systems name them (``"x"``,
``"omega"``, ``"phi2"``, ``"u1"``, ``"L3"``, ``"mode"``) or by group: ``"pose"`` (x, y, θ),
``"velocity"`` (v_x, v_y, ω), ``"angles"`` (the shaft angles), ``"inputs"`` (every motor
voltage on one panel) and ``"radii"`` (every wheel's contact radius, one lane per wheel, so
the square waves never overlap).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..model.references import Reference
from ..simulation.results import SimulationResult
from ._registry import draws
from ._style import RADIUS_COLORS, axes_for, legend_below, legend_right

__all__ = ["DEFAULT_SIGNALS", "draw_lanes", "path_figure", "signals_figure"]

#: What ``res.plot()`` draws when no signals are named.
DEFAULT_SIGNALS = ("pose", "velocity", "inputs", "radii")

_UNITS = {"x": "m", "y": "m", "theta": "rad", "vx": "m/s", "vy": "m/s", "omega": "rad/s"}
_SYMBOLS = {"theta": "θ", "vx": "v_x", "vy": "v_y", "omega": "ω"}
_GROUPS = {"pose": ("x", "y", "theta"), "velocity": ("vx", "vy", "omega")}
_AVERAGE_STYLE = dict(color="#E69F00", ls="--", lw=1.2)
_REFERENCE_STYLE = dict(color="0.55", ls=":", lw=2.0)


@dataclass(frozen=True)
class _Panel:
    """One axes: its signals (names of the result) and its y label."""

    names: tuple[str, ...]
    ylabel: str
    lanes: bool = False  # the radii, one lane per wheel


def _panels(res: SimulationResult, signals: Sequence[str]) -> list[_Panel]:
    N = res.params.n_wheels
    states = res.state_labels
    inputs = [f"u{i + 1}" for i in range(N)]
    radii = [f"L{i + 1}" for i in range(N)]
    panels: list[_Panel] = []
    for s in signals:
        if s in _GROUPS:
            panels += [_Panel((n,), _label(n)) for n in _GROUPS[s]]
        elif s == "angles":
            panels.append(_Panel(tuple(states[6:]), "shaft angle φ_i [rad]"))
        elif s == "inputs":
            panels.append(_Panel(tuple(inputs), "motor voltage u_i [V]"))
        elif s == "radii":
            panels.append(_Panel(tuple(radii), "contact radius, per wheel", lanes=True))
        elif s in states:
            panels.append(_Panel((s,), _label(s) if s in _UNITS else f"{s} [rad]"))
        elif s in inputs:
            panels.append(_Panel((s,), f"{s} [V]"))
        elif s in radii:
            panels.append(_Panel((s,), f"{s} [mm]"))
        elif s == "mode":
            panels.append(_Panel(("mode",), "Table I mode [-]\n(0: a wheel slides)"))
        else:
            known = [*_GROUPS, "angles", "inputs", "radii", "mode", *states, *inputs, *radii]
            raise ValueError(f"signals: unknown signal {s!r}; expected among {known}")
    return panels


def _check_overlays(reference: object, average: object) -> None:
    """The runs drawn over a result: a Reference and a SimulationResult, or None."""
    if average is not None and not isinstance(average, SimulationResult):
        raise ValueError(f"average must be a SimulationResult; got {type(average).__name__}")
    if reference is not None and not isinstance(reference, Reference):
        raise ValueError(f"reference must be a Reference; got {type(reference).__name__}")


def _label(name: str) -> str:
    return f"{_SYMBOLS.get(name, name)} [{_UNITS[name]}]"


def _values(res: SimulationResult, name: str) -> np.ndarray:
    """A named signal on the result's time grid (radii in mm)."""
    if name == "mode":
        return res.mode.astype(float)
    if name.startswith("u") and name[1:].isdigit():
        return res.inputs[int(name[1:]) - 1]
    if name.startswith("L") and name[1:].isdigit():
        return res.contact_radius[int(name[1:]) - 1] * 1e3
    return res.state(name)


def _reference_values(ref: Reference, name: str, t: np.ndarray) -> np.ndarray | None:
    if name in ("x", "y", "theta"):
        return ref.pose(t)[("x", "y", "theta").index(name)]
    if name in ("vx", "vy", "omega"):
        return ref.body_velocity(t)[("vx", "vy", "omega").index(name)]
    return None


def _mark_events(a: Axes, res: SimulationResult, sliding: np.ndarray | None, events: bool) -> None:
    if sliding is not None and sliding.any():
        a.fill_between(
            res.time,
            0,
            1,
            where=sliding.any(axis=0),
            transform=a.get_xaxis_transform(),
            color=RADIUS_COLORS["sliding"],
            alpha=0.18,
            lw=0,
            label="a wheel sliding",
        )
    if events:
        t = np.array([e.time for e in res.events_of("switch")])
        if t.size:
            a.plot(
                t,
                np.full(t.size, 0.97),
                "|",
                transform=a.get_xaxis_transform(),
                color="0.25",
                ms=4,
                mew=0.6,
                ls="none",
                label="contact switch (any wheel)",
            )


def draw_lanes(a: Axes, res: SimulationResult, *, t_max: float | None = None) -> None:
    """Each wheel's radius in its own lane: ``D_in`` at the lane's foot, ``D_out`` at its top.

    Parameters
    ----------
    a : Axes
        Where to draw.
    res : SimulationResult
        The run.
    t_max : float, optional
        Last time to show [s].

    Returns
    -------
    None
    """
    p = res.params
    N = p.n_wheels
    span = p.D_out - p.D_in
    end = res.t_final if t_max is None else min(t_max, res.t_final)
    keep = res.time <= end
    for i in range(N):
        base = N - 1 - i  # wheel 1 on top
        lane = base + 0.8 * (res.contact_radius[i, keep] - p.D_in) / span
        a.plot(res.time[keep], lane, color="#0072B2", ls="-", lw=0.9, label=_name(res))
        a.axhline(base + 0.4, label="average model", **_AVERAGE_STYLE)
    a.set_yticks(
        [N - 1 - i + 0.4 for i in range(N)], [f"wheel {i + 1}" for i in range(N)], fontsize=8
    )
    a.set_ylim(-0.15, N - 0.05)
    a.set_ylabel(
        f"contact radius\n(low: D_in {p.D_in * 1e3:g} mm,\nhigh: D_out {p.D_out * 1e3:g} mm)",
        fontsize=8,
    )
    a.grid(False, axis="y")
    a.set_xlim(res.t0, end)


@draws(SimulationResult, "signals")
def signals_figure(
    res: SimulationResult,
    signals: Sequence[str] | str | None = None,
    *,
    ax: Axes | Sequence[Axes] | None = None,
    events: bool = True,
    sliding: bool = True,
    reference: Reference | None = None,
    average: SimulationResult | None = None,
    t_max: float | None = None,
    title: str | None = None,
) -> Figure:
    """The chosen signals against time, one panel each (see :meth:`SimulationResult.plot`).

    Parameters
    ----------
    res : SimulationResult
        The run.
    signals : sequence of str or str, optional
        Signal names or groups (``"pose"``, ``"velocity"``, ``"angles"``, ``"inputs"``,
        ``"radii"``); default :data:`DEFAULT_SIGNALS`.
    ax : Axes or sequence of Axes, optional
        Where to draw (one per panel); default a new figure.
    events : bool
        Mark each contact switch with a tick along the panels' top.
    sliding : bool
        Shade where a wheel slides.
    reference : Reference, optional
        Overlay its pose and moving-frame velocity.
    average : SimulationResult, optional
        Overlay this run (dashed).
    t_max : float, optional
        Last time to show [s].
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    if isinstance(signals, str):
        signals = [signals]
    panels = _panels(res, DEFAULT_SIGNALS if signals is None else list(signals))
    if not panels:
        raise ValueError("signals: name at least one signal")
    _check_overlays(reference, average)
    height = sum(1.9 if p.lanes else 1.35 for p in panels) + 1.2
    end = res.t_final if t_max is None else min(float(t_max), res.t_final)
    title = title or f"Simulation of the {_name(res)}, {res.t0:g}–{end:g} s"
    fig, axes = axes_for(ax, len(panels), title, (8.0, height))
    mask = res.sliding_flags() if sliding else None
    if mask is not None:
        mask[:, res.time > end] = False  # nothing to shade (nor list) beyond the window
    for a, panel in zip(axes, panels, strict=True):
        if panel.lanes:
            draw_lanes(a, res)
        else:
            _draw_panel(a, res, panel, reference, average)
        _mark_events(a, res, mask, events)
        a.set_xlim(res.t0, end)
    axes[-1].set_xlabel("time t [s]")
    legend_below(fig, axes)
    return fig


def _draw_panel(
    a: Axes,
    res: SimulationResult,
    panel: _Panel,
    reference: Reference | None,
    average: SimulationResult | None,
) -> None:
    if len(panel.names) > 1:  # a signal per wheel: the palette tells them apart
        for name in panel.names:
            a.plot(res.time, _values(res, name), lw=1.0, label=name)
        a.set_ylabel(panel.ylabel)
        legend_right(a)  # its own legend: the palette here tells wheels apart, not models
        return
    (name,) = panel.names
    a.plot(res.time, _values(res, name), color="#0072B2", ls="-", lw=1.0, label=_name(res))
    if average is not None:
        a.plot(average.time, _values(average, name), label="average model", **_AVERAGE_STYLE)
    ref = None if reference is None else _reference_values(reference, name, res.time)
    if ref is not None:
        a.plot(res.time, ref, label="reference", **_REFERENCE_STYLE)
    a.set_ylabel(panel.ylabel)


def _name(res: SimulationResult) -> str:
    """The model's name in a legend: ``detailed (switched) model``, ``mode 3 model``."""
    if res.model == "detailed":
        return "detailed (switched) model"
    return f"{res.model.replace(':', ' ')} model"


@draws(SimulationResult, "path")
def path_figure(
    res: SimulationResult,
    *,
    ax: Axes | None = None,
    reference: Reference | None = None,
    average: SimulationResult | None = None,
    title: str | None = None,
) -> Figure:
    """The path in the plane, with the reference and the average model's when given.

    Parameters
    ----------
    res : SimulationResult
        The run.
    ax : Axes, optional
        Where to draw; default a new figure.
    reference : Reference, optional
        Its path, dotted.
    average : SimulationResult, optional
        This run's path, dashed.
    title : str, optional
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    _check_overlays(reference, average)
    fig, (a,) = axes_for(ax, 1, title or f"Path in the plane, {_name(res)}", (6.0, 6.4))
    if reference is not None:
        pose = reference.pose(np.linspace(res.t0, res.t_final, 721))
        a.plot(pose[0], pose[1], label="reference", **_REFERENCE_STYLE)
    a.plot(res.states[0], res.states[1], color="#0072B2", ls="-", lw=1.2, label=_name(res))
    if average is not None:
        a.plot(average.states[0], average.states[1], label="average model", **_AVERAGE_STYLE)
    a.plot(res.states[0, :1], res.states[1, :1], "ko", ls="none", label="start")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_aspect("equal", adjustable="datalim")
    legend_below(fig, [a])
    return fig
