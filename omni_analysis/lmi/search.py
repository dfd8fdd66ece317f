"""Arguments of the certificate searches (bisections on a rate or a box), checked one way.

Every search loops; a tolerance of zero or below, or a NaN limit, would make it loop for
ever or stop at a meaningless point. These checks name the argument, and
:data:`MAX_BISECTIONS` caps every loop whatever the arguments.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

__all__ = [
    "MAX_BISECTIONS",
    "bisect_largest",
    "check_limit",
    "check_tolerance",
    "golden_section",
]

#: Most halvings of a search interval: 2^-64 is far below any useful relative tolerance.
MAX_BISECTIONS = 64


def check_tolerance(name: str, tol: float) -> float:
    """A relative tolerance in (0, 1).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    tol : float
        The tolerance.

    Returns
    -------
    float
        ``tol``.

    Examples
    --------
    >>> from omni_analysis.lmi.search import check_tolerance
    >>> check_tolerance("tol", 1e-3)
    0.001
    """
    if isinstance(tol, bool) or not isinstance(tol, numbers.Real) or not 0.0 < tol < 1.0:
        raise ValueError(f"{name} must be a relative tolerance in (0, 1); got {tol!r}")
    return float(tol)


def check_limit(name: str, value: float, least: float, unit: str = "") -> float:
    """A finite search limit of at least ``least``.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : float
        The limit.
    least : float
        Its smallest sensible value.
    unit : str
        Its unit, for the message.

    Returns
    -------
    float
        ``value``.
    """
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value < least
    ):
        suffix = f" [{unit}]" if unit else ""
        raise ValueError(f"{name} must be finite and at least {least:g}{suffix}; got {value!r}")
    return float(value)


def bisect_largest(
    accept: Callable[[float], bool], lo: float, hi: float, tol: float, *, floor: float = 0.0
) -> tuple[float, float]:
    """Bisection between an accepted ``lo`` and a rejected ``hi``: at most
    :data:`MAX_BISECTIONS` halvings, until ``hi - lo <= tol * hi`` or ``hi <= floor``.

    Parameters
    ----------
    accept : callable
        ``accept(x) -> bool``, monotone: True below some value, False above.
    lo, hi : float
        The bracket.
    tol : float
        Relative tolerance.
    floor : float
        Stop once ``hi`` is at or below it.

    Returns
    -------
    tuple of float
        The final ``(lo, hi)``.
    """
    for _ in range(MAX_BISECTIONS):
        if hi - lo <= tol * hi or hi <= floor:
            break
        mid = 0.5 * (lo + hi)
        if accept(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def golden_section(value: Callable[[float], float], lo: float, hi: float, steps: int) -> None:
    """``steps`` golden-section steps toward a minimum of ``value`` on ``[lo, hi]``.

    The caller keeps what ``value`` evaluated (a cache) and picks the best point from it.

    Parameters
    ----------
    value : callable
        ``value(x) -> float``, to be minimised (``inf`` where nothing was found).
    lo, hi : float
        The interval.
    steps : int
        Steps (each evaluates one new point).
    """
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    for _ in range(steps):
        if value(a) <= value(b):
            hi, b = b, a
            a = hi - ratio * (hi - lo)
        else:
            lo, a = a, b
            b = lo + ratio * (hi - lo)
