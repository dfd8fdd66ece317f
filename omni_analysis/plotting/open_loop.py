"""Figures of the open-loop study (the paper's Figs. 6-10), for people.

Every function takes ``ax=`` (one axes, or a sequence for multi-panel figures) or makes its
own :class:`matplotlib.figure.Figure`, and returns the figure. The library never calls
``plt.show()`` and needs no display.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..simulation.results import sample
from ..studies.open_loop import OpenLoopStudy
from ._style import axes_for as _axes

__all__ = [
    "plot_contact_radius",
    "plot_inputs",
    "plot_path",
    "plot_pose",
    "plot_velocity",
]

_DET: dict[str, Any] = dict(color="C0", lw=1.2, label="detailed (switched) model")
_AVG: dict[str, Any] = dict(color="C1", lw=1.2, ls="--", label="average model")


def plot_pose(study: OpenLoopStudy, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """Fig. 6: ``x``, ``y``, ``theta`` of both models against time.

    Parameters
    ----------
    study : OpenLoopStudy
        The study to draw.
    ax : Axes or sequence of Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, axes = _axes(ax, 3, f"Pose of both models, {study.name}", (8, 7))
    t = study.timepts
    Xd, Xa = sample(study.detailed, t), sample(study.average, t)
    _both_models(axes, (t, Xd[:3]), (t, Xa[:3]), ["x [m]", "y [m]", "θ [rad]"])
    return fig


def _both_models(
    axes: list[Axes],
    det: tuple[np.ndarray, np.ndarray],
    avg: tuple[np.ndarray, np.ndarray],
    labels: list[str],
) -> None:
    for k, a in enumerate(axes):
        a.plot(det[0], det[1][k], **_DET)
        a.plot(avg[0], avg[1][k], **_AVG)
        a.set_ylabel(labels[k])
        a.grid(alpha=0.3)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time t [s]")


def plot_path(study: OpenLoopStudy, ax: Axes | None = None) -> Figure:
    """Fig. 7: the path in the plane, both models and the reference.

    Parameters
    ----------
    study : OpenLoopStudy
        The study to draw.
    ax : Axes or sequence of Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, (a,) = _axes(ax, 1, f"Path in the plane, {study.name}", (6, 6))
    t = study.timepts
    Xd, Xa = sample(study.detailed, t), sample(study.average, t)
    ref = study.reference.pose(t)
    a.plot(ref[0], ref[1], color="0.6", lw=3, alpha=0.5, label="reference")
    a.plot(Xd[0], Xd[1], **_DET)
    a.plot(Xa[0], Xa[1], **_AVG)
    a.plot(Xd[0, :1], Xd[1, :1], "ko", label="start")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(alpha=0.3)
    a.legend(loc="best")
    return fig


def plot_velocity(study: OpenLoopStudy, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """Fig. 8: moving-frame velocities ``vx``, ``vy``, ``omega`` of both models.

    Parameters
    ----------
    study : OpenLoopStudy
        The study to draw.
    ax : Axes or sequence of Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, axes = _axes(ax, 3, f"Velocity in the moving frame, {study.name}", (8, 7))
    d, avg = study.detailed, study.average
    _both_models(
        axes,
        (d.time, d.states[3:6]),
        (avg.time, avg.states[3:6]),
        ["v_x [m/s]", "v_y [m/s]", "ω [rad/s]"],
    )
    return fig


def plot_inputs(study: OpenLoopStudy, ax: Axes | None = None) -> Figure:
    """Fig. 9: the motor voltages (the average model's inverse dynamics).

    Parameters
    ----------
    study : OpenLoopStudy
        The study to draw.
    ax : Axes or sequence of Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, (a,) = _axes(ax, 1, f"Applied motor voltages, {study.name}", (8, 4))
    t = study.timepts
    U = study.average.inputs[:, np.isin(study.average.time, t)]
    for i in range(U.shape[0]):
        a.plot(t, U[i], lw=1.2, label=f"u{i + 1}")
    a.set_xlabel("time t [s]")
    a.set_ylabel("voltage [V]")
    a.grid(alpha=0.3)
    a.legend(loc="best")
    return fig


def plot_contact_radius(
    study: OpenLoopStudy, ax: Axes | Sequence[Axes] | None = None, *, t_max: float | None = None
) -> Figure:
    """Fig. 10: contact radius of each wheel (solid) and the average radius (dashed).

    Sliding intervals, where the radius is the equivalent ``L*``, are shaded.

    Parameters
    ----------
    study : OpenLoopStudy
        The study to draw.
    ax : sequence of Axes, optional
        One axes per wheel; default a new figure.
    t_max : float, optional
        Last time to draw [s].

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    d = study.detailed
    N = d.params.n_wheels
    fig, axes = _axes(ax, N, f"Contact radius (switching signal), {study.name}", (8, 1.8 * N + 1))
    keep = d.time <= (t_max if t_max is not None else d.t_final)
    for i, a in enumerate(axes):
        a.plot(
            d.time[keep],
            d.contact_radius[i, keep],
            color="C0",
            lw=1.0,
            label="contact radius L_i (detailed)",
        )
        a.axhline(d.params.L_average, color="C1", ls="--", lw=1.2, label="average radius L_a")
        first = True
        for s in d.sliding:
            if s.wheel == i + 1 and (t_max is None or s.start <= t_max):
                a.axvspan(
                    s.start,
                    s.end,
                    color="C3",
                    alpha=0.25,
                    label="sliding (L = L*)" if first else None,
                )
                first = False
        a.set_ylabel(f"L{i + 1} [m]")
        a.set_ylim(
            d.params.D_in - 0.15 * (d.params.D_out - d.params.D_in),
            d.params.D_out + 0.15 * (d.params.D_out - d.params.D_in),
        )
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time t [s]")
    return fig
