"""Figures of the design studies: ``study.plot("distribution" | "radius")`` of a
:class:`WheelAngleStudy` (one panel per case; :func:`omni_analysis.plotting.stacked` puts
cases one above the other), ``dmap.plot("map" | "drift")`` of a :class:`DesignMap` and
``study.plot()`` of a :class:`SensitivityStudy`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ..studies.design import WheelAngleStudy
from ..studies.design_maps import DRIFT_FLOOR, WIDE_INTERVAL, DesignMap
from ..studies.sensitivity import SensitivityStudy
from ._registry import draws
from ._style import axes_for, legend_below, new_figure

__all__ = [
    "design_map_figure",
    "distribution_figure",
    "drift_figure",
    "radius_choice_figure",
    "sensitivity_figure",
]


@draws(WheelAngleStudy, "distribution")
def distribution_figure(study: WheelAngleStudy, *, ax: Axes | None = None) -> Figure:
    """Histogram of the average model's position error over the draws, ``phi(0) = 0`` marked.

    Parameters
    ----------
    study : WheelAngleStudy
        One case.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    title = f"How representative is the paper's φ(0) = 0? {study.name}"
    fig, (a,) = axes_for(ax, 1, title, (7.0, 3.6))
    err = study.position_error * 1e3
    bins = min(40, max(8, len(err) // 8))
    a.hist(err, bins=bins, color="#0072B2", alpha=0.75, label="random initial wheel angles")
    a.axvline(study.paper["position_error"] * 1e3, color="#D55E00", lw=1.5, label="φ(0) = 0")
    a.axvline(np.percentile(err, 95), color="k", ls=":", lw=1.2, label="95th percentile")
    a.set_title(f"{study.name}: {len(err)} draws of φ(0)", loc="left")
    a.set_ylabel("draws [-]")
    a.set_xlabel("largest position error, detailed − average model [mm]")
    legend_below(fig, [a], ncols=3)
    return fig


@draws(WheelAngleStudy, "radius")
def radius_choice_figure(study: WheelAngleStudy, *, ax: Axes | None = None) -> Figure:
    """Median, 95th percentile and worst error over the draws against the constant radius.

    Parameters
    ----------
    study : WheelAngleStudy
        One case.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    title = f"Which constant radius predicts the switching robot best? {study.name}"
    fig, (a,) = axes_for(ax, 1, title, (7.0, 3.6))
    L = study.radii * 1e3
    e = study.error_by_radius * 1e3
    a.plot(L, np.median(e, axis=0), label="median over the draws")
    a.plot(L, np.percentile(e, 95, axis=0), label="95th percentile")
    a.plot(L, e.max(axis=0), label="worst draw")
    a.axvline(study.average_radius * 1e3, color="k", ls=":", lw=1.2, label="(D_in+D_out)/2")
    a.set_title(study.name, loc="left")
    a.set_ylabel("position error [mm]")
    a.set_xlabel("constant contact radius L of the compared model [mm]")
    legend_below(fig, [a], ncols=4)
    return fig


def _edges(v: np.ndarray) -> np.ndarray:
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


@draws(DesignMap, "map")
def design_map_figure(dmap: DesignMap, *, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """The median and the 95th percentile of the average model's error over the draws, side
    by side on one colour scale; a dot marks a cell whose 95 % interval is wider than 25 % of
    its value.

    Parameters
    ----------
    dmap : DesignMap
        The grid.
    ax : Axes or sequence of two Axes, optional
        Where to draw (the median's panel, the 95th percentile's).

    Returns
    -------
    matplotlib.figure.Figure
        The two maps with one colour bar in mm; failed cells blank.
    """
    if ax is None:
        fig = new_figure((10.0, 4.2))
        panels = list(fig.subplots(1, 2, sharey=True))
        fig.suptitle(
            f"{dmap.title[0].upper()}{dmap.title[1:]} ({dmap.draws} draws of φ(0) per cell)"
        )
    else:
        fig, panels = axes_for(ax, 2, "", (10.0, 4.2))
    values = [dmap.median.value * 1e3, dmap.p95.value * 1e3]
    finite = np.concatenate([v[np.isfinite(v)] for v in values])
    vmax = float(finite.max()) if finite.size else 1.0
    for a, est, v in zip(panels, (dmap.median, dmap.p95), values, strict=True):
        mesh = a.pcolormesh(
            _edges(dmap.x),
            _edges(dmap.y),
            np.ma.masked_invalid(v),
            cmap="viridis",
            vmin=0,
            vmax=vmax,
        )
        j, i = np.nonzero(est.wide())
        a.plot(
            dmap.x[i],
            dmap.y[j],
            "o",
            ms=3.5,
            mfc="white",
            mec="k",
            mew=0.6,
            ls="none",
            label=f"95 % interval wider than {WIDE_INTERVAL:.0%} of the value",
        )
        a.set_xlabel(dmap.x_name)
        a.set_title(
            "median over the draws" if est.statistic == "median" else "95th percentile", loc="left"
        )
        a.grid(False)
    for a in panels:
        a.set_ylabel(dmap.y_name)
    fig.colorbar(mesh, ax=panels, label="largest position error,\ndetailed − average [mm]")
    legend_below(fig, panels[:1], ncols=1)
    return fig


@draws(DesignMap, "drift")
def drift_figure(dmap: DesignMap, *, ax: Axes | None = None) -> Figure:
    """Each cell's median error against its median lever-arm drift, on log axes.

    Parameters
    ----------
    dmap : DesignMap
        The grid.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        One point per cell whose drift exceeds the floor (``design_maps.DRIFT_FLOOR``), with
        the median's 95 % interval; the line where the error equals the drift; the rank
        correlation in the title.
    """
    title = "What explains the average model's error? The wheels' lever-arm drift"
    fig, (a,) = axes_for(ax, 1, title, (6.0, 4.2))
    explained = dmap.drift_explanation()
    drift = np.array(explained["median"], dtype=float) * 1e3  # None -> NaN
    m = dmap.median
    shown = np.isfinite(m.value) & (drift > 1e3 * DRIFT_FLOOR)
    error = m.value[shown] * 1e3
    span = np.vstack([error - m.low[shown] * 1e3, m.high[shown] * 1e3 - error])
    a.errorbar(
        drift[shown], error, yerr=span, fmt="o", ms=4, capsize=2, label="a cell: median, 95 % CI"
    )
    if shown.any():
        ends = np.array([drift[shown].min(), drift[shown].max()]) * np.array([0.8, 1.25])
        a.plot(ends, ends, "--", color="0.4", lw=1.0, label="error = drift")
    a.set_xscale("log")
    a.set_yscale("log")
    for axis in (a.xaxis, a.yaxis):  # ticked 1, 2, 5 per decade, as plain numbers
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
    a.set_xlabel("lever-arm drift, median over the draws [mm]")
    a.set_ylabel("largest position error,\nmedian over the draws [mm]")
    rho = explained["spearman_rho"]
    ranked = "too few cells to rank" if rho is None else f"Spearman ρ = {rho:.2f}"
    a.set_title(f"{dmap.title}: {ranked}; {int(shown.sum())} of {m.value.size} cells", loc="left")
    legend_below(fig, [a], ncols=2)
    return fig


@draws(SensitivityStudy, "indices")
def sensitivity_figure(study: SensitivityStudy, *, ax: Axes | None = None) -> Figure:
    """First-order and total Sobol' indices of ``log(error)`` per group, with their 95 %
    intervals.

    Parameters
    ----------
    study : SensitivityStudy
        The study.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        Horizontal bars, one pair per group, the largest total index on top.
    """
    title = "What drives the average model's error? Sobol' indices of log(error)"
    fig, (a,) = axes_for(ax, 1, title, (7.0, 3.8))
    ix = study.log_error
    order = np.argsort(ix.total)
    pos = np.arange(len(order))
    bars = (
        (0.2, ix.total, ix.total_ci, "#0072B2", "total (with every interaction)"),
        (-0.2, ix.first, ix.first_ci, "#E69F00", "first order (alone)"),
    )
    for shift, value, half, color, label in bars:
        a.barh(
            pos + shift,
            value[order],
            0.38,
            xerr=half[order],
            color=color,
            ecolor="k",
            capsize=2,
            label=label,
        )
    a.set_yticks(pos, [study.groups[k] for k in order])
    a.set_ylabel("group of variables")
    a.axvline(0.0, color="k", lw=0.8)
    a.set_xlabel("share of the variance of log(error) [-]")
    a.set_title(f"N = {study.base_samples}: {study.runs} runs; bars: 95 % intervals", loc="left")
    a.grid(True, axis="x")
    a.grid(False, axis="y")
    legend_below(fig, [a], ncols=2)
    return fig
