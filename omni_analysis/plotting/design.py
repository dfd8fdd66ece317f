"""Figures of the design studies: distributions over the wheel angles, the best radius, maps.

Each function makes its own :class:`matplotlib.figure.Figure` (no display needed) and returns
it; axes carry units, legends sit outside the data.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.design import DesignMap, WheelAngleStudy

__all__ = ["plot_design_map", "plot_radius_choice", "plot_wheel_angle_distribution"]


def _case_panels(studies: Sequence[WheelAngleStudy], sharex: bool) -> tuple[Figure, list[Axes]]:
    """One panel per case, stacked."""
    fig = Figure(figsize=(7.0, 2.6 * len(studies) + 0.6), layout="constrained")
    return fig, list(fig.subplots(len(studies), 1, squeeze=False, sharex=sharex)[:, 0])


def _legend_outside(ax: Axes) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)


def plot_wheel_angle_distribution(studies: Sequence[WheelAngleStudy]) -> Figure:
    """Histograms of the average model's position error over the draws, per case.

    Parameters
    ----------
    studies : sequence of WheelAngleStudy
        One per case.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per case, the paper's ``phi(0) = 0`` marked.
    """
    fig, axes = _case_panels(studies, sharex=False)
    for ax, st in zip(axes, studies, strict=True):
        err = st.position_error * 1e3
        ax.hist(err, bins=min(40, max(8, len(err) // 8)), color="C0", alpha=0.75, label="draws")
        ax.axvline(st.paper["position_error"] * 1e3, color="C3", lw=1.5, label="phi(0) = 0")
        ax.axvline(np.percentile(err, 95), color="k", ls=":", lw=1.2, label="95th percentile")
        ax.set_title(f"{st.name}: {len(err)} random initial wheel angles", fontsize=10)
        ax.set_ylabel("draws")
        _legend_outside(ax)
    axes[-1].set_xlabel("largest position error, detailed - average model [mm]")
    fig.suptitle("How representative is the paper's phi(0) = 0?")
    return fig


def plot_radius_choice(studies: Sequence[WheelAngleStudy]) -> Figure:
    """Median, 95th percentile and worst error over the draws against the constant radius.

    Parameters
    ----------
    studies : sequence of WheelAngleStudy
        One per case.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per case, the average radius and the robust radii marked.
    """
    fig, axes = _case_panels(studies, sharex=True)
    for ax, st in zip(axes, studies, strict=True):
        L = st.radii * 1e3
        e = st.error_by_radius * 1e3
        ax.plot(L, np.median(e, axis=0), color="C0", label="median")
        ax.plot(L, np.percentile(e, 95, axis=0), color="C1", label="95th percentile")
        ax.plot(L, e.max(axis=0), color="C3", label="worst")
        ax.axvline(st.average_radius * 1e3, color="k", ls=":", lw=1.2, label="(D_in+D_out)/2")
        ax.set_title(st.name, fontsize=10)
        ax.set_ylabel("position error [mm]")
        _legend_outside(ax)
    axes[-1].set_xlabel("constant contact radius L of the compared model [mm]")
    fig.suptitle("Which constant radius predicts the switching robot best?")
    return fig


def plot_design_map(dmap: DesignMap) -> Figure:
    """Heat map of the average model's largest position error.

    Parameters
    ----------
    dmap : DesignMap
        The grid.

    Returns
    -------
    matplotlib.figure.Figure
        The map with a colour bar in mm; failed cells blank.
    """
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = fig.subplots()

    def edges(v: np.ndarray) -> np.ndarray:
        mid = 0.5 * (v[1:] + v[:-1])
        return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])

    mesh = ax.pcolormesh(
        edges(dmap.x), edges(dmap.y), np.ma.masked_invalid(dmap.error * 1e3), cmap="viridis"
    )
    fig.colorbar(mesh, ax=ax, label="largest position error, detailed - average [mm]")
    ax.set_xlabel(dmap.x_name)
    ax.set_ylabel(dmap.y_name)
    ax.set_title(dmap.title, fontsize=10)
    return fig
