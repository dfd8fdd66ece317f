"""Figures of the switching analysis: ``analysis.plot("modes" | "dwell")`` of a
:class:`SwitchingStudy` and ``study.plot()`` of a :class:`SwitchesPerTurnStudy`."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.switching import SwitchesPerTurnStudy, SwitchingStudy
from ._registry import draws
from ._style import axes_for as _axes
from ._style import legend_below

__all__ = ["dwell_histogram", "mode_sequence", "switching_frequency"]


@draws(SwitchingStudy, "modes")
def mode_sequence(
    analysis: SwitchingStudy, *, ax: Axes | None = None, t_max: float | None = None
) -> Figure:
    """The active Table I mode against time (0 while a wheel slides).

    Parameters
    ----------
    analysis : SwitchingStudy
        The case.
    ax : Axes, optional
        Where to draw; default a new figure.
    t_max : float, optional
        Last time to draw [s].

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    title = f"Active subsystem (Table I mode) against time, {analysis.name}"
    fig, (a,) = _axes(ax, 1, title, (9, 3.4))
    t, m = [], []
    for start, end, mode in analysis.mode_sequence:
        if t_max is not None and start > t_max:
            break
        t += [start, end]
        m += [mode, mode]
    a.plot(t, m, color="#0072B2", ls="-", lw=1.0)
    a.set_yticks(range(0, max(analysis.modes_visited) + 1))
    a.set_xlabel("time t [s]")
    a.set_ylabel("Table I mode [-]\n(0: a wheel slides)")
    return fig


@draws(SwitchingStudy, "dwell")
def dwell_histogram(analysis: SwitchingStudy, *, ax: Axes | None = None) -> Figure:
    """Histogram of the dwell times between subsystem changes.

    Parameters
    ----------
    analysis : SwitchingStudy
        The case.
    ax : Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, (a,) = _axes(ax, 1, f"Dwell times between subsystem changes, {analysis.name}", (7, 4))
    d = analysis.dwell_times * 1e3
    a.hist(d, bins=40, color="#0072B2", alpha=0.8, label=f"{d.size} intervals")
    median = float(np.median(d))
    a.axvline(median, color="#D55E00", ls="--", label=f"median {median:.0f} ms")
    a.set_xlabel("dwell time between subsystem changes [ms]")
    a.set_ylabel("intervals [-]")
    legend_below(fig, [a], ncols=2)
    return fig


@draws(SwitchesPerTurnStudy, "frequency")
def switching_frequency(study: SwitchesPerTurnStudy, *, ax: Axes | None = None) -> Figure:
    """Remark 1: subsystem switching frequency against switches per wheel turn.

    Parameters
    ----------
    study : SwitchesPerTurnStudy
        The comparison.
    ax : Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, (a,) = _axes(ax, 1, "Switch-wheel mechanisms: switching frequency", (7, 4.4))
    k = np.array(study.switches_per_turn)
    a.plot(
        k, study.subsystem_frequency, marker="o", label="simulated: subsystem changes (all events)"
    )
    a.plot(
        k,
        study.switch_counts.sum(axis=1) / study.t_final,
        marker="^",
        label="simulated: contact switches, all wheels",
    )
    a.plot(
        k,
        study.predicted_counts.sum(axis=1) / study.t_final,
        marker="s",
        label="predicted: Σ k |φ̇_i| / 2π along the reference",
    )
    a.set_xlabel("switches per wheel turn [-]")
    a.set_ylabel("switching frequency [Hz]")
    legend_below(fig, [a], ncols=1)
    return fig
