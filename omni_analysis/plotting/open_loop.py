"""Figures of the open-loop study (the paper's Figs. 6-10): ``study.plot(kind)``.

Kinds: ``"pose"`` (Fig. 6), ``"path"`` (Fig. 7), ``"velocity"`` (Fig. 8), ``"inputs"``
(Fig. 9) and ``"contact_radius"`` (Fig. 10), each the simulation figure of
:mod:`.simulation` with the average model (and the reference) overlaid.
"""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.open_loop import OpenLoopStudy
from ._registry import draws
from .simulation import path_figure, signals_figure

__all__ = [
    "contact_radius_figure",
    "inputs_figure",
    "path_in_plane_figure",
    "pose_figure",
    "velocity_figure",
]


@draws(OpenLoopStudy, "pose")
def pose_figure(study: OpenLoopStudy, *, ax: Sequence[Axes] | None = None) -> Figure:
    """Fig. 6: ``x``, ``y``, ``theta`` of both models and the reference against time.

    Parameters
    ----------
    study : OpenLoopStudy
        The case.
    ax : sequence of Axes, optional
        Where to draw (one per panel); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    return signals_figure(
        study.detailed,
        "pose",
        ax=ax,
        average=study.average,
        reference=study.reference,
        title=f"Fig. 6, pose of both models, {study.name}",
    )


@draws(OpenLoopStudy, "path")
def path_in_plane_figure(study: OpenLoopStudy, *, ax: Axes | None = None) -> Figure:
    """Fig. 7: the path in the plane, both models and the reference.

    Parameters
    ----------
    study : OpenLoopStudy
        The case.
    ax : Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    return path_figure(
        study.detailed,
        ax=ax,
        average=study.average,
        reference=study.reference,
        title=f"Fig. 7, path in the plane, {study.name}",
    )


@draws(OpenLoopStudy, "velocity")
def velocity_figure(study: OpenLoopStudy, *, ax: Sequence[Axes] | None = None) -> Figure:
    """Fig. 8: moving-frame velocities ``vx``, ``vy``, ``omega`` of both models.

    Parameters
    ----------
    study : OpenLoopStudy
        The case.
    ax : sequence of Axes, optional
        Where to draw (one per panel); default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    return signals_figure(
        study.detailed,
        "velocity",
        ax=ax,
        average=study.average,
        title=f"Fig. 8, velocity in the moving frame, {study.name}",
    )


@draws(OpenLoopStudy, "inputs")
def inputs_figure(study: OpenLoopStudy, *, ax: Axes | None = None) -> Figure:
    """Fig. 9: the motor voltages (the average model's inverse dynamics).

    Parameters
    ----------
    study : OpenLoopStudy
        The case.
    ax : Axes, optional
        Where to draw; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    return signals_figure(
        study.average,
        "inputs",
        ax=ax,
        events=False,
        sliding=False,
        title=f"Fig. 9, motor voltages (the average model's inverse dynamics), {study.name}",
    )


@draws(OpenLoopStudy, "contact_radius")
def contact_radius_figure(
    study: OpenLoopStudy, *, ax: Axes | None = None, t_max: float | None = None
) -> Figure:
    """Fig. 10: each wheel's contact radius in its own lane, sliding shaded.

    Parameters
    ----------
    study : OpenLoopStudy
        The case.
    ax : Axes, optional
        Where to draw; default a new figure.
    t_max : float, optional
        Last time to show [s].

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    return signals_figure(
        study.detailed,
        "radii",
        ax=ax,
        events=False,
        t_max=t_max,
        title=f"Fig. 10, contact radius of each wheel (switching signal), {study.name}",
    )
