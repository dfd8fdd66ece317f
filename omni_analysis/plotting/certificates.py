"""Figures of the certificates: ``rate_map.plot(box=...)`` of a :class:`ContractionMap`,
``check.plot()`` of an :class:`ErrorBoundStudy` (bound against measured error) and
``bound.plot(measured=...)`` of an :class:`ErrorBound` or a :class:`ReferenceErrorBound`, and
``check.plot()`` of a :class:`RegionCheck` (how much of the certified region its runs used).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..certify.bound import ErrorBound
from ..certify.contraction import ContractionMap
from ..certify.reference_bound import ReferenceErrorBound
from ..model.velocity_box import VelocityBox
from ..studies.attraction import RegionCheck
from ..studies.error_bound import ErrorBoundStudy
from ._registry import draws
from ._style import axes_for, legend_below
from ._style import plain_log_labels as _plain_log_labels

__all__ = [
    "bound_bars",
    "certified_bound_figure",
    "contraction_map_figure",
    "error_bound_figure",
    "region_usage_figure",
]


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges of a geometric grid (midpoints in log scale)."""
    lv = np.log(v)
    mid = 0.5 * (lv[1:] + lv[:-1])
    return np.exp(np.concatenate([[2 * lv[0] - mid[0]], mid, [2 * lv[-1] - mid[-1]]]))


@draws(ContractionMap, "map")
def contraction_map_figure(
    rate_map: ContractionMap, *, ax: Axes | None = None, box: VelocityBox | None = None
) -> Figure:
    """Every mode's certified contraction rate against the box's ``v_bar`` and ``w_bar``.

    Parameters
    ----------
    rate_map : ContractionMap
        The map (geometric grids).
    ax : Axes, optional
        Where to draw.
    box : VelocityBox, optional
        A box to mark on the map (the default box: what the voltage limit allows).

    Returns
    -------
    matplotlib.figure.Figure
        Heat map in 1/s; boxes without a certificate are left blank (grey).
    """
    fig, (a,) = axes_for(ax, 1, "", (6.4, 3.9))
    a.set_facecolor("0.85")
    mesh = a.pcolormesh(
        _edges(rate_map.v_bars),
        _edges(rate_map.w_bars),
        np.ma.masked_invalid(rate_map.decay_rate),
        cmap="viridis",
    )
    a.set_xscale("log")
    a.set_yscale("log")
    _plain_log_labels(a.xaxis)
    _plain_log_labels(a.yaxis)
    a.grid(False)
    fig.colorbar(mesh, ax=a, label="certified contraction rate, every mode [1/s]")
    if box is not None:
        a.plot([box.v_bar], [box.w_bar], marker="o", mfc="none", mec="white", ms=10, ls="none")
        a.annotate(
            f"what {box.u_max:g} V allows",
            (box.v_bar, box.w_bar),
            xytext=(8, 8),
            textcoords="offset points",
            color="white",
            fontsize=8,
        )
    a.set_xlabel("box half-width of v_x and v_y, v_bar [m/s]")
    a.set_ylabel("box half-width of ω, ω_bar [rad/s]")
    a.set_title("Contraction: one metric P for every mode at every vertex (grey: none)")
    return fig


_COMPONENTS = (("speed", "planar speed [m/s]"), ("omega", "ω [rad/s]"))


def bound_bars(
    a: Axes, series: list[tuple[str, list[float]]], *, ylabel: str = "largest velocity error"
) -> None:
    """Bars per velocity component (planar speed, ω), one colour per series, log scale.

    Parameters
    ----------
    a : Axes
        Where to draw.
    series : list of (label, values)
        Each series' value per component (speed [m/s], omega [rad/s]).
    ylabel : str
        The y label.

    Returns
    -------
    None
    """
    x = np.arange(len(_COMPONENTS))
    width = 0.8 / max(len(series), 1)
    for k, (label, vals) in enumerate(series):
        a.bar(x + (k - (len(series) - 1) / 2) * width, vals, width, label=label)
    a.set_yscale("log")
    _plain_log_labels(a.yaxis)
    a.set_xticks(x, [lab for _, lab in _COMPONENTS])
    a.set_ylabel(ylabel)
    a.grid(False, axis="x")


@draws(ErrorBoundStudy, "bounds")
def error_bound_figure(check: ErrorBoundStudy, *, ax: Axes | None = None, name: str = "") -> Figure:
    """Certified bound on the box, the run's estimate and the measured error, per component.

    Parameters
    ----------
    check : ErrorBoundStudy
        One pair of runs.
    ax : Axes, optional
        Where to draw.
    name : str
        The case's label.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    title = f"{name or 'the runs'}: detailed − average model"
    fig, (a,) = axes_for(ax, 1, "Certified bound against the measured error", (7.0, 3.4))
    bound_bars(
        a,
        [
            ("certified on the box", [check.bound.components[c].bound for c, _ in _COMPONENTS]),
            ("estimated from the run's g(t)", [check.run_estimate[c] for c, _ in _COMPONENTS]),
            ("measured", [check.measured[c] for c, _ in _COMPONENTS]),
        ],
    )
    a.set_title(title, loc="left")
    legend_below(fig, [a], ncols=3)
    return fig


@draws(ErrorBound, "bounds")
@draws(ReferenceErrorBound, "bounds")
def certified_bound_figure(
    bound: ErrorBound | ReferenceErrorBound,
    *,
    ax: Axes | None = None,
    measured: Mapping[str, float] | None = None,
) -> Figure:
    """The certified bound of the velocity error per component, and a measured error beside.

    Parameters
    ----------
    bound : ErrorBound or ReferenceErrorBound
        The certificate.
    ax : Axes, optional
        Where to draw.
    measured : mapping, optional
        ``{"speed": ..., "omega": ...}``: a run's largest errors [m/s, rad/s] to compare.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    where = (
        "along the circle's input"
        if isinstance(bound, ReferenceErrorBound)
        else f"on the box |v| ≤ {bound.box.v_bar:g} m/s, |ω| ≤ {bound.box.w_bar:g} rad/s"
    )
    title = f"Certified bound of the detailed − average velocity error, {where}"
    fig, (a,) = axes_for(ax, 1, title, (7.0, 3.4))
    series = [(f"certified ({bound.radii})", [bound.components[c].bound for c, _ in _COMPONENTS])]
    if measured is not None:
        series.append(("measured", [float(measured[c]) for c, _ in _COMPONENTS]))
    bound_bars(a, series)
    legend_below(fig, [a], ncols=2)
    return fig


@draws(RegionCheck, "usage")
def region_usage_figure(check: RegionCheck, *, ax: Axes | None = None) -> Figure:
    """How much of the certified region the runs from its boundary used: each quantity's
    largest value over the runs, relative to its certified radius (1: the boundary).

    Parameters
    ----------
    check : RegionCheck
        The runs.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    title = f"{check.starts} runs from the certified region's boundary, {check.t_final:g} s each"
    fig, (a,) = axes_for(ax, 1, title, (7.0, 3.4))
    names = list(check.worst)
    x = np.arange(len(names))
    a.bar(x - 0.2, [check.worst[n] for n in names], 0.4, label="largest over the runs")
    a.bar(x + 0.2, [check.final[n] for n in names], 0.4, label="at the end of the runs")
    a.axhline(1.0, color="k", ls=":", lw=1.2, label="the certified radius")
    a.set_xticks(x, names)
    a.set_ylabel("value / certified radius [-]")
    a.grid(False, axis="x")
    legend_below(fig, [a], ncols=3)
    return fig
