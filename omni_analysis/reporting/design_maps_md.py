"""The parts of ``design.md`` on the maps of the design and the Sobol' indices."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..studies.design_maps import DRIFT_FLOOR, WIDE_INTERVAL, DesignMap, MapEstimate
from ..studies.design_radius import COMPARISON_TIME
from ..studies.sensitivity import MAX_LEADING, SensitivityStudy
from ._format import format_interval, format_mm, format_mm_interval
from .tables import markdown_table

__all__ = [
    "TABLE_COLUMNS",
    "design_effect",
    "drift_line",
    "map_lines",
    "ordered_pairs",
    "sensitivity_lines",
]

#: a map's cells are tabulated when it has at most this many columns (else summary.json)
TABLE_COLUMNS = 8


def _cell(est: MapEstimate, j: int, i: int) -> str:
    if not np.isfinite(est.value[j, i]):
        return "failed"
    mark = " ◦" if est.wide()[j, i] else ""
    return f"{format_mm(est.value[j, i])} {format_mm_interval(est.low[j, i], est.high[j, i])}{mark}"


def _axis_value(v: float) -> str:
    return f"{v:.3g}"


def _table(dmap: DesignMap, est: MapEstimate) -> list[str]:
    header = [f"{dmap.y_name} \\ {dmap.x_name}", *(_axis_value(v) for v in dmap.x)]
    rows = [
        [_axis_value(yv), *(_cell(est, j, i) for i in range(len(dmap.x)))]
        for j, yv in enumerate(dmap.y)
    ]
    return markdown_table(header, rows, "r" * (len(dmap.x) + 1))


def ordered_pairs(est: MapEstimate, axis: int) -> tuple[int, int, int]:
    """Neighbouring cells along ``axis`` whose intervals do not overlap, and how they order.

    Parameters
    ----------
    est : MapEstimate
        A statistic of a map.
    axis : {0, 1}
        0: along the map's y (rows), 1: along its x (columns).

    Returns
    -------
    tuple of int
        ``(resolved pairs, of them increasing with the axis, decreasing)``.
    """
    lo, hi = (np.moveaxis(a, axis, 0) for a in (est.low, est.high))
    up = np.asarray(lo[1:] > hi[:-1])
    down = np.asarray(hi[1:] < lo[:-1])
    return int(up.sum() + down.sum()), int(up.sum()), int(down.sum())


def _order_line(dmap: DesignMap) -> str:
    parts = []
    for axis, name in ((0, dmap.y_name), (1, dmap.x_name)):
        n, up, down = ordered_pairs(dmap.median, axis)
        label = name.split(" [")[0]
        if n == 0:
            parts.append(f"no neighbouring pair along {label} is resolved")
        else:
            parts.append(
                f"along {label}, {n} neighbouring pair(s) are resolved (intervals apart): "
                f"{up} rise and {down} fall with it"
            )
    return "Order of the medians: " + "; ".join(parts) + "."


def drift_line(dmap: DesignMap) -> str:
    """What explains a map's errors: the rank correlation with the lever-arm drift.

    Parameters
    ----------
    dmap : DesignMap
        The map.

    Returns
    -------
    str
        One sentence (empty when the map has too few cells to rank).
    """
    d = dmap.drift_explanation()
    if d["spearman_rho"] is None:
        return ""
    text = (
        f"What explains it: the cells' median error ranks with their median lever-arm drift "
        f"(Spearman ρ = {d['spearman_rho']:.2f} over {d['cells']} cells)"
    )
    if d["error_over_drift"] is not None:
        lo, mid, hi = d["error_over_drift"]
        text += f"; where the drift exceeds {1e3 * DRIFT_FLOOR:g} mm the error is {lo:.1f} to "
        text += f"{hi:.1f} times it "
        text += f"(median {mid:.1f})"
    return text + "."


def map_lines(dmap: DesignMap, fig: str) -> list[str]:
    """One map's part: the figure, the order of its cells, the tables of cells.

    Parameters
    ----------
    dmap : DesignMap
        The map.
    fig : str
        Relative path of its figure.

    Returns
    -------
    list of str
        Markdown lines.
    """
    marked = int(dmap.median.wide().sum()), int(dmap.p95.wide().sum())
    cells = dmap.median.value.size
    lines = [f"### {dmap.title[0].upper()}{dmap.title[1:]}", "", f"![{dmap.title}]({fig})", ""]
    lines += [
        f"*Left the median, right the 95th percentile of the error over the {dmap.draws} draws "
        "of every cell (the same draws in every cell); one colour scale; a dot marks a cell "
        f"whose 95 % interval is wider than {WIDE_INTERVAL:.0%} of its value.*",
        "",
        f"{_order_line(dmap)} Marked cells: {marked[0]} of {cells} medians, {marked[1]} of "
        f"{cells} 95th percentiles.",
        "",
    ]
    if explained := drift_line(dmap):
        lines += [explained, ""]
    if len(dmap.x) <= TABLE_COLUMNS:
        for est, what in ((dmap.median, "Median"), (dmap.p95, "95th percentile")):
            lines += [
                f"{what} of the error [mm] [95 % interval] (◦: interval wider than "
                f"{WIDE_INTERVAL:.0%}):",
                "",
                *_table(dmap, est),
                "",
            ]
    else:
        lines += ["The cells' values and intervals are in `summary.json` (`design.maps`).", ""]
    if dmap.failures:
        lines += [f"{dmap.failures} run(s) did not finish (a budget or Zeno guard).", ""]
    return lines


def design_effect(dmap: DesignMap, column: int) -> dict[str, Any]:
    """The median error at the first and the last row of one column, and whether they differ.

    Parameters
    ----------
    dmap : DesignMap
        The map (its rows the design variable).
    column : int
        The column (a value of the other variable).

    Returns
    -------
    dict
        ``from``/``to`` (row values), ``at``/``at_name`` (the column), ``median_from``/
        ``median_to`` with ``ci95``, ``ratio`` and ``resolved`` (the two intervals apart).
    """
    m = dmap.median
    a, b = (0, column), (len(dmap.y) - 1, column)
    resolved = bool(m.high[b] < m.low[a] or m.low[b] > m.high[a])
    return {
        "from": float(dmap.y[0]),
        "to": float(dmap.y[-1]),
        "at": float(dmap.x[column]),
        "at_name": dmap.x_name,
        "median_from": float(m.value[a]),
        "median_from_ci95": [float(m.low[a]), float(m.high[a])],
        "median_to": float(m.value[b]),
        "median_to_ci95": [float(m.low[b]), float(m.high[b])],
        "ratio": float(m.value[a] / m.value[b]) if m.value[b] > 0 else float("nan"),
        "resolved": resolved,
    }


def sensitivity_lines(study: SensitivityStudy, fig: str) -> list[str]:
    """The Sobol' part: the table of indices, the sums, what leads and how sure.

    Parameters
    ----------
    study : SensitivityStudy
        The study.
    fig : str
        Relative path of its figure.

    Returns
    -------
    list of str
        Markdown lines.
    """
    log, raw = study.log_error, study.error
    order = np.argsort(-log.total)
    header = [
        "group",
        "total, log(error) [95 % CI]",
        "first order, log(error)",
        "total, error [m]",
        "first order, error [m]",
    ]
    rows = [
        [
            study.groups[k],
            format_interval(log.total[k], log.total_ci[k]),
            format_interval(log.first[k], log.first_ci[k]),
            format_interval(raw.total[k], raw.total_ci[k]),
            format_interval(raw.first[k], raw.first_ci[k]),
        ]
        for k in order
    ]
    ranges = "; ".join(
        f"{n} {lo:.3g}–{hi:.3g}" + ("" if u == "-" else f" {u}")
        for n, _, lo, hi, u in study.space[:6]
    )
    lines = [
        f"Sobol' indices (SALib: Saltelli's sample on a scrambled Sobol' sequence, N = "
        f"{study.base_samples}, {study.runs} runs of {COMPARISON_TIME:g} s; bootstrap 95 % "
        "intervals) of the "
        "average model's largest position error over a design space sampled uniformly: "
        f"{ranges}; switches per shaft turn an even number from 4 to 32; each initial wheel "
        "angle uniform on one period of the contact law. The first-order index is the share "
        "of the variance a group explains alone, the total index the share it takes part in "
        "(with its interactions). The error spans about two orders of magnitude over this "
        "space, so the variance of the error itself is dominated by its largest values: the "
        "indices of log(error) (its relative variations) are the headline, those of the "
        "error in metres beside them, from the same runs.",
        "",
        *markdown_table(header, rows, "lllll"),
        "",
        f"![Sobol' indices]({fig})",
        "",
        "*Total and first-order indices of log(error) per group with their 95 % intervals.*",
        "",
    ]
    for ix in (log, raw):
        lead = (
            f"the leading group(s) — {', '.join(ix.leading)} — are resolved: their total "
            "indices' intervals lie above every other group's"
            if ix.leading
            else f"no set of at most {MAX_LEADING} groups is resolved from the others at "
            "this sample size"
        )
        lines.append(
            f"- {ix.output}: {lead}; the total indices sum to "
            f"{format_interval(ix.total_sum, ix.total_sum_ci)} and the first-order ones to "
            f"{ix.first_sum:.2f} (a sum of totals above 1, and of first orders below 1, is "
            "the variance shared by interactions)."
        )
    lines.append(
        f"- The sample: N started at the report's size and doubled (every run kept) until the "
        f"leading total indices of log(error) were resolved or N reached its cap; it ended at "
        f"N = {study.base_samples} ({'resolved' if study.resolved else 'not resolved'})."
        + (f" {study.failures} run(s) failed; their blocks are left out." if study.failures else "")
    )
    return [*lines, ""]
