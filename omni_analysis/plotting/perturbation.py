"""Figures of the perturbation g(t) of eq. (12) and its worst-case bound."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.perturbation import PerturbationStudy
from ._style import axes_for as _axes

__all__ = ["plot_perturbation"]


def plot_perturbation(
    trace: PerturbationStudy, ax: Sequence[Axes] | None = None, *, title: str = ""
) -> Figure:
    """``||g(t)||`` with the worst-case bound, and ``g`` per component.

    Parameters
    ----------
    trace : PerturbationStudy
        The trace to draw.
    ax : sequence of two Axes, optional
        Where to draw; default a new figure.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    fig, axes = _axes(ax, 2, title or "Perturbation g(t) of eq. (12)", (9, 6))
    t = trace.time
    axes[0].plot(t, trace.norm, color="C0", lw=0.8, label="‖g(t)‖ (detailed − average)")
    axes[0].plot(
        t,
        trace.bound,
        color="C3",
        lw=1.2,
        ls="--",
        label="worst-case bound over modes and sliding radii",
    )
    axes[0].set_ylabel("‖g‖ [mixed: m/s², rad/s²]")
    axes[0].legend(loc="upper right", fontsize="small")
    labels = ["g_x [m/s²]", "g_y [m/s²]", "g_θ [rad/s²]"]
    for k in range(3):
        axes[1].plot(t, trace.g[k], lw=0.8, label=labels[k])
    axes[1].set_ylabel("g components")
    axes[1].set_xlabel("time t [s]")
    axes[1].legend(loc="upper right", fontsize="small", ncols=3)
    for a in axes:
        a.grid(alpha=0.3)
    return fig
