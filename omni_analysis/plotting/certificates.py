"""Figures of the polytopic certificates: the contraction-rate map and bound against error.

Each function makes its own :class:`matplotlib.figure.Figure` (no display needed) and returns
it; axes carry units, legends sit outside the data.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ..certify.contraction import ContractionMap
from ..model.velocity_box import VelocityBox
from ..studies.error_bound import ErrorBoundStudy
from ._style import plain_log_labels as _plain_log_labels

__all__ = ["plot_contraction_map", "plot_error_bounds"]


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges of a geometric grid (midpoints in log scale)."""
    lv = np.log(v)
    mid = 0.5 * (lv[1:] + lv[:-1])
    return np.exp(np.concatenate([[2 * lv[0] - mid[0]], mid, [2 * lv[-1] - mid[-1]]]))


def plot_contraction_map(rate_map: ContractionMap, box: VelocityBox) -> Figure:
    """Every mode's certified contraction rate against the box's ``v_bar`` and ``w_bar``.

    Parameters
    ----------
    rate_map : ContractionMap
        The map (geometric grids).
    box : VelocityBox
        The default box, marked on the map.

    Returns
    -------
    matplotlib.figure.Figure
        Heat map in 1/s; boxes without a certificate are left blank (grey).
    """
    fig = Figure(figsize=(6.4, 3.8), layout="constrained")
    ax = fig.subplots()
    ax.set_facecolor("0.85")
    mesh = ax.pcolormesh(
        _edges(rate_map.v_bars),
        _edges(rate_map.w_bars),
        np.ma.masked_invalid(rate_map.decay_rate),
        cmap="viridis",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_labels(ax.xaxis)
    _plain_log_labels(ax.yaxis)
    fig.colorbar(mesh, ax=ax, label="certified contraction rate, every mode [1/s]")
    ax.plot([box.v_bar], [box.w_bar], marker="o", mfc="none", mec="white", ms=10)
    ax.annotate(
        "what 24 V allows",
        (box.v_bar, box.w_bar),
        xytext=(8, 8),
        textcoords="offset points",
        color="white",
        fontsize=8,
    )
    ax.set_xlabel("box half-width of v_x and v_y, v_bar [m/s]")
    ax.set_ylabel("box half-width of ω, ω_bar [rad/s]")
    ax.set_title("one metric P for every mode at every vertex (grey: none certified)", fontsize=9)
    return fig


def plot_error_bounds(checks: Mapping[str, ErrorBoundStudy], names: Mapping[str, str]) -> Figure:
    """Certified bound (box worst case and a posteriori) against the measured error.

    Parameters
    ----------
    checks : mapping of str to ErrorBoundStudy
        One per case.
    names : mapping of str to str
        Case labels.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per case, bars per component on a log scale.
    """
    comps = [("speed", "planar speed [m/s]"), ("omega", "ω [rad/s]")]
    fig = Figure(figsize=(7.0, 2.4 * len(checks) + 0.4), layout="constrained")
    axes = fig.subplots(len(checks), 1, squeeze=False)[:, 0]
    width = 0.26
    for row, (ax, (key, chk)) in enumerate(zip(axes, checks.items(), strict=True)):
        x = np.arange(len(comps))
        series = [
            ("certified on the box", [chk.bound.components[c].bound for c, _ in comps]),
            ("estimated from the run's g(t)", [chk.run_estimate[c] for c, _ in comps]),
            ("measured", [chk.measured[c] for c, _ in comps]),
        ]
        for k, (label, vals) in enumerate(series):
            ax.bar(x + (k - 1) * width, vals, width, label=label)
        ax.set_yscale("log")
        _plain_log_labels(ax.yaxis)
        ax.set_xticks(x, [lab for _, lab in comps])
        ax.set_ylabel("largest velocity error")
        ax.set_title(f"{names.get(key, key)}: detailed − average model", fontsize=9)
        if row == 0:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return fig
