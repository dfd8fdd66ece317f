"""Monte-Carlo statistics that say how sure they are: a value, its 95 % interval, its draws.

- :func:`quantile_estimate`: a quantile (the median, the 95th percentile) of the draws with
  a bootstrap interval (:func:`scipy.stats.bootstrap`, percentile method);
- :func:`worst_estimate`: the largest of the draws, which only bounds the true worst from
  below; what it certifies is the quantile it exceeds with 95 % confidence;
- :func:`draws_for_precision`: how many draws a quantile within a given relative half-width
  would take, scaled from the interval measured (an estimate: the half-width of a quantile
  shrinks as ``1/sqrt(n)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "Estimate",
    "draws_for_precision",
    "quantile_estimate",
    "worst_estimate",
]

#: Bootstrap resamples of each interval.
BOOTSTRAP_RESAMPLES = 2000
#: The confidence level of every interval.
LEVEL = 0.95


@dataclass(frozen=True)
class Estimate:
    """A statistic of Monte-Carlo draws with its 95 % interval.

    Attributes
    ----------
    value : float
        The statistic of the draws.
    low, high : float
        Its 95 % interval (bootstrap percentile interval for a quantile; for the worst of
        the draws ``low = high = value``: see :func:`worst_estimate`).
    draws : int
        The number of draws.
    statistic : str
        ``"median"``, ``"p95"`` (a quantile, ``"pNN"``) or ``"max"``.
    """

    value: float
    low: float
    high: float
    draws: int
    statistic: str

    @property
    def relative_width(self) -> float:
        """``(high - low) / |value|`` (inf for a zero value)."""
        return (self.high - self.low) / abs(self.value) if self.value else math.inf

    def summary(self) -> dict[str, Any]:
        """JSON-ready: value, ``ci95`` and draws.

        Returns
        -------
        dict
            ``{"value", "ci95": [low, high], "draws", "statistic"}``.
        """
        return {
            "value": self.value,
            "ci95": [self.low, self.high],
            "draws": self.draws,
            "statistic": self.statistic,
        }


def _samples(samples: Any, name: str = "samples") -> np.ndarray:
    x = np.asarray(samples, dtype=float).reshape(-1)
    if x.size < 2:
        raise ValueError(f"{name} must hold at least 2 draws; got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite; got {int((~np.isfinite(x)).sum())} non-finite")
    return x


def _name(q: float) -> str:
    return "median" if q == 50 else f"p{q:g}"


def quantile_estimate(
    samples: Any, q: float = 95.0, *, resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0
) -> Estimate:
    """The ``q``-th percentile of the draws with its bootstrap 95 % interval.

    Parameters
    ----------
    samples : array_like
        The draws (at least 2, finite).
    q : float
        The percentile, in (0, 100); 50 is the median.
    resamples : int
        Bootstrap resamples (100 to 100,000).
    seed : int
        Seed of the resampling (the interval is reproducible).

    Returns
    -------
    Estimate
        ``np.percentile(samples, q)`` and the percentile bootstrap interval.

    Examples
    --------
    >>> import numpy as np
    >>> from omni_analysis.studies.statistics import quantile_estimate
    >>> e = quantile_estimate(np.random.default_rng(1).exponential(size=400), 50)
    >>> bool(e.low < np.log(2) < e.high)  # the exponential's median
    True
    """
    x = _samples(samples)
    if not 0 < q < 100:
        raise ValueError(f"q must be a percentile between 0 and 100; got {q!r}")
    if (
        isinstance(resamples, bool)
        or not isinstance(resamples, int)
        or not (100 <= resamples <= 100_000)
    ):
        raise ValueError(f"resamples must be an integer from 100 to 100000; got {resamples!r}")
    from scipy.stats import bootstrap

    value = float(np.percentile(x, q))
    if np.ptp(x) == 0.0:  # every draw equal: nothing to resample
        return Estimate(value, value, value, x.size, _name(q))
    res = bootstrap(
        (x,),
        lambda s, axis=-1: np.percentile(s, q, axis=axis),
        n_resamples=resamples,
        confidence_level=LEVEL,
        method="percentile",
        vectorized=True,
        random_state=np.random.default_rng(seed),
    )
    low, high = float(res.confidence_interval.low), float(res.confidence_interval.high)
    return Estimate(value, min(low, value), max(high, value), x.size, _name(q))


def worst_estimate(samples: Any) -> tuple[Estimate, float]:
    """The largest of the draws, and the percentile it exceeds with 95 % confidence.

    A sample maximum only bounds the true worst case from below (the bootstrap cannot give it
    an interval). What it does certify: with probability ``1 - 0.05``, the largest of ``n``
    independent draws exceeds the ``100 * 0.05**(1/n)``-th percentile of the distribution
    (``P(all n below the q-quantile) = q**n``).

    Parameters
    ----------
    samples : array_like
        The draws.

    Returns
    -------
    tuple
        ``(Estimate with low = high = value, the percentile it exceeds [%])``.

    Examples
    --------
    >>> from omni_analysis.studies.statistics import worst_estimate
    >>> worst, level = worst_estimate(range(64))
    >>> worst.value, round(level, 1)
    (63.0, 95.4)
    """
    x = _samples(samples)
    value = float(x.max())
    return Estimate(value, value, value, x.size, "max"), 100.0 * (1.0 - LEVEL) ** (1.0 / x.size)


def draws_for_precision(estimate: Estimate, relative: float = 0.05) -> int:
    """Draws for a 95 % interval within ``±relative`` of the value (an estimate).

    The half-width of a quantile's interval shrinks as ``1/sqrt(n)`` (its asymptotic variance
    is ``q(1 - q) / (n f(x_q)**2)``), so the measured half-width scales to the draws wanted.

    Parameters
    ----------
    estimate : Estimate
        A quantile's estimate (not ``"max"``).
    relative : float
        The wanted half-width over the value, in (0, 1).

    Returns
    -------
    int
        The estimated number of draws (at least the draws of ``estimate`` when they already
        suffice).

    Examples
    --------
    >>> from omni_analysis.studies.statistics import Estimate, draws_for_precision
    >>> draws_for_precision(Estimate(1.0, 0.8, 1.2, 64, "p95"), 0.05)  # ±20 % -> ±5 %: 16x
    1024
    """
    if estimate.statistic == "max":
        raise ValueError("the worst of the draws has no interval to scale")
    if not 0 < relative < 1:
        raise ValueError(f"relative must be in (0, 1); got {relative!r}")
    half = 0.5 * (estimate.high - estimate.low)
    if half == 0.0 or estimate.value == 0.0:
        return estimate.draws
    wanted = relative * abs(estimate.value)
    return max(estimate.draws, math.ceil(estimate.draws * (half / wanted) ** 2))
