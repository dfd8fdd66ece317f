"""Figure of the perturbation g(t) of eq. (12) and its worst-case bound: ``trace.plot()``."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.perturbation import PerturbationStudy
from ._registry import draws
from ._style import axes_for as _axes
from ._style import legend_below, legend_right

__all__ = ["perturbation_figure"]


@draws(PerturbationStudy, "perturbation")
def perturbation_figure(
    trace: PerturbationStudy, *, ax: Sequence[Axes] | None = None, title: str = ""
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
    axes[0].plot(
        t, trace.norm, color="#0072B2", ls="-", lw=0.8, label="‖g(t)‖ (detailed − average)"
    )
    axes[0].plot(
        t,
        trace.bound,
        color="#D55E00",
        lw=1.2,
        ls="--",
        label="worst-case bound over modes and sliding radii",
    )
    axes[0].set_ylabel("‖g‖ [m/s², rad/s²]")
    labels = ["g_x [m/s²]", "g_y [m/s²]", "g_θ [rad/s²]"]
    for k in range(3):
        axes[1].plot(t, trace.g[k], lw=0.8, label=labels[k])
    axes[1].set_ylabel("g per component\n[m/s², rad/s²]")
    axes[1].set_xlabel("time t [s]")
    legend_right(axes[1])
    legend_below(fig, axes[:1], ncols=2)
    return fig
