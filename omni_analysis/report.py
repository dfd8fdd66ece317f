"""Reports for people: Markdown, PNG figures and a JSON summary, written atomically.

:func:`write_reports` builds every report into a temporary folder beside ``out`` and moves the
files into ``out`` only when all of them were made, so a failure leaves nothing half-written.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .contact import contact_modes
from .dynamics import moving_frame_matrices
from .linearization import nonrotating_lti
from .lmi import DwellTimeResult, minimum_dwell_time
from .openloop import (
    OpenLoopStudy,
    StatementCheck,
    check_paper_statements,
    open_loop_study,
)
from .openloop import format_vector as _vec
from .parameters import SCALAR_FIELDS, RobotParameters
from .perturbation import (
    PerturbationBound,
    PerturbationTrace,
    perturbation_bound,
    perturbation_trace,
    plot_perturbation,
)
from .plotting import plot_contact_radius, plot_inputs, plot_path, plot_pose, plot_velocity
from .stability import default_envelope, stability_checks
from .switching import (
    SwitchesPerTurnStudy,
    SwitchingAnalysis,
    plot_dwell_histogram,
    plot_mode_sequence,
    plot_switches_per_turn,
    switches_per_turn_study,
    switching_analysis,
    switching_rate_map,
)

__all__ = [
    "SUMMARY_SCHEMA",
    "model_report",
    "open_loop_report",
    "perturbation_report",
    "stability_report",
    "switching_report",
    "validate_summary",
    "write_reports",
]

_UNITS = {
    "m": "kg",
    "Iv": "kg·m²",
    "R": "m",
    "D_in": "m",
    "D_out": "m",
    "I0": "kg·m²",
    "kt": "N·m/A",
    "kb": "V·s/rad",
    "n": "–",
    "b0": "N·m·s/rad",
    "Ra": "Ω",
}


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def model_report(params: RobotParameters) -> tuple[str, dict[str, Any]]:
    """The model report: parameters, derived constants, contact modes and their time constants.

    Parameters
    ----------
    params : RobotParameters
        The robot.

    Returns the Markdown text and a JSON-ready dict.
    """
    modes = contact_modes(params)
    lines = [
        "# Robot model",
        "",
        "The detailed model (eq. 9 of the paper) in each contact mode, and the average model "
        "(eq. 11). All values SI; `kb` is the back-emf constant in V·s/rad "
        f"(the paper's 328 rpm/V gives {params.kb:.6g}).",
        "",
        "## Parameters",
        "",
        "| parameter | value | unit |",
        "|---|---:|---|",
    ]
    lines += [f"| `{k}` | {_fmt(getattr(params, k))} | {_UNITS[k]} |" for k in SCALAR_FIELDS]
    psi_deg = ", ".join(f"{np.degrees(a):.1f}°" for a in params.psi)
    lines += [
        f"| `psi` (traction directions) | {psi_deg} | – |",
        f"| switches per shaft turn | {params.switches_per_turn} | – |",
        "",
        "## Derived constants (eq. 9)",
        "",
        "| constant | formula | value | unit |",
        "|---|---|---:|---|",
        f"| `p0` | n² I0 / R² | {_fmt(params.p0)} | kg |",
        f"| `p1` | (n²/R²)(b0 + kt kb / Ra) | {_fmt(params.p1)} | N·s/m |",
        f"| `p2` | n kt / (R Ra) | {_fmt(params.p2)} | N/V |",
        f"| `L_a` | (D_in + D_out)/2 | {_fmt(params.L_average)} | m |",
        "",
        "## Contact modes (Table I order)",
        "",
        "Time constants are those of the non-rotating velocity dynamics "
        "`V' = -M2⁻¹ C2 V` (ω = 0) of each mode: `1/λ` for the eigenvalues `λ` of `M2⁻¹ C2`.",
        "",
        "| mode | "
        + " | ".join(f"L{i} [m]" for i in range(1, params.n_wheels + 1))
        + " | time constants [ms] |",
        "|---|" + "---:|" * params.n_wheels + "---|",
    ]
    table = []
    entries = [(f"{m.index}", m.radii) for m in modes]
    entries.append(("average", (params.L_average,) * params.n_wheels))
    for label, radii in entries:
        M2, C2, _ = moving_frame_matrices(radii, 0.0, params)
        lam = np.sort(np.linalg.eigvals(np.linalg.solve(M2, C2)).real)
        tau_ms = 1e3 / lam
        table.append({"mode": label, "radii": list(radii), "time_constants_s": list(1 / lam)})
        lines.append(
            f"| {label} | "
            + " | ".join(_fmt(r) for r in radii)
            + " | "
            + ", ".join(f"{t:.2f}" for t in tau_ms)
            + " |"
        )
    lines.append("")
    data = {
        "parameters": params.to_dict(),
        "derived": {
            "p0": params.p0,
            "p1": params.p1,
            "p2": params.p2,
            "L_average": params.L_average,
        },
        "modes": table,
    }
    return "\n".join(lines), data


def open_loop_report(
    studies: dict[str, OpenLoopStudy],
    checks: Sequence[StatementCheck],
    figures: dict[str, dict[str, str]],
) -> str:
    """The open-loop report (Markdown): summary table, the paper's statements, figures.

    Parameters
    ----------
    studies : dict of str to OpenLoopStudy
        The studies, by case key.
    checks : sequence of StatementCheck
        The paper's statements, checked.
    figures : dict
        For each case key, figure title to relative PNG path.
    """
    first = next(iter(studies.values()))
    d = first.detailed
    lines = [
        "# Open-loop study: detailed versus average model",
        "",
        "Reproduces Section IV of the paper (Figs. 6–10) and measures what it only shows. The "
        "input is the average model's inverse dynamics along the reference (eq. 11), given "
        "unchanged to the detailed switched model (eq. 9, mode chosen by the wheel angles) and "
        "to the average model. Both start on the reference at t = 0 (pose (1 m, 0, 0)); the "
        "initial wheel angles, which the paper does not give, are "
        f"{_vec(d.states[6:, 0])} rad. The detailed model is simulated event by event: every "
        "switch is located by root finding, and where a switching surface is attractive the "
        f"wheel slides on it with its equivalent radius ({d.reset} velocity at switches).",
        "",
        "## Summary",
        "",
        "| quantity | " + " | ".join(s.name for s in studies.values()) + " |",
        "|---|" + "---:|" * len(studies),
    ]

    def row(label: str, fn: Callable[[OpenLoopStudy], str]) -> None:
        lines.append(f"| {label} | " + " | ".join(fn(s) for s in studies.values()) + " |")

    row("duration [s]", lambda s: f"{s.t_final:g}")
    row("contact switches per wheel", lambda s: ", ".join(map(str, s.switch_counts)))
    row(
        "switching frequency per wheel [Hz]",
        lambda s: _vec(s.switching_frequency, "{:.2f}"),
    )
    row("subsystem changes per second [Hz]", lambda s: f"{s.subsystem_switching_frequency:.2f}")
    row(
        "sliding episodes (total time [s])",
        lambda s: f"{len(s.detailed.sliding)} ({sum(x.duration for x in s.detailed.sliding):.3f})",
    )
    row(
        "max pose error x, y [mm]; θ [mrad]",
        lambda s: _vec(1e3 * s.pose_error_max, "{:.1f}"),
    )
    row(
        "RMS pose error x, y [mm]; θ [mrad]",
        lambda s: _vec(1e3 * s.pose_error_rms, "{:.1f}"),
    )
    row(
        "final pose error x, y [mm]; θ [mrad]",
        lambda s: _vec(1e3 * s.final_pose_error, "{:.1f}"),
    )
    row(
        "RMS velocity ripple vx, vy [mm/s]; ω [mrad/s]",
        lambda s: _vec(1e3 * s.velocity_ripple_rms, "{:.1f}"),
    )
    row(
        "max velocity ripple vx, vy [mm/s]; ω [mrad/s]",
        lambda s: _vec(1e3 * s.velocity_ripple_max, "{:.1f}"),
    )
    row(
        f"time in modes 1–{2**d.params.n_wheels} [%]",
        lambda s: ", ".join(
            f"{100 * s.mode_occupancy.get(k, 0.0):.0f}" for k in range(1, 2**d.params.n_wheels + 1)
        ),
    )
    row("time with a wheel sliding [%]", lambda s: f"{100 * s.mode_occupancy.get(0, 0.0):.1f}")
    lines += [
        "",
        "Errors are detailed minus average model on a 10 ms grid; the ripple is the detailed "
        "model's velocity minus the average model's (which follows the reference exactly).",
        "",
        "## The paper's statements, checked",
        "",
        "| statement | measured | verdict |",
        "|---|---|---|",
    ]
    lines += [f"| {c.statement} | {c.measured} | **{c.verdict}** |" for c in checks]
    for key, study in studies.items():
        figs = figures[key]
        lines += ["", f"## Figures, {study.name}", ""]
        for title, rel in figs.items():
            lines += [f"![{title}]({rel})", ""]
    return "\n".join(lines)


_FIGURES = {
    "pose": ("Fig. 6: pose against time", plot_pose),
    "path": ("Fig. 7: path in the plane", plot_path),
    "velocity": ("Fig. 8: velocities", plot_velocity),
    "voltages": ("Fig. 9: motor voltages", plot_inputs),
    "contact_radius": ("Fig. 10: contact radii", plot_contact_radius),
}


def switching_report(
    analyses: dict[str, SwitchingAnalysis],
    spt: SwitchesPerTurnStudy | None,
    dwell: DwellTimeResult,
    figures: dict[str, dict[str, str]],
    rate_map: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> str:
    """The switching-frequency report (Markdown).

    Parameters
    ----------
    analyses : dict of str to SwitchingAnalysis
        Per case key.
    spt : SwitchesPerTurnStudy or None
        Remark 1 comparison.
    dwell : DwellTimeResult
        Minimum-dwell-time bound of the non-rotating modes.
    figures : dict
        Per case key (and ``"spt"``), figure title to relative PNG path.
    rate_map : (speeds, omegas, table), optional
        Predicted switching rate in steady motion (:func:`switching_rate_map`).
    """
    first = next(iter(analyses.values()))
    n_modes = 2 ** len(first.switch_counts)
    lines = [
        "# Switching frequency",
        "",
        "How often the detailed model changes subsystem in the paper's open-loop cases, against "
        "the analytic prediction: a wheel crosses `k` switching angles per shaft turn (k = 8 "
        "for MY wheel-II), so it switches `k |φ̇_i| / 2π` times per second — `4 |φ̇_i| / π` — "
        "with the shaft rate `φ̇_i` of the average model along the reference.",
        "",
        "## Per case",
        "",
        "| quantity | " + " | ".join(a.name for a in analyses.values()) + " |",
        "|---|" + "---:|" * len(analyses),
    ]

    def row(label: str, fn: Callable[[SwitchingAnalysis], str]) -> None:
        lines.append(f"| {label} | " + " | ".join(fn(a) for a in analyses.values()) + " |")

    row("switches per wheel (simulated)", lambda a: ", ".join(map(str, a.switch_counts)))
    row(
        "switches per wheel (predicted, 4·∫abs(φ̇_i)dt/π)",
        lambda a: ", ".join(f"{x:.1f}" for x in a.predicted_counts),
    )
    row(
        "switching frequency per wheel [Hz]",
        lambda a: _vec(a.switching_frequency, "{:.2f}"),
    )
    row("subsystem changes per second [Hz]", lambda a: f"{a.subsystem_frequency:.2f}")
    row(
        f"Table I modes visited (of {n_modes})",
        lambda a: ", ".join(str(m) for m in a.modes_visited if m > 0),
    )
    row(
        "dwell time min / median / max [ms]",
        lambda a: "{:.1f} / {:.1f} / {:.1f}".format(
            *(1e3 * a.dwell_statistics()[k] for k in ("min", "median", "max"))
        ),
    )
    row("sliding episodes", lambda a: str(a.sliding_durations.size))
    row(
        "sliding durations [ms]",
        lambda a: ", ".join(f"{1e3 * d:.0f}" for d in a.sliding_durations) or "–",
    )
    lines += [
        "",
        _modes_sentence(analyses, n_modes),
        "",
        "## How the rate scales with speed and rotation rate",
        "",
        "Predicted contact switches per second of all wheels together in steady motion "
        "(mean over travel directions), `Σ_i k abs(d_i·v + L_a ω) / 2πR`:",
        "",
    ]
    if rate_map is not None:
        speeds, omegas, table = rate_map
        lines += [
            "| ω [rad/s] \\ speed [m/s] | " + " | ".join(f"{v:.2g}" for v in speeds) + " |",
            "|---|" + "---:|" * len(speeds),
        ]
        for w, r in zip(omegas, table, strict=True):
            lines.append(f"| {w:.2g} | " + " | ".join(f"{x:.1f}" for x in r) + " |")
        lines += [
            "",
            "Translation alone and rotation alone each give a rate proportional to their "
            "size. Together the rate is close to the larger of the two, not their sum: the "
            "mean over directions of abs(a cos χ + b) is abs(b) while abs(b) ≥ abs(a), so "
            "while `L_a abs(ω)` exceeds the speed, translating adds no switches on average.",
        ]
    lines += [
        "",
        "## Dwell-time bounds of the LMI layer",
        "",
    ]
    if dwell.verified and dwell.bound == 0.0:
        lines.append(
            "The non-rotating velocity dynamics of all modes share a common quadratic Lyapunov "
            "function (see [stability.md](stability.md)), so the minimum dwell time "
            "(Geromel–Colaneri) is **0**: switching between them at any rate is stable, and "
            "the shortest dwell times above cannot destabilise the linear velocity dynamics."
        )
    elif dwell.verified:
        lines.append(
            f"Minimum dwell time (Geromel–Colaneri): {dwell.bound:.4g} s, against a "
            "shortest simulated dwell of "
            f"{1e3 * min(a.dwell_statistics()['min'] for a in analyses.values()):.2f} ms."
        )
    else:
        lines.append("No dwell-time bound could be certified for the non-rotating modes.")
    if spt is not None:
        lines += [
            "",
            "## Other switch-wheel mechanisms (Remark 1)",
            "",
            "The same robot and input with contact laws of `k` switches per wheel turn (only "
            f"the contact law changes), {spt.t_final:g} s of Case 1:",
            "",
            "| switches per turn k | switches per wheel (simulated) | predicted | subsystem "
            "changes [Hz] | sliding episodes | max pose error x, y [mm]; θ [mrad] |",
            "|---:|---|---|---:|---:|---|",
        ]
        for i, k in enumerate(spt.switches_per_turn):
            lines.append(
                f"| {k} | {', '.join(map(str, spt.switch_counts[i]))} | "
                f"{', '.join(f'{x:.1f}' for x in spt.predicted_counts[i])} | "
                f"{spt.subsystem_frequency[i]:.2f} | {spt.sliding_episodes[i]} | "
                f"{_vec(1e3 * spt.max_pose_error[i], '{:.1f}')} |"
            )
        lines += [
            "",
            "The switching frequency grows linearly with `k` as predicted; the model error does "
            "not fall monotonically with it (see the last column): more, smaller switches "
            "average better, but where they fall against the wheel reversals matters too.",
        ]
    for key, a in analyses.items():
        lines += ["", f"## Figures, {a.name}", ""]
        lines += [f"![{t}]({rel})\n" for t, rel in figures[key].items()]
    if "spt" in figures:
        lines += ["", "## Figure, switches per turn", ""]
        lines += [f"![{t}]({rel})\n" for t, rel in figures["spt"].items()]
    return "\n".join(lines)


def perturbation_report(
    traces: dict[str, PerturbationTrace],
    studies: dict[str, OpenLoopStudy],
    bound: PerturbationBound,
    case_bounds: dict[str, float],
    checks: Sequence[StatementCheck],
    figures: dict[str, str],
) -> str:
    """The perturbation-bound report (Markdown).

    Parameters
    ----------
    traces : dict of str to PerturbationTrace
        ``g(t)`` per case key.
    studies : dict of str to OpenLoopStudy
        The open-loop studies.
    bound : PerturbationBound
        The worst-case bound.
    case_bounds : dict of str to float
        The bound at each case's largest speed, rotation rate and input.
    checks : sequence of StatementCheck
        The paper's statements (Case 1 vs 2, non-rotating claim).
    figures : dict
        Per case key, relative PNG path.
    """
    lines = [
        "# Perturbation term g(t) and its bound",
        "",
        "Eq. (12) writes the detailed model as the average model plus a perturbation `g(t)`. "
        "At the same state and input, `g` is the difference of the two models' accelerations "
        "and its norm is that of `V̇_detailed − V̇_average` (a rotation preserves norms). Units "
        "are mixed (m/s² for x, y; rad/s² for θ), so the components are reported too.",
        "",
        "The worst-case bound over the contact radii (the 2^N modes and, because sliding "
        f"wheels run on an equivalent radius, a grid of {len(bound.radii)} radius vectors on "
        "[D_in, D_out]^N):",
        "",
        "`‖g‖ ≤ max_L (‖ΔA0_L‖ + abs(ω) ‖ΔS_L‖) · ‖V‖ + max_L ‖ΔB_L‖ · ‖u‖`, with "
        f"max ‖ΔA0_L‖ = {bound.a.max():.4g} 1/s, max ‖ΔS_L‖ = {bound.b.max():.4g}, "
        f"max ‖ΔB_L‖ = {bound.dB_norm:.4g} (m/s²)/V.",
        "",
        "| quantity | " + " | ".join(s.name for s in studies.values()) + " |",
        "|---|" + "---:|" * len(studies),
    ]

    def row(label: str, fn: Callable[[str], str]) -> None:
        lines.append(f"| {label} | " + " | ".join(fn(k) for k in studies) + " |")

    row("max ‖g‖", lambda k: f"{traces[k].max_norm:.4g}")
    row(
        "max abs g_x, g_y [m/s²]; g_θ [rad/s²]",
        lambda k: _vec(traces[k].max_component, "{:.3g}"),
    )
    row(
        "RMS g_x, g_y [m/s²]; g_θ [rad/s²]",
        lambda k: _vec(traces[k].rms_component, "{:.3g}"),
    )
    row("bound at the case's max speed, abs ω, ‖u‖", lambda k: f"{case_bounds[k]:.4g}")
    row("smallest pointwise bound / ‖g‖ (≥ 1: holds)", lambda k: f"{traces[k].bound_ratio:.2f}")
    row(
        "max pose error x, y [mm]; θ [mrad]",
        lambda k: _vec(1e3 * studies[k].pose_error_max, "{:.1f}"),
    )
    row(
        "RMS pose error x, y [mm]; θ [mrad]",
        lambda k: _vec(1e3 * studies[k].pose_error_rms, "{:.1f}"),
    )
    lines += ["", "## The paper's observations, measured", ""]
    lines += [f"- **{c.verdict}** — {c.statement}: {c.measured}" for c in checks]
    for key, rel in figures.items():
        lines += ["", f"## Figure, {studies[key].name}", "", f"![g(t), {key}]({rel})"]
    return "\n".join(lines)


def _modes_sentence(analyses: dict[str, SwitchingAnalysis], n_modes: int) -> str:
    """A sentence on the modes visited that follows the data (all, or which are missing)."""
    parts = []
    for key, a in analyses.items():
        seen = {m for m in a.modes_visited if m > 0}
        missing = sorted(set(range(1, n_modes + 1)) - seen)
        parts.append(
            f"case {key}: all {n_modes}"
            if not missing
            else f"case {key}: {len(seen)} of {n_modes} (never {', '.join(map(str, missing))})"
        )
    every = all(
        {m for m in a.modes_visited if m > 0} == set(range(1, n_modes + 1))
        for a in analyses.values()
    )
    tail = (
        "every mode appears here, although the paper rightly notes that not all need to"
        if every
        else "not every mode appears, as the paper notes can happen"
    )
    return f"Table I modes visited — {'; '.join(parts)}: {tail}."


def stability_report(res: dict[str, Any]) -> str:
    """The LMI stability report (Markdown) from :func:`stability_checks`.

    Parameters
    ----------
    res : dict
        The output of :func:`omni_analysis.stability.stability_checks`.

    Returns
    -------
    str
        Markdown: what each certificate proves, the table, the grid map, the LQR by heading.
    """
    grid = res["rotating_linearisation_grid"]
    lqr = res["lqr_heading0_linearisation"]
    lines = [
        "# Stability certificates of linear models (LMIs)",
        "",
        "Common quadratic Lyapunov functions found with cvxpy and Clarabel and checked "
        "independently with `numpy.linalg.eigvalsh`. Convention: " + res["convention"] + ".",
        "",
        "**Scope.** Every certificate below is a certificate of *linear models* of the robot "
        "— LTI modes, or linearisations at grid points — and none is a certificate of the "
        "nonlinear switched robot: not for rotation between grid points, not for other "
        "headings, not for sliding wheels.",
        "",
        "| check | verified | certified common decay rate [1/s] |",
        "|---|---|---:|",
    ]
    labels = {
        "nonrotating_velocity_modes": "non-rotating LTI velocity models, all modes",
        "lqr_heading0_linearisation": "LQR (average model) × every mode, linearised at heading 0",
        "rotating_linearisation_grid": "rotating linearisations at the grid points (minimum)",
    }
    for key, label in labels.items():
        r = res[key]
        rate = r["decay_rate"]
        lines.append(
            f"| {label} | {'**yes**' if r['verified'] else '**NO**'} | "
            + (f"{rate:.6g}" if rate is not None else "none verified")
            + " |"
        )
    lines += ["", "What each certificate proves:", ""]
    for key, label in labels.items():
        lines.append(f"- *{label}*: {res[key]['proves']}")
    by_heading = lqr["closed_loop_abscissa_by_heading"]
    unstable = [h for h in by_heading if h["max_abscissa"] >= 0]
    lines += [
        "",
        "## The LQR gain at other headings",
        "",
        "The gain feeds back the world-frame pose error, so the closed loop depends on the "
        "heading. Largest spectral abscissa over the modes (linearised at rest about each "
        "heading; > 0 means unstable there):",
        "",
        "| heading [rad] | " + " | ".join(f"{h['heading']:.3f}" for h in by_heading) + " |",
        "|---|" + "---:|" * len(by_heading),
        "| max Re λ [1/s] | " + " | ".join(f"{h['max_abscissa']:.3f}" for h in by_heading) + " |",
        "",
        (
            f"It is unstable at {len(unstable)} of these {len(by_heading)} headings: the "
            "certificate holds about heading 0 only, and both paper cases rotate through "
            "many headings."
            if unstable
            else "It is stable at each of these headings (linearised), certified at 0 only."
        ),
        "",
        "## The rotating linearisations, grid point by grid point",
        "",
        f"Speeds up to {max(grid['speeds']):.3g} m/s and rotation rates up to "
        f"{max(grid['omegas']):.3g} rad/s (what u_max = {grid['u_max']:g} V allows the average "
        f"model), {len(grid['directions'])} travel directions and every mode at each point, "
        "each mode linearised about its own trim. Each cell is the common decay rate [1/s] of "
        "one certificate for that point alone:",
        "",
        "| ω [rad/s] \\ speed [m/s] | " + " | ".join(f"{v:.3g}" for v in grid["speeds"]) + " |",
        "|---|" + "---:|" * len(grid["speeds"]),
    ]
    for w, row_, adm in zip(grid["omegas"], grid["map"], grid["admissible"], strict=True):
        cells = [
            (f"{r:.3f}" if r is not None else "none") + ("" if a else " (beyond u_max)")
            for r, a in zip(row_, adm, strict=True)
        ]
        lines.append(f"| {w:.3g} | " + " | ".join(cells) + " |")
    every = all(r is not None for row_ in grid["map"] for r in row_)
    lines += [
        "",
        (
            "A common quadratic function was verified at every grid point."
            if every
            else "At the points marked *none* no common quadratic function was verified."
        ),
        "",
        "Overall: **"
        + ("all certificates verified" if res["all_verified"] else "NOT all verified")
        + "**.",
    ]
    return "\n".join(lines)


#: Keys every ``summary.json`` holds (type checks in :func:`validate_summary`).
SUMMARY_SCHEMA: dict[str, Any] = {
    "schema": str,
    "parameters": dict,
    "model": dict,
    "cases": {
        "*": {
            "switch_counts": list,
            "sliding_episodes": int,
            "max_position_error": list,
            "rms_position_error": list,
            "max_perturbation_norm": float,
            "max_perturbation_component": list,
            "perturbation_bound": float,
            "switching": dict,
        }
    },
    "switches_per_turn": (dict, type(None)),
    "paper_statements": list,
    "stability": {
        "nonrotating_velocity_modes": dict,
        "lqr_heading0_linearisation": dict,
        "rotating_linearisation_grid": dict,
        "all_verified": bool,
        "all_passed": bool,
    },
}


def validate_summary(data: Any, schema: Any = None, path: str = "summary") -> None:
    """Check a ``summary.json`` against :data:`SUMMARY_SCHEMA`; raise ``ValueError`` if not.

    Parameters
    ----------
    data : object
        The loaded JSON.
    schema : object, optional
        Sub-schema (internal recursion).
    path : str
        Location for error messages.
    """
    schema = SUMMARY_SCHEMA if schema is None else schema
    if isinstance(schema, dict):
        if not isinstance(data, dict):
            raise ValueError(f"{path} must be an object")
        if "*" in schema:
            if not data:
                raise ValueError(f"{path} must not be empty")
            for k, v in data.items():
                validate_summary(v, schema["*"], f"{path}.{k}")
            return
        for k, sub in schema.items():
            if k not in data:
                raise ValueError(f"{path}.{k} is missing")
            validate_summary(data[k], sub, f"{path}.{k}")
        return
    types = schema if isinstance(schema, tuple) else (schema,)
    if float in types:
        types = (*types, int)
    if not isinstance(data, types) or (isinstance(data, bool) and bool not in types):
        raise ValueError(f"{path} must be {' or '.join(t.__name__ for t in types)}")


def strict_json(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by ``null`` (strict JSON, RFC 8259).

    In a dict, a key whose value was not finite gets a sibling ``"<key>_reason"`` saying what
    it was (``"inf"``, ``"-inf"``, ``"nan"``), so that nothing is lost silently.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, numbers and strings.

    Returns
    -------
    object
        The same structure, strict-JSON serialisable with ``allow_nan=False``.
    """
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
                out.setdefault(f"{k}_reason", f"not finite: {v}")
            else:
                out[k] = strict_json(v)
        return out
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _strip_timings(obj: Any) -> Any:
    """Drop wall-clock fields so that the summary is deterministic."""
    if isinstance(obj, dict):
        return {k: _strip_timings(v) for k, v in obj.items() if k != "solve_time"}
    if isinstance(obj, list):
        return [_strip_timings(v) for v in obj]
    return obj


def write_reports(
    out: str | os.PathLike[str],
    params: RobotParameters,
    *,
    cases: Sequence[int] = (1, 2),
    wheel_angles: Sequence[float] | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write every report for ``params`` into the folder ``out``; return the files written.

    Writes ``README.md`` (an index), ``model.md``, ``open_loop.md``, ``switching.md``,
    ``perturbation.md``, ``stability.md``, ``figures/*.png`` and ``summary.json``. Everything
    is made in a temporary folder first; ``out`` receives the files only when all of them
    exist, each by an atomic rename, so an error leaves ``out`` as it was.

    Parameters
    ----------
    out : path
        Output folder (created if missing; files of the same names are replaced).
    params : RobotParameters
        The robot.
    cases : sequence of int
        The paper's open-loop cases to run (1, 2 or both).
    wheel_angles : sequence of float, optional
        Initial wheel shaft angles [rad]; default zeros.
    progress : callable, optional
        Called with a message before each long step.
    """
    if not isinstance(params, RobotParameters):
        raise ValueError(f"params must be a RobotParameters; got {type(params).__name__}")
    cases = tuple(cases)
    if not cases or any(c not in (1, 2) for c in cases) or len(set(cases)) != len(cases):
        raise ValueError(f"cases must be distinct values among 1 and 2; got {list(cases)}")
    if wheel_angles is not None:
        wa = np.asarray(wheel_angles, dtype=float)
        if wa.shape != (params.n_wheels,) or not np.all(np.isfinite(wa)):
            raise ValueError(
                f"wheel_angles must be {params.n_wheels} finite angles [rad]; got {wheel_angles!r}"
            )
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"output path {str(out_dir)!r} exists and is not a folder")
    say = progress or (lambda msg: None)
    say(f"open-loop study, cases {', '.join(map(str, cases))}")
    studies = {str(c): open_loop_study(params, c, wheel_angles=wheel_angles) for c in cases}
    checks: tuple[StatementCheck, ...] = ()
    if set(cases) == {1, 2}:
        say("checking the paper's statements")
        checks = check_paper_statements(params, studies["1"], studies["2"])
    say("switching analysis (and other switch-wheel mechanisms)")
    analyses = {k: switching_analysis(s) for k, s in studies.items()}
    spt = switches_per_turn_study(params, cases[0], wheel_angles=wheel_angles)
    v_max, w_max = default_envelope(params, 24.0)
    rm_speeds = np.linspace(0.0, v_max, 5)
    rm_omegas = np.linspace(0.0, w_max, 5)
    rate_map = (rm_speeds, rm_omegas, switching_rate_map(params, rm_speeds, rm_omegas))
    say("perturbation term and bound")
    bound = perturbation_bound(params)
    traces = {k: perturbation_trace(s, bound) for k, s in studies.items()}
    case_bounds = {}
    for k, s in studies.items():
        d = s.detailed
        case_bounds[k] = float(
            bound(
                np.hypot(d.states[3], d.states[4]).max(),
                np.abs(d.states[5]).max(),
                np.linalg.norm(d.inputs, axis=0).max(),
            )
        )
    say("LMI stability certificates")
    stab = stability_checks(params)
    dwell = minimum_dwell_time([nonrotating_lti(m, params).A for m in contact_modes(params)])
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    say(f"writing {out_dir}/")
    with tempfile.TemporaryDirectory(dir=parent, prefix=".omni-report-") as tmp:
        tmp_dir = Path(tmp)
        (tmp_dir / "figures").mkdir()
        names: list[Path] = []

        def figure(fig: Figure, rel: str) -> str:
            fig.savefig(tmp_dir / rel, dpi=110, metadata={"Software": None})
            names.append(tmp_dir / rel)
            return rel

        text, model = model_report(params)
        names.append(_write(tmp_dir / "model.md", text))
        ol_figs: dict[str, dict[str, str]] = {}
        sw_figs: dict[str, dict[str, str]] = {}
        pt_figs: dict[str, str] = {}
        for key, study in studies.items():
            ol_figs[key] = {
                title: figure(plot(study), f"figures/case{key}_{name}.png")
                for name, (title, plot) in _FIGURES.items()
            }
            sw_figs[key] = {
                "active subsystem, first 10 s": figure(
                    plot_mode_sequence(analyses[key], t_max=10.0), f"figures/case{key}_modes.png"
                ),
                "dwell-time histogram": figure(
                    plot_dwell_histogram(analyses[key]), f"figures/case{key}_dwell.png"
                ),
            }
            pt_figs[key] = figure(
                plot_perturbation(traces[key], title=f"g(t), {study.name}"),
                f"figures/case{key}_perturbation.png",
            )
        sw_figs["spt"] = {
            "switching frequency against switches per turn": figure(
                plot_switches_per_turn(spt), "figures/switches_per_turn.png"
            )
        }
        names.append(_write(tmp_dir / "open_loop.md", open_loop_report(studies, checks, ol_figs)))
        names.append(
            _write(
                tmp_dir / "switching.md", switching_report(analyses, spt, dwell, sw_figs, rate_map)
            )
        )
        pcheck = [
            c
            for c in checks
            if c.statement.startswith("IV: the average") or "rotates" in c.statement
        ]
        names.append(
            _write(
                tmp_dir / "perturbation.md",
                perturbation_report(traces, studies, bound, case_bounds, pcheck, pt_figs),
            )
        )
        names.append(_write(tmp_dir / "stability.md", stability_report(stab)))
        names.append(_write(tmp_dir / "README.md", _index(params, studies, stab)))
        summary: dict[str, Any] = {
            "schema": "omni_analysis.summary/2",
            "parameters": params.to_dict(),
            "model": model,
            "cases": {
                k: {
                    **s.summary(),
                    "max_perturbation_norm": traces[k].max_norm,
                    "max_perturbation_component": traces[k].max_component.tolist(),
                    "perturbation_bound": case_bounds[k],
                    "perturbation_bound_ratio_min": traces[k].bound_ratio,
                    "switching": analyses[k].summary(),
                }
                for k, s in studies.items()
            },
            "switches_per_turn": spt.summary(),
            "paper_statements": [
                {"statement": c.statement, "measured": c.measured, "verdict": c.verdict}
                for c in checks
            ],
            "stability": _strip_timings(stab),
            "minimum_dwell_time": {
                "bound": dwell.bound,
                "verified": dwell.verified,
                "convention": dwell.convention,
            },
        }
        summary = strict_json(summary)
        validate_summary(summary)
        names.append(
            _write(
                tmp_dir / "summary.json",
                json.dumps(summary, indent=2, default=float, allow_nan=False) + "\n",
            )
        )
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "figures").mkdir(exist_ok=True)
        written = []
        for src in names:
            dst = out_dir / src.relative_to(tmp_dir)
            os.replace(src, dst)  # atomic on one file system (the temp folder is beside out)
            written.append(dst)
    return written


def _index(params: RobotParameters, studies: dict[str, OpenLoopStudy], stab: dict[str, Any]) -> str:
    return (
        "\n".join(
            [
                "# Reports",
                "",
                "Written by `omni-analysis report` for the robot in [model.md](model.md) "
                f"({params.n_wheels} wheels, {params.switches_per_turn} switches per wheel turn).",
                "",
                "- [model.md](model.md): parameters, derived constants, Table I's contact modes",
                "- [open_loop.md](open_loop.md): the open-loop study (Figs. 6–10), measured, "
                "and the paper's statements checked",
                "- [switching.md](switching.md): switching frequency, modes, dwell times, "
                "sliding; other switch-wheel mechanisms (Remark 1)",
                "- [perturbation.md](perturbation.md): g(t) of eq. (12) and its worst-case bound",
                "- [stability.md](stability.md): LMI certificates of linear models of the "
                "robot (not of the nonlinear switched robot) — "
                + ("all verified" if stab["all_verified"] else "NOT all verified"),
                "- [summary.json](summary.json): the numbers (schema `omni_analysis.summary/2`, "
                "keys "
                "documented in `omni_analysis.report.SUMMARY_SCHEMA` and the project README)",
                "",
                "Cases: " + ", ".join(s.name for s in studies.values()) + ".",
            ]
        )
        + "\n"
    )


def _write(path: Path, text: str) -> Path:
    path.write_text(text if text.endswith("\n") else text + "\n", encoding="utf-8")
    return path
