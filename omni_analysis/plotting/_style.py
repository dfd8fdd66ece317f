"""The figures' shared look: palette, line styles, legends off the data, axes and saving.

Private to the plotting layer. Every figure is drawn under :data:`RC` (one colour-blind-safe
palette, Okabe and Ito's, paired with line styles so a figure also reads in grey), puts its
legends outside the axes (:func:`legend_below`, :func:`legend_right`) and is saved by
:func:`save_figure` (150 dpi PNG or SVG, no timestamp, so files are reproducible).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

from cycler import cycler
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogFormatter

__all__ = [
    "COLORS",
    "DPI",
    "FORMATS",
    "RADIUS_COLORS",
    "RC",
    "adopt",
    "axes_for",
    "figure_bytes",
    "legend_below",
    "legend_right",
    "new_figure",
    "plain_log_labels",
    "save_figure",
]

#: Okabe and Ito's colour-blind-safe palette (blue, orange, green, vermillion, purple, sky
#: blue, yellow, black), in the order the lines take them.
COLORS = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")
#: Line styles paired with the colours, so two lines differ in more than hue.
LINESTYLES = ("-", "--", "-.", ":", "-", "--", "-.", ":")

#: The colours of a wheel's contact state, in every figure and the animation: on ``D_in``,
#: on ``D_out``, sliding on a switching angle at its equivalent radius ``L*``.
RADIUS_COLORS = {"D_in": "#0072B2", "D_out": "#E69F00", "sliding": "#D55E00"}

#: matplotlib settings every figure is drawn under (``matplotlib.rc_context(RC)``).
RC: dict[str, Any] = {
    "axes.prop_cycle": cycler(color=COLORS) + cycler(linestyle=LINESTYLES),
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "figure.titlesize": 11,
    "image.cmap": "viridis",
    "svg.hashsalt": "omni_analysis",  # the same ids in every run: reproducible SVG files
    "svg.fonttype": "none",  # text stays text
}

#: Resolution of PNG figures [dots per inch].
DPI = 150
#: The file formats :func:`save_figure` writes.
FORMATS = ("png", "svg")


def axes_for(
    ax: Axes | Sequence[Axes] | None, n: int, title: str, size: tuple[float, float]
) -> tuple[Figure, list[Axes]]:
    """The figure and ``n`` stacked axes to draw on: the caller's, or a new figure's.

    Parameters
    ----------
    ax : Axes, sequence of Axes or None
        The caller's axes (one, or ``n``), or None for a new figure.
    n : int
        Panels needed.
    title : str
        Title of a new figure.
    size : tuple of float
        Size of a new figure [in].

    Returns
    -------
    tuple
        The figure and its ``n`` axes.
    """
    if ax is None:
        fig = new_figure(size)
        axes = list(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
        fig.suptitle(title)
        return fig, axes
    axes = [ax] if isinstance(ax, Axes) else list(ax)
    if len(axes) != n or not all(isinstance(a, Axes) for a in axes):
        raise ValueError(f"ax: this figure needs {n} matplotlib Axes; got {len(axes)}")
    fig = axes[0].figure
    fig = getattr(fig, "figure", fig)  # a subfigure's root figure
    assert isinstance(fig, Figure)
    return fig, axes


#: the label of a figure the toolbox made (its legend goes below the panels)
_OWN = "omni_analysis"


def new_figure(size: tuple[float, float]) -> Figure:
    """A figure of the toolbox's own (constrained layout; its legend below the panels).

    Parameters
    ----------
    size : tuple of float
        Width and height [in].

    Returns
    -------
    Figure
        The figure.
    """
    fig = Figure(figsize=size, layout="constrained")
    fig.set_label(_OWN)
    return fig


def adopt(fig: Figure) -> Figure:
    """Make ``fig`` the toolbox's own: :func:`legend_below` then puts one legend below it.

    Parameters
    ----------
    fig : Figure
        A figure drawn on through ``ax=`` (whose panels each carry a legend beside them).

    Returns
    -------
    Figure
        ``fig``.
    """
    fig.set_label(_OWN)
    return fig


def legend_below(fig: Figure, axes: Sequence[Axes], *, ncols: int | None = None) -> None:
    """One legend for the figure, below its panels and off every axes.

    Collects the labelled artists of ``axes`` that carry no legend of their own (each label
    once). On a figure the caller made, with axes of their own, the legend goes beside the
    first axes instead.

    Parameters
    ----------
    fig : Figure
        The figure.
    axes : sequence of Axes
        The panels whose artists to list.
    ncols : int, optional
        Legend columns; default up to four.

    Returns
    -------
    None
    """
    handles, labels = [], []
    for a in axes:
        if a.get_legend() is not None:
            continue
        for h, label in zip(*a.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    if not labels:
        return
    if fig.get_label() != _OWN:  # the caller's axes: keep to the first one
        legend_right(axes[0], handles=handles, labels=labels)
        return
    fig.legend(handles, labels, loc="outside lower center", ncols=ncols or min(4, len(labels)))


def legend_right(ax: Axes, **kwargs: Any) -> None:
    """The axes' legend to the right of it, off the data.

    Parameters
    ----------
    ax : Axes
        The axes.
    **kwargs
        Passed to :meth:`matplotlib.axes.Axes.legend`.

    Returns
    -------
    None
    """
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)


def plain_log_labels(axis: Axis) -> None:
    """Label a log-scaled axis with plain numbers (``0.01``, ``1``, ``100``).

    As readable as powers of ten, and without the mathtext that matplotlib's default log
    labels need (its parser is the slowest part of drawing such a figure). Minor ticks are
    labelled, as by default, only when the axis spans few decades.

    Parameters
    ----------
    axis : Axis
        The log-scaled axis.

    Returns
    -------
    None
    """
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(LogFormatter(labelOnlyBase=False))


def figure_bytes(fig: Figure, fmt: str = "png") -> bytes:
    """The file of a figure as bytes: 150 dpi PNG or SVG, with no timestamp.

    Parameters
    ----------
    fig : Figure
        The figure.
    fmt : {"png", "svg"}
        The format.

    Returns
    -------
    bytes
        The file's contents (the same bytes for the same figure in every run).

    Examples
    --------
    >>> from omni_analysis.plotting import figure_bytes
    >>> fig = simulate(RobotParameters.paper(), paper_case(1), 1.0).plot(["x"])
    >>> figure_bytes(fig, "png")[:4], figure_bytes(fig, "svg")[:5]
    (b'\x89PNG', b'<?xml')
    """
    import matplotlib

    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {list(FORMATS)}; got {fmt!r}")
    buffer = io.BytesIO()
    metadata: dict[str, Any] = {"Software": None} if fmt == "png" else {"Date": None}
    with matplotlib.rc_context({"svg.hashsalt": RC["svg.hashsalt"]}):
        fig.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata)
    return buffer.getvalue()


def save_figure(fig: Figure, path: Any, fmt: str | None = None) -> None:
    """Save a figure as a person would print it: 150 dpi PNG, or SVG.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : path-like
        The file; its suffix picks the format unless ``fmt`` is given.
    fmt : {"png", "svg"}, optional
        The format.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from omni_analysis.plotting import save_figure
    >>> fig = simulate(RobotParameters.paper(), paper_case(1), 1.0).plot("path")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     save_figure(fig, pathlib.Path(tmp) / "path.svg")
    """
    from pathlib import Path

    from .._files import write_atomic

    target = Path(path)
    fmt = fmt or target.suffix.lstrip(".").lower()
    data = figure_bytes(fig, fmt)
    write_atomic(target, lambda tmp: tmp.write_bytes(data))
