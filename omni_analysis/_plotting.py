"""Where a result's ``.plot()`` finds the plotting layer.

The results live below the plotting layer and never import it; their ``.plot()`` methods
call :func:`plot`, which loads :mod:`omni_analysis.plotting` by name when a figure is asked
for (as pandas' ``DataFrame.plot`` loads its plotting backend). Only this module names the
plotting layer below it (a test checks).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["plot"]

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
