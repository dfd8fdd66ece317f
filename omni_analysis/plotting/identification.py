"""Figures of an identification: ``result.plot("fit" | "residuals" | "intervals")`` (the fit
against the log, its residuals, its intervals), ``check.plot("errors" | "path")`` of a
held-out :class:`ValidationResult` and ``plan.plot()`` of an :class:`Excitation`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies.experiment import Excitation
from ..studies.identification import WIDE, IdentificationResult
from ..studies.validation import ValidationResult
from ._registry import draws
from ._style import COLORS, legend_below, legend_right
from ._style import axes_for as _axes
from ._style import plain_log_labels as _plain_log_labels

__all__ = [
    "excitation_figure",
    "fit_figure",
    "intervals_figure",
    "residuals_figure",
    "validation_errors_figure",
    "validation_path_figure",
]


def _panels(result: IdentificationResult, ax: Any, title: str, heights: tuple[float, float]):  # type: ignore[no-untyped-def]
    """The log, whether it has a pose, and the figure: one panel, or two with the pose
    (``heights`` [in] of the figure without and with it)."""
    if result.log is None:
        raise ValueError("the result carries no log to plot against")
    pose = "pose" in result.residuals
    fig, axes = _axes(ax, 2 if pose else 1, title, (9, heights[pose]))
    return result.log, pose, fig, axes


@draws(IdentificationResult, "fit")
def fit_figure(result: IdentificationResult, *, ax: Sequence[Axes] | None = None) -> Figure:
    """Measured and fitted encoder angles (and the motion-capture path) against time.

    Parameters
    ----------
    result : IdentificationResult
        The fit.
    ax : sequence of Axes, optional
        Where to draw: two (angles, and the path when the pose was logged) or one.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    log, pose, fig, axes = _panels(
        result, ax, "Identification: the fitted model against the log", (3.6, 6.4)
    )
    if ax is None and pose:  # the path is not a time plot: unshare its axes
        fig.clear()
        axes = list(fig.subplots(2, 1, squeeze=False)[:, 0])
        fig.suptitle("Identification: the fitted model against the log")
    t = log.time - log.time[0]
    fitted = log.encoder_angles + result.residuals["encoders"]
    for i in range(log.n_wheels):
        (line,) = axes[0].plot(t, fitted[i], lw=1.0, label=f"wheel {i + 1}, fitted")
        step = max(1, t.size // 200)
        axes[0].plot(
            t[::step],
            log.encoder_angles[i, ::step],
            ".",
            ms=3,
            color=line.get_color(),
            label=f"wheel {i + 1}, encoder",
        )
    axes[0].set_xlabel("time since the log's start [s]")
    axes[0].set_ylabel("encoder angle [rad]")
    legend_right(axes[0])
    axes[0].grid(alpha=0.3)
    if pose:
        model = log.pose + result.residuals["pose"]
        axes[1].plot(log.pose[0], log.pose[1], ".", ms=2, color="0.5", label="motion capture")
        axes[1].plot(model[0], model[1], lw=1.0, label="fitted model")
        axes[1].set_xlabel("x [m]")
        axes[1].set_ylabel("y [m]")
        axes[1].set_aspect("equal", adjustable="datalim")
        legend_right(axes[1])
        axes[1].grid(alpha=0.3)
    return fig


@draws(IdentificationResult, "residuals")
def residuals_figure(result: IdentificationResult, *, ax: Sequence[Axes] | None = None) -> Figure:
    """Model minus log against time: each encoder [mrad] and, when logged, the pose.

    Parameters
    ----------
    result : IdentificationResult
        The fit.
    ax : sequence of Axes, optional
        Where to draw: two (encoders, pose) or one (encoders only).

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    log, pose, fig, axes = _panels(
        result, ax, "Identification residuals (model minus log)", (3.2, 5.4)
    )
    t = log.time - log.time[0]
    q = result.noise["encoder"] * np.sqrt(12.0)
    for i in range(log.n_wheels):
        axes[0].plot(t, result.residuals["encoders"][i] * 1e3, lw=0.6, label=f"wheel {i + 1}")
    axes[0].axhspan(-q * 1e3, q * 1e3, color="0.85", zorder=0, label="± one encoder count")
    axes[0].set_ylabel("encoder residual [mrad]")
    legend_right(axes[0])
    if pose:
        r = result.residuals["pose"]
        axes[1].plot(t, r[0] * 1e3, lw=0.6, label="x [mm]")
        axes[1].plot(t, r[1] * 1e3, lw=0.6, label="y [mm]")
        axes[1].plot(t, r[2] * 1e3, lw=0.6, label="heading [mrad]")
        axes[1].set_ylabel("pose residual [mm, mrad]")
        legend_right(axes[1])
    axes[-1].set_xlabel("time since the log's start [s]")
    for a in axes:
        a.grid(alpha=0.3)
    return fig


@draws(IdentificationResult, "intervals")
def intervals_figure(result: IdentificationResult, *, ax: Axes | None = None) -> Figure:
    """How sure the fit is of each value: the 95 % interval's half-width relative to it.

    Parameters
    ----------
    result : IdentificationResult
        The fit.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    names = list(result.fit)
    fig, axes = _axes(ax, 1, "How sure the fit is: 95 % intervals", (7, 0.45 * len(names) + 1.8))
    a = axes[0]
    y = np.arange(len(names))[::-1]
    widths = []
    for name in names:
        lo, hi = result.intervals[name]
        widths.append(100 * 0.5 * (hi - lo) / abs(result.estimates[name]))
    finite = [w for w in widths if np.isfinite(w) and w > 0]
    top = max([WIDE * 100, *finite]) * 3
    for k, w in enumerate(widths):
        if np.isfinite(w) and w > 0:
            a.barh(y[k], w, color="#0072B2" if w <= WIDE * 100 else "#D55E00", height=0.6)
        else:
            a.barh(y[k], top, color="#D55E00", height=0.6, alpha=0.3)
            a.annotate(
                "not determined",
                (top, y[k]),
                xytext=(-4, 0),
                textcoords="offset points",
                ha="right",
                va="center",
            )
    a.axvline(WIDE * 100, color="#D55E00", lw=1, ls="--")
    a.annotate(
        f"±{WIDE:.0%}: not identifiable beyond",
        (WIDE * 100, y[0] + 0.5),
        xytext=(4, 0),
        textcoords="offset points",
        fontsize="small",
        color="#D55E00",
        va="bottom",
    )
    a.set_xscale("log")
    _plain_log_labels(a.xaxis)
    a.set_xlim(min([*finite, 1.0]) / 3, top)
    a.set_ylim(-0.6, len(names) - 0.1)
    a.set_yticks(y, names)
    a.set_ylabel("fitted field")
    a.set_xlabel("95 % interval half-width, relative to the value [%]")
    a.grid(alpha=0.3, axis="x")
    return fig


@draws(ValidationResult, "errors")
def validation_errors_figure(
    check: ValidationResult, *, ax: Sequence[Axes] | None = None
) -> Figure:
    """How well each model predicts the held-out log: RMS and largest error per signal.

    Parameters
    ----------
    check : ValidationResult
        The check.
    ax : sequence of Axes, optional
        Where to draw: two (encoders, pose) with motion capture, else one.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    pose = check.log.pose is not None
    title = f"Prediction of a log the fit did not see ({check.calibration:g} s calibration)"
    fig, axes = _axes(ax, 2 if pose else 1, title, (8, 5.6 if pose else 3.4))
    groups = [[f"phi{i + 1}" for i in range(check.log.n_wheels)]]
    units = [("encoder error [mrad]", 1e3)]
    if pose:
        groups.append(["x", "y", "theta"])
        units.append(("pose error [mm, mrad]", 1e3))
    for a, names, (label, scale) in zip(axes, groups, units, strict=True):
        x = np.arange(len(names))
        for k, (model, stat) in enumerate(
            (("detailed", "rms"), ("detailed", "max"), ("average", "rms"), ("average", "max"))
        ):
            values = getattr(check, stat)[model]
            a.bar(
                x + (k - 1.5) * 0.2,
                [values[n] * scale for n in names],
                0.2,
                label=f"{model} model, {'RMS' if stat == 'rms' else 'largest'}",
                color=COLORS[k],
            )
        a.set_xticks(x, names)
        a.set_yscale("log")
        _plain_log_labels(a.yaxis)
        a.set_ylabel(label)
        a.grid(False, axis="x")
    legend_below(fig, axes, ncols=2)
    return fig


@draws(ValidationResult, "path")
def validation_path_figure(check: ValidationResult, *, ax: Axes | None = None) -> Figure:
    """The motion-capture path against both models' predictions.

    Parameters
    ----------
    check : ValidationResult
        The check (its log must have motion capture).
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    if check.log.pose is None:
        raise ValueError("the log has no motion capture: there is no path to compare")
    fig, (a,) = _axes(ax, 1, "Held-out log: measured path and predictions", (6.4, 6.4))
    a.plot(check.log.pose[0], check.log.pose[1], ".", ms=2, color="0.5", label="motion capture")
    for model, style in (("detailed", {}), ("average", {"ls": "--"})):
        X = check.predicted[model]
        a.plot(X[0], X[1], lw=1.0, label=f"{model} model", **style)
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_aspect("equal", adjustable="datalim")
    legend_below(fig, [a], ncols=3)
    return fig


@draws(Excitation, "voltages")
def excitation_figure(plan: Excitation, *, ax: Axes | None = None) -> Figure:
    """The voltages an identification experiment plays, each held to the next sample.

    Parameters
    ----------
    plan : Excitation
        The experiment.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.
    """
    title = f"Identification experiment for {', '.join(plan.fit)}: voltages to play"
    fig, (a,) = _axes(ax, 1, title, (8, 3.6))
    for i, u in enumerate(plan.voltages):
        a.step(plan.times, u, where="post", lw=1.0, label=f"u{i + 1}")
    a.set_xlabel("time t [s]")
    a.set_ylabel("motor voltage [V]")
    legend_right(a)
    return fig
