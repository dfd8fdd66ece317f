"""``open_loop.md``: the paper's open-loop study measured, and its statements checked."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..plotting.open_loop import (
    plot_contact_radius,
    plot_inputs,
    plot_path,
    plot_pose,
    plot_velocity,
)
from ..studies.open_loop import OpenLoopStudy
from ._format import format_vector as _vec
from .paper_statements import StatementCheck
from .tables import markdown_table, quantity_table

__all__ = ["FIGURES", "open_loop_report"]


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

    Returns
    -------
    str
        Markdown.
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
    ]

    rows: list[tuple[str, Callable[[Any], str]]] = [
        ("duration [s]", lambda s: f"{s.t_final:g}"),
        ("contact switches per wheel", lambda s: ", ".join(map(str, s.switch_counts))),
        (
            "switching frequency per wheel [Hz]",
            lambda s: _vec(s.switching_frequency, "{:.2f}"),
        ),
        ("subsystem changes per second [Hz]", lambda s: f"{s.subsystem_switching_frequency:.2f}"),
        (
            "sliding episodes (total time [s])",
            lambda s: (
                f"{len(s.detailed.sliding)} ({sum(x.duration for x in s.detailed.sliding):.3f})"
            ),
        ),
        (
            "max pose error x, y [mm]; θ [mrad]",
            lambda s: _vec(1e3 * s.pose_error_max, "{:.1f}"),
        ),
        (
            "RMS pose error x, y [mm]; θ [mrad]",
            lambda s: _vec(1e3 * s.pose_error_rms, "{:.1f}"),
        ),
        (
            "final pose error x, y [mm]; θ [mrad]",
            lambda s: _vec(1e3 * s.final_pose_error, "{:.1f}"),
        ),
        (
            "RMS velocity ripple vx, vy [mm/s]; ω [mrad/s]",
            lambda s: _vec(1e3 * s.velocity_ripple_rms, "{:.1f}"),
        ),
        (
            "max velocity ripple vx, vy [mm/s]; ω [mrad/s]",
            lambda s: _vec(1e3 * s.velocity_ripple_max, "{:.1f}"),
        ),
        (
            f"time in modes 1–{2**d.params.n_wheels} [%]",
            lambda s: ", ".join(
                f"{100 * s.mode_occupancy.get(k, 0.0):.0f}"
                for k in range(1, 2**d.params.n_wheels + 1)
            ),
        ),
        ("time with a wheel sliding [%]", lambda s: f"{100 * s.mode_occupancy.get(0, 0.0):.1f}"),
    ]
    lines += quantity_table([s.name for s in studies.values()], list(studies.values()), rows)
    lines += [
        "",
        "Errors are detailed minus average model on a 10 ms grid; the ripple is the detailed "
        "model's velocity minus the average model's (which follows the reference exactly).",
        "",
        "## The paper's statements, checked",
        "",
        *_statements_table(checks),
    ]
    for key, study in studies.items():
        figs = figures[key]
        lines += ["", f"## Figures, {study.name}", ""]
        for title, rel in figs.items():
            lines += [f"![{title}]({rel})", ""]
    return "\n".join(lines)


#: Title and plotting function of each figure, by the tag of :data:`OPEN_LOOP_FIGURES`.
FIGURES = {
    "pose": ("Fig. 6: pose against time", plot_pose),
    "path": ("Fig. 7: path in the plane", plot_path),
    "velocity": ("Fig. 8: velocities", plot_velocity),
    "voltages": ("Fig. 9: motor voltages", plot_inputs),
    "contact_radius": ("Fig. 10: contact radii", plot_contact_radius),
}


def _statements_table(checks: Sequence[StatementCheck]) -> list[str]:
    return markdown_table(
        ["statement", "measured", "verdict"],
        [[c.statement, c.measured, f"**{c.verdict}**"] for c in checks],
        "lll",
    )
