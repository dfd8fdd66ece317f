"""``switching.md``: switching frequency, modes, dwell times, sliding; Remark 1."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..lmi.dwell import DwellTimeResult
from ..studies.switching import SwitchesPerTurnStudy, SwitchingStudy
from ._format import format_vector as _vec
from .tables import markdown_table

__all__ = ["switching_report"]


def switching_report(
    analyses: dict[str, SwitchingStudy],
    spt: SwitchesPerTurnStudy | None,
    dwell: DwellTimeResult,
    figures: dict[str, dict[str, str]],
    rate_map: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> str:
    """The switching-frequency report (Markdown).

    Parameters
    ----------
    analyses : dict of str to SwitchingStudy
        Per case key.
    spt : SwitchesPerTurnStudy or None
        Remark 1 comparison.
    dwell : DwellTimeResult
        Minimum-dwell-time bound of the non-rotating modes.
    figures : dict
        Per case key (and ``"spt"``), figure title to relative PNG path.
    rate_map : (speeds, omegas, table), optional
        Predicted switching rate in steady motion (:func:`switching_rate_map`).

    Returns
    -------
    str
        Markdown.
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
        *_per_case_table(analyses, n_modes),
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
        lines += _rate_map_section(*rate_map)
    lines += ["", "## Dwell-time bounds of the LMI layer", "", _dwell_sentence(dwell, analyses)]
    if spt is not None:
        lines += _switches_per_turn_section(spt)
    for key, a in analyses.items():
        lines += ["", f"## Figures, {a.name}", ""]
        for t, rel in figures[key].items():
            lines += [f"![{t}]({rel})\n", f"*{_CAPTIONS.get(t.split(',')[0], '')}*\n"]
    if "spt" in figures:
        lines += ["", "## Figure, switches per turn", ""]
        for t, rel in figures["spt"].items():
            lines += [f"![{t}]({rel})\n", f"*{_CAPTIONS[t]}*\n"]
    return "\n".join(lines)


def _per_case_table(analyses: dict[str, SwitchingStudy], n_modes: int) -> list[str]:
    def dwell(a: SwitchingStudy) -> str:
        stats = a.dwell_statistics()
        return "{:.1f} / {:.1f} / {:.1f}".format(
            *(1e3 * stats[k] for k in ("min", "median", "max"))
        )

    rows: list[tuple[str, Callable[[SwitchingStudy], str]]] = [
        ("switches per wheel (simulated)", lambda a: ", ".join(map(str, a.switch_counts))),
        (
            "switches per wheel (predicted, 4·∫abs(φ̇_i)dt/π)",
            lambda a: ", ".join(f"{x:.1f}" for x in a.predicted_counts),
        ),
        ("switching frequency per wheel [Hz]", lambda a: _vec(a.switching_frequency, "{:.2f}")),
        ("subsystem changes per second [Hz]", lambda a: f"{a.subsystem_frequency:.2f}"),
        (
            f"Table I modes visited (of {n_modes})",
            lambda a: ", ".join(str(m) for m in a.modes_visited if m > 0),
        ),
        ("dwell time min / median / max [ms]", dwell),
        ("sliding episodes", lambda a: str(a.sliding_durations.size)),
        (
            "sliding durations [ms]",
            lambda a: ", ".join(f"{1e3 * d:.0f}" for d in a.sliding_durations) or "–",
        ),
    ]
    return markdown_table(
        ["quantity", *(a.name for a in analyses.values())],
        [[label, *(fn(a) for a in analyses.values())] for label, fn in rows],
    )


def _rate_map_section(speeds: np.ndarray, omegas: np.ndarray, table: np.ndarray) -> list[str]:
    return [
        *markdown_table(
            ["ω [rad/s] \\ speed [m/s]", *(f"{v:.2g}" for v in speeds)],
            [[f"{w:.2g}", *(f"{x:.1f}" for x in r)] for w, r in zip(omegas, table, strict=True)],
        ),
        "",
        "Translation alone and rotation alone each give a rate proportional to their "
        "size. Together the rate is close to the larger of the two, not their sum: the "
        "mean over directions of abs(a cos χ + b) is abs(b) while abs(b) ≥ abs(a), so "
        "while `L_a abs(ω)` exceeds the speed, translating adds no switches on average.",
    ]


def _dwell_sentence(dwell: DwellTimeResult, analyses: dict[str, SwitchingStudy]) -> str:
    if dwell.verified and dwell.bound == 0.0:
        return (
            "The non-rotating velocity dynamics of all modes share a common quadratic Lyapunov "
            "function (see [stability.md](stability.md)), so the minimum dwell time "
            "(Geromel–Colaneri) is **0**: switching between them at any rate is stable, and "
            "the shortest dwell times above cannot destabilise the linear velocity dynamics."
        )
    if dwell.verified:
        return (
            f"Minimum dwell time (Geromel–Colaneri): {dwell.bound:.4g} s, against a "
            "shortest simulated dwell of "
            f"{1e3 * min(a.dwell_statistics()['min'] for a in analyses.values()):.2f} ms."
        )
    return "No dwell-time bound could be certified for the non-rotating modes."


def _switches_per_turn_section(spt: SwitchesPerTurnStudy) -> list[str]:
    rows = [
        [
            k,
            ", ".join(map(str, spt.switch_counts[i])),
            ", ".join(f"{x:.1f}" for x in spt.predicted_counts[i]),
            f"{spt.subsystem_frequency[i]:.2f}",
            spt.sliding_episodes[i],
            _vec(1e3 * spt.max_pose_error[i], "{:.1f}"),
        ]
        for i, k in enumerate(spt.switches_per_turn)
    ]
    header = [
        "switches per turn k",
        "switches per wheel (simulated)",
        "predicted",
        "subsystem changes [Hz]",
        "sliding episodes",
        "max pose error x, y [mm]; θ [mrad]",
    ]
    return [
        "",
        "## Other switch-wheel mechanisms (Remark 1)",
        "",
        "The same robot and input with contact laws of `k` switches per wheel turn (only "
        f"the contact law changes), {spt.t_final:g} s of Case 1:",
        "",
        *markdown_table(header, rows, "rllrrl"),
        "",
        "The switching frequency grows linearly with `k` as predicted; the model error does "
        "not fall monotonically with it (see the last column): more, smaller switches "
        "average better, but where they fall against the wheel reversals matters too.",
    ]


def _modes_sentence(analyses: dict[str, SwitchingStudy], n_modes: int) -> str:
    """A sentence on the modes visited that follows the data (all, or which are missing)."""
    parts = []
    every = True
    for key, a in analyses.items():
        seen = {m for m in a.modes_visited if m > 0}
        missing = sorted(set(range(1, n_modes + 1)) - seen)
        every &= not missing
        parts.append(
            f"all {n_modes} in case {key}"
            if not missing
            else f"{len(seen)} of {n_modes} in case {key} (never {', '.join(map(str, missing))})"
        )
    tail = (
        "every mode appears here, although the paper rightly notes that not all need to"
        if every
        else "not every mode appears, as the paper notes can happen"
    )
    return f"Table I modes visited: {', '.join(parts)} — {tail}."


#: What to see in each figure, by its title (before any comma).
_CAPTIONS = {
    "active subsystem": "The Table I mode the robot is in, over the first 10 s: it changes at "
    "every contact switch of any wheel (0 while a wheel slides).",
    "dwell-time histogram": "How long the robot stays in one mode between changes; the dashed "
    "line is the median.",
    "switching frequency against switches per turn": "Mode changes and contact switches per "
    "second for wheels with more switches per turn, against the prediction from the wheel "
    "speeds along the reference: the rate grows in proportion.",
}
