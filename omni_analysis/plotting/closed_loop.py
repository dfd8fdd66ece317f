"""Figures of the closed-loop study: ``study.plot("error" | "radii")``, the pose errors and
the contact radii under each controller."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.closed_loop import CONTROLLERS, ClosedLoopStudy, pose_error
from ._registry import draws
from ._style import axes_for as _axes
from ._style import legend_below
from ._style import plain_log_labels as _plain_log_labels
from .simulation import draw_lanes

__all__ = ["error_figure", "radii_figure"]


@draws(ClosedLoopStudy, "error")
def error_figure(
    study: ClosedLoopStudy, *, ax: Sequence[Axes] | None = None, timing: str = "sampled"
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
        axes[1].semilogy(
            res.time, np.maximum(np.abs(e[2]), 1e-12) * 1e3, lw=0.9, label=r.controller
        )
    axes[0].set_ylabel("position error [mm]")
    axes[1].set_ylabel("heading error [mrad]")
    axes[1].set_xlabel("time t [s]")
    for a in axes:
        a.set_ylim(bottom=1e-3)  # below a micrometre (microradian) is round-off here
        a.grid(alpha=0.3, which="both")
        _plain_log_labels(a.yaxis)
    legend_below(fig, axes, ncols=3)
    return fig


@draws(ClosedLoopStudy, "radii")
def radii_figure(
    study: ClosedLoopStudy,
    *,
    ax: Sequence[Axes] | None = None,
    timing: str = "sampled",
    t_max: float = 10.0,
) -> Figure:
    """The contact radius of each wheel under each of the three, over the first ``t_max`` s:
    one panel per controller, one lane per wheel.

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
    fig, axes = _axes(ax, 3, f"Contact radii, {study.name} ({timing} controllers)", (9, 8.2))
    runs = [
        r for r in study.runs if r.timing in (timing, "open loop") and r.controller in CONTROLLERS
    ]
    for a, r in zip(axes, runs, strict=True):
        draw_lanes(a, r.result, t_max=t_max)
        a.set_title(r.controller, fontsize=9, loc="left")
    axes[-1].set_xlabel("time t [s]")
    legend_below(fig, axes, ncols=2)
    return fig
