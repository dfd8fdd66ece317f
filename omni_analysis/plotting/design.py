"""Figures of the design studies: ``study.plot("distribution" | "radius")`` of a
:class:`WheelAngleStudy` (one panel per case; :func:`omni_analysis.plotting.stacked` puts
cases one above the other) and ``dmap.plot()`` of a :class:`DesignMap`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.design import DesignMap, WheelAngleStudy
from ._registry import draws
from ._style import axes_for, legend_below

__all__ = ["design_map_figure", "distribution_figure", "radius_choice_figure"]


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
def design_map_figure(dmap: DesignMap, *, ax: Axes | None = None) -> Figure:
    """Heat map of the average model's largest position error over two design variables.

    Parameters
    ----------
    dmap : DesignMap
        The grid.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The map with a colour bar in mm; failed cells blank.
    """
    fig, (a,) = axes_for(ax, 1, "", (6.4, 4.4))
    mesh = a.pcolormesh(
        _edges(dmap.x), _edges(dmap.y), np.ma.masked_invalid(dmap.error * 1e3), cmap="viridis"
    )
    fig.colorbar(mesh, ax=a, label="largest position error, detailed − average [mm]")
    a.set_xlabel(dmap.x_name)
    a.set_ylabel(dmap.y_name)
    a.set_title(dmap.title)
    a.grid(False)
    return fig
