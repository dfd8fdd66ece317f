"""``open_loop.md``: the paper's open-loop study measured, and its statements checked."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..studies.open_loop import OpenLoopStudy
from ._format import format_vector as _vec
from .paper_statements import StatementCheck
from .tables import markdown_table, quantity_table

__all__ = ["CAPTIONS", "FIGURES", "open_loop_report"]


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
        lines += _figure_section(study.name, figures[key])
    return "\n".join(lines)


def _figure_section(name: str, figures: dict[str, str]) -> list[str]:
    """A case's figures, each with its caption (what to see in it)."""
    lines = ["", f"## Figures, {name}", ""]
    for title, rel in figures.items():
        lines += [f"![{title}]({rel})", ""]
        if title in CAPTIONS:
            lines += [f"*{title}.* {CAPTIONS[title]}", ""]
    return lines


#: Title, kind of :meth:`OpenLoopStudy.plot` and its options, of each figure, by the tag of
#: :data:`OPEN_LOOP_FIGURES`.
FIGURES: dict[str, tuple[str, str, dict[str, float]]] = {
    "pose": ("Fig. 6: pose against time", "pose", {}),
    "path": ("Fig. 7: path in the plane", "path", {}),
    "velocity": ("Fig. 8: velocities", "velocity", {}),
    "voltages": ("Fig. 9: motor voltages", "inputs", {}),
    "contact_radius": ("Fig. 10: contact radii", "contact_radius", {}),
}


def _statements_table(checks: Sequence[StatementCheck]) -> list[str]:
    return markdown_table(
        ["statement", "measured", "verdict"],
        [[c.statement, c.measured, f"**{c.verdict}**"] for c in checks],
        "lll",
    )


#: What a reader should see in each figure, by its title.
CAPTIONS = {
    "Fig. 6: pose against time": "The detailed model (solid blue) against the average model "
    "(dashed orange), which follows the reference (dotted grey): how far apart they end up is "
    "the average model's error. The ticks along each panel's top are contact switches; shaded "
    "bands, a wheel sliding.",
    "Fig. 7: path in the plane": "The average model stays on the reference; the detailed "
    "model's path leaves it as its heading error accumulates.",
    "Fig. 8: velocities": "The detailed model's velocity ripples about the average model's at "
    "every contact switch; the average model runs through the ripple's middle.",
    "Fig. 9: motor voltages": "The paper's open-loop input, the average model's inverse "
    "dynamics along the reference, applied to both models.",
    "Fig. 10: contact radii": "Each wheel's contact radius in its own lane, low on D_in and "
    "high on D_out (the average model's constant radius dashed); a shaded band is a slide on "
    "a switching angle, at the equivalent radius L*.",
    "animation: the robot seen from above": "Each wheel is drawn at its contact point, "
    "coloured by its radius (blue: D_in, orange: D_out, vermillion: sliding at L*); the dials "
    "below show each shaft turning over its contact sectors; the orange ghost is the average "
    "model under the same input.",
}
