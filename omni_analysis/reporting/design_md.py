"""``design.md``: unknown wheel angles, the best constant radius, design maps."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..studies.design import DesignMap, WheelAngleStudy
from .tables import markdown_table

__all__ = ["design_report", "design_summary"]


def _mm(x: float) -> str:
    return f"{1e3 * x:.1f}"


def _wheel_angle_rows(studies: list[WheelAngleStudy]) -> list[str]:
    header = [
        "case",
        "draws",
        "error median [mm]",
        "95th pct [mm]",
        "worst [mm]",
        "at φ(0) = 0 [mm] (percentile)",
        "sliding median / 95th pct / φ(0)=0 [s]",
        "switches median (range)",
    ]
    rows = []
    for st in studies:
        s = st.summary()
        e, sl, sw, p0 = s["position_error"], s["sliding_time"], s["switches"], s["paper_phi0"]
        rows.append(
            [
                st.name,
                s["draws"],
                _mm(e["median"]),
                _mm(e["p95"]),
                _mm(e["max"]),
                f"{_mm(p0['position_error'])} ({p0['position_error_rank']:.0f})",
                f"{sl['median']:.2f} / {sl['p95']:.2f} / {p0['sliding_time']:.2f}",
                f"{sw['median']:.0f} ({sw['min']:.0f}–{sw['max']:.0f})",
            ]
        )
    return markdown_table(header, rows, "lrrrrrll")


def _radius_rows(studies: list[WheelAngleStudy]) -> list[str]:
    header = [
        "case",
        "best L per draw [mm]: median (range)",
        "its error reduction, median",
        "robust L for the 95th pct [mm]",
        "95th pct: L_a → robust [mm]",
        "robust L for the worst [mm]",
        "worst: L_a → robust [mm]",
    ]
    rows = []
    for st in studies:
        s = st.summary()
        b, p, w = s["best_radius"], s["robust_radius_p95"], s["robust_radius_max"]
        rows.append(
            [
                st.name,
                f"{_mm(b['median'])} ({_mm(b['min'])}–{_mm(b['max'])})",
                f"{100 * b['error_reduction_median']:.0f} %",
                _mm(p["radius"]),
                f"{_mm(p['average_error'])} → {_mm(p['error'])}",
                _mm(w["radius"]),
                f"{_mm(w['average_error'])} → {_mm(w['error'])}",
            ]
        )
    return markdown_table(header, rows, "llrrlrl")


def _at(name: str, value: float) -> str:
    """``"speed along the circle [m/s]"``, 0.42 -> ``"speed along the circle 0.42 m/s"``."""
    if name.endswith("]") and " [" in name:
        label, unit = name[:-1].rsplit(" [", 1)
        return f"{label} {value:.3g}" if unit == "-" else f"{label} {value:.3g} {unit}"
    return f"{name} {value:.3g}"


def _map_lines(dmap: DesignMap, fig: str) -> list[str]:
    err = dmap.error
    finite = err[np.isfinite(err)]
    lines = [f"### {dmap.title[0].upper()}{dmap.title[1:]}", "", f"![{dmap.title}]({fig})", ""]
    lines += ["*Each cell is one run from φ(0) = 0; brighter is a larger error.*", ""]
    if finite.size:
        j, i = np.unravel_index(np.nanargmax(err), err.shape)
        lo_j, lo_i = np.unravel_index(np.nanargmin(err), err.shape)
        lines.append(
            f"Largest error {_mm(float(err[j, i]))} mm ({_at(dmap.x_name, dmap.x[i])}, "
            f"{_at(dmap.y_name, dmap.y[j])}); smallest {_mm(float(err[lo_j, lo_i]))} mm "
            f"({_at(dmap.x_name, dmap.x[lo_i])}, {_at(dmap.y_name, dmap.y[lo_j])})."
        )
    if dmap.failures:
        lines.append(f"{dmap.failures} grid point(s) did not finish (a budget or Zeno guard).")
    return [*lines, ""]


def design_report(
    studies: list[WheelAngleStudy], maps: tuple[DesignMap, ...], figures: dict[str, str]
) -> str:
    """The design report (Markdown).

    Parameters
    ----------
    studies : list of WheelAngleStudy
        The Monte-Carlo over the initial wheel angles, per case.
    maps : tuple of DesignMap
        The design maps.
    figures : dict
        Relative paths: ``"distribution"``, ``"radius"``, and one per map title.

    Returns
    -------
    str
        Markdown.
    """
    draws = studies[0].summary()["draws"] if studies else 0
    lines = [
        "# Design studies",
        "",
        "What the paper leaves open: its results rest on one initial wheel position, φ(0) = 0, "
        "and one design. Each number below compares the detailed (switched) model with a "
        "constant-radius model, both driven by the paper's open-loop input (the average "
        "model's inverse dynamics) for 30 s: the largest distance between their positions, on "
        "a 10 ms grid.",
        "",
        "## Unknown initial wheel angles",
        "",
        f"{draws} draws per case of φ(0), uniform on one period of the contact law "
        "(the percentile of φ(0) = 0 among them in brackets):",
        "",
        *_wheel_angle_rows(studies),
        "",
        f"![distribution over the wheel angles]({figures['distribution']})",
        "",
        "*The average model's error over random initial wheel angles, per case; the "
        "vermillion line is the paper's φ(0) = 0, the dotted one the 95th percentile.*",
        "",
    ]
    for st in studies:
        rank = st.paper["position_error_rank"]
        verdict = (
            "a favourable draw" if rank < 25 else "an unfavourable draw" if rank > 75 else "typical"
        )
        lines.append(
            f"- {st.name}: φ(0) = 0 is {verdict} — {rank:.0f} % of the draws have a smaller "
            f"error; the median draw's error is {_mm(float(np.median(st.position_error)))} mm "
            f"against {_mm(st.paper['position_error'])} mm at φ(0) = 0."
        )
    lines += [
        "",
        "## The best constant radius",
        "",
        "For each draw, the constant radius L (the average model's form, "
        '`simulate(model="constant:L")`) with the smallest error, on '
        f"{len(studies[0].radii) if studies else 0} radii from D_in to D_out; and the one L "
        "that minimises the 95th percentile or the worst error over all draws, with the "
        "paper's average radius L_a = (D_in+D_out)/2 beside it:",
        "",
        *_radius_rows(studies),
        "",
        f"![error against the constant radius]({figures['radius']})",
        "",
        "*The error of a model with one constant radius, against that radius: the median, "
        "95th percentile and worst over the draws; the dotted line is the paper's average "
        "radius.*",
        "",
        "## Design maps (φ(0) = 0)",
        "",
        "Circles of 1 m as in the paper's cases; the speed axis scales Case 1's speed "
        "(0.209 m/s) from 0.25 to 2 times. Each point is one run from φ(0) = 0: the wheel-angle "
        "study above shows how far one run can sit from the typical one, so read the maps for "
        "their trends (D_in/D_out nearer 1: less error; faster rotation: more), not for "
        "single cells.",
        "",
    ]
    for dmap in maps:
        lines += _map_lines(dmap, figures[dmap.title])
    return "\n".join(lines).rstrip() + "\n"


def design_summary(studies: list[WheelAngleStudy], maps: tuple[DesignMap, ...]) -> dict[str, Any]:
    """The ``design`` section of ``summary.json``.

    Parameters
    ----------
    studies : list of WheelAngleStudy
        Per case.
    maps : tuple of DesignMap
        The maps.

    Returns
    -------
    dict
        ``wheel_angles`` (per case) and ``maps``.
    """
    return {
        "wheel_angles": {st.name: st.summary() for st in studies},
        "maps": [m.summary() for m in maps],
    }
