"""Which drawing function draws which kind of figure of which result type.

Each plotting module registers its functions with :func:`draws`; :func:`plot` (what every
result's ``.plot()`` calls, through :mod:`omni_analysis._plotting`) picks one by the result's
type and the kind asked for, and draws it under the shared style.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import matplotlib
from matplotlib.figure import Figure

from ._style import RC

__all__ = ["draws", "plot", "plot_kinds"]

F = TypeVar("F", bound=Callable[..., Figure])

#: result type -> kind -> drawing function; the first kind registered is the default
_DRAWERS: dict[type, dict[str, Callable[..., Figure]]] = {}


def draws(cls: type, kind: str) -> Callable[[F], F]:
    """Register the decorated function as the ``kind`` figure of results of type ``cls``.

    Parameters
    ----------
    cls : type
        The result type (its subclasses inherit the figure).
    kind : str
        The figure's name; the first one registered for ``cls`` is its default.

    Returns
    -------
    callable
        The decorator (it returns the function unchanged).
    """

    def register(fn: F) -> F:
        _DRAWERS.setdefault(cls, {})[kind] = fn
        return fn

    return register


def _kinds_of(obj: Any) -> dict[str, Callable[..., Figure]]:
    for klass in type(obj).__mro__:
        if klass in _DRAWERS:
            return _DRAWERS[klass]
    raise TypeError(f"there is no figure of a {type(obj).__name__}")


def plot_kinds(obj: Any) -> tuple[str, ...]:
    """The kinds of figure ``obj.plot(kind)`` draws, the default first.

    Parameters
    ----------
    obj : object
        A result of the toolbox (a simulation, study or certificate result).

    Returns
    -------
    tuple of str
        The kinds.

    Examples
    --------
    >>> from omni_analysis.plotting import plot_kinds
    >>> res = simulate(RobotParameters.paper(), paper_case(1), 1.0)
    >>> plot_kinds(res)
    ('signals', 'path')
    """
    return tuple(_kinds_of(obj))


def plot(obj: Any, kind: str | None = None, **options: Any) -> Figure:
    """Draw a result: the figure of kind ``kind`` (default the result's first kind).

    Parameters
    ----------
    obj : object
        A result of the toolbox (see :func:`plot_kinds`).
    kind : str, optional
        Which figure.
    **options
        The drawing function's options (``ax=`` and those its result's ``.plot`` lists).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on (new unless ``ax=`` was given); never shown.
    """
    kinds = _kinds_of(obj)
    if kind is None:
        kind = next(iter(kinds))
    if kind not in kinds:
        raise ValueError(f"kind: a {type(obj).__name__} draws {sorted(kinds)}; got {kind!r}")
    with matplotlib.rc_context(RC):
        return kinds[kind](obj, **options)
