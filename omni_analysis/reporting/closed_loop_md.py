"""``closed_loop.md``: open loop against the two tracking controllers, continuous and sampled."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..closedloop import ClosedLoopStudy

__all__ = ["closed_loop_report", "closed_loop_summary"]


def _mm(v: np.ndarray) -> str:
    """Millimetres (mrad) with round-off shown as a bound."""
    return ", ".join(
        "< 1e-6" if abs(x) < 1e-9 else f"{1e3 * x:.3g}" for x in np.asarray(v).tolist()
    )


def _ratio(avg: np.ndarray, sw: np.ndarray) -> str:
    """The compensation's gain, or a bound when the switching-aware error is round-off."""
    parts = []
    for a, s in zip(np.asarray(avg).tolist(), np.asarray(sw).tolist(), strict=True):
        parts.append(f"> {a / 1e-9:.0e}" if s < 1e-9 else f"{a / s:.1f}")
    return ", ".join(parts)


def closed_loop_report(
    studies: list[ClosedLoopStudy],
    offsets: dict[str, list[tuple[float, float, float]]],
    figures: dict[str, dict[str, str]],
) -> str:
    """The closed-loop report (Markdown).

    Parameters
    ----------
    studies : list of ClosedLoopStudy
        One per reference.
    offsets : dict
        For each controller name, ``(t, position error [m], heading error [rad])`` after a
        5 cm initial offset.
    figures : dict
        Per study name, figure title to relative PNG path.

    Returns
    -------
    str
        Markdown.
    """
    first = studies[0]
    lines = [
        "# Closed loop on the switched robot",
        "",
        "The detailed (switched) model driven along each reference in open loop (the paper's "
        "experiment: the average model's inverse dynamics), by the computed-torque controller "
        "designed on the average model, and by the switching-aware one that uses the contact "
        "radii (`L*` while a wheel slides) — each controller continuous and sampled at "
        f"{1 / first.dt:g} Hz (zero-order hold), the voltage saturated at {first.u_max:g} V. "
        "Both controllers use the same world-frame pose-error gains (LQR on the error "
        "dynamics), so they are correct at any heading. Errors are measured on a 10 ms grid; "
        "the voltage ripple is the applied voltage minus the average model's feedforward.",
        "",
    ]
    for st in studies:
        lines += [
            f"## {st.name} ({st.t_final:g} s)",
            "",
            "| controller | timing | RMS pose error x, y [mm]; θ [mrad] | max pose error x, y "
            "[mm]; θ [mrad] | RMS velocity ripple vx, vy [mm/s]; ω [mrad/s] | RMS voltage "
            "ripple [V] | time saturated [s] | time sliding [s] |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        ]
        for r in st.runs:
            lines.append(
                f"| {r.controller} | {r.timing} | {_mm(r.pose_error_rms)} | "
                f"{_mm(r.pose_error_max)} | {_mm(r.velocity_ripple_rms)} | "
                f"{r.voltage_ripple_rms:.3f} | {r.time_saturated:.2f} | {r.sliding_time:.3f} |"
            )
        for timing in ("continuous", "sampled"):
            avg = st.run("average-model controller", timing).pose_error_rms
            sw = st.run("switching-aware controller", timing).pose_error_rms
            lines.append("")
            lines.append(
                f"{timing.capitalize()}: the switching costs the average-model controller an "
                f"RMS error of ({_mm(avg)}) mm / mrad; the compensation divides it by "
                f"({_ratio(avg, sw)})."
            )
        lines.append("")
        for title, rel in figures.get(st.name, {}).items():
            lines += [f"![{title}]({rel})", ""]
    lines += [
        "## Starting 5 cm off",
        "",
        f"{first.name}, the robot starting 5 cm off in x, sampled controllers: the position "
        "and heading error at a few instants (both converge; the pose error obeys the designed "
        "error dynamics up to the switching the average-model controller ignores).",
        "",
        "| controller | "
        + " | ".join(f"t = {t:g} s" for t, _, _ in next(iter(offsets.values())))
        + " |",
        "|---|" + "---:|" * len(next(iter(offsets.values()))),
    ]
    for name, rows in offsets.items():
        cells = [f"{1e3 * e:.3g} mm, {1e3 * h:.3g} mrad" for _, e, h in rows]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "What this shows, in the numbers above: in open loop the average model's input leaves "
        "the detailed robot centimetres off; a controller designed on the average model "
        "brings that to millimetres, and the rest is the switching it does not know about. "
        "Knowing the contact radii removes it: continuous, the switching-aware controller "
        "makes the error dynamics exactly linear (the error is round-off); sampled, what is "
        "left is the zero-order hold between samples.",
    ]
    return "\n".join(lines)


def closed_loop_summary(studies: list[ClosedLoopStudy]) -> dict[str, Any]:
    """The ``closed_loop`` section of ``summary.json``.

    Parameters
    ----------
    studies : list of ClosedLoopStudy
        One per reference.

    Returns
    -------
    dict
        Per reference: duration, sample time, voltage limit and each run's measures.
    """
    return {
        st.name: {
            "t_final": st.t_final,
            "dt": st.dt,
            "u_max": st.u_max,
            "runs": [r.summary() for r in st.runs],
        }
        for st in studies
    }
