"""Figures of the closed-loop study: pose errors and contact radii of each controller."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.closed_loop import CONTROLLERS, ClosedLoopStudy, pose_error
from ._style import axes_for as _axes
from ._style import plain_log_labels as _plain_log_labels

__all__ = ["plot_closed_loop_error", "plot_closed_loop_radii"]


def plot_closed_loop_error(
    study: ClosedLoopStudy, ax: Sequence[Axes] | None = None, *, timing: str = "sampled"
) -> Figure:
    """Position and heading error of the three against time (log scale).

    Parameters
    ----------
    study : ClosedLoopStudy
        The study.
    ax : sequence of two Axes, optional
        Where to draw.
    timing : str
        Which controller runs: ``"sampled"`` or ``"continuous"``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, axes = _axes(ax, 2, f"Tracking error, {study.name} ({timing} controllers)", (9, 5.4))
    for r in study.runs:
        if r.timing not in (timing, "open loop"):
            continue
        res = r.result
        e = pose_error(study.reference, res.time, res.states)
        pos = np.hypot(e[0], e[1])
        axes[0].semilogy(res.time, np.maximum(pos, 1e-12) * 1e3, lw=0.9, label=r.controller)
        axes[1].semilogy(res.time, np.maximum(np.abs(e[2]), 1e-12) * 1e3, lw=0.9)
    axes[0].set_ylabel("position error [mm]")
    axes[1].set_ylabel("heading error [mrad]")
    axes[1].set_xlabel("time t [s]")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    for a in axes:
        a.set_ylim(bottom=1e-3)  # below a micrometre (microradian) is round-off here
        a.grid(alpha=0.3, which="both")
        _plain_log_labels(a.yaxis)
    return fig


def plot_closed_loop_radii(
    study: ClosedLoopStudy,
    ax: Sequence[Axes] | None = None,
    *,
    timing: str = "sampled",
    t_max: float = 10.0,
) -> Figure:
    """The contact radius of each wheel under each of the three, over the first ``t_max`` s.

    Parameters
    ----------
    study : ClosedLoopStudy
        The study.
    ax : sequence of three Axes, optional
        Where to draw.
    timing : str
        Which controller runs: ``"sampled"`` or ``"continuous"``.
    t_max : float
        End of the window [s].

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, axes = _axes(ax, 3, f"Contact radii, {study.name} ({timing} controllers)", (9, 7.6))
    runs = [
        r for r in study.runs if r.timing in (timing, "open loop") and r.controller in CONTROLLERS
    ]
    for a, r in zip(axes, runs, strict=True):
        res = r.result
        m = res.time <= t_max
        for i in range(res.contact_radius.shape[0]):
            a.plot(res.time[m], res.contact_radius[i, m] * 1e3, lw=0.8, label=f"L{i + 1}")
        a.set_ylabel(f"{r.controller}\nL [mm]", fontsize="small")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    axes[-1].set_xlabel("time t [s]")
    for a in axes:
        a.grid(alpha=0.3)
    return fig
