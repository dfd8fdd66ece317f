"""What people see: every result draws itself (``res.plot()``, ``study.plot("pose")``).

Each module registers the figures of one layer's results; :func:`plot` picks one by the
result's type and a kind, and draws it under one style (a colour-blind-safe palette with line
styles, legends off the data, units on every axis). Every figure takes ``ax=`` (one axes, or
a sequence for multi-panel figures) or makes its own :class:`matplotlib.figure.Figure`, and
returns the figure; the library never calls ``plt.show()`` and needs no display.
:func:`save_figure` writes 150 dpi PNG or SVG; :func:`animate` writes the switching robot as
a GIF or an MP4.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

import matplotlib
from matplotlib.figure import Figure

from . import _registry
from ._style import RC, adopt, figure_bytes, legend_below, save_figure

__all__ = [
    "Animation",
    "animate",
    "figure_bytes",
    "gif_bytes",
    "plot",
    "plot_kinds",
    "save_figure",
    "stacked",
]

#: the modules that register figures, imported on the first :func:`plot`
_DRAWING_MODULES = (
    "simulation",
    "open_loop",
    "switching",
    "perturbation",
    "closed_loop",
    "design",
    "certificates",
    "identification",
)


def _load() -> None:
    for name in _DRAWING_MODULES:
        importlib.import_module(f"{__name__}.{name}")


def plot(obj: Any, kind: str | None = None, **options: Any) -> Figure:
    """Draw a result of the toolbox: the figure of kind ``kind`` (default its first).

    What every result's ``.plot()`` calls (``res.plot()`` is ``plot(res)``).

    Parameters
    ----------
    obj : object
        A simulation, study or certificate result (:func:`plot_kinds` lists its figures).
    kind : str, optional
        Which figure.
    **options
        The figure's options: ``ax=`` and those the result's ``.plot`` lists.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Examples
    --------
    >>> from omni_analysis import plotting
    >>> res = simulate(RobotParameters.paper(), paper_case(1), 2.0)
    >>> fig = plotting.plot(res, signals=["omega", "radii"])
    >>> [a.get_ylabel() for a in fig.axes][0]
    'ω [rad/s]'
    """
    _load()
    return _registry.plot(obj, kind, **options)


def plot_kinds(obj: Any) -> tuple[str, ...]:
    """The kinds of figure ``obj.plot(kind)`` draws, the default first.

    Parameters
    ----------
    obj : object
        A result of the toolbox.

    Returns
    -------
    tuple of str
        The kinds.

    Examples
    --------
    >>> from omni_analysis.plotting import plot_kinds
    >>> plot_kinds(simulate(RobotParameters.paper(), paper_case(1), 0.5))
    ('signals', 'path')
    """
    _load()
    return _registry.plot_kinds(obj)


def stacked(
    objs: Sequence[Any],
    kind: str | None = None,
    *,
    title: str = "",
    titles: Sequence[str] | None = None,
    **options: Any,
) -> Figure:
    """One panel per result, stacked: the one-panel figure ``kind`` of each (cases compared).

    Parameters
    ----------
    objs : sequence
        Results of one type whose figure ``kind`` has one panel.
    kind : str, optional
        Which figure (default their first kind).
    title : str
        The figure's title.
    titles : sequence of str, optional
        Each panel's title (default the figure's own).
    **options
        The figure's options.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, one panel per result.

    Examples
    --------
    >>> from omni_analysis import plotting
    >>> runs = [simulate(RobotParameters.paper(), paper_case(c), 1.0) for c in (1, 2)]
    >>> fig = plotting.stacked(runs, signals=["omega"], titles=["case 1", "case 2"])
    >>> len(fig.axes), len(fig.legends)
    (2, 1)
    """
    objs = list(objs)
    if not objs:
        raise ValueError("objs: give at least one result")
    with matplotlib.rc_context(RC):  # the axes take the style's cycle when made
        return _stacked(objs, kind, title, titles, options)


def _stacked(
    objs: list[Any],
    kind: str | None,
    title: str,
    titles: Sequence[str] | None,
    options: dict[str, Any],
) -> Figure:
    fig = Figure(figsize=(7.5, 2.6 * len(objs) + 0.9), layout="constrained")
    axes = list(fig.subplots(len(objs), 1, squeeze=False)[:, 0])
    if titles is not None and len(titles) != len(objs):
        raise ValueError(f"titles: give one per result ({len(objs)}); got {len(titles)}")
    for k, (a, obj) in enumerate(zip(axes, objs, strict=True)):
        plot(obj, kind, ax=a, **options)
        if titles is not None:
            a.set_title(titles[k], loc="left")
        if a.get_legend() is not None:
            a.get_legend().remove()  # one legend for the figure, below the panels
    legend_below(adopt(fig), axes)
    if title:
        fig.suptitle(title)
    return fig


def __getattr__(name: str) -> Any:
    if name in ("Animation", "animate", "gif_bytes"):  # Pillow loads on first use
        from . import animation

        return getattr(animation, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
