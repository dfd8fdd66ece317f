"""Where a result's ``.plot()`` finds the plotting layer.

The results live below the plotting layer and never import it; their ``.plot()`` methods
call :func:`plot`, which loads :mod:`omni_analysis.plotting` by name when a figure is asked
for (as pandas' ``DataFrame.plot`` loads its plotting backend). Only this module names the
plotting layer below it (a test checks).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["Plottable", "plot"]

BACKEND = "omni_analysis.plotting"


def plot(obj: Any, kind: str | None, **options: Any) -> Any:
    """Draw ``obj`` with the plotting layer (see :func:`omni_analysis.plotting.plot`).

    Parameters
    ----------
    obj : object
        The result.
    kind : str or None
        Which figure (None: the result's default).
    **options
        The drawing function's options.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    return importlib.import_module(BACKEND).plot(obj, kind, **options)


class Plottable:
    """What a result needs to draw itself: ``result.plot(kind)``.

    The kinds of figure a result draws are listed by
    :func:`omni_analysis.plotting.plot_kinds` (the default first) and in its class's
    docstring; docs/guide/figures.md tabulates them.
    """

    __slots__ = ()

    def plot(self, kind: str | None = None, *, ax: Any = None, **options: Any) -> Any:
        """Draw the result (see :func:`omni_analysis.plotting.plot`).

        Parameters
        ----------
        kind : str, optional
            Which figure (:func:`omni_analysis.plotting.plot_kinds` lists them); default the
            result's first.
        ax : Axes or sequence of Axes, optional
            Where to draw; default a new figure.
        **options
            The figure's options (its drawing function's keyword arguments).

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on (never shown).
        """
        return plot(self, kind, ax=ax, **options)
