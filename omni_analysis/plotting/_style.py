"""The figures' shared layout: axes and log-axis labels (private to the plotting layer)."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogFormatter

__all__ = ["axes_for", "plain_log_labels"]


def axes_for(
    ax: Axes | Sequence[Axes] | None, n: int, title: str, size: tuple[float, float]
) -> tuple[Figure, list[Axes]]:
    if ax is None:
        fig = Figure(figsize=size, layout="constrained")
        axes = list(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
        fig.suptitle(title)
        return fig, axes
    axes = [ax] if isinstance(ax, Axes) else list(ax)
    if len(axes) != n:
        raise ValueError(f"this figure needs {n} axes; got {len(axes)}")
    fig = axes[0].get_figure()
    assert isinstance(fig, Figure)
    return fig, axes


def plain_log_labels(axis: Axis) -> None:
    """Label a log-scaled axis with plain numbers (``0.01``, ``1``, ``100``).

    As readable as powers of ten, and without the mathtext that matplotlib's default log
    labels need (its parser is the slowest part of drawing such a figure). Minor ticks are
    labelled, as by default, only when the axis spans few decades.
    """
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(LogFormatter(labelOnlyBase=False))
