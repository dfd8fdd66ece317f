"""Figures of the switching analysis: the mode sequence, dwell times, switches per turn."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.switching import SwitchesPerTurnStudy, SwitchingStudy
from ._style import axes_for as _axes

__all__ = ["plot_dwell_histogram", "plot_mode_sequence", "plot_switches_per_turn"]


def plot_mode_sequence(
    analysis: SwitchingStudy, ax: Axes | None = None, *, t_max: float | None = None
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
    fig, (a,) = _axes(ax, 1, f"Active subsystem, {analysis.name}", (9, 3.2))
    t, m = [], []
    for start, end, mode in analysis.mode_sequence:
        if t_max is not None and start > t_max:
            break
        t += [start, end]
        m += [mode, mode]
    a.plot(t, m, color="C0", lw=1.0, label="mode (0: a wheel sliding)")
    a.set_yticks(range(0, max(analysis.modes_visited) + 1))
    a.set_xlabel("time t [s]")
    a.set_ylabel("Table I mode [-]")
    a.grid(alpha=0.3)
    a.legend(loc="upper right", fontsize="small")
    return fig


def plot_dwell_histogram(analysis: SwitchingStudy, ax: Axes | None = None) -> Figure:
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
    a.hist(d, bins=40, color="C0", alpha=0.8, label=f"{d.size} intervals")
    a.axvline(float(np.median(d)), color="C3", ls="--", label=f"median {np.median(d):.0f} ms")
    a.set_xlabel("dwell time [ms]")
    a.set_ylabel("count [-]")
    a.grid(alpha=0.3)
    a.legend(loc="upper right")
    return fig


def plot_switches_per_turn(study: SwitchesPerTurnStudy, ax: Axes | None = None) -> Figure:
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
    fig, (a,) = _axes(ax, 1, "Switch-wheel mechanisms: switching frequency", (7, 4))
    k = np.array(study.switches_per_turn)
    a.plot(k, study.subsystem_frequency, "o-", label="simulated: subsystem changes (all events)")
    a.plot(
        k,
        study.switch_counts.sum(axis=1) / study.t_final,
        "^-",
        label="simulated: contact switches, all wheels",
    )
    a.plot(
        k,
        study.predicted_counts.sum(axis=1) / study.t_final,
        "s--",
        label="predicted: Σ k |φ̇_i| / 2π along the reference",
    )
    a.set_xlabel("switches per wheel turn [-]")
    a.set_ylabel("switching frequency [Hz]")
    a.grid(alpha=0.3)
    a.legend(loc="upper left")
    return fig
