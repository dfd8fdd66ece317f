"""Number formatting shared by the reports."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "ROUND_OFF_FLOOR",
    "format_interval",
    "format_mm",
    "format_mm_interval",
    "format_small",
    "format_vector",
    "verdict",
]


def format_vector(v: np.ndarray | Sequence[float], fmt: str = "{:.3g}") -> str:
    """``(a, b, c)`` with each entry formatted by ``fmt`` (for reports).

    Parameters
    ----------
    v : array_like
        The numbers.
    fmt : str
        Format of one entry.

    Returns
    -------
    str
        The entries formatted and joined, in parentheses.
    """
    return "(" + ", ".join(fmt.format(x) for x in np.asarray(v).tolist()) + ")"


#: Numbers below this magnitude are round-off in the reports (they differ between BLAS builds).
ROUND_OFF_FLOOR = 1e-9


def format_small(x: float, fmt: str = "{:.1e}") -> str:
    """``x`` for a report, or ``"< 1e-9"`` when it is at round-off level.

    Results such as the heading error of steady translation (6.8e-12 rad here, 1.5e-11 on
    another BLAS) are zero up to round-off; printing them as a bound keeps the reports the same
    on every machine.

    Parameters
    ----------
    x : float
        The number (its magnitude is compared with :data:`ROUND_OFF_FLOOR`).
    fmt : str
        Format when it is larger.

    Returns
    -------
    str
        The formatted number or the bound.
    """
    return "< 1e-9" if abs(x) < ROUND_OFF_FLOOR else fmt.format(x)


def verdict(ok: bool) -> str:
    """``"holds"`` or ``"does not hold"``.

    Parameters
    ----------
    ok : bool
        Whether the statement holds.

    Returns
    -------
    str
        The verdict's words.
    """
    return "holds" if ok else "does not hold"


def format_mm(x: float) -> str:
    """A length in metres as millimetres with one decimal (``0.1652`` -> ``"165.2"``).

    Parameters
    ----------
    x : float
        The length [m].

    Returns
    -------
    str
        The number of millimetres.
    """
    return f"{1e3 * x:.1f}"


def format_mm_interval(low: float, high: float) -> str:
    """An interval in metres as ``"[low–high]"`` in millimetres.

    Parameters
    ----------
    low, high : float
        Its ends [m].

    Returns
    -------
    str
        The interval's text.
    """
    return f"[{format_mm(low)}–{format_mm(high)}]"


def format_interval(value: float, half: float) -> str:
    """``value [value - half, value + half]`` with two decimals (a Sobol' index and its
    interval's half-width).

    Parameters
    ----------
    value, half : float
        The value and the half-width of its interval.

    Returns
    -------
    str
        The value and its interval.
    """
    return f"{value:.2f} [{value - half:.2f}, {value + half:.2f}]"
