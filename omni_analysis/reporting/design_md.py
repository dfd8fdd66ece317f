"""``design.md``: what drives the average model's error and which design choice reduces it —
the Sobol' indices, the maps of the design, unknown wheel angles, the best constant radius;
every Monte-Carlo figure with its interval."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.parameters import RobotParameters
from ..model.references import paper_case
from ..studies.design import WheelAngleStudy
from ..studies.design_maps import DRIFT_FLOOR, SPEED_FACTORS, DesignMap
from ..studies.design_radius import COMPARISON_STEP, COMPARISON_TIME
from ..studies.sensitivity import SensitivityStudy
from ._format import format_interval, format_mm, format_mm_interval
from .design_maps_md import design_effect, map_lines, sensitivity_lines
from .tables import markdown_table

__all__ = ["design_report", "design_summary"]


def _ci(values: list[float]) -> str:
    return format_mm_interval(values[0], values[1])


def _wheel_angle_rows(summaries: list[dict[str, Any]]) -> list[str]:
    header = [
        "case",
        "draws",
        "error median [mm] [95 % CI]",
        "95th pct [mm] [95 % CI]",
        "worst [mm] (exceeds pct)",
        "at φ(0) = 0 [mm] (percentile)",
        "sliding median / 95th pct / φ(0)=0 [s]",
        "switches median (range)",
    ]
    rows = []
    for s in summaries:
        e, sl, sw, p0 = s["position_error"], s["sliding_time"], s["switches"], s["paper_phi0"]
        rows.append(
            [
                s["name"],
                s["draws"],
                f"{format_mm(e['median'])} {_ci(e['median_ci95'])}",
                f"{format_mm(e['p95'])} {_ci(e['p95_ci95'])}",
                f"{format_mm(e['max'])} (p{e['max_exceeds_percentile']:.1f})",
                f"{format_mm(p0['position_error'])} ({p0['position_error_rank']:.0f})",
                f"{sl['median']:.2f} / {sl['p95']:.2f} / {p0['sliding_time']:.2f}",
                f"{sw['median']:.0f} ({sw['min']:.0f}–{sw['max']:.0f})",
            ]
        )
    return markdown_table(header, rows, "lrrrrrll")


def _radius_rows(summaries: list[dict[str, Any]]) -> list[str]:
    header = [
        "case",
        "run or statistic",
        "best L [mm]",
        "error at L_a → best L [mm]",
        "gain",
        "kinematic L [mm]",
        "error at kinematic L [mm]",
    ]
    rows = []
    for s in summaries:
        zero, p, w = s["paper_phi0_radius"], s["robust_radius_p95"], s["robust_radius_max"]
        b = s["best_radius"]
        rows += [
            [
                s["name"],
                "φ(0) = 0: largest error (RMS)",
                f"{format_mm(zero['radius'])}",
                f"{format_mm(zero['average_error'])} → {format_mm(zero['error'])} "
                f"({format_mm(zero['average_rms_error'])} → {format_mm(zero['rms_error'])})",
                f"{100 * zero['gain']:.0f} %",
                format_mm(zero["kinematic_radius"]),
                format_mm(zero["kinematic_error"]),
            ],
            [
                "",
                "each draw: median best L [95 % CI] (range)",
                f"{format_mm(b['median'])} {_ci(b['median_ci95'])} "
                f"({format_mm(b['min'])}–{format_mm(b['max'])})",
                "",
                f"{100 * b['error_reduction_median']:.0f} % (median)",
                "",
                "",
            ],
            [
                "",
                "95th pct over the draws [95 % CI]",
                format_mm(p["radius"]),
                f"{format_mm(p['average_error'])} {_ci(p['average_error_ci95'])} → "
                f"{format_mm(p['error'])} {_ci(p['error_ci95'])}",
                f"{100 * p['gain']:.0f} %",
                format_mm(p["kinematic_radius"]),
                format_mm(p["kinematic_error"]),
            ],
            [
                "",
                "worst over the draws",
                format_mm(w["radius"]),
                f"{format_mm(w['average_error'])} → {format_mm(w['error'])}",
                f"{100 * w['gain']:.0f} %",
                format_mm(w["kinematic_radius"]),
                format_mm(w["kinematic_error"]),
            ],
        ]
    return markdown_table(header, rows, "llrlrrr")


def _radius_verdicts(studies: list[WheelAngleStudy]) -> list[str]:
    lines = []
    for st in studies:
        p = st.robust["p95"]
        if (resolved := p.gain_resolved) is not None:
            lines.append(
                f"- {st.name}: the robust radius {format_mm(p.radius)} mm lowers the 95th "
                f"percentile from {format_mm(p.average_error)} to {format_mm(p.error)} mm; "
                + (
                    "the two intervals do not overlap: the gain is resolved."
                    if resolved
                    else "the two intervals overlap: with these draws the gain is not "
                    "resolved from the Monte-Carlo noise."
                )
            )
    for st in studies:
        z = st.paper_choice
        agree = abs(z.kinematic_radius - z.radius) <= 1e-3
        lines.append(
            f"- {st.name}: the best radius for φ(0) = 0 is {format_mm(z.radius)} mm "
            f"({format_mm(z.radius - st.average_radius)} mm from L_a), the kinematic one "
            f"{format_mm(z.kinematic_radius)} mm: the dynamic and the kinematic choice "
            + (
                "agree (within 1 mm)."
                if agree
                else f"disagree by {format_mm(abs(z.kinematic_radius - z.radius))} mm, and the "
                f"kinematic radius gives {format_mm(z.kinematic_error)} mm of error against "
                f"{format_mm(z.average_error)} mm at L_a."
            )
        )
    return lines


def _nearest(values: np.ndarray, x: float) -> int:
    return int(np.argmin(np.abs(np.asarray(values) - x)))


def _effects(robot: RobotParameters, maps: tuple[DesignMap, ...]) -> dict[str, dict[str, Any]]:
    """The two design choices the maps measure: D_in/D_out at Case 1's speed, switches per
    shaft turn at the robot's D_in/D_out."""
    speed = paper_case(1).radius * paper_case(1).alpha
    out = {}
    for dmap in maps:
        if dmap.y_name.startswith("D_in / D_out") and dmap.x_name.startswith("speed"):
            out["D_in/D_out"] = design_effect(dmap, _nearest(dmap.x, speed))
        if dmap.y_name.startswith("switches per shaft turn"):
            column = _nearest(dmap.x, robot.D_in / robot.D_out)
            out["switches per turn"] = design_effect(dmap, column)
    return out


def _at(name: str, value: float) -> str:
    """``"speed along the circle [m/s]"``, 0.42 -> ``"speed along the circle 0.42 m/s"``."""
    label, unit = name[:-1].rsplit(" [", 1) if name.endswith("]") else (name, "-")
    return f"{label} {value:.3g}" if unit == "-" else f"{label} {value:.3g} {unit}"


def _effect_line(name: str, e: dict[str, Any]) -> str:
    m0, m1 = e["median_from"], e["median_to"]
    verb = "lowers" if m1 < m0 else "raises"
    sure = (
        "the intervals are apart: resolved"
        if e["resolved"]
        else "the intervals overlap: not resolved with these draws"
    )
    return (
        f"- **{name}** from {e['from']:.3g} to {e['to']:.3g} (at {_at(e['at_name'], e['at'])}) "
        f"{verb} the median error from {format_mm(m0)} {_ci(e['median_from_ci95'])} to "
        f"{format_mm(m1)} {_ci(e['median_to_ci95'])} mm ({max(m0, m1) / min(m0, m1):.1f}x; {sure})."
    )


def _why_line(maps: tuple[DesignMap, ...]) -> str:
    """The mechanism the maps show: the error follows the wheels' lever-arm drift."""
    rhos = [d["spearman_rho"] for d in (m.drift_explanation() for m in maps)]
    rhos = [r for r in rhos if r is not None]
    if not rhos:
        return ""
    return (
        "- **Why**: a wheel's kinematics differ from the average model's by (L_i − L_a) ω, so "
        "the error grows where a wheel dwells on one radius while the robot rotates. The "
        "integral of that difference, the lever-arm drift (`lever_arm_drift`), ranks the maps' "
        f"cells much as the error does (Spearman ρ from {min(rhos):.2f} to {max(rhos):.2f} "
        f"over the {len(rhos)} maps). It is zero without rotation (the error, much smaller "
        "there, has other causes), and each wheel's share of it is proportional to "
        "D_out − D_in for a given sequence of sectors."
    )


def _answers(
    robot: RobotParameters,
    studies: list[WheelAngleStudy],
    maps: tuple[DesignMap, ...],
    sensitivity: SensitivityStudy,
) -> list[str]:
    """The report's answers first: what drives the error, what reduces it, by how much."""
    ix = sensitivity.log_error
    order = np.argsort(-ix.total)
    drivers = ", ".join(
        f"{sensitivity.groups[k]} {format_interval(ix.total[k], ix.total_ci[k])}" for k in order
    )
    lead = (
        f"led by {' and '.join(ix.leading)} (resolved)"
        if ix.leading
        else "no leading group resolved at this sample size"
    )
    lines = [
        "## The answers",
        "",
        f"- **What drives the error** (total Sobol' indices of log(error), 95 % intervals; "
        f"N = {sensitivity.base_samples}): {lead}. In order: {drivers}. The initial wheel "
        "angles are the share chance takes.",
    ]
    effects = _effects(robot, maps)
    if "D_in/D_out" in effects:
        lines.append(_effect_line("D_in/D_out", effects["D_in/D_out"]))
    if "switches per turn" in effects:
        lines.append(_effect_line("Switches per shaft turn", effects["switches per turn"]))
    if why := _why_line(maps):
        lines.append(why)
    for st in studies:
        p = st.robust["p95"]
        if (resolved := p.gain_resolved) is None:
            continue
        lines.append(
            f"- **A constant radius other than L_a** ({st.name}): {format_mm(p.radius)} mm "
            f"lowers the 95th percentile from {format_mm(p.average_error)} "
            f"{_ci(p.average_error_ci95)} to "
            f"{format_mm(p.error)} {_ci(p.error_ci95)} mm ({100 * p.gain:.0f} %; "
            + ("resolved)." if resolved else "the intervals overlap: not resolved).")
        )
    return [*lines, ""]


def design_report(
    robot: RobotParameters,
    studies: list[WheelAngleStudy],
    maps: tuple[DesignMap, ...],
    sensitivity: SensitivityStudy,
    figures: dict[str, str],
) -> str:
    """The design report (Markdown).

    Parameters
    ----------
    robot : RobotParameters
        The robot the studies ran on.
    studies : list of WheelAngleStudy
        The Monte-Carlo over the initial wheel angles, per case.
    maps : tuple of DesignMap
        The maps of the design.
    sensitivity : SensitivityStudy
        The Sobol' indices.
    figures : dict
        Relative paths: ``"distribution"``, ``"radius"``, ``"sensitivity"``, ``"drift"`` and
        one per map title.

    Returns
    -------
    str
        Markdown.
    """
    summaries = [st.summary() for st in studies]  # each bootstraps its intervals: once
    case_speed = paper_case(1).radius * paper_case(1).alpha
    lines = [
        "# Design studies",
        "",
        "The paper's closing question: how do the trajectory and the design influence the "
        "average model's error? Each number below compares the detailed (switched) model with "
        "a constant-radius model, both driven by the paper's open-loop input (the average "
        f"model's inverse dynamics) for {COMPARISON_TIME:g} s: the largest distance between "
        f"their positions, on a {1e3 * COMPARISON_STEP:g} ms grid. Every Monte-Carlo figure "
        "carries its 95 % interval (bootstrap "
        "percentile) and its number of draws.",
        "",
        *_answers(robot, studies, maps, sensitivity),
        "## What drives the error",
        "",
        *sensitivity_lines(sensitivity, figures["sensitivity"]),
        "## Maps of the design",
        "",
        "Circles of 1 m as in the paper's cases; the speed axis scales Case 1's speed "
        f"({case_speed:.3g} m/s) from {SPEED_FACTORS[0]:g} to {SPEED_FACTORS[1]:g} times. Every "
        "cell is a Monte-Carlo over the initial wheel "
        "angles with the same draws in every cell (common random numbers: the phases of the "
        "contact law are shared, scaled by each cell's period), so neighbouring cells differ "
        "by the design, not by the draws.",
        "",
    ]
    for dmap in maps:
        lines += map_lines(dmap, figures[dmap.title])
    lines += _drift_section(maps, figures["drift"])
    lines += _wheel_angle_section(studies, summaries, figures)
    lines += _radius_section(studies, summaries, figures)
    return "\n".join(lines).rstrip() + "\n"


def _drift_section(maps: tuple[DesignMap, ...], fig: str) -> list[str]:
    """The maps' cells against their lever-arm drift: the mechanism behind the error."""
    return [
        "### What explains the maps: the lever-arm drift",
        "",
        f"![What explains the maps? The wheels' lever-arm drift]({fig})",
        "",
        "*Each cell of the three maps: its median error against its median lever-arm drift, "
        "with the median's 95 % interval, on log axes; the dashed line is error = drift; cells "
        f"whose drift is under {1e3 * DRIFT_FLOOR:g} mm (a robot that hardly rotates) left "
        "out.*",
        "",
        "A wheel's kinematics, R φ̇_i = cos ψ_i v_x + sin ψ_i v_y + L_i ω, differ from the "
        "average model's by (L_i − L_a) ω. Where a wheel's radius alternates quickly the "
        "difference averages out; where the wheel dwells on one radius while the robot rotates "
        "it does not. The lever-arm drift is its integral over the run, the largest over the "
        "wheels (`lever_arm_drift`): the rolling distance by which the radii departed from the "
        "average geometry. An explanation measured on these cells, not a bound.",
        "",
    ]


def _wheel_angle_section(
    studies: list[WheelAngleStudy], summaries: list[dict[str, Any]], figures: dict[str, str]
) -> list[str]:
    draws = summaries[0]["draws"] if summaries else 0
    lines = [
        "## Unknown initial wheel angles",
        "",
        f"{draws} draws per case of φ(0), uniform on one period of the contact law "
        "(the percentile of φ(0) = 0 among them in brackets):",
        "",
        *_wheel_angle_rows(summaries),
        "",
        f"![distribution over the wheel angles]({figures['distribution']})",
        "",
        "*The average model's error over random initial wheel angles, per case; the "
        "vermillion line is the paper's φ(0) = 0, the dotted one the 95th percentile.*",
        "",
    ]
    for s in summaries:
        e = s["position_error"]
        lines.append(
            f"- {s['name']}: the 95th percentile's interval is ±"
            f"{50 * (e['p95_ci95'][1] - e['p95_ci95'][0]) / e['p95']:.0f} % of it with "
            f"{e['draws']} draws; about {e['draws_for_5pct_p95']} draws would make it ±5 % "
            "(an estimate: the half-width shrinks as 1/√n). The worst of the draws only bounds "
            f"the true worst from below: with 95 % confidence it exceeds the "
            f"{e['max_exceeds_percentile']:.1f}th percentile."
        )
    for st, s in zip(studies, summaries, strict=True):
        rank = st.paper["position_error_rank"]
        verdict = (
            "a favourable draw" if rank < 25 else "an unfavourable draw" if rank > 75 else "typical"
        )
        e = s["position_error"]
        lines.append(
            f"- {st.name}: φ(0) = 0 is {verdict} — {rank:.0f} % of the draws have a smaller "
            f"error; the median draw's error is {format_mm(e['median'])} "
            f"{_ci(e['median_ci95'])} mm against {format_mm(st.paper['position_error'])} mm "
            "at φ(0) = 0."
        )
    return [*lines, ""]


def _radius_section(
    studies: list[WheelAngleStudy], summaries: list[dict[str, Any]], figures: dict[str, str]
) -> list[str]:
    return [
        "## The best constant radius",
        "",
        "The constant radius L (the average model's form, "
        '`simulate(model="constant:L")`) with the smallest error, found by Brent\'s method '
        "to 0.1 mm inside the bracket of "
        f"{len(studies[0].radii) if studies else 0} radii from D_in to D_out: for the paper's "
        "run (φ(0) = 0), for each draw, and the one L that minimises the 95th percentile or "
        "the worst error over all draws; with the paper's average radius L_a = (D_in+D_out)/2 "
        "and the kinematic choice (the constant radius that best matches the wheel speeds: "
        "the ω²-weighted mean of the radii the wheels had; for the draws their mean) beside "
        "it. The gain is the share of L_a's error the best L removes:",
        "",
        *_radius_rows(summaries),
        "",
        *_radius_verdicts(studies),
        "",
        f"![error against the constant radius]({figures['radius']})",
        "",
        "*The error of a model with one constant radius, against that radius: the median, "
        "95th percentile and worst over the draws; the dotted line is the paper's average "
        "radius.*",
        "",
    ]


def design_summary(
    robot: RobotParameters,
    studies: list[WheelAngleStudy],
    maps: tuple[DesignMap, ...],
    sensitivity: SensitivityStudy,
) -> dict[str, Any]:
    """The ``design`` section of ``summary.json``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    studies : list of WheelAngleStudy
        Per case.
    maps : tuple of DesignMap
        The maps.
    sensitivity : SensitivityStudy
        The Sobol' indices.

    Returns
    -------
    dict
        ``wheel_angles`` (per case), ``maps``, ``sensitivity`` and ``effects`` (the design
        choices the maps measure).
    """
    return {
        "wheel_angles": {st.name: st.summary() for st in studies},
        "maps": [m.summary() for m in maps],
        "sensitivity": sensitivity.summary(),
        "effects": _effects(robot, maps),
    }
