"""``stability.md``: the ``omni-analysis lmi`` certificates, and what each proves."""

from __future__ import annotations

from typing import Any

from .tables import markdown_table

__all__ = ["stability_report"]


def stability_report(res: dict[str, Any]) -> str:
    """The LMI stability report (Markdown) from the checks' JSON summary.

    Parameters
    ----------
    res : dict
        :func:`~omni_analysis.reporting.stability_json.stability_summary` of
        :func:`omni_analysis.certify.stability.stability_checks`.

    Returns
    -------
    str
        Markdown: what each certificate proves, the table, the grid map, the LQR by heading.
    """
    grid = res["rotating_linearisation_grid"]
    lqr = res["lqr_heading0_linearisation"]
    lines = [
        "# Stability certificates (LMIs): the `omni-analysis lmi` checks",
        "",
        "Common quadratic Lyapunov functions found with Clarabel and checked "
        "independently with `numpy.linalg.eigvalsh`. Convention: " + res["convention"] + ".",
        "",
        "**Scope.** Three of the certificates below are certificates of *linear models* of "
        "the robot — LTI modes, or linearisations at grid points — and say nothing about "
        "rotation between grid points, other headings or sliding wheels. The fourth is a "
        "certificate of the nonlinear velocity dynamics of every mode on a velocity box "
        "([certificates.md](certificates.md) has it in full, with the detailed-vs-average "
        "bound). None is a certificate of the robot's state-dependent switching or of sliding.",
        "",
        *markdown_table(
            ["check", "verified", "certified common decay rate [1/s]"],
            [
                [
                    label,
                    "**yes**" if res[key]["verified"] else "**NO**",
                    _rate(res[key]["decay_rate"]),
                ]
                for key, label in _LABELS.items()
            ],
            "llr",
        ),
        "",
        "What each certificate proves:",
        "",
        *(f"- *{label}*: {res[key]['proves']}" for key, label in _LABELS.items()),
        *_lqr_section(lqr),
        *_grid_section(grid),
        "",
        "Overall: **"
        + ("all certificates verified" if res["all_verified"] else "NOT all verified")
        + "**.",
    ]
    return "\n".join(lines)


_LABELS = {
    "nonrotating_velocity_modes": "non-rotating LTI velocity models, all modes",
    "lqr_heading0_linearisation": "LQR (average model) × every mode, linearised at heading 0",
    "rotating_linearisation_grid": "rotating linearisations at the grid points (minimum)",
    "velocity_box_contraction": "nonlinear velocity dynamics, every mode, on the velocity box",
}


def _rate(rate: float | None) -> str:
    return f"{rate:.6g}" if rate is not None else "none verified"


def _lqr_section(lqr: dict[str, Any]) -> list[str]:
    by_heading = lqr["closed_loop_abscissa_by_heading"]
    unstable = [h for h in by_heading if h["max_abscissa"] >= 0]
    return [
        "",
        "## The LQR gain at other headings",
        "",
        "The gain feeds back the world-frame pose error, so the closed loop depends on the "
        "heading. Largest spectral abscissa over the modes (linearised at rest about each "
        "heading; > 0 means unstable there):",
        "",
        *markdown_table(
            ["heading [rad]", *(f"{h['heading']:.3f}" for h in by_heading)],
            [["max Re λ [1/s]", *(f"{h['max_abscissa']:.3f}" for h in by_heading)]],
        ),
        "",
        (
            f"It is unstable at {len(unstable)} of these {len(by_heading)} headings: the "
            "certificate holds about heading 0 only, and both paper cases rotate through "
            "many headings."
            if unstable
            else "It is stable at each of these headings (linearised), certified at 0 only."
        ),
    ]


def _grid_section(grid: dict[str, Any]) -> list[str]:
    rows = [
        [
            f"{w:.3g}",
            *(
                (f"{r:.3f}" if r is not None else "none") + ("" if a else " (beyond u_max)")
                for r, a in zip(row_, adm, strict=True)
            ),
        ]
        for w, row_, adm in zip(grid["omegas"], grid["map"], grid["admissible"], strict=True)
    ]
    every = all(r is not None for row_ in grid["map"] for r in row_)
    return [
        "",
        "## The rotating linearisations, grid point by grid point",
        "",
        f"Speeds up to {max(grid['speeds']):.3g} m/s and rotation rates up to "
        f"{max(grid['omegas']):.3g} rad/s (what u_max = {grid['u_max']:g} V allows the average "
        f"model), {len(grid['directions'])} travel directions and every mode at each point, "
        "each mode linearised about its own trim. Each cell is the common decay rate [1/s] of "
        "one certificate for that point alone:",
        "",
        *markdown_table(["ω [rad/s] \\ speed [m/s]", *(f"{v:.3g}" for v in grid["speeds"])], rows),
        "",
        (
            "A common quadratic function was verified at every grid point."
            if every
            else "At the points marked *none* no common quadratic function was verified."
        ),
    ]
